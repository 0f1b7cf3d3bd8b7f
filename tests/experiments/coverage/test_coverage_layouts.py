"""The shipped layouts' coverage at 36 headings: the old default's table-leg wedge, the new
default's protective fields seen everywhere, the fields the region is drawn from, the rangers'
echo masking.

The audit of issue 17 found a person unseen inside the zones' protective field behind the table
leg at (0.375, 0.475): ``scanner_0``'s shadow there falls in ``scanner_1``'s blind wedge. The
layout it audited is kept as ``default_v1``; ``default`` adds ``scanner_2`` at the table's
front-left corner.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest
from matplotlib.path import Path as Polygon

from fenceless.cell.cell import Cell
from fenceless.cell.config import CellConfig
from fenceless.cell.sensors.layout import LAYOUTS, TABLE_CORNER_SCANNER
from fenceless.cell.sim.world import quiet_stdout
from fenceless.experiments.coverage.maps import CoverageConfig, compute_coverage
from fenceless.experiments.coverage.probe import CoverageProbe
from fenceless.experiments.coverage.summary import coverage_summary
from fenceless.safety.registry import make_safeguard

WEDGE_POINT = (0.99, 1.47)
"""The audit's point in the table-leg wedge, 1.77 m from J1."""

PROTECTED = ("zones", "ssm", "predictive_zones")


def _probes(layout: str) -> Iterator[dict[str, CoverageProbe]]:
    with quiet_stdout(), Cell(CellConfig(layout=LAYOUTS[layout])) as cell:
        yield {n: CoverageProbe(cell, n) for n in (*PROTECTED, "predictive")}


@pytest.fixture(scope="module")
def v1() -> Iterator[dict[str, CoverageProbe]]:
    """Probes on the old default layout (two pedestal scanners, eight rangers)."""
    yield from _probes("default_v1")


@pytest.fixture(scope="module")
def default() -> Iterator[dict[str, CoverageProbe]]:
    """Probes on the shipped default layout (three scanners, eight rangers)."""
    yield from _probes("default")


def _summary(probe: CoverageProbe, layout: str, **kw) -> dict:
    config = CoverageConfig(probe.safeguard.name, layout=LAYOUTS[layout], **kw)
    with quiet_stdout():
        return coverage_summary(compute_coverage(config, probe))


def test_default_v1_hides_a_person_in_the_table_leg_wedge_at_36_headings(v1) -> None:
    """On a 3 cm grid (the audit's point is a cell centre), out to 1.8 m, at 36 headings: a blind
    region contains (0.99, 1.47), inside zones' protective field; at its nearest blind point the
    safeguard's own filter sees nothing at the reported heading."""
    probe = v1["zones"]
    s = _summary(probe, "default_v1", step_m=0.03, region_radius_m=1.8)
    field = next(f for f in s["protective_fields"] if f["name"] == "zones.protective")
    assert math.hypot(*WEDGE_POINT) < field["radius_m"]
    holding = [r for r in s["blind_regions"] if Polygon(r["outline_m"]).contains_point(WEDGE_POINT)]
    assert len(holding) == 1 and holding[0]["area_m2"] > 0.02
    assert s["blind_in_protective_field_m2"]["zones.protective"] >= holding[0]["area_m2"]
    nb = s["nearest_blind"]
    assert nb["distance_to_j1_m"] < field["radius_m"]
    xy, h = np.array(nb["xy_m"]), math.radians(nb["heading_deg"])
    assert probe.standable(xy, h) and not probe.seen(xy, h).any()
    probe.park()


@pytest.mark.parametrize("name", PROTECTED)
def test_new_default_sees_every_protective_field_at_36_headings(default, v1, name) -> None:
    """On a 10 cm grid over the whole region at 36 headings: 0 m² blind inside every protective
    field (and in the whole region) for the scanner safeguards; the same grid finds the old
    layout's hole, so it is a real check."""
    s = _summary(default[name], "default", step_m=0.1)
    assert s["headings"] == 36 and s["region"]["radius_m"] > 4.0
    protective = [f["name"] for f in s["protective_fields"] if f["protective"]]
    assert {"zones.protective", "ssm.full_speed_separation"} <= set(protective)
    assert all(s["blind_in_protective_field_m2"][f] == 0.0 for f in protective)
    assert s["blind_m2"] == 0.0 and s["nearest_blind"] is None
    old = _summary(v1[name], "default_v1", step_m=0.1)
    own = next(f["name"] for f in old["protective_fields"] if f["safeguard"] == name)
    assert old["blind_in_protective_field_m2"][own] > 0.1


