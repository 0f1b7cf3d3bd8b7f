"""`fenceless coverage`: which of a safeguard's sensors see a standing worker, on small grids."""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from fenceless.cell.cell import Cell
from fenceless.cell.sim.world import quiet_stdout
from fenceless.experiments.cli.main import main
from fenceless.experiments.coverage.maps import CoverageConfig, compute_coverage
from fenceless.experiments.coverage.probe import CoverageProbe
from fenceless.experiments.coverage.regions import blind_regions
from fenceless.experiments.coverage.summary import coverage_summary

# The JSON keys the issue spells out, restated here on purpose (the test holds the spec).
REQUIRED_KEYS = {
    "safeguard", "layout", "sensors", "grid_step_m", "headings", "region", "area_m2",
    "blind_cells", "blind_regions", "sensor_area_m2",
    # issue 17
    "blind_m2", "blind_in_protective_field_m2", "nearest_blind", "protective_fields",
    "echo_masking", "cells",
}  # fmt: skip
REGION_KEYS = {"area_m2", "centroid_m", "outline_m", "bbox_m"}
HEADINGS = np.radians([0.0, 45.0, 90.0, 135.0, 180.0, 270.0])


@pytest.fixture(scope="module")
def cell() -> Iterator[Cell]:
    """One default cell shared by the probes."""
    with quiet_stdout(), Cell() as c:
        yield c


@pytest.fixture(scope="module")
def probes(cell: Cell) -> dict[str, CoverageProbe]:
    """A probe per safeguard of interest, on the shared cell."""
    with quiet_stdout():
        return {n: CoverageProbe(cell, n) for n in ("zones", "predictive", "predictive_zones")}


@pytest.fixture(scope="module")
def quick_cli(tmp_path_factory: pytest.TempPathFactory) -> tuple[int, Path]:
    """`fenceless coverage --quick` for zones: exit status and output folder."""
    out = tmp_path_factory.mktemp("coverage")
    return main(["coverage", "--quick", "--safeguard", "zones", "--out", str(out)]), out


def _seen(probe: CoverageProbe, xy: tuple[float, float]) -> np.ndarray:
    """Which sensors see the body at ``xy`` at each test heading, bool (headings, sensors)."""
    return np.array([probe.seen(np.array(xy), float(h)) for h in HEADINGS])


def _segment_crosses_box(a: np.ndarray, b: np.ndarray, box: np.ndarray) -> bool:
    """Whether the floor segment a-b meets the rectangle [xmin, ymin, xmax, ymax]."""
    t = np.linspace(0.0, 1.0, 2001)[:, None]
    p = a + t * (b - a)
    inside = (p[:, 0] >= box[0]) & (p[:, 0] <= box[2]) & (p[:, 1] >= box[1]) & (p[:, 1] <= box[3])
    return bool(inside.any())


def test_rigidly_moved_body_boxes_equal_place_worker(cell, probes):
    """The probe's boxes for a placement are exactly the cell's after place_worker."""
    probe = probes["zones"]
    for xy, h in (((0.9, -1.1), 0.3), ((-1.2, 0.4), 2.5), ((0.0, 1.3), -1.0)):
        cell.place_worker(0, np.array(xy), h)
        ref = cell.worker_boxes()
        mine = probe.body_boxes(np.array(xy), h)
        np.testing.assert_allclose(mine.centers, ref.centers, atol=1e-9)
        np.testing.assert_allclose(mine.rotations, ref.rotations, atol=1e-9)
    probe.park()


def test_culling_never_changes_which_sensors_see(probes):
    """Measuring only the candidate sensors gives the same verdict as measuring all of them."""
    rng = np.random.default_rng(7)
    # Anywhere, and around the table and feeders (where fixture echoes shorten the thresholds).
    pts = np.vstack(
        [rng.uniform(-1.9, 1.9, (60, 2)), rng.uniform([0.2, -1.3], [1.5, 1.3], (60, 2))]
    )
    for name in ("zones", "predictive"):
        probe = probes[name]
        cand = probe.candidates(pts)
        for p, c, h in zip(pts, cand, rng.uniform(-math.pi, math.pi, len(pts)), strict=True):
            np.testing.assert_array_equal(probe.seen(p, h, c), probe.seen(p, h))
        assert not cand.all(), f"{name}: the cull removed nothing"


def test_worker_straight_in_front_of_a_scanner_at_1m_is_seen_by_zones(probes):
    """1 m along scanner_0's boresight (+45°) the worker is seen by it at every heading."""
    probe = probes["zones"]
    spec = next(s for s in probe.sims if s.name == "scanner_0").spec
    xy = spec.position_in_world[:2] + 1.0 * np.array([math.cos(math.pi / 4), math.sin(math.pi / 4)])
    seen = _seen(probe, (float(xy[0]), float(xy[1])))
    assert seen.sum(axis=1).min() >= 1
    assert seen[:, probe.sensor_names.index("scanner_0")].all()


