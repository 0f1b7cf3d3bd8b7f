"""ISO/TS 15066 separation distance, the override solve and the ssm safeguard."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from safety.ssm import (
    HumanSpeedEstimator,
    SsmConfig,
    SsmSafeguard,
    max_override_for_separation,
    protective_separation_distance,
    separation_at_override,
)

from safety.base import Decision, RobotState, SafeguardContext, SensorReading, SensorSpec
from safety.errors import SafetyError
from safety.perception import column_points, oracle_perception
from tests.safety.test_perception import (
    StillPath,
    background_of,
    legs,
    readings_of,
    scanner_pair,
    scara_state,
    stopping,
)
from tests.safety.test_zones import FAULTS, _bad_readings

C_H02 = 1.2 - 0.4 * 0.2  # ISO 13855 C for the 0.2 m scan plane [m]
SP_KW = {"v_h": 1.6, "robot_speed_bound": 1.5, "t_r": 0.1, "c": C_H02, "z_d": 0.05, "z_r": 0.01}


def make_ssm(**settings: object) -> SsmSafeguard:
    sensors = scanner_pair()
    context = SafeguardContext(sensors, stopping(), background_of(sensors))
    return SsmSafeguard(SsmConfig(**settings), context)  # type: ignore[arg-type]


def step(
    g: SsmSafeguard,
    t: float,
    worker: list[tuple[float, float, float]],
    robot: RobotState | None = None,
) -> Decision:
    robot = scara_state(t) if robot is None else robot
    return g.update(t, readings_of(scanner_pair(), t, worker), robot, StillPath(robot))


# ---------------------------------------------------------------- the formula


def test_protective_separation_distance_hand_value() -> None:
    """1.6 (0.1 + 0.35) + 1.0 * 0.1 + 0.2 + 0.85 + 0.05 + 0.01 = 1.93 m."""
    sp = protective_separation_distance(
        v_h=1.6, v_r=1.0, t_r=0.1, t_s=0.35, s_s=0.2, c=0.85, z_d=0.05, z_r=0.01
    )
    assert sp == pytest.approx(1.93)
    assert (
        protective_separation_distance(
            v_h=0.0, v_r=0.0, t_r=0.0, t_s=0.0, s_s=0.0, c=0.0, z_d=0.0, z_r=0.0
        )
        == 0.0
    )


def test_protective_separation_distance_is_keyword_only() -> None:
    """Positional arguments are refused (the order is easy to get wrong)."""
    with pytest.raises(TypeError):
        protective_separation_distance(1.6, 1.0, 0.1, 0.35, 0.2, 0.85, 0.05, 0.01)  # type: ignore[misc]


@pytest.mark.parametrize("name", ["v_h", "v_r", "t_r", "t_s", "s_s", "c", "z_d", "z_r"])
@pytest.mark.parametrize("bad", [-0.1, math.nan, math.inf])
def test_protective_separation_distance_rejects_bad_inputs(name: str, bad: float) -> None:
    """Negative, NaN or infinite inputs raise SafetyError naming the argument."""
    kw = {"v_h": 1.6, "v_r": 1.0, "t_r": 0.1, "t_s": 0.35, "s_s": 0.2, "c": 0.85, "z_d": 0.05}
    kw["z_r"] = 0.01
    kw[name] = bad
    with pytest.raises(SafetyError, match=f"{name}="):
        protective_separation_distance(**kw)


def test_separation_at_override_uses_the_stopping_behaviour() -> None:
    """S_p(1) = 1.6*0.45 + 1.5*0.1 + 1.5*0.175 + 1.18; S_p(0.1) (triangular stop) = 1.5225 m."""
    st = stopping()
    assert separation_at_override(1.0, stopping=st, **SP_KW) == pytest.approx(
        0.72 + 0.15 + 0.2625 + C_H02 + 0.06
    )
    assert separation_at_override(0.1, stopping=st, **SP_KW) == pytest.approx(
        1.6 * 0.2 + 0.015 + 1.5 * 0.005 + C_H02 + 0.06
    )
    assert separation_at_override(0.0, stopping=st, **SP_KW) == pytest.approx(0.16 + C_H02 + 0.06)


@pytest.mark.parametrize("s_true", [0.02, 0.1, 0.39, 0.4, 0.41, 0.7, 0.99])
def test_max_override_inverts_the_separation_in_both_stopping_regimes(s_true: float) -> None:
    """The solved s gives S_p(s) = separation, below (triangular) and above (trapezoid) the knee."""
    st = stopping()
    d = separation_at_override(s_true, stopping=st, **SP_KW)
    s = max_override_for_separation(d, stopping=st, **SP_KW)
    assert s == pytest.approx(s_true, abs=1e-9)
    assert separation_at_override(s, stopping=st, **SP_KW) <= d + 1e-12


def test_max_override_saturates_and_fails_safe() -> None:
    """s = 1 beyond S_p(1), s = 0 below S_p(0) (and for negative or NaN separation)."""
    st = stopping()
    sp0 = separation_at_override(0.0, stopping=st, **SP_KW)
    sp1 = separation_at_override(1.0, stopping=st, **SP_KW)
    assert max_override_for_separation(sp1 + 1e-6, stopping=st, **SP_KW) == 1.0
    assert max_override_for_separation(math.inf, stopping=st, **SP_KW) == 1.0
    assert max_override_for_separation(sp0 - 1e-6, stopping=st, **SP_KW) == 0.0
    assert max_override_for_separation(-0.3, stopping=st, **SP_KW) == 0.0
    assert max_override_for_separation(math.nan, stopping=st, **SP_KW) == 0.0


# ---------------------------------------------------------------- the safeguard


def test_far_worker_leaves_full_speed() -> None:
    """A worker 3 m from the arm: s = 1 with a positive margin."""
    g = make_ssm()
    d = step(g, 0.0, legs(3.7, 0.0))
    assert d.override == 1.0 and d.reason == "separation_ok"
    assert d.distance_m is not None and d.margin_m is not None and d.margin_m > 0.5
    assert step(g, 0.01, []).reason == "clear"


def test_override_decreases_continuously_as_the_worker_approaches() -> None:
    """Walking in from 4 m: s goes 1 -> 0 through many intermediate values in small steps."""
    g = make_ssm()
    xs = np.arange(4.0, 1.0, -0.02)
    out = [step(g, k * 0.01, legs(float(x), 0.0)) for k, x in enumerate(xs)]
    s = np.array([d.override for d in out])
    assert s[0] == 1.0 and s[-1] == 0.0
    assert np.all(np.diff(s) <= 1e-3)  # never faster as the worker comes closer
    assert np.max(np.abs(np.diff(s))) < 0.05  # no on/off switching
    mid = [d for d in out if 0.0 < d.override < 1.0]
    assert len(mid) >= 20
    assert all(d.reason == "reduced_speed" for d in mid)
    assert all(abs(d.margin_m) < 1e-6 for d in mid if d.margin_m is not None)
    assert g.protective_stops == 1


def test_inside_the_minimum_separation_the_robot_stops() -> None:
    """Separation below S_p(0) = v_h T_r + C + Z_d + Z_r: s = 0, a counted protective stop."""
    g = make_ssm()
    d = step(g, 0.0, legs(1.6, 0.0))
    assert d.distance_m is not None and d.distance_m < g.required_separation(0.0)
    assert d.override == 0.0 and d.reason == "protective_stop"
    assert d.margin_m is not None and d.margin_m < 0.0
    assert g.protective_stops == 1


def test_separation_is_measured_to_every_link_in_the_horizontal_plane() -> None:
    """A worker beside the base is measured to arm 1's J1 end, not to the far tool."""
    g = make_ssm()
    d = step(g, 0.0, legs(-0.2, -1.2))
    # nearest leg: centre (-0.2, -1.1), radius 0.07; arm 1 starts on the J1 axis, radius 0.06
    expected = math.hypot(0.2, 1.1) - 0.07 - 0.06
    assert d.distance_m == pytest.approx(expected, abs=5e-3)
    tool_only = math.hypot(0.55 + 0.2, 1.1) - 0.07 - 0.05
    assert d.distance_m < tool_only - 0.1


