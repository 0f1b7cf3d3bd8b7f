"""Inputs that used to crash or hang `fenceless run` (issue "Hardening", part 5): each ends with
one line ``fenceless: error: ...`` naming the option, file or field, the value and what was
expected, exit status 2, no traceback, in bounded time -- or runs correctly."""

from __future__ import annotations

import importlib
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from fenceless.cell.people.motion import ApproachRetreat, ScriptedWaypoints
from fenceless.cell.people.motion.scripted import EXACT_CYCLES
from fenceless.experiments.cli.main import main

REPO = Path(__file__).resolve().parents[3]

EARLY_S = 1.0
"""Wall-time bound of an error found before the cell is built (imports already done)."""

SIZED_S = 10.0
"""Wall-time bound of an error found when the safeguard is sized (after the cell is built)."""


@pytest.fixture(scope="module", autouse=True)
def _warm_imports() -> None:
    """Import what a run imports lazily, so the timings measure the work, not the imports."""
    for module in (
        "fenceless.experiments.episode.episode",
        "fenceless.experiments.batch.settings",
        "fenceless.experiments.api",
    ):
        importlib.import_module(module)
    from fenceless.experiments.episode import plausibility

    plausibility._body_radius_m()  # reads the worker URDF once (cached), as a run would


def _reach_scenario(target: str) -> str:
    """A worker who walks toward the robot and reaches for ``target`` from 0.1 s to 0.5 s."""
    return (
        '[worker]\nmodel = "waypoints"\npoints = [[1.0, 2.6], [1.0, 2.0]]\nspeeds = [1.0]\n'
        f'reaches = [{{ side = "right", target = {target}, start_s = 0.1, end_s = 0.5 }}]\n'
    )


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Bad (and a few good) scenario files and CSV tracks."""
    d = tmp_path_factory.mktemp("inputs")
    absent = '[worker]\nmodel = "absent"\n'
    texts = {
        "physics_1.toml": "physics_hz = 1\n" + absent,
        "nan.toml": "duration_s = nan\n" + absent,
        "huge.toml": "duration_s = 1e400\n" + absent,
        "long.toml": "duration_s = 1e9\n" + absent,
        "huge_int.toml": "safety_hz = 100000000000000000000000000000000000\n" + absent,
        "far_point.toml": (
            '[worker]\nmodel = "crossing"\nstart = [1e300, 0]\nend = [0, 0]\nspeed = 1.0\n'
        ),
        "repeat.toml": (
            'duration_s = 2.0\n[worker]\nmodel = "approach_retreat"\nstart = [1.0, 2.6]\n'
            "target = [0.15, 0.62]\nspeed = 1.0\nrepeat = 100000000\n"
        ),
        "overlap.toml": (
            '[[workers]]\nmodel = "waypoints"\npoints = [[1.0, 2.6], [1.0, 2.0]]\nspeeds = [1.0]\n'
            '[[workers]]\nmodel = "waypoints"\npoints = [[1.3, 2.6], [1.0, 2.0]]\nspeeds = [1.0]\n'
        ),
        "reach_far.toml": _reach_scenario("[6.0, 0.45, 1.1]"),
        "reach_below.toml": _reach_scenario("[1.0, 2.0, -1.0]"),
        "unsorted.csv": "t,x,y\n0,0,3\n2,0,3.5\n1,0,3\n",
        "fast.csv": "t,x,y\n0,0,3\n0.1,0,4\n",
        "far.csv": "t,x,y\n0,0,3\n0.1,0,40\n",
    }
    out = {}
    for name, text in texts.items():
        (d / name).write_text(text)
        out[name] = d / name
    for name in ("folder.csv", "folder.toml"):
        (d / name).mkdir()
        out[name] = d / name
    (d / "a_file").write_text("not a folder")
    out["a_file"] = d / "a_file"
    return out


def _run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str, float]:
    t0 = time.perf_counter()
    rc = main(args)
    elapsed = time.perf_counter() - t0
    cap = capsys.readouterr()
    return rc, cap.out, cap.err, elapsed


def _one_line_error(rc: int, err: str) -> str:
    lines = err.splitlines()
    assert rc == 2, err
    assert len(lines) == 1, err
    assert lines[0].startswith("fenceless: error: ")
    assert "Traceback" not in err
    return lines[0]


# Each: the arguments after `run` (with {name} for a file of the `files` fixture) and words the
# one-line message must contain.
EARLY = [
    (["--duration", "1e-9"], ["'--duration'", "at least one physics step (0.001 s)"]),
    (["--duration", "1e9"], ["'--duration'", "1000000000.0", "at most 3600 s"]),
    (["--duration", "nan"], ["'--duration'", "'nan' is not a finite number"]),
    (["--duration", "inf"], ["'--duration'", "'inf' is not a finite number"]),
    (["--duration", "-inf"], ["'--duration'", "'-inf' is not a finite number"]),
    (["--seed", "-1"], ["'--seed'", "-1 is not in the range x>=0"]),
    (["--safeguard", "ssm", "--set", "v_h_mps=fast"], ["--set v_h_mps=fast", "not a number"]),
    (
        ["--safeguard", "predictive", "--set", "include_links=no"],
        ["--set include_links=no", "'no' is not true or false"],
    ),
    (
        ["--safeguard", "predictive", "--set", "include_links=0"],
        ["--set include_links=0", "'0' is not true or false"],
    ),
    (
        ["--safeguard", "zones", "--set", "include_links=0"],
        ["unknown setting 'include_links' of safeguard 'zones'", "valid settings: axis_xy_m"],
    ),
    (
        ["--safeguard", "predictive", "--set", "alpha=nan"],
        ["--set alpha=nan", "'nan' is not a number (only finite numbers)"],
    ),
    (
        ["--safeguard", "predictive", "--set", "alpha=-1"],
        ["alpha=-1.0", "expected a finite value >= 0"],
    ),
    (
        ["--safeguard", "predictive_zones", "--set", "predictive.alpha=nan"],
        ["--set predictive.alpha=nan", "only finite numbers"],
    ),
    (
        ["--safeguard", "predictive_zones", "--set", "predictive.nope=1"],
        ["unknown setting 'nope' of safeguard 'predictive_zones' layer 'predictive'"],
    ),
    (
        ["--safeguard", "predictive_zones", "--set", "predictive=1"],
        ["'predictive' is a layer", "LAYER.FIELD=VALUE"],
    ),
    (["--safeguard", "ssm", "--set", "novalue"], ["--set 'novalue'", "expected KEY=VALUE"]),
    (
        ["--safeguard", "ssm", "--set", "v_h_mps=1", "--set", "v_h_mps=2"],
        ["--set v_h_mps given twice"],
    ),
    (["--safeguard", "ssm", "--set", "bad\nkey=1"], ["unknown setting 'bad\\nkey'"]),
    (["--safety-rate-hz", "7"], ["'--safety-rate-hz'", "a divisor of physics_hz = 1000"]),
    (["--safety-rate-hz", "2000"], ["'--safety-rate-hz'", "<= physics_hz = 1000.0"]),
    (["--safety-rate-hz", "nan"], ["'--safety-rate-hz'", "not a finite number"]),
    (["--safety-rate-hz", "0"], ["'--safety-rate-hz'", "expected a number > 0 [Hz]"]),
    (["--scenario", "{physics_1.toml}"], ["physics_1.toml", "physics_hz = 1.0", "[10, 10000]"]),
    (["--scenario", "{nan.toml}"], ["nan.toml", "duration_s = nan", "a finite number"]),
    (["--scenario", "{huge.toml}"], ["huge.toml", "duration_s = inf"]),
    (["--scenario", "{long.toml}"], ["long.toml", "duration_s = 1000000000.0", "at most 3600"]),
    (["--scenario", "{huge_int.toml}"], ["huge_int.toml", "safety_hz = 1e+35"]),
    (["--scenario", "{far_point.toml}"], ["far_point.toml", "worker.start", "within +-10 m"]),
    (["--scenario", "{folder.toml}"], ["folder.toml", "is a directory"]),
    (
        ["--worker-csv", "{unsorted.csv}"],
        ["unsorted.csv", "line 4 column 't': t=1.0 after t=2.0 on line 3"],
    ),
    (
        ["--worker-csv", "{fast.csv}"],
        ["fast.csv", "line 3: 10 m/s from the previous row, expected at most 3 m/s"],
    ),
    (
        ["--worker-csv", "{fast.csv}", "--max-track-speed", "5"],
        ["fast.csv", "expected at most 5 m/s"],
    ),
    (["--worker-csv", "{far.csv}"], ["far.csv", "line 3: position (0.0, 40.0) m"]),
    (["--worker-csv", "{folder.csv}"], ["'--worker-csv'", "folder.csv", "is a directory"]),
    (["--max-track-speed", "5"], ["'--max-track-speed'", "expected --worker-csv FILE"]),
    (
        ["--worker-csv", "{fast.csv}", "--max-track-speed", "0"],
        ["'--max-track-speed'", "expected a number > 0 [m/s]"],
    ),
    (["--out", "{a_file}/sub"], ["'--out'", "Not a directory", "a_file"]),
    (
        ["--scenario", "{overlap.toml}"],
        ["overlap.toml", "workers[0] and workers[1] start 0.300 m apart", "at least 0.462 m"],
    ),
    (
        ["--scenario", "{reach_far.toml}"],
        ["reach_far.toml", "worker.reaches[0].target = [6.0, 0.45, 1.1]", "arm's length (0.77 m"],
    ),
    (
        ["--scenario", "{reach_below.toml}"],
        ["reach_below.toml", "worker.reaches[0].target = [1.0, 2.0, -1.0]", "expected z >= 0"],
    ),
]


def _expand(args: list[str], files: dict[str, Path]) -> list[str]:
    out = []
    for a in args:
        if a.startswith("{") and "}" in a:
            name, _, rest = a[1:].partition("}")
            a = str(files[name]) + rest
        out.append(a)
    return out


@pytest.mark.parametrize(("args", "needles"), EARLY, ids=[" ".join(a) for a, _ in EARLY])
def test_bad_input_is_refused_in_one_line_before_any_work(args, needles, files, tmp_path, capsys):
    """Each bad input: one line naming the option/file/field, the value and what was
    expected; exit 2; found before the cell is built (well under a second); no folder made."""
    out = tmp_path / "out"
    argv = ["run", "--duration", "0.05", "--out", str(out), *_expand(args, files)]
    rc, _, err, elapsed = _run(argv, capsys)
    line = _one_line_error(rc, err)
    for needle in needles:
        assert needle in line
    assert "np.float64" not in line
    assert elapsed < EARLY_S
    assert not out.exists()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the display check is Linux's")
def test_gui_without_a_display_is_refused_in_one_line(tmp_path, capsys, monkeypatch):
    """``run --gui`` with no X or Wayland display named: one line naming ``--gui`` and why,
    exit 2, before any work and with no folder made (PyBullet would print its own message and
    exit 1)."""
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    out = tmp_path / "out"
    rc, _, err, elapsed = _run(["run", "--gui", "--duration", "0.05", "--out", str(out)], capsys)
    line = _one_line_error(rc, err)
    assert "'--gui'" in line and "no display" in line
    assert elapsed < EARLY_S and not out.exists()


def test_workers_apart_and_reaches_within_the_arm_run(files, tmp_path, capsys):
    """The checks refuse only what they should: two workers 0.5 m apart and a reach for a
    point about 0.6 m in front of the shoulder run."""
    ok = tmp_path / "ok.toml"
    ok.write_text(files["overlap.toml"].read_text().replace("[1.3, 2.6]", "[1.5, 2.6]"))
    reach = tmp_path / "reach_ok.toml"
    reach.write_text(_reach_scenario("[1.0, 2.0, 1.2]"))
    for scenario in (ok, reach):
        rc, _, err, _ = _run(
            [
                "run",
                "--scenario",
                str(scenario),
                "--duration",
                "0.05",
                "--out",
                str(tmp_path / scenario.stem),
            ],
            capsys,
        )
        assert rc == 0, err


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux's /proc")
def test_an_out_folder_that_cannot_be_created_is_named(capsys):
    """--out in a folder nobody can create (under /proc) is refused up front."""
    rc, _, err, elapsed = _run(["run", "--duration", "0.05", "--out", "/proc/nope/out"], capsys)
    line = _one_line_error(rc, err)
    assert "'--out'" in line and "'/proc/nope/out'" in line and "expected a writable folder" in line
    assert elapsed < EARLY_S


SIZED = [
    (["--safeguard", "zones", "--safety-rate-hz", "0.001"], ["zones: the protective field"]),
    (["--safeguard", "zones", "--safety-rate-hz", "0.5"], ["with a 2 s cycle", "(4.315 m)"]),
    (["--safeguard", "ssm", "--safety-rate-hz", "0.001"], ["ssm: the separation needs"]),
    (["--safeguard", "ssm", "--safety-rate-hz", "0.5"], ["S_p(0) = 4.588 m", "2 s cycle"]),
    (["--safeguard", "predictive", "--safety-rate-hz", "0.001"], ["prediction horizon"]),
    (["--safeguard", "predictive_zones", "--safety-rate-hz", "0.001"], ["prediction horizon"]),
    (
        ["--safeguard", "zones", "--set", 'scanners=["us_0"]'],
        [
            "scanners: sensor 'us_0' is of kind 'ultrasonic'",
            "['scanner_0', 'scanner_1', 'scanner_2']",
        ],
    ),
]


@pytest.mark.parametrize(("args", "needles"), SIZED, ids=[" ".join(a) for a, _ in SIZED])
def test_a_rate_or_setting_the_safeguard_cannot_be_sized_for_is_refused(
    args, needles, tmp_path, capsys
):
    """A safety rate (or sensor choice) at which a safeguard's sizing is invalid: one line from
    the safeguard, before the episode runs."""
    rc, _, err, elapsed = _run(
        ["run", "--duration", "0.05", "--out", str(tmp_path / "o"), *args], capsys
    )
    line = _one_line_error(rc, err)
    for needle in needles:
        assert needle in line
    assert elapsed < SIZED_S
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("safeguard", ["none", "zones", "ssm", "predictive", "predictive_zones"])
def test_at_1_hz_every_safeguard_runs_and_reports_the_real_cycle(safeguard, tmp_path, capsys):
    """At 1 Hz each safeguard runs (its sizing holds) and the summary carries the 1 s cycle."""
    out = tmp_path / "o"
    argv = ["run", "--safeguard", safeguard, "--safety-rate-hz", "1", "--duration", "1.0"]
    rc, _, err, _ = _run([*argv, "--out", str(out), "--no-trace"], capsys)
    assert rc == 0, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["rates_hz"]["safety"] == 1.0
    settings = summary["safeguard_settings"]
    if safeguard == "zones":
        assert settings["cycle_time_s"] == 1.0
        assert settings["fields"]["T_s"] == pytest.approx(
            settings["fields"]["scanner_response_time_s"]
            + settings["fields"]["robot_stopping_time_s"]
            + 1.0
        )
    if safeguard == "ssm":
        assert settings["derived"]["t_r_s"] == pytest.approx(0.08 + 1.0)
    if safeguard == "predictive_zones":
        assert settings["zones"]["cycle_time_s"] == 1.0


def test_dotted_settings_reach_the_layer_and_typed_values_arrive(tmp_path, capsys):
    """`--set predictive.alpha=10` reaches predictive_zones' predictive layer as the number 10;
    `include_links=false` arrives as False (not the truthy string)."""
    out = tmp_path / "o"
    argv = ["run", "--safeguard", "predictive_zones", "--duration", "0.05", "--no-trace"]
    argv += ["--set", "predictive.alpha=10", "--set", "predictive.include_links=false"]
    argv += ["--set", "zones.restart_delay_s=2", "--out", str(out)]
    rc, _, err, _ = _run(argv, capsys)
    assert rc == 0, err
    settings = json.loads((out / "summary.json").read_text())["safeguard_settings"]
    assert settings["predictive"]["alpha"] == 10.0
    assert settings["predictive"]["include_links"] is False
    assert settings["zones"]["restart_delay_s"] == 2.0


def test_compare_takes_dotted_settings_of_a_layer(tmp_path):
    """`compare --set predictive_zones.predictive.alpha=10,100` builds a two-point sweep."""
    from fenceless.experiments.api import build_grid
    from fenceless.experiments.batch.settings import parse_set_option

    g, key, values = parse_set_option("predictive_zones.predictive.alpha=10,100")
    assert (g, key, values) == ("predictive_zones", "predictive.alpha", [10.0, 100.0])
    grid = build_grid(["default"], ["predictive_zones"], 1, sweeps={g: {key: values}})
    assert [e.settings for e in grid.episodes()] == [
        (("predictive.alpha", 10.0),),
        (("predictive.alpha", 100.0),),
    ]


def test_compare_refuses_a_grid_whose_episodes_cannot_run(tmp_path, capsys):
    """A duration or scenario rate the episodes would refuse is refused when the grid is built
    (one line, exit 2), not as a batch of failed episodes."""
    base = ["compare", "--scenarios", "empty", "--safeguards", "none", "--seeds", "1"]
    rc, _, err, _ = _run([*base, "--duration", "1e9", "--out", str(tmp_path / "c")], capsys)
    assert "at most 3600 s" in _one_line_error(rc, err)
    assert not (tmp_path / "c").exists()


def test_a_huge_repeat_runs_a_short_episode_quickly(files, tmp_path, capsys):
    """approach_retreat with repeat = 1e8 (built lazily) runs its 2 s episode in seconds."""
    out = tmp_path / "o"
    argv = ["run", "--scenario", str(files["repeat.toml"]), "--out", str(out), "--no-trace"]
    rc, _, err, elapsed = _run(argv, capsys)
    assert rc == 0, err
    assert json.loads((out / "summary.json").read_text())["duration_s"] == 2.0
    assert elapsed < 20.0


def test_a_fast_track_runs_when_the_bound_is_lifted(files, tmp_path, capsys):
    """--max-track-speed lifts the CSV speed bound for stress tests."""
    out = tmp_path / "o"
    argv = ["run", "--worker-csv", str(files["fast.csv"]), "--max-track-speed", "20"]
    rc, _, err, _ = _run([*argv, "--duration", "0.05", "--out", str(out), "--no-trace"], capsys)
    assert rc == 0, err
    assert json.loads((out / "summary.json").read_text())["worker_model"] == "csv"


# --------------------------------------------------------------------------- approach_retreat


def _explicit_track(start, target, speed, dwell, start_time, repeat, rest) -> ScriptedWaypoints:
    """The track as it was built before the lazy evaluation: every cycle as knots."""
    start, target = np.asarray(start, float), np.asarray(target, float)
    pts, pauses = [start], [0.0]
    for r in range(repeat):
        pts += [target, start]
        pauses += [dwell, rest if r < repeat - 1 else 0.0]
    return ScriptedWaypoints(np.stack(pts), np.array([speed]), start_time, np.array(pauses))


@pytest.mark.parametrize("repeat", [1, 2, 4, EXACT_CYCLES])
@pytest.mark.parametrize(("dwell", "rest"), [(0.0, 0.0), (2.0, 0.0), (0.0, 1.5), (4.0, 1.0)])
def test_approach_retreat_moves_exactly_as_before_for_a_few_cycles(repeat, dwell, rest):
    """Up to EXACT_CYCLES cycles, every position and velocity is bit for bit the explicit
    waypoint track's (the library's scenarios move as before)."""
    args = ([1.0, 2.6], [0.15, 0.62], 1.1, dwell, 2.0, repeat, rest)
    old = _explicit_track(*args)
    new = ApproachRetreat(np.array(args[0]), np.array(args[1]), *args[2:])
    assert new.end_time == old.end_time
    times = np.concatenate([np.linspace(-1.0, old.end_time + 3.0, 4001), old._track.times])
    for t in times:
        p0, v0 = old.state(t)
        p1, v1 = new.state(t)
        assert np.array_equal(p0, p1) and np.array_equal(v0, v1), t


def test_approach_retreat_repeats_lazily_and_periodically():
    """repeat = 1e8 costs nothing up front; a later cycle repeats the first ones (to rounding),
    and after the last cycle the worker stands at the start."""
    t0 = time.perf_counter()
    m = ApproachRetreat(np.array([1.0, 2.6]), np.array([0.15, 0.62]), 1.0, 4.0, 2.0, 10**8, 1.0)
    assert time.perf_counter() - t0 < 0.1
    d = math.hypot(0.85, 1.98)
    period = 2 * d + 4.0 + 1.0
    assert m.end_time == pytest.approx(2.0 + (10**8 - 1) * period + 2 * d + 4.0, rel=1e-12)
    for t in np.linspace(2.0, 2.0 + 3 * period, 101):
        for k in (EXACT_CYCLES + 5, 10**6):
            p, v = m.state(t + k * period)
            q, w = m.state(t)
            assert np.allclose(p, q, atol=1e-6) and np.allclose(v, w, atol=1e-9)
    p, v = m.state(m.end_time + 10.0)
    assert np.allclose(p, [1.0, 2.6]) and not v.any()
    short = ApproachRetreat(np.array([0.0, 0.0]), np.array([1.0, 0.0]), 1.0, 0.0, 0.0, 10**9, 0.0)
    assert np.allclose(short.state(1e9 + 1.0)[0], [1.0, 0.0], atol=1e-6)  # target, mid-cycle
    assert np.allclose(short.state(1e9 + 0.5)[0], [0.5, 0.0], atol=1e-6)


# --------------------------------------------------------------------------- subprocesses


SUBPROCESS = [
    ["--duration", "1e-9"],
    ["--seed", "-1"],
    ["--safeguard", "ssm", "--set", "v_h_mps=fast"],
    ["--duration", "1e9"],
    ["--safeguard", "predictive", "--set", "include_links=no"],
]


@pytest.mark.parametrize("args", SUBPROCESS, ids=[" ".join(a) for a in SUBPROCESS])
def test_the_console_command_gives_one_line_and_exit_2(args, tmp_path):
    """Through a real process (`python -m fenceless`): exit 2, one stderr line,
    no traceback, within seconds including the interpreter's start."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    t0 = time.perf_counter()
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "fenceless",
            "run",
            *args,
            "--out",
            str(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
        timeout=60,
    )
    elapsed = time.perf_counter() - t0
    _one_line_error(proc.returncode, proc.stderr)
    assert proc.stdout == ""
    assert elapsed < 10.0


def test_a_bad_option_value_is_refused_before_the_simulator_is_loaded():
    """`fenceless run --seed -1` ends with the one-line error without importing pybullet,
    numba, pinocchio or scipy.optimize (the lazily registered subcommands), so it is quick."""
    code = (
        "import sys\n"
        "from fenceless.experiments.cli.main import main\n"
        "rc = main(['run', '--seed', '-1'])\n"
        "heavy = [m for m in ('pybullet', 'numba', 'pinocchio', 'scipy.optimize') "
        "if m in sys.modules]\n"
        "print(rc, heavy)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True
    )
    assert out.stdout.strip() == "2 []", out.stdout + out.stderr
    assert out.stderr.startswith("fenceless: error: Invalid value for '--seed'")
