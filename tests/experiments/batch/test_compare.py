"""`fenceless compare` / `fenceless report` and the comparison API: validation, determinism
across worker counts and on Dask, resume after SIGKILL, failure capture, results, report."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from fenceless.experiments import load_results, run_grid, run_one
from fenceless.experiments.api import build_grid, compare
from fenceless.experiments.batch.results import TIMING_COLUMNS
from fenceless.experiments.cli.main import main
from fenceless.experiments.report.markdown import render
from fenceless.experiments.report.tables import mean_interval
from fenceless.experiments.scenarios.scenario import Scenario, WorkerSpec
from fenceless.safety.base import Safeguard, SafeguardConfig
from fenceless.safety.registry import register_safeguard, unregister_safeguard

REPO = Path(__file__).resolve().parents[3]
SCENARIOS = "default,random_walk"
SAFEGUARDS = "zones,predictive"
DURATION = "1.0"
GRID_ARGS = ["--scenarios", SCENARIOS, "--safeguards", SAFEGUARDS, "--seeds", "2"]
GRID_ARGS += ["--duration", DURATION]
N_EPISODES = 8


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(REPO)}


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "fenceless", *args]


def _strip(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in TIMING_COLUMNS}


def _csv_without_timing(out: Path) -> pd.DataFrame:
    df = pd.read_csv(out / "results.csv", dtype=str, keep_default_na=False)
    return df.drop(columns=[c for c in TIMING_COLUMNS if c in df.columns])


def _summaries(out: Path) -> dict[str, dict]:
    return {
        str(p.parent.relative_to(out)): _strip(json.loads(p.read_text()))
        for p in sorted(out.glob("*/*/seed-*/summary.json"))
    }


def _assert_same_results(a: Path, b: Path) -> None:
    pd.testing.assert_frame_equal(_csv_without_timing(a), _csv_without_timing(b))
    sa, sb = _summaries(a), _summaries(b)
    assert len(sa) == N_EPISODES
    assert sa == sb


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The small grid run uninterrupted in this process (--workers 1)."""
    out = tmp_path_factory.mktemp("reference")
    assert main(["compare", *GRID_ARGS, "--workers", "1", "--no-render", "--out", str(out)]) == 0
    return out


# --------------------------------------------------------------------------- validation


_BAD = [
    (["--scenarios", "nowhere"], "unknown scenario 'nowhere'"),
    (["--safeguards", "zones,fence"], "unknown safeguard 'fence'"),
    (["--seeds", "many"], "--seeds 'many'"),
    (["--seeds", "0"], "--seeds '0'"),
    (["--seeds", "3,3"], "given twice"),
    (["--seeds", "-1,2"], "--seeds '-1,2'"),
    (["--set", "fence.alpha=1"], "unknown safeguard 'fence'"),
    (["--set", "predictive.gamma=1"], "unknown setting 'gamma'"),
    (["--set", "predictive.alpha=10,abc"], "'abc' is not a number"),
    (["--set", "predictive.include_links=yes"], "'yes' is not true or false"),
    (["--set", "predictive.alpha=-1"], "alpha=-1.0"),
    (["--set", "ssm.max_nan_run=1.5"], "'1.5' is not an integer"),
    (["--set", "alpha=1"], "expected SAFEGUARD.KEY=V1,V2"),
    (["--workers", "0"], "--workers"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "exclude each other"),
]


@pytest.mark.parametrize(("args", "needle"), _BAD, ids=[" ".join(a) for a, _ in _BAD])
def test_bad_compare_input_is_one_line_exit_2_and_runs_nothing(args, needle, tmp_path, capsys):
    """Each bad option ends in one line `fenceless: error: ...` naming it, exit 2, no episode."""
    base = ["--scenarios", "default", "--safeguards", SAFEGUARDS + ",ssm", "--seeds", "1"]
    argv = ["compare", *base, "--duration", "0.2", "--out", str(tmp_path / "o"), *args]
    # later options win in click, so the bad one given last is the one in force
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("fenceless: error:")
    assert "\n" not in err and "Traceback" not in err
    assert needle in err
    assert not list(tmp_path.glob("**/episode.json"))


