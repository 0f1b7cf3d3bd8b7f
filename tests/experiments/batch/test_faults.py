"""Sensor faults: what each kind of `fenceless.cell.sensors.faults` does to readings and that its
draws leave the other streams alone; fault-set files and their one-line errors; the grid's fault-set
dimension (ids, identity, resume); the report's fault table; and the behaviours the safeguards
promise under faults, pinned on short episodes."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from fenceless.cell.assets import FIXTURES_URDF, asset_path
from fenceless.cell.errors import CellError
from fenceless.cell.robot.urdf import read_frames
from fenceless.cell.sensors.faults import FaultInjector, FaultSpec
from fenceless.cell.sensors.layout import LAYOUTS
from fenceless.experiments import load_results
from fenceless.experiments.api import build_grid, compare
from fenceless.experiments.batch.faultsets import (
    NO_FAULTS,
    FaultSet,
    default_fault_sets,
    load_fault_sets,
    resolve_fault_sets,
)
from fenceless.experiments.batch.grid import Grid, to_jsonable
from fenceless.experiments.batch.results import TIMING_COLUMNS
from fenceless.experiments.cli.main import main
from fenceless.experiments.episode.config import EpisodeConfig
from fenceless.experiments.episode.episode import episode_cell
from fenceless.experiments.errors import ScenarioError
from fenceless.experiments.report.faults import fault_hits, fault_table
from fenceless.experiments.report.markdown import render
from fenceless.experiments.scenarios.scenario import load_scenario, scenario_from_mapping
from fenceless.safety.sensing import SensorReading

SENSING = ["zones", "ssm", "predictive", "predictive_zones"]
"""The safeguards that read sensors (``none`` reads none)."""


@pytest.fixture(scope="module")
def specs():
    """The default layout's sensors (no simulator)."""
    return {s.name: s for s in LAYOUTS["default"].sensors(read_frames(asset_path(FIXTURES_URDF)))}


def _injector(specs, *faults: FaultSpec, seed: int = 0) -> FaultInjector:
    return FaultInjector(faults, list(specs.values()), np.random.default_rng(seed))


def _scan(t: float, name: str = "scanner_0", n: int = 541, far: bool = True) -> SensorReading:
    """A scanner reading: ranges 0.5..3.0 m, every 10th ray without echo (inf)."""
    r = np.linspace(0.5, 3.0, n) + 0.01 * t
    if far:
        r[::10] = math.inf
    return SensorReading(name, t, r)


def _us(t: float, name: str = "us_4", r: float = 1.3) -> SensorReading:
    return SensorReading(name, t, np.array([r]))


# --------------------------------------------------------------------------- cell/faults.py


def test_noise_adds_gaussian_noise_of_the_given_std_inside_its_window_only(specs):
    """`noise` adds N(0, value) to finite ranges (std within 10 %), keeps inf, only in window."""
    inj = _injector(specs, FaultSpec("noise", ("scanner_0",), start_s=1.0, end_s=2.0, value=0.05))
    before = inj.apply(0.5, {"scanner_0": _scan(0.5)})["scanner_0"]
    np.testing.assert_array_equal(before.ranges, _scan(0.5).ranges)
    diffs = []
    for k in range(20):
        t = 1.0 + 0.04 * k
        got = inj.apply(t, {"scanner_0": _scan(t)})["scanner_0"]
        true = _scan(t).ranges
        assert np.array_equal(np.isinf(got.ranges), np.isinf(true))
        assert got.t == t
        finite = np.isfinite(true)
        diffs.append(got.ranges[finite] - true[finite])
    d = np.concatenate(diffs)
    assert abs(float(d.std()) - 0.05) < 0.005 and abs(float(d.mean())) < 0.005
    after = inj.apply(2.0, {"scanner_0": _scan(2.0)})["scanner_0"]
    np.testing.assert_array_equal(after.ranges, _scan(2.0).ranges)


def test_dropout_blanks_each_range_with_the_given_probability(specs):
    """`dropout` makes ~value of the ranges NaN and leaves the others exactly as they were."""
    inj = _injector(specs, FaultSpec("dropout", ("*",), value=0.1))
    n_nan = n_all = 0
    for k in range(40):
        t = 0.04 * k
        true = _scan(t, far=False).ranges
        got = inj.apply(t, {"scanner_0": _scan(t, far=False)})["scanner_0"].ranges
        keep = ~np.isnan(got)
        np.testing.assert_array_equal(got[keep], true[keep])
        n_nan += int((~keep).sum())
        n_all += got.size
    p = n_nan / n_all  # 21640 draws: 3 sigma = 0.006
    assert 0.09 < p < 0.11


def test_stuck_with_a_value_reports_that_range_on_every_ray(specs):
    """`stuck` with a value: every ray reads the value, fresh time stamps."""
    inj = _injector(specs, FaultSpec("stuck", ("scanner_0", "us_4"), start_s=1.0, value=5.0))
    out = inj.apply(1.2, {"scanner_0": _scan(1.2), "us_4": _us(1.2)})
    assert np.all(out["scanner_0"].ranges == 5.0) and out["scanner_0"].t == 1.2
    assert out["us_4"].ranges.tolist() == [5.0]


