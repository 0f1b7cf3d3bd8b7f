"""ISO 13855 field sizing and the zone safeguard's fields and restart state machine."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from safety.zones import (
    ZonesConfig,
    ZonesSafeguard,
    iso13855_intrusion_distance,
    iso13855_protective_distance,
)

from safety.base import SafeguardContext, SensorReading
from safety.errors import SafetyError
from safety.perception import column_points, oracle_perception
from tests.safety.test_perception import (
    SCAN_HEIGHT,
    StillPath,
    background_of,
    legs,
    readings_of,
    scanner_pair,
    scara_state,
    stopping,
)

ENVELOPE = 0.6


def make_zones(**settings: object) -> ZonesSafeguard:
    sensors = scanner_pair()
    context = SafeguardContext(sensors, stopping(), background_of(sensors))
    args: dict[str, object] = {"envelope_radius_m": ENVELOPE, **settings}
    return ZonesSafeguard(ZonesConfig(**args), context)  # type: ignore[arg-type]


def step(z: ZonesSafeguard, t: float, worker_x: float | None, angle: float = 0.0):
    """One cycle at time t with the worker's legs centred on (worker_x, 0) (None: nobody)."""
    sensors = scanner_pair()
    worker = [] if worker_x is None else legs(worker_x, 0.0)
    robot = scara_state(t, angle_rad=angle)
    return z.update(t, readings_of(sensors, t, worker), robot, StillPath(robot))


def x_at_radius(r: float) -> float:
    """Leg centre x (on the -x side) whose nearest leg point is at radius ``r`` from the axis."""
    # nearest point of a leg at (x, +-0.1) with radius 0.07: hypot(x, 0.1) - 0.07 = r
    return -math.sqrt((r + 0.07) ** 2 - 0.1**2)


# ---------------------------------------------------------------- ISO 13855


def test_iso13855_textbook_values() -> None:
    """T = 0.5 s, H = 0.2 m: C = 1.12 m and S = 1.92 m; H = 1 m: C clamps to 0.85 m."""
    s, c = iso13855_protective_distance(response_time_s=0.1, stopping_time_s=0.4, scan_height_m=0.2)
    assert c == pytest.approx(1.12) and s == pytest.approx(1.92)
    s, c = iso13855_protective_distance(response_time_s=0.1, stopping_time_s=0.4, scan_height_m=1.0)
    assert c == pytest.approx(0.85) and s == pytest.approx(1.65)
    assert iso13855_intrusion_distance(0.0) == pytest.approx(1.2)
    assert iso13855_intrusion_distance(0.875) == pytest.approx(0.85)


@pytest.mark.parametrize(
    "kw",
    [
        {"response_time_s": -0.1, "stopping_time_s": 0.4, "scan_height_m": 0.2},
        {"response_time_s": 0.1, "stopping_time_s": math.nan, "scan_height_m": 0.2},
        {"response_time_s": 0.1, "stopping_time_s": 0.4, "scan_height_m": -0.01},
        {"response_time_s": 0.1, "stopping_time_s": 0.4, "scan_height_m": 1.2},
    ],
)
def test_iso13855_rejects_invalid_inputs(kw: dict[str, float]) -> None:
    """Negative, NaN or out-of-range (H > 1 m) inputs raise SafetyError."""
    with pytest.raises(SafetyError):
        iso13855_protective_distance(**kw)


def test_field_radii_follow_the_formula_with_the_robots_stopping_time() -> None:
    """R_p = envelope + K (response + stop + cycle) + C(H); slow and warning add their margins."""
    z = make_zones(response_time_s=0.08, cycle_time_s=0.01, slow_margin_m=0.4, warning_margin_m=0.7)
    f = z.fields()
    t = 0.08 + 0.35 + 0.01
    c = 1.2 - 0.4 * SCAN_HEIGHT
    assert f["T_s"] == pytest.approx(t)
    assert f["C_m"] == pytest.approx(c)
    assert f["S_m"] == pytest.approx(1.6 * t + c)
    assert f["protective_radius_m"] == pytest.approx(ENVELOPE + 1.6 * t + c)
    assert f["slow_radius_m"] == pytest.approx(ENVELOPE + 1.6 * t + c + 0.4)
    assert f["warning_radius_m"] == pytest.approx(ENVELOPE + 1.6 * t + c + 1.1)
    assert f["slow_override"] == pytest.approx(0.25 / 1.5)
    json.dumps(z.settings(), allow_nan=False)


