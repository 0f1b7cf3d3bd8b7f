"""ISO/TS 15066 separation distance, the override solve and the ssm safeguard."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from safety import standards
from safety.base import SafeguardContext
from safety.decision import Decision
from safety.errors import SafetyError
from safety.perception import FAULT_KINDS, column_points, oracle_perception
from safety.safeguards.ssm import HumanSpeedEstimator, SsmConfig, SsmSafeguard
from safety.sensing import SensorReading, SensorSpec
from safety.standards import (
    SsmParameters,
    max_override_for_separation,
    protective_separation_distance,
    separation_at_override,
)

C_H02 = 1.2 - 0.4 * 0.2  # ISO 13855 C for the 0.2 m scan plane [m]
PARAMS = SsmParameters(v_h=1.6, robot_speed_bound=1.5, t_r=0.1, c=C_H02, z_d=0.05, z_r=0.01)


@pytest.fixture
def make_ssm(scanner_context):
    """``make_ssm(**settings)``: an ssm safeguard on the synthetic scanner cell."""

    def make(**settings: object) -> SsmSafeguard:
        return SsmSafeguard(SsmConfig(**settings), scanner_context)  # type: ignore[arg-type]

    return make


@pytest.fixture
def step(scan_readings, robot_state, planned_path):
    """``step(g, t, worker_columns, robot=None)``: one cycle of ``g`` at time ``t``."""

    def run(g: SsmSafeguard, t: float, worker, robot=None) -> Decision:
        robot = robot_state(t) if robot is None else robot
        return g.update(t, scan_readings(t, worker), robot, planned_path())

    return run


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


@pytest.mark.parametrize("name", ["v_h", "robot_speed_bound", "t_r", "c", "z_d", "z_r"])
def test_ssm_parameters_reject_negative_terms(name: str) -> None:
    """Every term of SsmParameters must be finite and >= 0."""
    kw = {"v_h": 1.6, "robot_speed_bound": 1.5, "t_r": 0.1, "c": 1.0, "z_d": 0.0, "z_r": 0.0}
    kw[name] = -1.0
    with pytest.raises(SafetyError, match=f"{name}="):
        SsmParameters(**kw)


def test_separation_at_override_uses_the_stopping_behaviour(stopping) -> None:
    """S_p(1) = 1.6*0.45 + 1.5*0.1 + 1.5*0.175 + 1.18; S_p(0.1) (triangular stop) = 1.5225 m."""
    assert separation_at_override(1.0, PARAMS, stopping) == pytest.approx(
        0.72 + 0.15 + 0.2625 + C_H02 + 0.06
    )
    assert separation_at_override(0.1, PARAMS, stopping) == pytest.approx(
        1.6 * 0.2 + 0.015 + 1.5 * 0.005 + C_H02 + 0.06
    )
    assert separation_at_override(0.0, PARAMS, stopping) == pytest.approx(0.16 + C_H02 + 0.06)


def test_stop_time_in_both_regimes_by_hand(stopping) -> None:
    """a = 4, j = 40: T(1) = 1/4 + 4/40 = 0.35 s (trapezoid), T(0.1) = 2 sqrt(0.1/40) = 0.1 s."""
    assert stopping.stop_time(1.0) == pytest.approx(0.35)
    assert stopping.stop_time(0.4) == pytest.approx(0.2)  # the knee: both formulas agree
    assert stopping.stop_time(0.1) == pytest.approx(0.1)
    assert stopping.stop_time(0.0) == 0.0 and stopping.stop_time(-1.0) == 0.0
    assert stopping.stop_path_distance(1.0) == pytest.approx(0.175)


@pytest.mark.parametrize("s_true", [0.02, 0.1, 0.39, 0.4, 0.41, 0.7, 0.99])
def test_max_override_inverts_the_separation_in_both_stopping_regimes(
    s_true: float, stopping
) -> None:
    """The solved s gives S_p(s) = separation, below (triangular) and above (trapezoid) the knee."""
    d = separation_at_override(s_true, PARAMS, stopping)
    s = max_override_for_separation(d, PARAMS, stopping)
    assert s == pytest.approx(s_true, abs=1e-9)
    assert separation_at_override(s, PARAMS, stopping) <= d + 1e-12


@pytest.mark.parametrize("s_true", [0.41, 0.55, 0.7, 0.99])
def test_above_the_knee_the_override_is_the_closed_form_root(
    s_true: float, stopping, monkeypatch: pytest.MonkeyPatch
) -> None:
    """In the trapezoidal regime S_p is quadratic in s: solved in closed form, no root finder."""

    def no_root_finder(*args: object, **kwargs: object) -> float:
        raise AssertionError("the root finder was called in the trapezoidal regime")

    monkeypatch.setattr(standards, "brentq", no_root_finder)
    d = separation_at_override(s_true, PARAMS, stopping)
    assert max_override_for_separation(d, PARAMS, stopping) == pytest.approx(s_true, abs=1e-9)


def test_max_override_saturates_and_fails_safe(stopping) -> None:
    """s = 1 beyond S_p(1), s = 0 below S_p(0) (and for negative or NaN separation)."""
    sp0 = separation_at_override(0.0, PARAMS, stopping)
    sp1 = separation_at_override(1.0, PARAMS, stopping)
    assert max_override_for_separation(sp1, PARAMS, stopping) == 1.0
    assert max_override_for_separation(sp1 + 1e-6, PARAMS, stopping) == 1.0
    assert max_override_for_separation(math.inf, PARAMS, stopping) == 1.0
    assert max_override_for_separation(sp0 - 1e-6, PARAMS, stopping) == 0.0
    assert max_override_for_separation(-0.3, PARAMS, stopping) == 0.0
    assert max_override_for_separation(math.nan, PARAMS, stopping) == 0.0


def test_max_override_is_monotone_in_the_separation(stopping) -> None:
    """More separation never gives a lower override, over the whole range."""
    sp0 = separation_at_override(0.0, PARAMS, stopping)
    sp1 = separation_at_override(1.0, PARAMS, stopping)
    d = np.linspace(sp0 - 0.1, sp1 + 0.1, 400)
    s = np.array([max_override_for_separation(x, PARAMS, stopping) for x in d])
    assert np.all(np.diff(s) >= 0.0)
    assert s[0] == 0.0 and s[-1] == 1.0


# ---------------------------------------------------------------- the safeguard


def test_far_worker_leaves_full_speed(make_ssm, step, worker_legs) -> None:
    """A worker 3 m from the arm: s = 1 with a positive margin."""
    g = make_ssm()
    d = step(g, 0.0, worker_legs(3.7, 0.0))
    assert d.override == 1.0 and d.reason == "separation_ok"
    assert d.info["distance_m"] is not None and d.info["margin_m"] > 0.5
    assert step(g, 0.01, []).reason == "clear"


def test_override_decreases_continuously_as_the_worker_approaches(
    make_ssm, step, worker_legs
) -> None:
    """Walking in from 4 m: s goes 1 -> 0 through many intermediate values in small steps."""
    g = make_ssm()
    xs = np.arange(4.0, 1.0, -0.02)
    out = [step(g, k * 0.01, worker_legs(float(x), 0.0)) for k, x in enumerate(xs)]
    s = np.array([d.override for d in out])
    assert s[0] == 1.0 and s[-1] == 0.0
    assert np.all(np.diff(s) <= 1e-3)  # never faster as the worker comes closer
    assert np.max(np.abs(np.diff(s))) < 0.05  # no on/off switching
    mid = [d for d in out if 0.0 < d.override < 1.0]
    assert len(mid) >= 20
    assert all(d.reason == "reduced_speed" for d in mid)
    assert all(abs(d.info["margin_m"]) < 1e-6 for d in mid)
    assert g.protective_stops == 1


def test_inside_the_minimum_separation_the_robot_stops(make_ssm, step, worker_legs) -> None:
    """Separation below S_p(0) = v_h T_r + C + Z_d + Z_r: s = 0, a counted protective stop."""
    g = make_ssm()
    d = step(g, 0.0, worker_legs(1.6, 0.0))
    assert d.info["distance_m"] < g.required_separation(0.0)
    assert d.override == 0.0 and d.reason == "protective_stop"
    assert d.info["margin_m"] < 0.0
    assert g.protective_stops == 1
    step(g, 0.01, worker_legs(1.6, 0.0))
    assert g.protective_stops == 1  # one stop, not one per cycle


def test_a_worker_leaving_and_coming_back_is_a_second_protective_stop(
    make_ssm, step, worker_legs
) -> None:
    """Leaving the stop (s > 0) and entering it again counts a second stop."""
    g = make_ssm()
    step(g, 0.0, worker_legs(1.6, 0.0))
    assert step(g, 0.01, worker_legs(3.7, 0.0)).override == 1.0
    step(g, 0.02, worker_legs(1.6, 0.0))
    assert g.protective_stops == 2 and g.fault_stops == 0


def test_separation_is_measured_to_every_link_in_the_horizontal_plane(
    make_ssm, step, worker_legs
) -> None:
    """A worker beside the base is measured to arm 1's J1 end, not to the far tool."""
    g = make_ssm()
    d = step(g, 0.0, worker_legs(-0.2, -1.2))
    # nearest leg: centre (-0.2, -1.1), radius 0.07; arm 1 starts on the J1 axis, radius 0.06
    expected = math.hypot(0.2, 1.1) - 0.07 - 0.06
    assert d.info["distance_m"] == pytest.approx(expected, abs=5e-3)
    tool_only = math.hypot(0.55 + 0.2, 1.1) - 0.07 - 0.05
    assert d.info["distance_m"] < tool_only - 0.1


