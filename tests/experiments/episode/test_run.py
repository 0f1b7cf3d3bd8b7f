"""`fenceless run`: one headless episode, its summary, its trace and its bad-input errors."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

import fenceless.experiments.scenarios as scenarios_package
from fenceless.experiments.bench.measure import HORIZON_INTERVALS, JSON_KEYS
from fenceless.experiments.cli.bench import tables
from fenceless.experiments.cli.main import main
from fenceless.experiments.episode import SUMMARY_KEYS, EpisodeConfig, run_episode
from fenceless.experiments.scenarios.scenario import load_scenario
from fenceless.safety.registry import safeguard_names

# The keys issue 2 spells out (the public interface), restated here on purpose: the test holds
# the spec, not a copy of the code's constant.
REQUIRED_KEYS = {
    "scenario", "safeguard", "seed", "duration_s", "wall_time_s", "cycles_completed",
    "productivity_index", "nominal_productivity_index", "contacts", "contacts_moving",
    "min_separation_m", "time_stopped_s", "protective_stops",
}  # fmt: skip
EXAMPLES = Path(scenarios_package.__file__).resolve().parent / "examples"


@pytest.mark.integration
def test_worker_walking_into_the_sweep_is_hit_without_safeguard(default_none_run):
    """With --safeguard none the robot ignores the worker and its moving arm touches them."""
    summary, _ = default_none_run
    assert summary["contacts_moving"] >= 1
    assert summary["contacts"] >= summary["contacts_moving"]
    assert summary["min_separation_m"] == 0.0
    assert summary["min_separation_moving_m"] == 0.0  # touched by a moving link
    event = summary["contact_events"][0]
    assert event["max_link_speed_mps"] > 0.01
    assert summary["productivity_index"] == pytest.approx(summary["nominal_productivity_index"])


@pytest.mark.integration
def test_summary_has_every_documented_key_and_a_trace(default_none_run):
    """summary.json holds the issue's keys; trace.csv has time, joints, tool, worker, ranges."""
    summary, out = default_none_run
    on_disk = json.loads((out / "summary.json").read_text())
    assert set(on_disk) >= REQUIRED_KEYS
    assert set(SUMMARY_KEYS) >= REQUIRED_KEYS  # what `fenceless run` prints
    assert on_disk == summary
    assert on_disk["decision_info"] == {}  # the none safeguard reports no diagnostics
    with (out / "trace.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == round(9.0 * 50)
    for col in ("t", "q_j1", "tool_x", "worker_x", "override", "separation_m"):
        assert col in rows[0]
    for col in ("separation_moving_m", "hand_left_x", "hand_right_z"):
        assert col in rows[0]
    # Only the sensors a safeguard reads are simulated (and traced): none reads none.
    assert summary["sensors_simulated"] == []
    assert not any(col.startswith("range_") for col in rows[0])
    assert len(summary["sensors"]) == len(summary["sensor_layout"]) > 0
    assert float(rows[-1]["t"]) == pytest.approx(9.0)
    # The path is periodic: cycles_completed follows from the cycle duration (7.37 s).
    assert summary["cycles_completed"] == 1


@pytest.mark.integration
def test_worker_outside_the_envelope_gives_no_contact_and_nominal_productivity():
    """A worker who never enters the envelope is never touched; productivity equals nominal."""
    summary = run_episode(
        EpisodeConfig(scenario=load_scenario("outside"), safeguard="none", duration_s=4.0)
    )
    assert summary["contacts"] == 0
    assert summary["min_separation_m"] > 2.0
    assert summary["productivity_index"] == summary["nominal_productivity_index"]
    # Eq 16: half the integral of the tool speed; the arm moves, so it is clearly positive.
    assert summary["productivity_index"] > 0.5


@pytest.mark.integration
def test_same_seed_gives_the_same_episode():
    """Two runs with the same seed agree on every scored number."""
    cfg = EpisodeConfig(scenario=load_scenario("random_walk"), duration_s=2.0, seed=7, trace=False)
    a, b = run_episode(cfg), run_episode(cfg)
    for key in ("productivity_index", "min_separation_m", "contacts", "mean_override"):
        assert a[key] == b[key]


@pytest.mark.integration
def test_worker_csv_replays_a_recorded_track(tmp_path: Path):
    """--worker-csv moves the worker along the recorded t,x,y track (held after its end)."""
    track = tmp_path / "track.csv"
    track.write_text("t,x,y\n0,-2.0,3.0\n1,-1.0,3.0\n")
    out = tmp_path / "run"
    rc = main(
        [
            "run",
            "--scenario",
            "empty",
            "--duration",
            "2",
            "--worker-csv",
            str(track),
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    with (out / "trace.csv").open() as f:
        rows = list(csv.DictReader(f))
    by_t = {round(float(r["t"]), 2): r for r in rows}
    assert float(by_t[0.5]["worker_x"]) == pytest.approx(-1.5, abs=1e-6)
    assert float(by_t[2.0]["worker_x"]) == pytest.approx(-1.0, abs=1e-6)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["worker_model"] == "csv"


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["run", "--scenario", "nowhere"], "unknown scenario 'nowhere'"),
        (["run", "--safeguard", "fence"], "'fence' is not one of"),
        (["run", "--duration", "-3"], "--duration"),
        (["run", "--seed", "one"], "--seed"),
        (["run", "--worker-csv", "/no/such/track.csv"], "/no/such/track.csv"),
        (["run", "--scenario", "/no/such/scenario.toml"], "/no/such/scenario.toml"),
    ],
)
def test_bad_cli_input_is_one_line_and_exit_2(args, needle, capsys):
    """Bad options end with a one-line error naming the option or file, exit status 2."""
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err
    assert err.startswith("fenceless: error:")
    assert needle in err
    assert "Traceback" not in err