def test_region_reaches_the_largest_field_plus_1m_read_from_the_safeguards(default) -> None:
    """zones' field is its ISO 13855 protective radius (2.455 m), ssm's is envelope + S_p(1);
    the larger (ssm's) plus 1 m is the region; both scanner safeguards' sizing is valid for the
    new layout (they build), within the scanners' reach."""
    probe = default["zones"]
    ctx = probe.safeguard.context
    zones = make_safeguard("zones", ctx)
    ssm = make_safeguard("ssm", ctx)
    zones_r = zones.fields()["protective_radius_m"]
    ssm_r = ctx.envelope_radius_m + ssm.required_separation(1.0)
    assert zones_r == pytest.approx(2.4547, abs=1e-4)
    s = _summary(probe, "default", step_m=0.25, headings=1)
    radii = {f["name"]: f["radius_m"] for f in s["protective_fields"]}
    assert radii["zones.protective"] == pytest.approx(zones_r, abs=1e-6)
    assert radii["ssm.full_speed_separation"] == pytest.approx(ssm_r, abs=1e-6)
    assert s["region"]["radius_m"] == pytest.approx(max(radii.values()) + 1.0, abs=1e-6)
    assert ssm_r > zones_r
    for spec in ctx.sensors:
        if spec.kind == "scanner":
            assert spec.max_range - float(np.hypot(*spec.position_in_world[:2])) > ssm_r


def test_table_corner_scanner_is_mounted_like_the_pedestal_scanners() -> None:
    """scanner_2 scans at the pedestal scanners' 0.2 m, within 8 cm of the table's front-left
    leg, looking outward (+45 deg) so its blind wedge (the back) points into the table."""
    m = TABLE_CORNER_SCANNER
    x, y, z = m.position_m
    assert z == 0.2 and m.pitch_deg == 0.0
    leg_corner = np.array([1.0, 0.5])  # the leg spans x 0.95-1.0, y 0.45-0.5 (fixtures URDF)
    assert 0.0 < x - leg_corner[0] <= 0.08 and 0.0 < y - leg_corner[1] <= 0.08
    back = np.array(
        [math.cos(math.radians(m.yaw_deg + 180)), math.sin(math.radians(m.yaw_deg + 180))]
    )
    inside = np.array([x, y]) + 0.3 * back
    assert 0.35 < inside[0] < 1.0 and -0.5 < inside[1] < 0.5  # under the table top


def test_a_ranger_never_sees_past_its_fixture_echo(default) -> None:
    """Nearest-echo physics: on the predictive map no cell farther from a ranger than its mask
    distance (fixture echo - margin) + the body's radius is ever seen by it, and each ranger
    sees some cell nearer; the echoes come from the table, the feeders and the pedestal."""
    probe = default["predictive"]
    config = CoverageConfig("predictive", layout=LAYOUTS["default"], step_m=0.1, headings=4)
    with quiet_stdout():
        m = compute_coverage(config, probe)
    s = coverage_summary(m)
    X, Y = np.meshgrid(m.x_m, m.y_m)
    for i, name in enumerate(m.sensor_names):
        echo = s["echo_masking"][name]
        assert echo["mask_distance_m"] == pytest.approx(
            float(probe.background[name][0]) - probe.safeguard.config.background_margin_m,
            abs=1e-3,
        )
        assert echo["masked_by"].split("/")[1] in {
            "work_table", "feeder_left", "feeder_right", "pedestal",
        }  # fmt: skip
        pos = probe.sims[i].spec.position_in_world
        d = np.hypot(X - pos[0], Y - pos[1])[m.sensor_seen_any[i]]
        assert d.size > 0
        assert d.max() <= echo["mask_distance_m"] + probe.body_radius_m + 1e-9