def test_worker_under_the_arm_stops_the_robot(make_ssm, step) -> None:
    """Legs seen at 0.2 m below an arm at 0.9 m count as inside its floor projection."""
    g = make_ssm()
    d = step(g, 0.0, [(0.2, 0.3, 0.07)])
    assert d.override == 0.0 and d.info["distance_m"] < 0.3


def test_fixtures_are_filtered_by_the_background(make_ssm, step) -> None:
    """Only the table legs (in the reference) are in view: s = 1, nothing detected."""
    g = make_ssm()
    d = step(g, 0.0, [])
    assert d.override == 1.0 and d.reason == "clear" and d.info["distance_m"] is None


def test_robot_speed_bound_grows_with_faster_links(make_ssm, step, worker_legs, robot_state):
    """Links faster than the path's max tool speed raise V and lower s for the same worker."""
    g1, g2 = make_ssm(), make_ssm()
    worker = worker_legs(2.65, 0.0)
    s1 = step(g1, 0.0, worker).override
    fast = robot_state(0.0, link_speeds=(0.5, 2.4, 2.4))
    s2 = step(g2, 0.0, worker, fast).override
    assert g1.robot_speed_bound == pytest.approx(1.5)
    assert g2.robot_speed_bound == pytest.approx(2.4)
    assert 0.0 < s2 < s1 < 1.0
    assert g2.settings()["derived"]["robot_speed_bound_mps"] == pytest.approx(2.4)