def test_frozen_sensor_repeats_its_last_reading_before_the_fault_with_fresh_stamps(specs):
    """`stuck` without a value: the last reading before start_s, stamped with the new time."""
    inj = _injector(specs, FaultSpec("stuck", ("us_4",), start_s=1.0))
    inj.apply(0.9, {"us_4": _us(0.9, r=1.3)})
    for t, r in [(1.0, 0.4), (1.5, 0.3), (3.0, 2.0)]:
        got = inj.apply(t, {"us_4": _us(t, r=r)})["us_4"]
        assert got.ranges.tolist() == [1.3] and got.t == t


def test_frozen_from_the_start_freezes_at_the_first_reading(specs):
    """A frozen sensor that gave no reading before the fault repeats its first one."""
    inj = _injector(specs, FaultSpec("stuck", ("us_4",), start_s=0.0))
    first = inj.apply(0.025, {"us_4": _us(0.025, r=1.3)})["us_4"]
    later = inj.apply(0.5, {"us_4": _us(0.5, r=0.4)})["us_4"]
    assert first.ranges.tolist() == later.ranges.tolist() == [1.3]


def test_blind_reports_no_echo_on_every_ray_then_recovers(specs):
    """`blind`: every range inf during [start_s, end_s), the true reading after."""
    inj = _injector(specs, FaultSpec("blind", ("kind:scanner",), start_s=1.0, end_s=2.0))
    assert np.all(np.isinf(inj.apply(1.5, {"scanner_1": _scan(1.5, "scanner_1")})["scanner_1"]
                           .ranges))  # fmt: skip
    back = inj.apply(2.0, {"scanner_1": _scan(2.0, "scanner_1")})["scanner_1"]
    np.testing.assert_array_equal(back.ranges, _scan(2.0, "scanner_1").ranges)


def test_latency_delays_readings_visible_keeps_true_stamps_hidden_stamps_on_arrival(specs):
    """`latency`: a reading arrives value s late; its stamp is the true time unless hidden."""
    for hidden in (False, True):
        inj = _injector(specs, FaultSpec("latency", ("us_4",), value=0.3, hidden=hidden))
        assert inj.apply(0.1, {"us_4": _us(0.1)}) == {}
        assert inj.apply(0.3, {}) == {}
        got = inj.apply(0.4, {})["us_4"]
        assert got.t == pytest.approx(0.4 if hidden else 0.1)
        assert got.ranges.tolist() == [1.3]


def test_dies_gives_no_reading_from_its_start_on(specs):
    """`dies`: readings pass before start_s, none at all after it."""
    inj = _injector(specs, FaultSpec("dies", ("us_4",), start_s=1.0))
    assert "us_4" in inj.apply(0.9, {"us_4": _us(0.9)})
    assert inj.apply(1.0, {"us_4": _us(1.0), "us_5": _us(1.0, "us_5")}).keys() == {"us_5"}


def test_occluder_box_is_present_from_its_start_only(specs):
    """`occluder`: its box from start_s on, none before; it names no sensor."""
    f = FaultSpec("occluder", start_s=5.0, position=(-0.3, 1.3, 0.5), size=(0.2, 0.2, 0.4))
    inj = _injector(specs, f)
    assert inj.occluders(4.9) is None
    boxes = inj.occluders(5.0)
    assert boxes is not None
    np.testing.assert_allclose(boxes.centers, [[-0.3, 1.3, 0.5]])
    np.testing.assert_allclose(boxes.half_extents, [[0.1, 0.1, 0.2]])


def test_selectors_pick_sensors_by_name_kind_or_star_and_unknown_names_are_refused(specs):
    """`kind:ultrasonic` hits every ranger and no scanner; an unknown name lists the valid."""
    f = FaultSpec("blind", ("kind:ultrasonic",))
    assert {n for n, s in specs.items() if f.applies_to(s)} == {f"us_{i}" for i in range(8)}
    assert all(FaultSpec("blind").applies_to(s) for s in specs.values())
    with pytest.raises(CellError, match=r"sensor 'us_9' is not in the layout; valid: \["):
        _injector(specs, FaultSpec("dies", ("us_9",)))


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"kind": "melts"}, "fault kind 'melts'"),
        ({"kind": "noise"}, "value missing, expected a noise std > 0"),
        ({"kind": "dropout", "value": 1.5}, "expected a probability in (0, 1]"),
        ({"kind": "blind", "start_s": 2.0, "end_s": 1.0}, "0 <= start_s < end_s"),
        ({"kind": "occluder", "position": (0.0, 0.0, 0.0)}, "size=None, expected 3 numbers"),
    ],
)
def test_fault_spec_refuses_invalid_faults_naming_the_field(kwargs, needle):
    """Invalid kinds, missing values, bad windows and occluder shapes are refused."""
    with pytest.raises(CellError) as info:
        FaultSpec(**kwargs)
    assert needle in str(info.value)


