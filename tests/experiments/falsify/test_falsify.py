"""`fenceless falsify`: the behaviour box -> plausible tracks, the objective, the search's
outputs, their replay with `fenceless run --worker-csv`, determinism across worker counts."""

from __future__ import annotations

import itertools
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from fenceless.cell.people.motion import CsvTrack
from fenceless.experiments.cli.main import main
from fenceless.experiments.falsify.search import (
    CONTACT_SPEED_WEIGHT,
    CONTACT_TIME_WEIGHT,
    FalsifyConfig,
    falsify,
    keep_out_discs,
    objective,
)
from fenceless.experiments.falsify.space import BehaviourSpace, csv_heading_supported

CYCLE_S = 6.4
TIMING_KEYS = ("search_wall_time_s", "seconds_per_evaluation")
JSON_KEYS = (
    "safeguard",
    "max_speed_mps",
    "budget",
    "evaluations",
    "margin_m",
    "contacts_moving",
    "seed",
    "progress",
    "best_parameters",
    "duration_s",
)


def _space(max_speed: float = 1.6, duration: float = 12.0) -> BehaviourSpace:
    return BehaviourSpace(max_speed, duration, CYCLE_S, keep_out_discs())


def _u(space: BehaviourSpace, **values: float) -> np.ndarray:
    """A box vector at the middle, with some coordinates set (as values in [0, 1])."""
    names = [d.name for d in space.dims()]
    u = np.full(space.n, 0.5)
    for name, v in values.items():
        u[names.index(name)] = v
    return u


# --------------------------------------------------------------------------- the behaviour box


def test_every_box_vector_gives_a_track_within_the_speed_bound_and_outside_the_fixtures():
    """200 random vectors: row speeds <= --max-speed, no row inside a keep-out disc."""
    space = _space(max_speed=1.3)
    discs = np.array(space.keep_out)
    rng = np.random.default_rng(7)
    for _ in range(200):
        track = space.track(space.decode(rng.random(space.n)))
        assert track.t[0] == 0.0 and track.t[-1] == pytest.approx(12.0)
        assert track.max_speed_mps() <= 1.3 * (1 + 1e-12)
        assert track.min_clearance_m(discs) >= -1e-9


def test_a_turn_point_inside_the_table_stops_the_worker_at_its_rim():
    """Walking at the table's centre ends on a keep-out rim, not inside: no walking through."""
    space = _space()
    # start on the +x side (azimuth 0), walk to (0.6, 0) (inside the table discs), dwell.
    u = _u(space, start_azimuth_rad=0.5, turn1_azimuth_rad=0.5, turn2_azimuth_rad=0.5)
    u[[d.name for d in space.dims()].index("turn1_radius_m")] = 0.6 / 1.8
    u[[d.name for d in space.dims()].index("turn2_radius_m")] = 0.6 / 1.8
    track = space.track(space.decode(u))
    end = track.xy[-1]
    assert track.min_clearance_m(np.array(space.keep_out)) == pytest.approx(0.0, abs=1e-6)
    assert end[0] > 0.95  # stopped at the table discs' rim (x = 0.98 on the axis)
    assert np.hypot(*(track.xy[0] - end)) > 0.5  # it did walk


def test_the_reach_starts_at_its_phase_of_the_robot_cycle_after_the_worker_arrives():
    """reach_phase p: the reach starts at the first k * cycle + p * cycle after the arrival,
    and the worker stands still from the arrival until after the retraction."""
    space = _space()
    u = _u(space, reach_on=1.0, reach_turn=0.0, reach_phase=0.3, turn1_dwell_s=0.0)
    b = space.decode(u)
    track = space.track(b)
    assert track.reach_s is not None
    start, end = track.reach_s
    phase = (start % CYCLE_S) / CYCLE_S
    assert phase == pytest.approx(0.3, abs=0.02 / CYCLE_S + 1e-9)
    rows = np.flatnonzero(np.all(np.isfinite(track.reach_xyz), axis=1))
    assert track.t[rows[0]] == start and track.t[rows[-1]] == end
    assert end - start == pytest.approx(b.parameters["reach_duration_s"], abs=0.011)
    still = (track.t >= start - 1e-9) & (track.t <= end + 0.5)
    assert np.ptp(track.xy[still], axis=0).max() == 0.0