def test_robot_speed_bound_ignores_a_nearly_stopped_path(make_ssm, step, worker_legs, robot_state):
    """Below path speed 0.05 the ratio link speed / path speed is not used (ill-conditioned)."""
    g = make_ssm()
    slow = robot_state(0.0, path_speed=0.01, link_speeds=(0.01, 0.02, 0.02))
    step(g, 0.0, worker_legs(3.7, 0.0), slow)
    assert g.robot_speed_bound == pytest.approx(1.5)
    fast = robot_state(0.01, path_speed=0.05, link_speeds=(0.01, 0.1, 0.1))
    step(g, 0.01, worker_legs(3.7, 0.0), fast)
    assert g.robot_speed_bound == pytest.approx(2.0)


def test_measured_human_speed_of_a_standing_worker_allows_more_speed(
    make_ssm, step, worker_legs
) -> None:
    """Measured mode: a worker standing still reads v_h ~ 0, so s exceeds the 1.6 m/s case."""
    const, meas = make_ssm(), make_ssm(human_speed="measured")
    worker = worker_legs(2.45, 0.0)
    for k in range(5):
        d_const = step(const, k * 0.025, worker)
        d_meas = step(meas, k * 0.025, worker)
    assert meas.last_v_h == pytest.approx(0.0, abs=1e-9)
    assert const.last_v_h == 1.6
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


def test_human_speed_estimator_keeps_the_largest_speed_of_its_window() -> None:
    """A fast step stays in the estimate for window_s, then ages out."""
    est = HumanSpeedEstimator(default_mps=1.6, minimum_mps=0.0, window_s=0.1)
    est.update(0.0, np.array([0.0, 0.0]))
    assert est.update(0.05, np.array([0.1, 0.0])) == pytest.approx(2.0)
    assert est.update(0.1, np.array([0.1, 0.0])) == pytest.approx(2.0)
    assert est.update(0.2, np.array([0.1, 0.0])) == pytest.approx(0.0)