def test_set_for_a_safeguard_outside_the_grid_is_refused(tmp_path, capsys):
    """--set ssm.* while --safeguards has no ssm is an error naming the safeguard."""
    argv = ["compare", "--scenarios", "default", "--safeguards", "zones", "--seeds", "1"]
    argv += ["--set", "ssm.v_h_mps=1.6", "--out", str(tmp_path)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "safeguard 'ssm' is not in the grid's safeguards" in err


def test_bad_input_in_a_real_process_gives_exit_status_2_and_one_stderr_line(tmp_path):
    """As a console command: exit status 2, one stderr line, nothing on stdout."""
    proc = subprocess.run(
        _cli("compare", "--set", "predictive.alpha=fast", "--out", str(tmp_path)),
        capture_output=True,
        text=True,
        env=_env(),
        cwd=REPO,
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1
    assert lines[0] == ("fenceless: error: --set predictive.alpha=fast: 'fast' is not a number")


def test_scheduler_without_distributed_tells_to_install_the_extra(monkeypatch, tmp_path, capsys):
    """Without the optional `distributed`, --scheduler fails in one line naming the extra."""
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    argv = ["compare", *GRID_ARGS, "--scheduler", "tcp://127.0.0.1:1", "--out", str(tmp_path)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err
    assert "pip install 'fenceless[dask]'" in err


def test_resuming_into_a_folder_of_a_different_grid_is_refused(reference, tmp_path, capsys):
    """Another grid (more seeds, another duration) into the same --out is a one-line error;
    the same grid listed in another order resumes without running anything."""
    out = tmp_path / "copy"
    shutil.copytree(reference, out)
    for extra, needle in [
        (
            ["--seeds", "3"],
            "holds a different grid (4 new episodes, e.g. default/predictive/seed-2)",
        ),
        (["--duration", "2"], "(episode default/predictive/seed-0: duration_s 1.0 vs 2.0)"),
        (["--oracle"], "(episode default/predictive/seed-0: oracle False vs True)"),
    ]:
        assert main(["compare", *GRID_ARGS, *extra, "--out", str(out)]) == 2
        err = capsys.readouterr().err.strip()
        assert needle in err and "\n" not in err
    argv = ["compare", *GRID_ARGS, "--safeguards", "predictive,zones", "--out", str(out)]
    assert main(argv) == 0
    assert "0 run now, 8 resumed, 0 failed" in capsys.readouterr().out
    assert list(load_results(out).safeguard[:2]) == ["predictive", "predictive"]


# --------------------------------------------------------------------------- identity, sweeps


def test_episode_ids_are_readable_stable_and_sweeps_multiply_one_safeguard():
    """Ids are <scenario>/<safeguard>[__k=v]/seed-<n>; a sweep multiplies its safeguard only."""
    grid = build_grid(
        ["default"],
        ["zones", "predictive"],
        [3, 7],
        duration_s=1.0,
        sweeps={"predictive": {"alpha": ["10", 1000], "include_links": [True, False]}},
    )
    ids = [e.episode_id for e in grid.episodes()]
    assert ids[:2] == ["default/zones/seed-3", "default/zones/seed-7"]
    assert "default/predictive__alpha=10.0__include_links=true/seed-7" in ids
    assert "default/predictive__alpha=1000.0__include_links=false/seed-3" in ids
    assert len(ids) == 2 + 2 * 2 * 2 == len(set(ids))
    again = build_grid(["default"], ["zones", "predictive"], [3, 7], duration_s=1.0, sweeps={
        "predictive": {"alpha": [10.0, 1000.0], "include_links": ["true", "false"]}
    })  # fmt: skip
    assert [e.episode_id for e in again.episodes()] == ids
    assert again.to_json() == grid.to_json()
    first = grid.episodes()[2]
    assert first.sweep == "alpha=10.0,include_links=true"
    assert first.variant == "predictive[alpha=10.0,include_links=true]"
    assert first.config(trace=False).seed == 3  # the episode runs with seed = n exactly


def test_cli_set_and_api_sweeps_give_the_same_grid(tmp_path):
    """`--set predictive.alpha=10,1000` and sweeps={'predictive': {'alpha': [...]}} agree."""
    from fenceless.experiments.batch.settings import parse_set_option

    g, key, values = parse_set_option("predictive.alpha=10,1000")
    cli_grid = build_grid(["default"], ["predictive"], 1, sweeps={g: {key: values}})
    sweeps = {"predictive": {"alpha": [10, 1e3]}}
    api_grid = build_grid(["default"], ["predictive"], 1, sweeps=sweeps)
    assert cli_grid.to_json() == api_grid.to_json()


def test_setting_text_is_parsed_by_the_config_field_type():
    """bool only true/false, int only integers, float numbers, `X | None` also none, tuples."""
    from fenceless.experiments.batch.settings import parse_value, split_values
    from fenceless.experiments.errors import ScenarioError

    assert parse_value("predictive", "include_links", "false") is False
    assert parse_value("ssm", "max_nan_run", "3") == 3
    assert parse_value("predictive", "alpha", "1e3") == 1000.0
    assert parse_value("predictive", "self_filter_margin_m", "none") is None
    assert parse_value("predictive", "self_filter_margin_m", "0.05") == 0.05
    assert parse_value("predictive", "sensors", "us_0") == ("us_0",)
    assert parse_value("predictive", "sensors", '["us_0","us_1"]') == ("us_0", "us_1")
    assert parse_value("zones", "axis_xy_m", "[0, 0.5]") == (0.0, 0.5)
    assert parse_value("predictive", "weights", "[[1,0],[0,1]]") == ((1.0, 0.0), (0.0, 1.0))
    assert parse_value("predictive", "robot_shape", "square") == "square"
    assert split_values('["us_0","us_1"],us_2') == ['["us_0","us_1"]', "us_2"]
    bad = [
        ("predictive", "include_links", "1", "true or false"),
        ("ssm", "max_nan_run", "2.0", "an integer"),
        ("predictive", "alpha", "nan", "a number"),
        ("predictive", "self_filter_margin_m", "off", "a number or none"),
        ("zones", "axis_xy_m", "[0]", "a JSON list ([number, number]) or none"),
        ("predictive", "sensors", "[1, 2]", "a JSON list of names"),
    ]
    for safeguard, key, text, kind in bad:
        with pytest.raises(ScenarioError) as info:
            parse_value(safeguard, key, text)
        msg = str(info.value)
        assert f"{safeguard}.{key}={text}" in msg and repr(text) in msg and kind in msg


# --------------------------------------------------------------------------- determinism


def test_workers_1_and_2_give_bit_identical_results(reference, tmp_path, capsys):
    """--workers 2 (processes) and --workers 1 give identical results.csv and summaries."""
    out = tmp_path / "w2"
    assert main(["compare", *GRID_ARGS, "--workers", "2", "--trace", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "| zones" in printed and f"report: {out / 'report.md'}" in printed
    _assert_same_results(reference, out)
    ref_traces = sorted(reference.glob("*/*/seed-*/trace.csv"))
    assert len(ref_traces) == 4  # the first seed's only, by default
    for p in ref_traces:
        assert (out / p.relative_to(reference)).read_bytes() == p.read_bytes()
    assert len(list(out.glob("*/*/seed-*/trace.csv"))) == N_EPISODES  # --trace: all of them


def test_every_safeguard_faces_the_same_worker_and_sensor_noise(reference):
    """Common random numbers: for one scenario and seed, the worker track and the ultrasonic
    ranges are the same whichever safeguard runs; another seed gives another walk."""
    zones = pd.read_csv(reference / "random_walk/zones/seed-0/trace.csv")
    pred = pd.read_csv(reference / "random_walk/predictive/seed-0/trace.csv")
    same = ["t", "worker_x", "worker_y", *[c for c in zones if c.startswith("range_us_")]]
    pd.testing.assert_frame_equal(zones[same], pred[same])
    s0 = json.loads((reference / "random_walk/zones/seed-0/summary.json").read_text())
    s1 = json.loads((reference / "random_walk/zones/seed-1/summary.json").read_text())
    assert s0["decision_info"] != s1["decision_info"]


def test_fenceless_run_with_the_same_seed_reproduces_a_grid_episode(reference, tmp_path):
    """`fenceless run --seed n` and run_one give the grid episode's summary exactly."""
    ep = reference / "random_walk/predictive/seed-1"
    expected = _strip(json.loads((ep / "summary.json").read_text()))
    argv = ["run", "--scenario", "random_walk", "--safeguard", "predictive", "--seed", "1"]
    assert main([*argv, "--duration", DURATION, "--out", str(tmp_path / "run")]) == 0
    assert _strip(json.loads((tmp_path / "run/summary.json").read_text())) == expected
    assert _strip(run_one("random_walk", "predictive", seed=1, duration_s=1.0)) == expected


# --------------------------------------------------------------------------- nothing is lost


def _complete(out: Path) -> list[str]:
    """Episodes with an episode.json; each must be whole (its summary parses)."""
    done = []
    for rec_path in sorted(out.glob("*/*/seed-*/episode.json")):
        rec = json.loads(rec_path.read_text())
        assert rec["status"] == "ok"
        json.loads((rec_path.parent / "summary.json").read_text())
        done.append(rec["id"])
    return done


@pytest.mark.parametrize("after", [0, 3, 6])
def test_a_batch_killed_with_sigkill_resumes_to_the_same_results(reference, tmp_path, after):
    """SIGKILL at a seeded random moment (during the first episode, after 3, after 6 done);
    a rerun with the same --out skips what was complete and ends with the same results."""
    rng = np.random.default_rng(1000 + after)
    out = tmp_path / "killed"
    proc = subprocess.Popen(
        _cli("compare", *GRID_ARGS, "--workers", "2", "--out", str(out)),
        env=_env(),
        cwd=REPO,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # its own process group: the kill takes its workers too
    )
    try:
        deadline = time.monotonic() + 120
        while not (out / "grid.json").exists() or len(_complete(out)) < after:
            assert proc.poll() is None, "the batch ended before the kill point"
            assert time.monotonic() < deadline
            time.sleep(0.02)
        time.sleep(float(rng.uniform(0.0, 0.4)))
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    done = _complete(out)
    assert len(done) >= after
    if after == 0:
        assert done == []  # killed during the first episodes, before any was written
    result = compare(build_grid(SCENARIOS.split(","), SAFEGUARDS.split(","), 2, duration_s=1.0),
                     out, workers=2)  # fmt: skip
    assert result.batch.resumed == len(done)
    assert result.batch.ran == N_EPISODES - len(done)
    _assert_same_results(reference, out)


def test_a_truncated_summary_without_episode_json_is_run_again(reference, tmp_path):
    """A partial summary.json (no episode.json) and a stale temp file are not taken as done."""
    out = tmp_path / "partial"
    shutil.copytree(reference, out)
    ep = out / "default/predictive/seed-1"
    (ep / "episode.json").unlink()
    text = (ep / "summary.json").read_text()
    (ep / "summary.json").write_text(text[: len(text) // 2])
    (ep / ".summary.json.abc123.tmp").write_text(text[:10])
    grid = build_grid(SCENARIOS.split(","), SAFEGUARDS.split(","), 2, duration_s=1.0)
    result = compare(grid, out, workers=1)
    assert (result.batch.ran, result.batch.resumed) == (1, N_EPISODES - 1)
    assert not list(ep.glob(".*.tmp"))
    _assert_same_results(reference, out)


# --------------------------------------------------------------------------- failures


@dataclass(frozen=True)
class _ToyConfig(SafeguardConfig):
    """No settings."""


class _ToyRaises(Safeguard[_ToyConfig]):
    """A safeguard that raises on its first decision."""

    name = "toy_raises"
    config_class = _ToyConfig

    def decide(self, t, seen, robot, path):
        raise RuntimeError("toy safeguard fails on purpose\nsecond line of the message")


def _bad_track_scenario(tmp_path: Path) -> Path:
    toml = tmp_path / "bad_track.toml"
    toml.write_text(
        'name = "bad_track"\ndescription = "track file missing"\n'
        '[worker]\nmodel = "csv"\npath = "no_such_track.csv"\n'
    )
    return toml


def test_a_failing_episode_is_recorded_and_the_batch_goes_on(tmp_path, capsys):
    """A raising safeguard fails its episodes (message, type); the others complete; the table
    marks the failures; the exit status is 1."""
    register_safeguard(_ToyRaises)
    try:
        out = tmp_path / "fail"
        argv = ["compare", "--scenarios", "default,empty", "--safeguards", "zones,toy_raises"]
        argv += ["--seeds", "1", "--duration", "0.5", "--workers", "1", "--out", str(out)]
        assert main(argv) == 1
    finally:
        unregister_safeguard("toy_raises")
    printed = capsys.readouterr()
    assert "failed: default/toy_raises/seed-0: RuntimeError: toy safeguard" in printed.err
    assert "0 / 2 ⚠" in printed.out and "2 / 0" in printed.out
    df = load_results(out).set_index("episode_id")
    assert df.loc["default/zones/seed-0", "status"] == "ok"
    toy = df.loc["default/toy_raises/seed-0"]
    assert (toy.status, toy.error_type) == ("failed", "RuntimeError")
    assert toy.error == "toy safeguard fails on purpose"
    report = (out / "report.md").read_text()
    assert _row(report, "`default/toy_raises/seed-0`")[1] == "RuntimeError"
    rec = json.loads((out / "default/toy_raises/seed-0/episode.json").read_text())
    assert "Traceback" in rec["error_traceback"] and not (out / rec["id"] / "summary.json").exists()


def test_a_scenario_whose_track_file_is_missing_is_refused_before_any_episode(tmp_path, capsys):
    """A worker CSV that does not exist fails the whole grid up front (the workers of every
    scenario are built before the first episode): one line naming the file, exit 2, no batch
    folder."""
    out = tmp_path / "o"
    toml = _bad_track_scenario(tmp_path)
    argv = ["compare", "--scenarios", f"empty,{toml}", "--safeguards", "zones", "--seeds", "1"]
    assert main([*argv, "--duration", "0.5", "--workers", "1", "--out", str(out)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert (
        len(err) == 1 and err[0].startswith("fenceless: error: ") and "no_such_track.csv" in err[0]
    )
    assert not out.exists()


def _die() -> None:
    os._exit(3)


class _DiesWhenUnpickled(str):
    """A string that kills the process that unpickles it (a crash in native code, simulated)."""

    def __reduce__(self):
        return (_die, ())


def test_a_worker_process_that_dies_fails_only_its_episode(tmp_path):
    """A worker process dying (not an exception) fails that episode; the others complete."""
    boom = Scenario(
        "boom", "kills its worker", (WorkerSpec("absent", {"x": _DiesWhenUnpickled()}),)
    )
    scenarios = [boom, "default", "empty"]
    df = run_grid(scenarios, ["zones"], [0], duration_s=0.5, out_dir=tmp_path / "o", workers=2)
    status = dict(zip(df.episode_id, df.status, strict=True))
    assert status == {
        "boom/zones/seed-0": "failed",
        "default/zones/seed-0": "ok",
        "empty/zones/seed-0": "ok",
    }
    died = df.set_index("episode_id").loc["boom/zones/seed-0", "error"]
    assert "worker process running it died" in died


# --------------------------------------------------------------------------- results, report


def test_results_table_has_identity_settings_and_flattened_summary(tmp_path):
    """One row per episode: identity, setting.<key>, dotted summary fields, JSON lists; the
    oracle ablation is recorded and reported."""
    sweeps = {"predictive": {"alpha": [10.0, 1000.0]}}
    df = run_grid(["default"], ["zones", "predictive"], [0], duration_s=0.5, sweeps=sweeps,
                  out_dir=tmp_path, workers=2, oracle=True)  # fmt: skip
    assert df.oracle.all()
    assert (
        "All 3 completed episodes used the oracle ablation" in (tmp_path / "report.md").read_text()
    )
    assert list(df.columns[:11]) == [
        "episode_id", "scenario", "safeguard", "sweep", "variant", "seed", "seed_index",
        "duration_s", "status", "error", "error_type",
    ]  # fmt: skip
    assert list(df.variant) == ["zones", "predictive[alpha=10.0]", "predictive[alpha=1000.0]"]
    assert list(df["setting.alpha"].iloc[1:]) == list(df["safeguard_settings.alpha"].iloc[1:])
    assert df["safeguard_settings.fields.protective_radius_m"].iloc[0] > 1.0
    assert json.loads(df["contact_events"].iloc[0]) == []
    again = load_results(tmp_path)
    pd.testing.assert_frame_equal(df.reset_index(drop=True), again)
    csv = pd.read_csv(tmp_path / "results.csv")
    assert list(csv.columns) == list(df.columns) and len(csv) == 3
    assert (tmp_path / "default/predictive__alpha=1000.0/seed-0/episode.json").is_file()


def test_report_has_tables_three_figures_and_animation_links(reference, tmp_path, capsys):
    """report.md: per-scenario and overall tables, the three PNGs, an existing gif linked."""
    out = tmp_path / "r"
    shutil.copytree(reference, out)
    shutil.rmtree(out / "figures")
    (out / "default/zones/seed-0/episode.gif").write_bytes(b"GIF89a")
    assert main(["report", str(out)]) == 0
    assert f"report: {out / 'report.md'}" in capsys.readouterr().out
    report = (out / "report.md").read_text()
    for needle in ("## Overall", "## Scenario `default`", "## Scenario `random_walk`",
                   "mean productivity ratio", "[gif](default/zones/seed-0/episode.gif)",
                   "No episode used the oracle ablation"):  # fmt: skip
        assert needle in report
    figures = ["timeline_default.png", "timeline_random_walk.png"]
    figures += ["productivity_vs_separation.png", "moving_contacts.png"]
    for name in figures:
        assert f"(figures/{name})" in report
        assert (out / "figures" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert report.count("[gif](") == 1


def test_report_is_rebuilt_from_the_results_alone(reference, tmp_path):
    """Without the episode folders (no traces), `fenceless report` still writes the tables and
    the results-only figures, and says the traces are missing."""
    out = tmp_path / "bare"
    out.mkdir()
    shutil.copy(reference / "results.parquet", out)
    assert main(["report", str(out)]) == 0
    report = (out / "report.md").read_text()
    assert "Traces missing (not drawn in the timeline figure): `default/zones/seed-0`" in report
    assert "| predictive" in report and "## Overall" in report
    assert (out / "figures/productivity_vs_separation.png").is_file()
    assert (out / "figures/moving_contacts.png").is_file()
    assert not list(out.glob("figures/timeline_*.png"))
    assert report == (reference / "report.md").read_text().replace(
        "![override and separation, default](figures/timeline_default.png)\n\n",
        "Traces missing (not drawn in the timeline figure): `default/zones/seed-0`, "
        "`default/predictive/seed-0`.\n\n",
    ).replace(
        "![override and separation, random_walk](figures/timeline_random_walk.png)\n\n",
        "Traces missing (not drawn in the timeline figure): `random_walk/zones/seed-0`, "
        "`random_walk/predictive/seed-0`.\n\n",
    )


def test_report_statistics_use_student_t_mark_failures_and_oracle(tmp_path):
    """Mean and 95 % t-interval over seeds, "n=1" for one seed, failures counted and listed."""
    m, lo, hi, n = mean_interval([0.5, 0.6, 0.7])
    assert (n, m) == (3, pytest.approx(0.6))
    assert hi - m == pytest.approx(4.302653 * 0.1 / 3**0.5, rel=1e-6) == m - lo
    base = {"scenario": "s", "contacts": 0, "time_stopped_s": 1.0, "time_slowed_s": 0.0,
            "protective_stops": 1, "oracle": True, "error": None, "error_type": None}  # fmt: skip
    rows = [
        {**base, "variant": "a", "safeguard": "a", "seed": i, "seed_index": i, "status": "ok",
         "episode_id": f"s/a/seed-{i}", "productivity_ratio": r, "contacts_moving": c,
         "contacts_over_body_limit": min(c, 1), "min_separation_moving_m": d}
        for i, (r, c, d) in enumerate([(0.5, 0, 0.4), (0.6, 2, 0.0), (0.7, 0, 0.3)])
    ] + [
        {**base, "variant": "b", "safeguard": "b", "seed": 0, "seed_index": 0, "status": "ok",
         "episode_id": "s/b/seed-0", "productivity_ratio": 0.8, "contacts_moving": 0,
         "contacts_over_body_limit": 0, "min_separation_moving_m": 0.9},
        {**base, "variant": "b", "safeguard": "b", "seed": 1, "seed_index": 1,
         "status": "failed", "episode_id": "s/b/seed-1", "error": "boom", "error_type": "E",
         "oracle": None},
    ]  # fmt: skip
    text = render(pd.DataFrame(rows), tmp_path)
    a, b = _row(text, "a"), _row(text, "b")
    # n, ratio, contacts, moving, over the body limit
    assert a[1:6] == ["3", "0.600 [0.352, 0.848]", "0 / 0", "2 / 1", "1 / 1"]
    assert a[6:10] == ["0.000", "1.00", "0.00", "1.0"]  # min sep, stopped, slowed, stops
    assert b[1:3] == ["1", "0.800 (n=1)"] and b[5] == "0 / 0" and b[10] == "**1**"
    assert _row(text, "episodes ok / failed")[1:] == ["3 / 0", "1 / 1 ⚠"]
    assert _row(text, "worst min separation moving [m]")[1:] == ["0.000", "0.900"]
    assert _row(text, "mean productivity ratio")[1:] == ["0.600", "0.800"]
    assert _row(text, "`s/b/seed-1`")[1:] == ["E", "boom"]
    assert "All 4 completed episodes used the oracle ablation" in text


def _row(markdown: str, label: str) -> list[str]:
    """The cells of the markdown table row whose first cell is ``label``."""
    for line in markdown.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and cells[0] == label:
            return cells
    raise AssertionError(f"no table row {label!r}")


def test_user_check_predictive_never_hits_and_keeps_productivity_outside(tmp_path):
    """The manual's example of a user's own check (docs/python_api.md): on `outside`,
    predictive has no moving contact and keeps at least 95 % of nominal productivity, on every
    seed."""
    df = run_grid(["outside"], ["predictive"], seeds=2, duration_s=3.0, out_dir=tmp_path)
    assert (df.status == "ok").all() and len(df) == 2
    assert df.contacts_moving.sum() == 0
    assert df.productivity_ratio.min() >= 0.95


# --------------------------------------------------------------------------- Dask


def test_a_real_dask_cluster_gives_the_local_results(reference, tmp_path):
    """A scheduler and two worker processes on loopback run the grid to the same results."""
    pytest.importorskip("distributed", reason="the optional extra fenceless[dask] is missing")
    sched_file = tmp_path / "scheduler.json"
    common = {"env": _env(), "cwd": tmp_path, "start_new_session": True}
    log = (tmp_path / "dask.log").open("w")
    scheduler = subprocess.Popen(
        [sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port", "0",
         "--no-dashboard", "--scheduler-file", str(sched_file), "--idle-timeout", "300"],
        stdout=log, stderr=log, **common,
    )  # fmt: skip
    procs = [scheduler]
    try:
        deadline = time.monotonic() + 60
        while not sched_file.exists():
            assert scheduler.poll() is None and time.monotonic() < deadline, "no scheduler"
            time.sleep(0.1)
        time.sleep(0.2)  # the file is written whole, but give it a moment
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "dask", "worker", address, "--nworkers", "2",
             "--nthreads", "1", "--no-dashboard", "--host", "127.0.0.1",
             "--death-timeout", "60"],
            stdout=log, stderr=log, **common,
        ))  # fmt: skip
        out = tmp_path / "dask"
        assert main(["compare", *GRID_ARGS, "--scheduler", address, "--out", str(out)]) == 0
        _assert_same_results(reference, out)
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