# ---------------------------------------------------------------- fields


def test_protective_field_stops_even_when_the_robot_is_far_from_the_worker() -> None:
    """A worker inside the protective field behind the base stops an arm pointing away."""
    z = make_zones()
    r_p = z.radii_m["protective"]
    x = x_at_radius(r_p - 0.3)
    d = step(z, 0.0, x, angle=0.0)
    assert d.override == 0.0
    assert d.reason == "protective_field" and d.zone == "protective"
    assert d.distance_m == pytest.approx(r_p - 0.3, abs=0.02)
    assert abs(x) - 0.2 - 0.55 > 1.0  # the worker is more than a metre from the tool
    assert z.protective_stops == 1
    step(z, 0.01, x)
    assert z.protective_stops == 1  # one stop, not one per cycle


def test_slow_field_gives_the_tool_speed_override_and_warning_leaves_full_speed() -> None:
    """Slow field: s = 0.25 m/s / max tool speed; warning field: s = 1, recorded."""
    z = make_zones()
    d = step(z, 0.0, x_at_radius(z.radii_m["slow"] - 0.2))
    assert d.zone == "slow" and d.override == pytest.approx(0.25 / 1.5)
    d = step(z, 0.01, x_at_radius(z.radii_m["warning"] - 0.2))
    assert d.zone == "warning" and d.override == 1.0 and d.reason == "warning_field"
    d = step(z, 0.02, None)
    assert d.zone is None and d.override == 1.0 and d.reason == "clear"
    assert z.protective_stops == 0


def test_slow_field_fraction_mode() -> None:
    """slow_mode = 'fraction' uses the fixed fraction."""
    z = make_zones(slow_mode="fraction", slow_fraction=0.4)
    d = step(z, 0.0, x_at_radius(z.radii_m["slow"] - 0.2))
    assert d.override == pytest.approx(0.4)


def test_fixtures_inside_the_fields_do_not_trigger() -> None:
    """Table legs inside the protective radius are in the background: the robot runs."""
    z = make_zones()
    assert math.hypot(1.0, 0.6) < z.radii_m["protective"]
    d = step(z, 0.0, None)
    assert d.override == 1.0 and d.distance_m is None


def _first_restart(z: ZonesSafeguard, t0: float, worker_x: float | None) -> float:
    t = t0
    for _ in range(1000):
        if step(z, t, worker_x).override > 0.0:
            return t
        t = round(t + 0.01, 10)
    return math.inf


def test_restart_only_after_all_fields_clear_for_the_delay() -> None:
    """After a stop the robot stays stopped until the fields have been clear for the delay."""
    z = make_zones(restart_delay_s=1.0, restart_clear_of="warning")
    assert step(z, 0.0, x_at_radius(z.radii_m["protective"] - 0.3)).override == 0.0
    # in the warning field: still stopped (restart_clear_of = "warning")
    for k in range(1, 200):
        assert step(z, k * 0.01, x_at_radius(z.radii_m["warning"] - 0.2)).override == 0.0
    t_restart = _first_restart(z, 2.0, None)
    assert t_restart == pytest.approx(3.0, abs=1e-9)


def test_reentry_during_the_restart_delay_resets_the_clock() -> None:
    """A field occupied during the delay restarts the clearance clock."""
    z = make_zones(restart_delay_s=0.5, restart_clear_of="slow")
    step(z, 0.0, x_at_radius(z.radii_m["protective"] - 0.3))
    for k in range(1, 40):  # clear for 0.39 s
        assert step(z, k * 0.01, None).override == 0.0
    assert step(z, 0.40, x_at_radius(z.radii_m["slow"] - 0.1)).override == 0.0
    assert _first_restart(z, 0.41, None) == pytest.approx(0.91, abs=1e-9)