def test_the_written_csv_reads_back_with_the_reach_and_the_speed_bound(tmp_path):
    """The CSV replays as a CsvTrack under --max-speed, with one reach at the track's times."""
    space = _space(max_speed=1.1)
    track = space.track(space.decode(_u(space, reach_on=1.0, turn1_dwell_s=0.0)))
    path = tmp_path / "t.csv"
    track.to_csv(path)
    replay = CsvTrack.from_csv(path, max_speed_mps=1.1)
    np.testing.assert_array_equal(replay.xy, track.xy)
    assert track.reach_s is not None and len(replay.reaches) == 1
    assert (replay.reaches[0].start_s, replay.reaches[0].end_s) == track.reach_s


# --------------------------------------------------------------------------- the objective


def test_objective_is_the_margin_until_contact_then_ranks_contacts_by_time_and_speed():
    """No contact: the margin; a moving contact: 0 minus the duration and speed bonus."""
    assert objective({"min_separation_moving_m": 0.42, "contact_events": []}) == (0.42, 0.42)
    still = {"t_start": 1.0, "t_end": 3.0, "max_link_speed_mps": 0.0, "moving": False}
    assert objective({"min_separation_moving_m": 0.2, "contact_events": [still]})[0] == 0.2
    ev = {"t_start": 1.0, "t_end": 1.5, "max_link_speed_mps": 1.2, "moving": True}
    ev2 = {**ev, "t_start": 4.0, "t_end": 5.0, "max_link_speed_mps": 0.3}
    f, margin = objective({"min_separation_moving_m": 0.0, "contact_events": [ev, ev2]})
    assert margin == 0.0
    assert f == pytest.approx(-(CONTACT_TIME_WEIGHT * 1.5 + CONTACT_SPEED_WEIGHT * 1.2))
    longer = {**ev, "t_end": 3.0}
    assert objective({"min_separation_moving_m": 0.0, "contact_events": [longer]})[0] < f


# --------------------------------------------------------------------------- searches


def _run(tmp: Path, name: str, safeguard: str, budget: int, duration: float, *extra: str) -> Path:
    """``fenceless falsify`` into ``tmp/name`` (seed 3 unless ``extra`` gives another)."""
    out = tmp / name
    argv = ["falsify", "--safeguard", safeguard, "--budget", str(budget), "--out", str(out)]
    assert main([*argv, "--duration", str(duration), "--seed", "3", *extra]) == 0
    return out


@pytest.fixture(scope="module")
def none_run(tmp_path_factory) -> Path:
    """A 12-evaluation search against `none` (5 s episodes, two generations of 6 on 2 workers,
    speed bound 1.4 m/s)."""
    tmp = tmp_path_factory.mktemp("falsify")
    args = ("--max-speed", "1.4", "--popsize", "6", "--workers", "2", "--seed", "0")
    return _run(tmp, "none", "none", 12, 5.0, *args)


@pytest.fixture(scope="module")
def zones_runs(tmp_path_factory) -> tuple[Path, Path]:
    """The same 6-evaluation search against `zones` (3 s episodes) with 1 and with 2 workers."""
    tmp = tmp_path_factory.mktemp("falsify")
    args = ("--popsize", "4", "--turns", "1")
    one = _run(tmp, "w1", "zones", 6, 3.0, *args, "--workers", "1")
    two = _run(tmp, "w2", "zones", 6, 3.0, *args, "--workers", "2")
    return one, two


def test_against_none_the_search_finds_a_moving_contact_within_twelve_evaluations(none_run):
    """`none` never slows: a walk into the sweep is a moving contact (margin 0)."""
    data = json.loads((none_run / "falsify.json").read_text())
    assert data["margin_m"] == 0.0
    assert data["contacts_moving"] >= 1
    assert data["objective_m"] < 0.0