def test_worker_under_the_arm_stops_the_robot() -> None:
    """Legs seen at 0.2 m below an arm at 0.9 m count as inside its floor projection."""
    g = make_ssm()
    d = step(g, 0.0, [(0.2, 0.3, 0.07)])
    assert d.override == 0.0 and d.distance_m is not None and d.distance_m < 0.3


def test_fixtures_are_filtered_by_the_background() -> None:
    """Only the table legs (in the reference) are in view: s = 1, nothing detected."""
    g = make_ssm()
    d = step(g, 0.0, [])
    assert d.override == 1.0 and d.reason == "clear" and d.distance_m is None


def test_robot_speed_bound_grows_with_faster_links() -> None:
    """Links faster than the path's max tool speed raise V and lower s for the same worker."""
    g1, g2 = make_ssm(), make_ssm()
    worker = legs(2.65, 0.0)
    s1 = step(g1, 0.0, worker).override
    fast = scara_state(0.0, link_speeds=(0.5, 2.4, 2.4))
    s2 = step(g2, 0.0, worker, fast).override
    assert g1.robot_speed_bound == pytest.approx(1.5)
    assert g2.robot_speed_bound == pytest.approx(2.4)
    assert 0.0 < s2 < s1 < 1.0


def test_measured_human_speed_of_a_standing_worker_allows_more_speed() -> None:
    """Measured mode: a worker standing still reads v_h ~ 0, so s exceeds the 1.6 m/s case."""
    const, meas = make_ssm(), make_ssm(human_speed="measured")
    worker = legs(2.45, 0.0)
    for k in range(5):
        d_const = step(const, k * 0.025, worker)
        d_meas = step(meas, k * 0.025, worker)
    assert meas.last_v_h == pytest.approx(0.0, abs=1e-9)
    assert 0.0 < d_const.override < d_meas.override