def test_restart_can_ignore_the_warning_field_when_configured() -> None:
    """restart_clear_of = 'protective': a worker in the slow field allows a (slow) restart."""
    z = make_zones(restart_delay_s=0.2, restart_clear_of="protective")
    step(z, 0.0, x_at_radius(z.radii_m["protective"] - 0.3))
    x = x_at_radius(z.radii_m["slow"] - 0.1)
    assert _first_restart(z, 0.01, x) == pytest.approx(0.21, abs=1e-9)
    assert step(z, 0.3, x).override == pytest.approx(0.25 / 1.5)


def test_oracle_points_drive_the_same_fields() -> None:
    """decide() on ground-truth column points: protective stop, then slow after the restart."""
    z = make_zones(restart_delay_s=0.0, restart_clear_of="protective")
    robot = scara_state(0.0)
    inside = oracle_perception(
        0.0, column_points((-(z.radii_m["protective"] - 0.1), 0.0), 0.0, 0.2)
    )
    assert z.decide(0.0, inside, robot, StillPath(robot)).reason == "protective_field"
    slow = oracle_perception(0.01, column_points((-(z.radii_m["slow"] - 0.1), 0.0), 0.0, 0.2))
    assert z.decide(0.01, slow, robot, StillPath(robot)).zone == "slow"


# ---------------------------------------------------------------- fail safe


def _bad_readings(kind: str, t: float) -> dict[str, SensorReading]:
    sensors = scanner_pair()
    r = readings_of(sensors, t)
    a = r["scan_a"]
    if kind == "missing":
        del r["scan_a"]
    elif kind == "stale":
        r["scan_a"] = SensorReading("scan_a", t - 0.2, a.ranges)
    elif kind == "nan":
        ranges = a.ranges.copy()
        ranges[100] = np.nan
        r["scan_a"] = SensorReading("scan_a", t, ranges)
    elif kind == "wrong_shape":
        r["scan_a"] = SensorReading("scan_a", t, a.ranges[:-1])
    elif kind == "inconsistent":
        r["scan_a"] = SensorReading("scan_b", t, a.ranges)
    return r


FAULTS = ["missing", "stale", "nan", "wrong_shape", "inconsistent"]


@pytest.mark.parametrize("kind", FAULTS)
def test_a_faulty_reading_stops_within_one_cycle_and_restart_waits(kind: str) -> None:
    """Running or slowed, a bad reading gives s = 0 in the same cycle; restart needs the delay."""
    z = make_zones(restart_delay_s=0.3)
    assert step(z, 0.0, x_at_radius(z.radii_m["slow"] - 0.2)).override > 0.0
    robot = scara_state(0.01)
    d = z.update(0.01, _bad_readings(kind, 0.01), robot, StillPath(robot))
    assert d.override == 0.0 and d.reason == f"{kind}_reading"
    assert z.fault_stops == 1 and z.protective_stops == 0
    assert step(z, 0.02, None).override == 0.0  # valid again, but the delay runs
    assert _first_restart(z, 0.03, None) == pytest.approx(0.32, abs=1e-9)


# ---------------------------------------------------------------- config


def test_config_validation_names_the_bad_value() -> None:
    """Invalid settings raise SafetyError with the value and the valid choices."""
    with pytest.raises(SafetyError, match=r"slow_mode='fast'.*tool_speed"):
        make_zones(slow_mode="fast")
    with pytest.raises(SafetyError, match="envelope_radius_m=0"):
        make_zones(envelope_radius_m=0.0)
    with pytest.raises(SafetyError, match="restart_clear_of"):
        make_zones(restart_clear_of="everything")
    with pytest.raises(SafetyError, match=r"unknown sensor.*'lidar'.*scan_a"):
        make_zones(scanners=("lidar",))
    with pytest.raises(SafetyError, match="restart_delay_s"):
        make_zones(restart_delay_s=-1.0)