def test_spot_behind_the_pedestal_from_one_scanner_is_seen_by_the_other_only(probes):
    """Behind the pedestal from scanner_0, scanner_1 alone sees the worker: count 1."""
    probe = probes["zones"]
    xy = (-0.7, -0.7)
    pedestal = np.array([-0.15, -0.15, 0.15, 0.15])
    s0 = next(s for s in probe.sims if s.name == "scanner_0").spec.position_in_world[:2]
    assert _segment_crosses_box(s0, np.array(xy), pedestal)
    seen = _seen(probe, xy)
    i0, i1 = probe.sensor_names.index("scanner_0"), probe.sensor_names.index("scanner_1")
    assert not seen[:, i0].any()
    assert seen[:, i1].all()
    assert (seen.sum(axis=1) == 1).all()


def test_spot_inside_no_ultrasonic_beam_counts_0_for_predictive(probes):
    """In front of the table, outside every ranger's reach or wedge, predictive sees nobody;
    between the left pair it sees the worker with both."""
    probe = probes["predictive"]
    xy = np.array([1.3, -0.4])
    r = probe.body_radius_m
    for sim in probe.sims:
        spec = sim.spec
        d = xy - spec.position_in_world[:2]
        dist = float(np.hypot(*d))
        yaw = math.atan2(spec.R_world_sensor[1, 0], spec.R_world_sensor[0, 0])
        off = abs((math.atan2(d[1], d[0]) - yaw + math.pi) % (2 * math.pi) - math.pi)
        outside_wedge = off > spec.beam_half_angles_rad[0] + math.asin(min(1.0, r / dist))
        beyond_echo = dist - r >= float(probe.background[spec.name][0])
        assert outside_wedge or beyond_echo, spec.name
    assert not _seen(probe, (1.3, -0.4)).any()
    between = _seen(probe, (0.0, 1.1))
    assert (between.sum(axis=1) >= 2).all()


def test_layered_safeguard_sees_with_the_union_of_its_layers(probes):
    """predictive_zones' sensors seeing a placement are predictive's plus zones' sensors."""
    both, pred, zones = probes["predictive_zones"], probes["predictive"], probes["zones"]
    assert set(both.sensor_names) == set(pred.sensor_names) | set(zones.sensor_names)
    for xy, h in (((1.0, 1.0), 0.0), ((-1.0, 0.3), 1.0), ((1.3, -0.4), 2.0)):
        got = dict(zip(both.sensor_names, both.seen(np.array(xy), h), strict=True))
        want = dict(zip(pred.sensor_names, pred.seen(np.array(xy), h), strict=True))
        want.update(zip(zones.sensor_names, zones.seen(np.array(xy), h), strict=True))
        assert got == want


def test_areas_add_up_to_the_region_standable_area(probes):
    """0 + 1 + ≥2 = standable area; standable + not = the region disc; fixtures do not fit."""
    probe = probes["zones"]
    m = compute_coverage(CoverageConfig("zones", step_m=0.1, headings=2), probe)
    s = coverage_summary(m)
    region = s["region"]
    assert sum(s["area_m2"].values()) == pytest.approx(region["standable_area_m2"])
    total = region["standable_area_m2"] + region["not_standable_area_m2"]
    assert total == pytest.approx(region["area_m2"])
    assert region["area_m2"] == pytest.approx(math.pi * region["radius_m"] ** 2, rel=0.03)
    # Pedestal 0.3 x 0.3, table 0.65 x 1.0 and two feeder trays lie inside the region; the body
    # (about 0.5 m across) cannot stand on them, nor within its half-width of them.
    footprints = 0.09 + 0.65 + 2 * 0.0256
    assert footprints < region["not_standable_area_m2"] < 4.0 * footprints
    assert not m.standable[np.argmin(abs(m.y_m)), np.argmin(abs(m.x_m - 0.7))]  # on the table
    assert s["area_m2"]["0"] == pytest.approx(len(s["blind_cells"]) * 0.01)