def test_human_speed_estimator_tracks_the_nearest_point() -> None:
    """Points moving at 0.8 m/s read 0.8 m/s; the default until two readings; reset on loss."""
    est = HumanSpeedEstimator(default_mps=1.6, minimum_mps=0.1, window_s=0.3)
    assert est.update(0.0, np.array([3.0, 0.0])) == 1.6
    v = 0.0
    for k in range(1, 10):
        v = est.update(k * 0.025, np.array([3.0 - 0.8 * k * 0.025, 0.0]))
    assert v == pytest.approx(0.8)
    assert est.update(0.25, None) == 1.6
    est.update(0.3, np.array([1.0, 0.0]))
    assert est.update(0.325, np.array([1.0, 0.0])) == pytest.approx(0.1)  # the floor


def test_self_filter_drops_points_on_the_robot() -> None:
    """A laser that sees the arm: with the self-filter on, the arm is not taken for a worker."""
    laser = SensorSpec(
        name="arm_laser",
        kind="laser",
        position_in_world=np.array([0.2, -1.0, 0.9]),
        ray_directions_in_world=np.array([[0.0, 1.0, 0.0]]),
        min_range=0.05,
        max_range=4.0,
        rate_hz=50.0,
    )
    context = SafeguardContext([laser], stopping(), {"arm_laser": np.array([np.inf])})
    robot = scara_state(0.0)
    reading = {"arm_laser": SensorReading("arm_laser", 0.0, np.array([0.94]))}  # arm 1 surface
    on = SsmSafeguard(SsmConfig(scanners=("arm_laser",), self_filter_margin_m=0.03), context)
    off = SsmSafeguard(SsmConfig(scanners=("arm_laser",)), context)
    assert on.update(0.0, reading, robot, StillPath(robot)).override == 1.0
    assert off.update(0.0, reading, robot, StillPath(robot)).override == 0.0
    assert on.c_m == pytest.approx(0.85)  # laser at 0.9 m: C clamps to 0.85 m


def test_oracle_points_give_the_exact_column_separation() -> None:
    """decide() on a ground-truth column: separation = centre distance - body - link radius."""
    g = make_ssm()
    robot = scara_state(0.0)
    seen = oracle_perception(0.0, column_points((2.55, 0.0), 0.25, 1.0, n=64))
    d = g.decide(0.0, seen, robot, StillPath(robot))
    assert d.distance_m == pytest.approx(2.55 - 0.55 - 0.25 - 0.05)


# ---------------------------------------------------------------- fail safe


@pytest.mark.parametrize("kind", FAULTS)
def test_a_faulty_reading_stops_within_one_cycle(kind: str) -> None:
    """From full speed, a missing/stale/NaN/misshapen/misnamed reading gives s = 0 at once."""
    g = make_ssm()
    assert step(g, 0.0, legs(3.7, 0.0)).override == 1.0
    robot = scara_state(0.01)
    d = g.update(0.01, _bad_readings(kind, 0.01), robot, StillPath(robot))
    assert d.override == 0.0 and d.reason == f"{kind}_reading"
    assert g.fault_stops == 1 and g.protective_stops == 0


def test_a_non_finite_robot_state_stops() -> None:
    """NaN link geometry is inconsistent input: s = 0."""
    g = make_ssm()
    bad = scara_state(0.0)
    bad.link_segments_in_world[1, 1, 0] = np.nan
    d = g.update(0.0, readings_of(scanner_pair(), 0.0, legs(3.7, 0.0)), bad, StillPath(bad))
    assert d.override == 0.0 and d.reason == "invalid_robot_state"


# ---------------------------------------------------------------- config


def test_config_validation_and_settings() -> None:
    """Bad settings raise SafetyError; settings() is JSON and reports the derived C and V."""
    with pytest.raises(SafetyError, match="human_speed='guess'"):
        SsmConfig(human_speed="guess")
    with pytest.raises(SafetyError, match="t_r_s=-1"):
        SsmConfig(t_r_s=-1.0)
    with pytest.raises(SafetyError, match="c_m=nan"):
        SsmConfig(c_m=math.nan)
    g = make_ssm()
    out = g.settings()
    json.dumps(out, allow_nan=False)
    assert out["name"] == "ssm"
    assert out["derived"]["c_m"] == pytest.approx(C_H02)  # type: ignore[index]
