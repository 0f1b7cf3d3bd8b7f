"""Sensors placed across the arm's sweep, closed loop in the cell: no safeguard stops or slows
for the robot itself (the self-filter removes its echoes by its known pose), and a person
standing where the beams cross the sweep is still seen."""

from __future__ import annotations

from typing import Any

import pytest

from fenceless.experiments.episode import EpisodeConfig
from fenceless.experiments.episode.episode import Episode
from fenceless.experiments.scenarios.scenario import scenario_from_mapping

EXTRA = [
    # the laser at the arm's height along x = 0, an ultrasonic ranger behind it and a
    # scanner whose plane is the arm's (z = 1.1 m), all three looking across the sweep
    {"name": "laser_arm", "kind": "laser", "position": [0.0, 1.5, 1.1], "yaw_deg": -90.0},
    {"name": "us_arm", "kind": "ultrasonic", "position": [0.0, 1.8, 1.1], "yaw_deg": -90.0},
    {"name": "scan_arm", "kind": "scanner", "position": [0.8, 0.8, 1.1], "yaw_deg": -135.0},
]
STANDING = {  # a person standing in the laser's line, 0.15 m outside the arm's reach
    "model": "waypoints",
    "points": [[0.0, 0.85], [0.0, 0.86]],
    "speeds": [1.0],
    "start_time": 100.0,
}


def run(safeguard: str, worker: dict[str, Any], duration_s: float, **settings: Any):
    """Overrides, reasons and the points the self-filter removed, per safety cycle."""
    raw = {
        "description": "sensors across the sweep",
        "expect": "full speed with nobody in the cell",
        "assumptions": "",
        "duration_s": duration_s,
        "layout": {"base": "default", "extra": EXTRA},
        "worker": worker,
    }
    cfg = EpisodeConfig(
        scenario=scenario_from_mapping("across", raw),
        safeguard=safeguard,
        duration_s=duration_s,
        seed=1,
        trace=False,
        safeguard_settings=settings,
    )
    overrides, reasons, removed = [], set(), 0
    with Episode(cfg) as ep:
        ep.reset()
        sf = ep.safeguard.self_filter
        while not ep.done:
            step = ep.step()
            overrides.append(step.override)
            reasons.add(step.decision.reason)
            removed += 0 if sf is None else sf.removed
        used = set(ep.safeguard.sensor_names())
    return overrides, reasons, removed, used


@pytest.mark.integration
@pytest.mark.parametrize("safeguard", ["zones", "ssm", "predictive"])
def test_an_empty_cell_with_sensors_across_the_sweep_runs_at_full_speed(safeguard: str) -> None:
    """Nobody in the cell, the arm in the extra beams all along: the override stays 1, the
    safeguard reads the extra sensors and its self-filter removed the arm's echoes."""
    overrides, reasons, removed, used = run(safeguard, {"model": "absent"}, 2.0)
    extra = {"scan_arm"} if safeguard != "predictive" else {"laser_arm", "us_arm"}
    assert extra <= used
    assert min(overrides) == 1.0, reasons
    assert removed > 0


@pytest.mark.integration
def test_without_the_self_filter_the_robot_stops_for_itself() -> None:
    """The same empty cell with the self-filter off: zones stops for the arm in its field."""
    overrides, reasons, _, _ = run("zones", {"model": "absent"}, 1.0, self_filter_margin_m=None)
    assert min(overrides) == 0.0 and "protective_field" in reasons


@pytest.mark.integration
@pytest.mark.parametrize(
    ("safeguard", "settings"),
    [
        # (zones refuses a scan plane above ISO 13855's 1.0 m: it shares ssm's self-filter)
        ("ssm", {"scanners": ("scan_arm",), "c_m": 1.2}),  # ISO 13855:2024's C at any height
        ("predictive", {"sensors": ("laser_arm", "us_arm")}),
    ],
)
def test_a_person_where_the_beams_cross_the_sweep_is_still_seen(safeguard, settings) -> None:
    """Only the sensors across the sweep, a person standing in their beams next to the arm:
    the safeguard slows or stops for them (the self-filter does not hide them)."""
    overrides, reasons, _, used = run(safeguard, STANDING, 1.0, **settings)
    assert used == set(settings.get("scanners", settings.get("sensors")))
    assert min(overrides) < 1.0, reasons