def test_falsify_json_has_every_key_and_a_monotone_progress_curve(none_run):
    """falsify.json: the documented keys, budget used exactly, the best-so-far never rises."""
    data = json.loads((none_run / "falsify.json").read_text())
    assert set(JSON_KEYS) <= set(data)
    assert data["evaluations"] == data["budget"] == 12
    assert (data["safeguard"], data["max_speed_mps"], data["seed"]) == ("none", 1.4, 0)
    e, m = zip(*data["progress"], strict=True)
    assert list(e) == list(range(e[0], 13))
    assert all(b <= a for a, b in itertools.pairwise(m))
    assert (
        m[-1] == data["margin_m"] == min(x for x in data["evaluation_margins_m"] if x is not None)
    )
    space = BehaviourSpace(1.6, 12.0, CYCLE_S, keep_out_discs(), heading=csv_heading_supported())
    assert list(data["best_parameters"]) == [d.name for d in space.dims()]
    assert (none_run / "progress.png").stat().st_size > 1000
    assert (none_run / "worst" / "trace.csv").is_file()
    assert not (none_run / ".candidates").exists()


def test_the_hazard_log_lists_distinct_kinds_with_a_replayable_track_and_gifs(none_run, tmp_path):
    """hazards.json: one record per kind (no two alike), most severe first, each with its
    track; the first 3 have a GIF; the first hazard's track replays to a moving contact."""
    log = json.loads((none_run / "hazards.json").read_text())
    hazards = log["hazards"]
    data = json.loads((none_run / "falsify.json").read_text())
    assert len(hazards) == data["hazard_kinds"] >= 1
    kinds = [h["kind"] for h in hazards]
    assert len(set(kinds)) == len(kinds)
    assert all(h["kind"] == f"{h['region']}/{h['link']}/{h['phase']}" for h in hazards)
    assert [h["objective_m"] for h in hazards] == sorted(h["objective_m"] for h in hazards)
    assert hazards[0]["objective_m"] == data["objective_m"]
    assert data["first_failure_evaluation"] == min(h["found_at_evaluation"] for h in hazards)
    for k, h in enumerate(hazards):
        assert (none_run / h["track_csv"]).is_file()
        assert (h["gif"] is not None) == (k < 3)
        if h["gif"]:
            assert (none_run / h["gif"]).read_bytes()[:6] == b"GIF89a"
    argv = ["run", "--worker-csv", str(none_run / hazards[0]["track_csv"]), "--safeguard", "none"]
    argv += ["--duration", "5", "--seed", "0", "--max-track-speed", "1.4"]
    assert main([*argv, "--out", str(tmp_path / "replay"), "--no-trace"]) == 0
    summary = json.loads((tmp_path / "replay" / "summary.json").read_text())
    assert summary["contacts_moving"] == hazards[0]["contacts_moving"] >= 1


def test_the_worst_track_never_exceeds_max_speed(none_run):
    """Every row-to-row speed of worst_track.csv is within --max-speed 1.4 m/s."""
    rows = np.genfromtxt(none_run / "worst_track.csv", delimiter=",", names=True, dtype=None)
    t, x, y = rows["t"], rows["x"], rows["y"]
    speed = np.hypot(np.diff(x), np.diff(y)) / np.diff(t)
    assert speed.max() <= 1.4 * (1 + 1e-9)
    assert speed.max() > 0.3  # it walks
    CsvTrack.from_csv(none_run / "worst_track.csv", max_speed_mps=1.4)  # accepted


@pytest.mark.parametrize("which", ["none", "zones"])
def test_fenceless_run_replays_the_worst_track_to_the_reported_margin_and_contacts(
    which, none_run, zones_runs, tmp_path
):
    """`fenceless run --worker-csv DIR/worst_track.csv` (same safeguard, duration, seed) gives
    the margin and moving contacts falsify.json reports."""
    out = none_run if which == "none" else zones_runs[1]
    data = json.loads((out / "falsify.json").read_text())
    argv = ["run", "--worker-csv", str(out / "worst_track.csv"), "--safeguard", which]
    argv += ["--duration", str(data["duration_s"]), "--seed", str(data["seed"])]
    assert main([*argv, "--out", str(tmp_path / "replay"), "--no-trace"]) == 0
    summary = json.loads((tmp_path / "replay" / "summary.json").read_text())
    assert summary["min_separation_moving_m"] == data["margin_m"]
    assert summary["contacts_moving"] == data["contacts_moving"]
    assert data["replay_matches"] is True