def test_json_has_every_key_and_the_png_is_written(quick_cli):
    """The CLI exits 0 and writes coverage_zones.json (every key) and a PNG image."""
    code, out = quick_cli
    assert code == 0
    s = json.loads((out / "coverage_zones.json").read_text())
    assert set(s) >= REQUIRED_KEYS
    assert set(s["area_m2"]) == {"0", "1", "2+"}
    assert {"center_m", "radius_m"} <= set(s["region"])
    assert set(s["sensors"]) == {"scanner_0", "scanner_1", "scanner_2"} == set(s["sensor_area_m2"])
    assert s["headings"] == 2 and s["grid_step_m"] == 0.1  # --quick stays small
    assert set(s["blind_in_protective_field_m2"]) == {f["name"] for f in s["protective_fields"]}
    assert s["blind_m2"] == s["area_m2"]["0"]
    cells = s["cells"]
    assert len(cells["count_worst_heading"]) == cells["ny"]
    assert {len(row) for row in cells["count_worst_heading"]} == {cells["nx"]}
    assert s["echo_masking"] == {}  # zones reads no nearest-echo sensor
    for region in s["blind_regions"]:
        assert set(region) >= REGION_KEYS
    png = (out / "coverage_zones.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000


def test_predictive_map_has_blind_regions_whose_areas_sum_to_area_0(tmp_path):
    """Predictive's blind regions are listed, their areas add up to the 0-sensor area."""
    assert main(["coverage", "--quick", "--safeguard", "predictive", "--out", str(tmp_path)]) == 0
    s = json.loads((tmp_path / "coverage_predictive.json").read_text())
    assert s["area_m2"]["0"] > 0.1
    assert sum(r["area_m2"] for r in s["blind_regions"]) == pytest.approx(s["area_m2"]["0"])
    assert s["sensors"] == [f"us_{i}" for i in range(8)]


def test_a_scenario_file_selects_the_layout(tmp_path):
    """--scenario FILE.toml maps that scenario's sensors (paper_pair: predictive reads one pair)."""
    toml = tmp_path / "pair.toml"
    toml.write_text('description = "pair"\nlayout = "paper_pair"\n[worker]\nmodel = "absent"\n')
    args = ["coverage", "--quick", "--safeguard", "predictive", "--scenario", str(toml)]
    assert main([*args, "--out", str(tmp_path)]) == 0
    s = json.loads((tmp_path / "coverage_predictive.json").read_text())
    assert s["layout"] == "paper_pair"
    assert s["sensors"] == ["us_4", "us_5"]
    assert s["area_m2"]["0"] > 0.5 * s["region"]["standable_area_m2"]


def test_safeguard_without_its_sensors_in_the_layout_is_a_one_line_error(tmp_path, capsys):
    """predictive on the scanners-only layout has no range sensor: exit 2, one line."""
    args = ["coverage", "--quick", "--safeguard", "predictive", "--layout", "scanners_only"]
    assert main([*args, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fenceless: error:")


def test_none_safeguard_sees_nobody_anywhere(tmp_path):
    """`none` reads no sensor: the whole standable region is blind, and the JSON says why."""
    assert main(["coverage", "--quick", "--safeguard", "none", "--out", str(tmp_path)]) == 0
    s = json.loads((tmp_path / "coverage_none.json").read_text())
    assert s["sensors"] == []
    assert s["area_m2"]["0"] == pytest.approx(s["region"]["standable_area_m2"])
    assert "no sensors" in s["note"]


@pytest.mark.parametrize(
    "args",
    [
        ["--safeguard", "nonsense"],
        ["--step", "0"],
        ["--step", "2.0"],
        ["--step", "abc"],
        ["--headings", "0"],
        ["--layout", "nonsense"],
    ],
)
def test_bad_option_gives_one_line_error_and_exit_2(args, tmp_path, capsys):
    """A bad --safeguard, --step, --headings or --layout: exit 2, one line naming the option."""
    assert main(["coverage", *args, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fenceless: error:")
    assert args[0].lstrip("-") in err[0]
    assert not list(tmp_path.iterdir())


def test_blind_region_outline_encloses_exactly_its_cells():
    """Outline area minus holes equals the cells' area; diagonal cells are separate regions."""
    mask = np.zeros((6, 7), dtype=bool)
    mask[1:5, 1:5] = True
    mask[2, 2] = False  # a hole
    mask[5, 6] = True  # touches nothing
    mask[0, 0] = True  # diagonal to (1, 1): not 4-connected
    xs = np.arange(7) * 0.1
    ys = np.arange(6) * 0.1
    regions = blind_regions(mask, xs, ys)
    assert [r["cells"] for r in regions] == [15, 1, 1]

    def area(loop: list[list[float]]) -> float:
        p = np.asarray(loop)
        return 0.5 * float(np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]))

    big = regions[0]
    assert area(big["outline_m"]) == pytest.approx(0.16)
    assert [area(h) for h in big["holes_m"]] == [pytest.approx(-0.01)]
    assert big["area_m2"] == pytest.approx(0.15)
    assert len(big["outline_m"]) == 4  # collinear corners dropped
    assert big["bbox_m"] == [0.1, 0.1, 0.4, 0.4]