def test_malformed_csv_and_scenario_files_name_the_problem(tmp_path: Path, capsys):
    """A malformed CSV track or scenario TOML gives a one-line error naming file and field."""
    bad_csv = tmp_path / "bad.csv"
    bad_csv.write_text("time,x,y\n0,1,2\n1,1,2\n")
    assert main(["run", "--worker-csv", str(bad_csv), "--duration", "1"]) == 2
    err = capsys.readouterr().err
    assert "bad.csv" in err and "t,x,y" in err
    bad_toml = tmp_path / "bad.toml"
    bad_toml.write_text('[worker]\nmodel = "crossing"\nstart = [0, 0]\nend = [1, 1]\nspeed = -1\n')
    assert main(["run", "--scenario", str(bad_toml), "--duration", "1"]) == 2
    err = capsys.readouterr().err
    assert "bad.toml" in err
    assert "speed" in err


@pytest.mark.integration
def test_stdout_is_clean_json_in_a_subprocess(tmp_path: Path):
    """The console command prints only JSON on stdout (pybullet's chatter is kept off it)."""
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "fenceless",
            "run",
            "--scenario",
            "empty",
            "--duration",
            "0.5",
            "--out",
            str(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    data = json.loads(proc.stdout)
    assert data["scenario"] == "empty"
    assert math.isclose(data["duration_s"], 0.5)


@pytest.mark.integration
def test_monitor_only_records_the_safeguard_without_acting():
    """Shadow mode: predictive asks to stop, the robot does not, and max C is reported as A."""
    s = run_episode(
        EpisodeConfig(
            scenario=load_scenario("default"),
            safeguard="predictive",
            duration_s=9.0,
            monitor_only=True,
            trace=False,
        )
    )
    assert s["productivity_index"] == s["nominal_productivity_index"]
    assert s["contacts_moving"] >= 1  # it did not act, so the arm hit the worker as under none
    assert s["min_override_requested"] == 0.0
    assert s["max_cost"] > 0 and s["calibrated_attenuator_A"] == s["max_cost"]
    assert all(r.startswith("monitor:") for r in s["decision_reasons"])


@pytest.fixture(scope="module")
def quick_bench(tmp_path_factory: pytest.TempPathFactory) -> tuple[int, dict, str]:
    """`fenceless bench --quick --json` with 0.5 s episodes and 20 evaluations, in a process of
    its own (so pybullet's C-level prints would reach its stdout): exit status, the JSON it
    wrote with --out and what it printed on stdout."""
    out = tmp_path_factory.mktemp("bench") / "bench.json"
    args = ["bench", "--quick", "--json", "--duration", "0.5", "--evaluations", "20"]
    proc = subprocess.run(
        [sys.executable, "-m", "fenceless", *args, "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=900,
    )
    return proc.returncode, json.loads(out.read_text()) if out.exists() else {}, proc.stdout


@pytest.mark.integration
def test_bench_quick_measures_every_figure_for_every_safeguard(quick_bench) -> None:
    """`fenceless bench --quick` gives every documented figure, for every registered safeguard,
    as positive numbers; the tables render from the JSON."""
    status, result, _ = quick_bench
    assert status == 0
    assert set(result) >= set(JSON_KEYS)
    assert set(result["eval_p99_us"]) == set(safeguard_names())
    assert set(result["real_time_factor"]) == set(safeguard_names())
    assert all(v > 0.0 for v in result["eval_median_us"].values())
    assert all(v > 0.0 for v in result["real_time_factor"].values())
    assert set(result["eval_p99_us_by_horizon"]) == {str(n) for n in HORIZON_INTERVALS}
    assert result["full_step_us"] > 0.0
    assert result["episodes_per_s"]["1"] > 0.0 and result["episodes_per_s"]["2"] > 0.0
    assert result["breakdown_us"]["total"] > 0.0
    assert result["inputs"]["recorded_cycles"] == 50  # 0.5 s at the 100 Hz safety rate
    text = tables(result)
    for heading in ("safeguard evaluation", "real-time factor", "batch throughput", "breakdown"):
        assert heading in text


@pytest.mark.integration
def test_bench_quick_times_the_bare_step(quick_bench) -> None:
    """The bare step (no sensor, no safeguard) is timed: a positive cost, a finite full/bare
    ratio, and the cell step's own row in the breakdown."""
    _, result, _ = quick_bench
    assert math.isfinite(result["bare_step_us"]) and result["bare_step_us"] > 0.0
    assert math.isfinite(result["step_ratio"]) and result["step_ratio"] > 0.0
    assert "cell step (rest)" in result["breakdown_us"]


# The public keys of `fenceless bench --json` as the issue "Performance" spells them, restated
# on purpose (the test holds the spec, not a copy of fenceless.experiments.bench.measure.JSON_KEYS).
BENCH_PUBLIC_KEYS = {
    "eval_p99_us", "eval_median_us", "eval_p99_us_by_horizon", "bare_step_us", "full_step_us",
    "step_ratio", "real_time_factor", "episodes_per_s", "speedup_2", "breakdown_us",
    "cold_start_s", "falsify_evals_per_s", "scaling_us",
}  # fmt: skip


def _finite_positive(value: object) -> bool:
    return isinstance(value, int | float) and math.isfinite(value) and value > 0.0


@pytest.mark.integration
def test_bench_quick_json_prints_one_object_with_every_public_key_finite_and_positive(
    quick_bench,
) -> None:
    """`--json` prints exactly one JSON object (nothing else on stdout: the --out file's
    content), with every public key; the latency dicts cover every registered safeguard, the
    horizon one 50/200/800 intervals, the throughput 1 and 2 processes, and every figure is a
    finite positive number (the breakdown's remainder row, clamped at 0, non-negative)."""
    status, written, stdout = quick_bench
    assert status == 0
    printed = json.loads(stdout)  # the whole of stdout is one JSON document
    assert isinstance(printed, dict) and printed == written
    assert set(printed) >= BENCH_PUBLIC_KEYS
    names = set(safeguard_names())
    for key in ("eval_p99_us", "eval_median_us", "real_time_factor"):
        assert set(printed[key]) == names, key
        assert all(_finite_positive(v) for v in printed[key].values()), key
    assert set(printed["eval_p99_us_by_horizon"]) == {"50", "200", "800"}
    assert all(_finite_positive(v) for v in printed["eval_p99_us_by_horizon"].values())
    assert set(printed["episodes_per_s"]) == {"1", "2"}
    assert all(_finite_positive(v) for v in printed["episodes_per_s"].values())
    for key in ("bare_step_us", "full_step_us", "step_ratio", "speedup_2"):
        assert _finite_positive(printed[key]), key
    assert printed["step_ratio"] == pytest.approx(printed["full_step_us"] / printed["bare_step_us"])
    parts = printed["breakdown_us"]
    rest = "loop rest (recorder, trace rows, loop)"
    assert {"total", rest, "cell step (rest)", "ground truth queries"} <= set(parts)
    assert all(_finite_positive(v) for k, v in parts.items() if k != rest), parts
    assert math.isfinite(parts[rest]) and parts[rest] >= 0.0


@pytest.mark.integration
def test_bench_quick_times_the_cold_start_the_falsifier_and_the_scaling(quick_bench) -> None:
    """Issue 20's keys: both runs of the cold start timed and their ratio; the falsifier's
    rate is its evaluations over its wall time; the step cost is given for 1, 2, 4, 8 people
    and 8, 16, 32 sensors (figures only: speed is read, never asserted)."""
    _, result, _ = quick_bench
    cold = result["cold_start_s"]["none"]
    assert _finite_positive(cold["warm_s"]) and _finite_positive(cold["first_s"])
    assert cold["ratio"] == pytest.approx(cold["first_s"] / cold["warm_s"])
    f = result["falsify"]
    assert f["evaluations"] == 2 and f["episode_duration_s"] == 3.0
    assert result["falsify_evals_per_s"] == pytest.approx(
        f["evaluations"] / f["search_wall_time_s"]
    )
    scaled = result["scaling_us"]
    assert set(scaled["workers"]) == {"1", "2", "4", "8"}
    assert set(scaled["sensors"]) == {"8", "16", "32"}
    assert all(_finite_positive(v) for rows in scaled.values() for v in rows.values())


@pytest.mark.integration
def test_bench_p99_of_fastest_replays_is_the_plain_p99_when_each_input_runs_once(
    quick_bench,
) -> None:
    """20 evaluations of 50 recorded cycles replay each input at most once: each input's
    fastest replay is its only one, so the two p99s are the same numbers."""
    _, result, _ = quick_bench
    assert set(result["eval_p99_of_fastest_us"]) == set(safeguard_names())
    for name, p99 in result["eval_p99_us"].items():
        assert result["eval_p99_of_fastest_us"][name] == pytest.approx(p99), name


@pytest.mark.integration
def test_bench_breakdown_times_the_exact_distances_on_their_own_row(quick_bench) -> None:
    """The breakdown has its documented 'exact distances' row (the default scenario's worker
    stands with hanging arms, where the cell computes them)."""
    _, result, _ = quick_bench
    assert "exact distances" in result["breakdown_us"]


@pytest.mark.integration
@pytest.mark.parametrize("safeguard", ["none", "zones", "ssm", "predictive"])
def test_every_safeguard_runs_on_a_replayed_track(safeguard, tmp_path: Path):
    """`--worker-csv` works with every safeguard; a far-away track leaves full speed."""
    track = tmp_path / "far.csv"
    track.write_text("t,x,y\n0,-2.5,3.4\n2,-1.5,3.4\n")
    out = tmp_path / "o"
    args = ["run", "--safeguard", safeguard, "--duration", "1.5", "--worker-csv", str(track)]
    assert main([*args, "--out", str(out), "--no-trace"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["safeguard"] == safeguard and s["worker_model"] == "csv"
    assert s["contacts"] == 0
    if safeguard in ("none", "ssm", "predictive"):
        assert s["productivity_index"] == pytest.approx(s["nominal_productivity_index"], rel=1e-9)


@pytest.mark.integration
def test_the_shipped_examples_run_as_documented(tmp_path: Path):
    """examples/late_visitor.toml gives a moving contact under none; examples/track.csv runs."""
    root = EXAMPLES
    sc = load_scenario(str(root / "late_visitor.toml"))
    assert sc.name == "late_visitor" and sc.source.endswith("late_visitor.toml")
    s = run_episode(EpisodeConfig(scenario=sc, duration_s=14.0, trace=False))
    assert s["contacts_moving"] >= 1
    out = tmp_path / "csv"
    args = ["run", "--worker-csv", str(root / "track.csv"), "--duration", "2", "--out", str(out)]
    assert main(args) == 0


@pytest.mark.integration
def test_plot_reads_only_the_saved_run(default_none_run, tmp_path: Path, capsys):
    """`fenceless plot RUN_DIR` draws a PNG from trace.csv; a folder without one is refused."""
    _, out = default_none_run
    png = tmp_path / "ep.png"
    assert main(["plot", str(out), "--out", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["plot", str(empty)]) == 2
    assert "trace.csv" in capsys.readouterr().err


def test_bench_tables_put_a_second_cells_steps_beside_the_default_and_their_ratio(
    quick_bench,
) -> None:
    """`bench --cell kr6` measures the default cell's steps in the same run: the table gives
    both cells' bare and full steps and the full-step ratio (here from a quick result with a
    second cell added to ``cell_step_us``)."""
    _, result, _ = quick_bench
    assert result["inputs"]["cell"] == "scara" and set(result["cell_step_us"]) == {"scara"}
    two = dict(result, inputs=dict(result["inputs"], cell="kr6"))
    two["cell_step_us"] = {
        "kr6": {"bare_step_us": 120.0, "full_step_us": 250.0},
        "scara": {"bare_step_us": 70.0, "full_step_us": 125.0},
    }
    text = tables(two)
    assert "cell kr6: full step" in text and "cell scara: bare step" in text
    row = next(line for line in text.splitlines() if line.startswith("full step kr6 / scara"))
    assert "2.00" in row