def test_the_same_seed_gives_the_same_search_with_one_and_two_workers(zones_runs):
    """Identical falsify.json (timings aside) and worst track for --workers 1 and 2."""
    one, two = (json.loads((p / "falsify.json").read_text()) for p in zones_runs)
    for d in (one, two):
        for key in TIMING_KEYS:
            d.pop(key)
    assert one == two
    assert one["evaluations"] == 6 and len(one["evaluation_margins_m"]) == 6
    a, b = ((p / "worst_track.csv").read_text() for p in zones_runs)
    assert a == b


def test_another_seed_searches_other_behaviours(zones_runs, tmp_path):
    """The seed matters: seed 4 evaluates other candidates than seed 3 (first generation)."""
    cfg = FalsifyConfig("zones", budget=2, duration_s=1.0, seed=4, turns=1, popsize=2)
    data = falsify(cfg, tmp_path / "s4", workers=1)
    seed3 = json.loads((zones_runs[0] / "falsify.json").read_text())
    assert data["best_unit_vector"] != seed3["best_unit_vector"]
    assert math.isfinite(data["margin_m"])


# --------------------------------------------------------------------------- bad input

_BAD = [
    (["--budget", "0"], "--budget"),
    (["--max-speed", "0"], "--max-speed"),
    (["--max-speed", "3.5"], "--max-speed"),
    (["--duration", "-1"], "--duration"),
    (["--safeguard", "bogus"], "--safeguard"),
    (["--turns", "0"], "--turns"),
    (["--seed", str(2**32)], "--seed"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "exclude each other"),
    (["--scenario", "no_such_scenario"], "no_such_scenario"),
]


@pytest.mark.parametrize(("args", "needle"), _BAD, ids=[" ".join(a) for a, _ in _BAD])
def test_bad_falsify_input_is_one_line_exit_2(args, needle, tmp_path, capsys):
    """Each bad option ends in one line `fenceless: error: ...` naming it, exit 2, no output."""
    out = tmp_path / "o"
    argv = ["falsify", "--safeguard", "none", "--budget", "2", "--out", str(out), *args]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("fenceless: error:")
    assert "\n" not in err and "Traceback" not in err
    assert needle in err
    assert not (out / "falsify.json").exists()


def test_an_out_that_is_a_file_is_one_line_exit_2(tmp_path, capsys):
    """--out naming an existing file is refused before any episode runs."""
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["falsify", "--safeguard", "none", "--budget", "2", "--out", str(f)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("fenceless: error: ") and "'--out'" in err and "\n" not in err
    assert "is a file; expected a folder" in err


# --------------------------------------------------------------------------- Dask


@pytest.mark.slow
def test_a_real_dask_cluster_gives_the_same_search_as_local_workers(zones_runs, tmp_path):
    """A scheduler and two worker processes on loopback run the search to the same result."""
    pytest.importorskip("distributed", reason="the optional extra fenceless[dask] is missing")
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[3])}
    sched_file = tmp_path / "scheduler.json"
    log = (tmp_path / "dask.log").open("w")
    common = {"env": env, "cwd": tmp_path, "start_new_session": True, "stdout": log, "stderr": log}
    procs = [
        subprocess.Popen(
            [sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port", "0",
             "--no-dashboard", "--scheduler-file", str(sched_file), "--idle-timeout", "300"],
            **common,
        )
    ]  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while not sched_file.exists():
            assert procs[0].poll() is None and time.monotonic() < deadline, "no scheduler"
            time.sleep(0.1)
        time.sleep(0.2)
        address = json.loads(sched_file.read_text())["address"]
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "dask", "worker", address, "--nworkers", "2", "--nthreads",
             "1", "--no-dashboard", "--host", "127.0.0.1", "--death-timeout", "60"],
            **common,
        ))  # fmt: skip
        args = ("--popsize", "4", "--turns", "1", "--scheduler", address)
        out = _run(tmp_path, "dask", "zones", 6, 3.0, *args)
    finally:
        for p in reversed(procs):
            os.killpg(p.pid, signal.SIGTERM)
        for p in reversed(procs):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=10)
        log.close()
    local, dask = (json.loads((p / "falsify.json").read_text()) for p in (zones_runs[0], out))
    for d in (local, dask):
        for key in TIMING_KEYS:
            d.pop(key)
    assert dask == local