def _cell_readings(faults: tuple[FaultSpec, ...], n_steps: int = 400):
    """Every reading and ground-truth separation of the `default` scenario's first steps,
    seeded as an episode with seed 4 (worker, sensor and fault streams)."""
    cfg = EpisodeConfig(scenario=load_scenario("default"), duration_s=3.0, seed=4, faults=faults)
    out: dict[str, list[tuple[float, np.ndarray]]] = {}
    truth = []
    with episode_cell(cfg, cfg.seed) as cell:
        cell.record_background()
        for _ in range(n_steps):
            step = cell.step(1.0)
            truth.append((step.separation_m, *step.workers_xy.ravel()))
            for name, r in step.readings.items():
                out.setdefault(name, []).append((r.t, np.array(r.ranges)))
    return out, np.array(truth)


@pytest.fixture(scope="module")
def clean_cell():
    """The cell's readings without faults."""
    return _cell_readings(())


def test_noise_on_one_sensor_leaves_every_other_sensor_and_the_workers_unchanged(clean_cell):
    """Noise on scanner_0 changes scanner_0 only; other sensors and workers are bit-identical."""
    clean, clean_truth = clean_cell
    noisy, noisy_truth = _cell_readings((FaultSpec("noise", ("scanner_0",), value=0.05),))
    np.testing.assert_array_equal(noisy_truth, clean_truth)
    assert noisy.keys() == clean.keys() and len(clean) == 11  # 3 scanners, 8 rangers
    for name in clean:
        a, b = clean[name], noisy[name]
        assert [t for t, _ in a] == [t for t, _ in b]
        pairs = zip(a, b, strict=True)
        same = all(np.array_equal(x, y, equal_nan=True) for (_, x), (_, y) in pairs)
        assert same == (name != "scanner_0"), name


def test_occluder_is_seen_by_the_sensor_behind_it_and_ignored_by_the_ground_truth(clean_cell):
    """A box in front of us_5 makes it read ~0.4 m from its start; the ground truth ignores it."""
    clean, clean_truth = clean_cell
    box = FaultSpec("occluder", start_s=0.2, position=(-0.3, 1.3, 0.5), size=(0.2, 0.2, 0.4))
    occ, occ_truth = _cell_readings((box,))
    np.testing.assert_array_equal(occ_truth, clean_truth)
    before = [r[0] for t, r in occ["us_5"] if t < 0.2]
    after = [r[0] for t, r in occ["us_5"] if t >= 0.2]
    assert min(before) > 1.0 and max(after) == pytest.approx(0.4, abs=0.05)
    pairs = zip(clean["us_0"], occ["us_0"], strict=True)
    assert all(np.array_equal(x, y) for (_, x), (_, y) in pairs)


# --------------------------------------------------------------------------- fault-set files


def test_default_fault_sets_hold_the_documented_sets_on_the_default_layout():
    """The built-in file holds the documented sets, valid on the default layout."""
    sets = {fs.name: fs for fs in default_fault_sets()}
    want = ["none", "dropout", "noise", "stuck_far", "frozen", "blind", "latency"]
    want += ["latency_hidden", "dies", "occluder"]
    assert set(want) <= set(sets)
    assert sets["none"].faults == ()
    (d,) = sets["dropout"].faults
    assert (d.kind, d.sensors, d.value) == ("dropout", ("*",), 0.1)
    (n,) = sets["noise"].faults
    assert (n.kind, n.sensors, n.value) == ("noise", ("*",), 0.05)
    (s,) = sets["stuck_far"].faults
    assert s.kind == "stuck" and s.start_s == 4.0 and s.value is not None and s.value >= 4.0
    assert set(s.sensors) == {"scanner_0", "scanner_1", "us_4", "us_5"}
    (f,) = sets["frozen"].faults
    assert (f.kind, f.sensors, f.start_s, f.value) == ("stuck", ("*",), 4.0, None)
    (b,) = sets["blind"].faults
    assert (b.kind, b.start_s, b.end_s) == ("blind", 4.0, 12.0)
    (lat,) = sets["latency"].faults
    (hid,) = sets["latency_hidden"].faults
    assert (lat.value, lat.hidden, hid.value, hid.hidden) == (0.3, False, 0.3, True)
    (die,) = sets["dies"].faults
    kinds = {specs_kind(x) for x in die.sensors}
    assert die.start_s == 6.0 and kinds == {"scanner", "ultrasonic"} and len(die.sensors) == 2
    boxes = sets["occluder"].faults
    assert [x.kind for x in boxes] == ["occluder"] * 2 and all(x.start_s == 5.0 for x in boxes)
    build_grid(["default"], ["zones"], 1, duration_s=1.0, fault_sets=["default"])  # names ok


def specs_kind(name: str) -> str:
    """The kind of a default-layout sensor from its name."""
    return "scanner" if name.startswith("scanner_") else "ultrasonic"