def test_self_filter_drops_points_on_the_robot(stopping, robot_state, planned_path) -> None:
    """A one-beam scanner that sees the arm: with the self-filter on, it is not taken for a
    worker."""
    beam = SensorSpec(
        name="arm_beam",
        kind="scanner",
        position_in_world=np.array([0.2, -1.0, 0.9]),
        ray_directions_in_world=np.array([[0.0, 1.0, 0.0]]),
        min_range=0.05,
        max_range=4.0,
        rate_hz=50.0,
    )
    context = SafeguardContext([beam], stopping, {"arm_beam": np.array([np.inf])})
    robot = robot_state(0.0)
    reading = {"arm_beam": SensorReading("arm_beam", 0.0, np.array([0.94]))}  # arm 1 surface
    on = SsmSafeguard(SsmConfig(scanners=("arm_beam",), self_filter_margin_m=0.03), context)
    off = SsmSafeguard(SsmConfig(scanners=("arm_beam",)), context)
    assert on.update(0.0, reading, robot, planned_path()).override == 1.0
    assert off.update(0.0, reading, robot, planned_path()).override == 0.0
    assert on.c_m == pytest.approx(0.85)  # beam at 0.9 m: C clamps to 0.85 m


def test_oracle_points_give_the_exact_column_separation(make_ssm, robot_state, planned_path):
    """decide() on a ground-truth column: separation = centre distance - body - link radius."""
    g = make_ssm()
    seen = oracle_perception(0.0, column_points((2.55, 0.0), 0.25, 1.0, n=64))
    d = g.decide(0.0, seen, robot_state(0.0), planned_path())
    assert d.info["distance_m"] == pytest.approx(2.55 - 0.55 - 0.25 - 0.05)


# ---------------------------------------------------------------- fail safe


@pytest.mark.parametrize("kind", FAULT_KINDS)
def test_a_faulty_reading_stops_within_one_cycle(
    kind: str, make_ssm, step, worker_legs, fault_readings, robot_state, planned_path
) -> None:
    """From full speed, a missing/stale/NaN/misshapen/misnamed reading gives s = 0 at once."""
    g = make_ssm()
    assert step(g, 0.0, worker_legs(3.7, 0.0)).override == 1.0
    d = g.update(0.01, fault_readings(kind, 0.01), robot_state(0.01), planned_path())
    assert d.override == 0.0 and d.reason == f"fault:{kind}"
    assert g.fault_stops == 1 and g.protective_stops == 0
    g.update(0.02, fault_readings(kind, 0.02), robot_state(0.02), planned_path())
    assert g.fault_stops == 1  # one stop, not one per cycle


@pytest.mark.parametrize(
    "bad",
    [
        {"link_segments": np.full((3, 2, 3), np.nan)},
        {"tool_position": [np.nan, 0.0, 0.9]},
        {"link_segments": np.zeros((3, 3))},
        {"path_speed": math.inf},
    ],
    ids=["nan_links", "nan_tool", "links_shape", "inf_path_speed"],
)
def test_a_malformed_or_non_finite_robot_state_stops(
    bad, make_ssm, scan_readings, worker_legs, robot_state, planned_path
) -> None:
    """NaN geometry, a misshapen link array or an infinite path speed: s = 0, a fault."""
    g = make_ssm()
    state = robot_state(0.0, **bad)
    d = g.update(0.0, scan_readings(0.0, worker_legs(3.7, 0.0)), state, planned_path())
    assert d.override == 0.0 and d.reason == "fault:invalid_robot_state"
    assert g.fault_stops == 1


# ---------------------------------------------------------------- config


def test_bad_settings_are_refused_and_settings_report_the_derived_c_and_v(make_ssm) -> None:
    """Bad settings raise SafetyError; settings() is JSON and reports the derived C and V."""
    with pytest.raises(SafetyError, match="human_speed='guess'"):
        SsmConfig(human_speed="guess")
    with pytest.raises(SafetyError, match="t_r_s=-1"):
        SsmConfig(t_r_s=-1.0)
    with pytest.raises(SafetyError, match="c_m=nan"):
        SsmConfig(c_m=math.nan)
    with pytest.raises(SafetyError, match="stale_after_s"):
        SsmConfig(stale_after_s=0.0)
    g = make_ssm()
    out = g.settings()
    json.dumps(out, allow_nan=False)
    assert out["name"] == "ssm"
    assert out["derived"]["c_m"] == pytest.approx(C_H02)  # type: ignore[index]
    assert make_ssm(c_m=0.5).c_m == 0.5