def test_the_ultrasonic_pair_of_stuck_far_sees_the_worker_at_the_feeder_in_default():
    """stuck_far's rangers us_4, us_5 are the pair facing the `default` worker at the feeder."""
    specs = {s.name: s for s in LAYOUTS["default"].sensors(read_frames(asset_path(FIXTURES_URDF)))}
    feeder = np.array([0.15, 0.62])
    facing = []
    for name, s in specs.items():
        if s.kind != "ultrasonic":
            continue
        d = feeder - s.position_in_world[:2]
        bore = s.ray_directions_in_world.mean(axis=0)[:2]
        angle = math.degrees(math.acos(d @ bore / np.linalg.norm(d) / np.linalg.norm(bore)))
        if angle < 30.0 and np.linalg.norm(d) < s.max_range:
            facing.append(name)
    stuck = next(fs for fs in default_fault_sets() if fs.name == "stuck_far").faults[0]
    assert {"us_4", "us_5"} <= set(facing)
    assert {x for x in stuck.sensors if x.startswith("us_")} == {"us_4", "us_5"}


def _write(tmp_path: Path, text: str, name: str = "faults.toml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def test_a_fault_file_reads_into_named_sets_of_fault_specs(tmp_path):
    """[[sets]] tables become FaultSets (the scenario's fault tables, all fields)."""
    p = _write(
        tmp_path,
        """
[[sets]]
name = "none"
faults = []

[[sets]]
name = "late.us+box"
description = "two faults"
faults = [
  { kind = "latency", sensors = "kind:ultrasonic", value = 0.2, hidden = true },
  { kind = "occluder", start_s = 1.5, end_s = 3, position = [1, 0, 0.5], size = [0.2, 0.2, 0.2] },
]
""",
    )
    none, late = load_fault_sets(p)
    assert none == FaultSet("none", (), "", str(p))
    assert late.name == "late.us+box" and late.description == "two faults"
    assert late.faults == (
        FaultSpec("latency", ("kind:ultrasonic",), value=0.2, hidden=True),
        FaultSpec("occluder", ("*",), 1.5, 3.0, position=(1.0, 0.0, 0.5), size=(0.2, 0.2, 0.2)),
    )
    assert resolve_fault_sets([p, "default"])[:2] == (none, late)  # none once: same definition


_BAD_FILES = [
    ("sets = [", "is not valid TOML"),
    ("description = 'x'", "sets = None, expected [[sets]] tables"),
    ("colour = 1\n[[sets]]\nname = 'a'\nfaults = []", "unknown fields ['colour']"),
    ("[[sets]]\nfaults = []", "sets[0].name = '(missing)', expected a name"),
    ("[[sets]]\nname = 'a b'\nfaults = []", "sets[0].name = 'a b', expected a name"),
    ("[[sets]]\nname = 'a'", "fault set 'a' ({f}): faults = '(missing)', expected a list"),
    ("[[sets]]\nname = 'a'\nfaults = []\nwhen = 1", "unknown fields ['when'] in the set"),
    (
        "[[sets]]\nname = 'a'\nfaults = []\n[[sets]]\nname = 'a'\nfaults = []",
        "fault set 'a' ({f}): name = 'a', expected a name not used before (sets[0] has it)",
    ),
    (
        "[[sets]]\nname = 'a'\nfaults = [{kind = 'melts'}]",
        "fault set 'a' ({f}): faults[0].kind = 'melts', expected one of ['noise', 'dropout'",
    ),
    (
        "[[sets]]\nname = 'a'\nfaults = [{kind = 'noise', value = -1}]",
        "fault set 'a' ({f}): faults[0].value = -1, expected a finite number > 0",
    ),
    (
        "[[sets]]\nname = 'b'\nfaults = [{kind = 'dropout', value = 2}]",
        "fault set 'b' ({f}): faults[0] = {{'kind': 'dropout', 'value': 2}}, expected fault "
        "'dropout': value=2.0, expected a probability in (0, 1]",
    ),
    (
        "[[sets]]\nname = 'a'\nfaults = [{kind = 'blind', wher = 1}]",
        "unknown fields ['wher'] in faults[0]",
    ),
    (
        "[[sets]]\nname = 'a'\nfaults = [{kind = 'dies', sensors = 'us_9'}]",
        "fault set 'a' ({f}): in scenario 'default': fault 'dies': sensor 'us_9' is not in the "
        "layout; valid: ['scanner_0'",
    ),
    (
        "[[sets]]\nname = 'none'\nfaults = [{kind = 'blind'}]",
        "fault set 'none' ({f}): faults = '1 faults', expected no faults: the name 'none' is "
        "reserved",
    ),
]


@pytest.mark.parametrize(("body", "needle"), _BAD_FILES, ids=[n[:40] for _, n in _BAD_FILES])
def test_bad_fault_file_is_one_line_exit_2_naming_file_set_and_field(
    body, needle, tmp_path, capsys
):
    """A bad --faults file: one line naming file, set, field and expectation; exit 2; no run."""
    p = _write(tmp_path, body)
    argv = ["compare", "--scenarios", "default", "--safeguards", "zones", "--seeds", "1"]
    argv += ["--duration", "0.2", "--faults", str(p), "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("fenceless: error:") and "\n" not in err and "Traceback" not in err
    assert str(p) in err
    assert needle.format(f=str(p)) in err
    assert not list(tmp_path.glob("**/episode.json"))


def test_missing_fault_file_and_conflicting_sets_are_one_line_errors(tmp_path, capsys):
    """A missing file, or one set name defined differently in two files, is a one-line error."""
    base = ["compare", "--scenarios", "default", "--safeguards", "zones", "--seeds", "1"]
    base += ["--duration", "0.2", "--out", str(tmp_path / "o")]
    assert main([*base, "--faults", str(tmp_path / "nowhere.toml")]) == 2
    err = capsys.readouterr().err.strip()
    assert f"fault-set file '{tmp_path / 'nowhere.toml'}': does not exist" in err
    a = _write(tmp_path, "[[sets]]\nname = 'x'\nfaults = [{kind = 'blind'}]", "a.toml")
    b = _write(tmp_path, "[[sets]]\nname = 'x'\nfaults = [{kind = 'dies'}]", "b.toml")
    assert main([*base, "--faults", str(a), "--faults", str(b)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err
    assert f"fault set 'x' is defined twice, differently ({a} and {b})" in err


# --------------------------------------------------------------------------- grid, ids, resume


def test_without_fault_sets_ids_identity_and_grid_json_are_as_before():
    """Without fault sets (or with `none` only) ids, identities and grid.json are as before."""
    plain = build_grid(["default"], ["zones", "predictive"], [3, 7], duration_s=1.0)
    only_none = build_grid(
        ["default"], ["zones", "predictive"], [3, 7], duration_s=1.0, fault_sets=[NO_FAULTS]
    )
    ids = [e.episode_id for e in plain.episodes()]
    assert ids == [f"default/{g}/seed-{n}" for g in ("zones", "predictive") for n in (3, 7)]
    assert only_none.to_json() == plain.to_json()
    j = plain.to_json()
    assert "fault_sets" not in j
    assert all("fault_set" not in e and "faults" not in e for e in j["episodes"])
    assert all(e.config(trace=False).faults == () for e in plain.episodes())


def test_fault_sets_multiply_the_grid_with_their_own_ids_and_definitions_in_the_identity():
    """Each set runs on every safeguard, under /faults-<set>/, its definition in the identity."""
    blind = FaultSet("blind", (FaultSpec("blind", ("*",), start_s=1.0),))
    grid = build_grid(
        ["default"], ["zones", "ssm"], 2, duration_s=1.0, fault_sets=[NO_FAULTS, blind]
    )
    ids = [e.episode_id for e in grid.episodes()]
    assert ids == [
        "default/zones/seed-0",
        "default/zones/seed-1",
        "default/ssm/seed-0",
        "default/ssm/seed-1",
        "default/zones/faults-blind/seed-0",
        "default/zones/faults-blind/seed-1",
        "default/ssm/faults-blind/seed-0",
        "default/ssm/faults-blind/seed-1",
    ]
    spec = grid.episodes()[4]
    assert spec.identity()["fault_set"] == "blind"
    assert spec.identity()["faults"] == [to_jsonable(blind.faults[0])]
    assert spec.config(trace=False).faults == blind.faults
    assert grid.to_json()["fault_sets"]["blind"]["faults"] == spec.identity()["faults"]
    with pytest.raises(ScenarioError, match="fault set 'blind' given twice"):
        Grid(grid.scenarios, ("zones",), (0,), 1.0, fault_sets=(blind, blind))


FAULT_FILE = """
[[sets]]
name = "none"
faults = []

[[sets]]
name = "blind"
faults = [{ kind = "blind", sensors = "*", start_s = 0.2 }]
"""


def test_fault_batches_resume_and_refuse_a_changed_set_like_any_grid_change(tmp_path, capsys):
    """Fault batches resume; a changed or added set is refused; plain batches resume with `none`."""
    f1 = _write(tmp_path, FAULT_FILE, "f1.toml")
    out = tmp_path / "batch"
    base = ["compare", "--scenarios", "default", "--safeguards", "zones", "--seeds", "1"]
    base += ["--duration", "0.3", "--no-render", "--workers", "1", "--out", str(out)]
    assert main([*base, "--faults", str(f1)]) == 0
    text = capsys.readouterr().out
    assert "2 episodes: 2 run now, 0 resumed" in text
    df = load_results(out)
    assert list(df["fault_set"]) == ["none", "blind"]
    assert list(df["episode_id"]) == ["default/zones/seed-0", "default/zones/faults-blind/seed-0"]
    assert main([*base, "--faults", str(f1)]) == 0
    assert "0 run now, 2 resumed" in capsys.readouterr().out
    f2 = _write(tmp_path, FAULT_FILE.replace("0.2", "0.25"), "f2.toml")
    assert main([*base, "--faults", str(f2)]) == 2
    err = capsys.readouterr().err.strip()
    assert (
        "\n" not in err
        and "holds a different grid (fault set 'blind' is defined differently)" in err
    )
    f3 = _write(
        tmp_path, FAULT_FILE + "\n[[sets]]\nname = 'x'\nfaults = [{kind = 'dies'}]", "f3.toml"
    )
    assert main([*base, "--faults", str(f3)]) == 2
    assert "(1 new episodes, e.g. default/zones/faults-x/seed-0)" in capsys.readouterr().err
    # a plain batch resumes under a file of `none` only: the same episode, id and identity
    plain = tmp_path / "plain"
    argv = [*base[:-1], str(plain)]
    assert main(argv) == 0
    capsys.readouterr()
    only_none = _write(tmp_path, "[[sets]]\nname = 'none'\nfaults = []", "none.toml")
    assert main([*argv, "--faults", str(only_none)]) == 0
    assert "1 episodes: 0 run now, 1 resumed" in capsys.readouterr().out
    a, b = (_summary(d / "default/zones/seed-0") for d in (plain, out))
    assert a == b


def _summary(folder: Path) -> dict:
    s = json.loads((folder / "summary.json").read_text())
    return {k: v for k, v in s.items() if k not in TIMING_COLUMNS}


# --------------------------------------------------------------------------- the report


def _row(fault_set: str, variant: str, seed: int, moving: int, sep: float, ratio: float,
         reasons: dict[str, int]) -> dict:  # fmt: skip
    row = {
        "episode_id": f"s/{variant}/faults-{fault_set}/seed-{seed}",
        "scenario": "s",
        "safeguard": variant,
        "sweep": "default",
        "variant": variant,
        "fault_set": fault_set,
        "seed": seed,
        "seed_index": seed,
        "duration_s": 3.0,
        "status": "ok",
        "error": None,
        "error_type": None,
        "contacts": moving,
        "contacts_moving": moving,
        "min_separation_moving_m": sep,
        "productivity_ratio": ratio,
        "contact_events": json.dumps(
            [{"moving": True, "max_link_speed_mps": 1.0 + 0.5 * seed}] * moving
        ),
        "stopping.max_point_speed_mps": 2.0,
        "sensors_simulated": "[]" if variant == "none" else '["us_4"]',
        "faults": "[]" if fault_set == "none" else '[{"kind": "stuck", "sensors": ["*"]}]',
    }
    row.update({f"decision_reasons.{k}": v for k, v in reasons.items()})
    return row


def _synthetic() -> pd.DataFrame:
    rows = []
    for seed in (0, 1):
        rows += [
            _row("none", "none", seed, 1, 0.0, 1.0, {"none": 300}),
            _row("none", "zones", seed, 0, 0.8, 0.2, {"protective_field": 300}),
            _row("frozen", "none", seed, 1, 0.0, 1.0, {"none": 300}),
            _row("frozen", "zones", seed, seed, 0.0 if seed else 0.4, 0.9, {"clear": 300}),
            _row("dies", "none", seed, 2, 0.0, 1.0, {"none": 300}),
            _row("dies", "zones", seed, 0, 10.0, 0.1, {"fault:stale": 200, "clear": 100}),
        ]
    return pd.DataFrame(rows)


def test_fault_table_sums_contacts_takes_min_separation_and_mean_productivity(tmp_path):
    """Cells: moving contacts summed, min separation (no motion at 10 m), mean productivity, HIT."""
    df = _synthetic()
    lines = fault_table(df, "s").splitlines()
    assert [c.strip() for c in lines[0].split("|")[1:4]] == ["fault set", "none", "zones"]
    body = {ln.split("|")[1].strip(): [c.strip() for c in ln.split("|")[2:4]] for ln in lines[2:]}
    assert body["`none`"] == ["⚠ **HIT** 2 · 0.000 · 1.000", "0 · 0.800 · 0.200"]
    assert body["`frozen`"] == ["⚠ **HIT** 2 · 0.000 · 1.000", "⚠ **HIT** 1 · 0.000 · 0.900"]
    assert body["`dies`"] == ["⚠ **HIT** 4 · 0.000 · 1.000", "0 · no motion · 0.100"]


def test_report_lists_in_words_each_safeguard_that_let_a_moving_robot_hit_under_faults(tmp_path):
    """The words line names every hit under a fault set, its speed, and whether it was detected."""
    df = _synthetic()
    hits = fault_hits(df, "s")
    assert [(h["fault_set"], h["variant"]) for h in hits] == [
        ("frozen", "none"),
        ("frozen", "zones"),
        ("dies", "none"),
    ]
    text = render(df, tmp_path)
    assert "## Sensor faults" in text and "### Faults in scenario `s`" in text
    assert (
        "⚠ **A moving robot touched the worker under sensor faults:** `zones` under `frozen` "
        "(1 moving contact at up to 1.50 m/s (75 % of the robot's top speed); the fault was "
        "never detected)."
    ) in text
    assert "(`none` reads no sensor: the unprotected reference, hit under 2 fault sets.)" in text
    shares = text.split("stopped for a fault (`fault:*` reasons):")[1].splitlines()
    cells = {ln.split("|")[1].strip(): [c.strip() for c in ln.split("|")[2:4]] for ln in shares
             if ln.startswith("| `")}  # fmt: skip
    assert cells == {"`none`": ["0 %", "0 %"], "`frozen`": ["0 %", "0 %"],
                     "`dies`": ["0 %", "67 % (fault:stale)"]}  # fmt: skip
    # the tables before the fault section use the fault-free episodes only
    overall = text.split("## Overall")[1].split("##")[0]
    assert "0.200" in overall and "0.900" not in overall


def test_report_without_fault_sets_has_no_fault_section(tmp_path):
    """A batch without fault sets (or an old one without the column) has no fault section."""
    df = _synthetic()
    df = df[df["fault_set"] == "none"].drop(columns=["fault_set"])
    text = render(df, tmp_path)
    assert "Sensor faults" not in text and "HIT" not in text


# --------------------------------------------------------------------------- pinned behaviours

DETECT_S = 0.15
"""Longest time from a fault to the stop: a sensor period (scanner 0.04 s, ranger 0.025 s) plus
the staleness limit (scanner safeguards 0.05 s, predictive 0.1 s) plus a safety cycle."""

PINNED = """
[[sets]]
name = "dies"
faults = [{ kind = "dies", sensors = ["scanner_0", "us_4"], start_s = 1.0 }]

[[sets]]
name = "stuck_far"
[[sets.faults]]
kind = "stuck"
sensors = ["scanner_0", "scanner_1", "us_4", "us_5"]
start_s = 1.0
value = 5.0

[[sets]]
name = "blind"
faults = [{ kind = "blind", sensors = "*", start_s = 1.0, end_s = 2.5 }]
"""
WINDOWS = {"dies": (1.0, 3.0, "fault:stale"), "stuck_far": (1.0, 3.0, "fault:contour")}
WINDOWS["blind"] = (1.0, 2.5, "fault:contour")

SELF_TESTED = {"stuck_far": ("zones", "ssm")}
"""Fault sets that the safety-rated scanners' own self-test catches first for the safeguards
that read only scanners: a stuck scanner locks itself out (fault:sensor_self_test) within its
response time; the predictive layers read the unrated rangers first (fault:contour)."""


def _reason(fault_set: str, safeguard: str) -> str:
    """The reason ``safeguard`` stops for in ``fault_set``'s window."""
    if safeguard in SELF_TESTED.get(fault_set, ()):
        return "fault:sensor_self_test"
    return WINDOWS[fault_set][2]


@pytest.fixture(scope="module")
def detected(tmp_path_factory):
    """dies, stuck_far and blind from 1 s on every sensor-reading safeguard, `default`
    scenario, 3 s, seed 0, every trace."""
    tmp = tmp_path_factory.mktemp("detected")
    path = tmp / "pinned.toml"
    path.write_text(PINNED, encoding="utf-8")
    grid = build_grid(["default"], SENSING, [0], duration_s=3.0, fault_sets=[path])
    result = compare(grid, tmp / "out", workers=2, trace="all", render=False)
    assert not result.batch.failed
    return tmp / "out", result.table


def _trace(out: Path, episode_id: str) -> pd.DataFrame:
    return pd.read_csv(out / episode_id / "trace.csv")


@pytest.mark.parametrize("fault_set", ["dies", "stuck_far", "blind"])
def test_detectable_faults_stop_every_safeguard_that_reads_the_sensors(detected, fault_set):
    """dies, stuck far, blind: every safeguard reading the sensors stops for the fault's reason."""
    # within DETECT_S of the fault: override 0, then path speed 0 after the worst-case stop,
    # the fault's reason in every safety cycle of the window, and no moving contact
    out, table = detected
    start, end, _ = WINDOWS[fault_set]
    rows = table[table["fault_set"] == fault_set]
    assert sorted(rows["safeguard"]) == sorted(SENSING)
    for r in rows.itertuples():
        reason = _reason(fault_set, str(r.safeguard))
        tr = _trace(out, r.episode_id)
        before = tr[tr.t < start - 0.05]  # premise: the robot was moving (zones: slowed)
        assert (before.override > 0.1).all() and before.path_speed.max() > 0.1, r.episode_id
        faulted = tr[(tr.t >= start + DETECT_S) & (tr.t < end)]
        assert len(faulted) > 0 and (faulted.override == 0.0).all(), r.episode_id
        stop_s = json.loads((out / r.episode_id / "summary.json").read_text())["stopping"][
            "worst_case_stop_time_s"
        ]
        halted = faulted[faulted.t >= start + DETECT_S + stop_s]
        assert len(halted) > 0 and (halted.path_speed == 0.0).all(), r.episode_id
        assert faulted.path_speed.max() < 1.0, r.episode_id
        count = float(table.loc[r.Index, f"decision_reasons.{reason}"])
        expected = (end - start - DETECT_S) * 100.0  # safety cycles at 100 Hz
        assert count >= expected, (r.episode_id, reason, count, expected)
        assert int(r.contacts_moving) == 0


def test_detected_faults_show_in_the_report_as_fault_stops_without_hits(detected):
    """The report of the detected faults shows their fault stops per safeguard and no HIT."""
    out, _ = detected
    text = (out / "report.md").read_text()
    section = text.split("## Sensor faults")[1]
    assert not any("HIT" in ln for ln in section.splitlines() if ln.startswith("| `"))
    assert "No safeguard that reads sensors let a moving robot touch the worker" in section
    for fs in WINDOWS:
        line = next(ln for ln in section.splitlines() if ln.startswith(f"| `{fs}`") and "%" in ln)
        for reason in {_reason(fs, g) for g in SENSING}:
            n = sum(_reason(fs, g) == reason for g in SENSING)
            assert line.count(f"({reason})") == n, (reason, line)


LATE_VISITOR = {
    "description": "A worker walks from beyond every sensor's range to the right feeder.",
    "duration_s": 5.0,
    "worker": {
        "model": "approach_retreat",
        "start": [1.8, -5.5],
        "target": [0.15, -0.62],
        "speed": 1.6,
        "dwell_s": 10.0,
        "start_time": 0.2,
    },
}
FROZEN = FaultSet("frozen", (FaultSpec("stuck", ("*",), start_s=0.3),), "frozen from 0.3 s")
FROZEN_UNTESTED = FaultSet(
    "frozen_untested",
    (FaultSpec("stuck", ("*",), start_s=0.3, self_test=False),),
    "frozen from 0.3 s, the scanners' self-test failed",
)
SCANNER_SAFEGUARDS = ["zones", "ssm", "predictive_zones"]
"""The safeguards that read the (safety-rated) scanners."""


@pytest.fixture(scope="module")
def frozen(tmp_path_factory):
    """The late visitor with no fault, with every sensor frozen from 0.3 s (the field is empty
    then; the scanners' self-test on), and frozen with the self-test failed; every
    sensor-reading safeguard, 5 s, seed 0."""
    out = tmp_path_factory.mktemp("frozen") / "out"
    sc = scenario_from_mapping("late_visitor", LATE_VISITOR)
    grid = build_grid(
        [sc], SENSING, [0], duration_s=5.0, fault_sets=[NO_FAULTS, FROZEN, FROZEN_UNTESTED]
    )
    result = compare(grid, out, workers=2, trace="none", render=False)
    assert not result.batch.failed
    return out, result.table


def test_rated_scanners_report_their_frozen_measurement_and_the_scanner_safeguards_stop(frozen):
    """Frozen rated scanners lock out: zones, ssm, predictive_zones stop for
    fault:sensor_self_test and never touch the worker; predictive (rangers only) does not."""
    out, table = frozen
    clean = table[table["fault_set"] == "none"].set_index("safeguard")
    bad = table[table["fault_set"] == "frozen"].set_index("safeguard")
    assert (clean["contacts_moving"] == 0).all(), "premise: each safeguard protects unfaulted"
    reason = "decision_reasons.fault:sensor_self_test"
    # 0.3 s + 80 ms response to the end at 5 s: about 462 cycles at 100 Hz, all stopped
    assert (bad.loc[SCANNER_SAFEGUARDS, reason] >= 450).all(), bad[reason]
    assert (bad.loc[SCANNER_SAFEGUARDS, "contacts_moving"] == 0).all()
    assert bad.loc["predictive", reason] == 0, "the rangers are not safety-rated"
    assert bad.loc["predictive", "contacts_moving"] > 0, "frozen rangers go unnoticed"
    text = (out / "report.md").read_text()
    assert "`predictive` under `frozen`" in text


# DOCUMENTED LIMITATION (cell/sensors/self_test.py, safety/perception/foreground.py): a frozen
# sensor without a working self-test repeats a valid reading with fresh time stamps, so no
# check can tell it from a sensor watching an empty cell. This pins the outcome; a safeguard
# that learns to detect frozen sensors by itself makes it fail.
def test_frozen_sensors_without_self_test_are_undetectable_and_the_report_shows_the_hits(frozen):
    """Frozen sensors whose self-test failed let every safeguard run into the worker: pinned."""
    out, table = frozen
    bad = table[table["fault_set"] == "frozen_untested"].set_index("safeguard")
    fault_cols = [c for c in table.columns if c.startswith("decision_reasons.fault:")]
    assert bad[fault_cols].fillna(0).to_numpy().sum() == 0, "frozen readings look alive"
    hit = sorted(bad.index[bad["contacts_moving"] > 0])
    assert hit == sorted(SENSING), (
        "documented limitation (frozen readings without self-test are undetectable): every "
        f"safeguard lets the moving robot hit the worker; this time only {hit} did"
    )
    assert (bad["productivity_ratio"] > 0.99).all(), "documented limitation: full speed"
    text = (out / "report.md").read_text()
    for g in SENSING:
        assert f"`{g}` under `frozen_untested`" in text and "the fault was never detected" in text


# --------------------------------------------------------------------------- large batches

_POOL_SCRIPT = """
import fenceless.experiments.batch.executors as ex
from fenceless.experiments.api import build_grid
from fenceless.experiments.batch.executors import Task, run_pool

ex.TASKS_PER_CHILD = 2
grid = build_grid(["empty"], ["none"], 3, duration_s=0.05)
done = []
run_pool([Task(s, False) for s in grid.episodes()], 1, lambda t, o: done.append(o.status))
print(",".join(done))
"""


def test_a_batch_longer_than_a_pool_s_task_limit_completes(tmp_path):
    """A batch longer than workers x TASKS_PER_CHILD completes (no CPython gh-115634 hang)."""
    repo = Path(__file__).resolve().parents[3]
    proc = subprocess.run(
        [sys.executable, "-c", _POOL_SCRIPT],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(repo)},
        timeout=240,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip().splitlines()[-1] == "ok,ok,ok"
