"""ISO/TS 15066 separation distance, the override solve and the ssm safeguard."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from fenceless.safety import stopping as stopping_module
from fenceless.safety.base import Observation, SafeguardContext
from fenceless.safety.decision import Decision
from fenceless.safety.errors import SafetyError
from fenceless.safety.perception.foreground import FAULT_KINDS, column_points, oracle_perception
from fenceless.safety.safeguards.ssm import HumanSpeedEstimator, SsmConfig, SsmSafeguard
from fenceless.safety.sensing import SensorReading, SensorSpec
from fenceless.safety.standards import (
    SsmParameters,
    max_override_for_separation,
    protective_separation_distance,
    separation_at_override,
)

C_H02 = 1.2 - 0.4 * 0.2  # ISO 13855:2010 C for the 0.2 m scan plane [m]
PARAMS = SsmParameters(v_h=1.6, robot_speed_bound=1.5, t_r=0.1, c=C_H02, z_d=0.05, z_r=0.01)
GRID_STEP = 1.0 / 2000  # the stopping table's speed grid [-]
T_WORST = 1 / 4 + 2 * 4 / 40  # a = 4, j = 40: the longest stop (at the corner (0.8, 4)) [s]
D_WORST = 1 / 8 + 3 * 4 / 80 - 4**3 / (6 * 40**2)  # its path distance [s]
T_R_DEFAULT = 2 / 40 + 0.01  # two 40 Hz scan periods + the 10 ms safety cycle [s]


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
        return g.update(Observation(t, scan_readings(t, worker), robot, planned_path()))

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


def test_separation_at_override_uses_the_worst_case_stop_below_the_speed_bound(stopping) -> None:
    """S_p(s) = v_h (T_r + T) + s V T_r + V D + C + Z_d + Z_r with T, D the longest stop from any
    reachable state with path speed <= s: at s = 1 the full-acceleration corner (0.45 s, not the
    0.35 s from steady full speed), at s = 0 no stop at all."""
    assert stopping.worst_case(1.0).time_s == pytest.approx(T_WORST)
    assert stopping.worst_case(1.0).path_distance_s == pytest.approx(D_WORST)
    assert separation_at_override(1.0, PARAMS, stopping) == pytest.approx(
        1.6 * (0.1 + T_WORST) + 1.5 * 0.1 + 1.5 * D_WORST + C_H02 + 0.06
    )
    assert separation_at_override(0.0, PARAMS, stopping) == pytest.approx(0.16 + C_H02 + 0.06)
    for b in (0.1, 0.4, 0.7, 0.8, 0.95):  # on the table's grid: the exact worst case
        w = stopping.worst_case(b)
        assert separation_at_override(b, PARAMS, stopping) == pytest.approx(
            1.6 * (0.1 + w.time_s) + b * 1.5 * 0.1 + 1.5 * w.path_distance_s + C_H02 + 0.06
        )
    # ... and at least the stop from steady speed s (a stop may come while speeding up).
    for b in np.linspace(0.0, 1.0, 41):
        steady = protective_separation_distance(
            v_h=1.6,
            v_r=b * 1.5,
            t_r=0.1,
            t_s=stopping.stop_time(b),
            s_s=1.5 * stopping.stop_path_distance(b),
            c=C_H02,
            z_d=0.05,
            z_r=0.01,
        )
        assert separation_at_override(b, PARAMS, stopping) >= steady - 1e-12


def test_separation_at_override_is_vectorised_and_monotone(stopping) -> None:
    """An array of overrides gives the array of S_p; S_p never decreases with s."""
    s = np.linspace(0.0, 1.0, 501)
    sp = separation_at_override(s, PARAMS, stopping)
    assert sp.shape == s.shape
    assert np.all(np.diff(sp) >= 0.0)
    assert sp[250] == pytest.approx(float(separation_at_override(0.5, PARAMS, stopping)))


def test_a_speed_floor_counts_the_speed_the_robot_has_whatever_the_override(stopping) -> None:
    """With speed_floor = f, S_p(s) = S_p(max(s, f)): lowering the override cannot make the robot
    slower than it already is before the stop."""
    floored = dataclasses.replace(PARAMS, speed_floor=0.6)
    for s_ in (0.0, 0.3, 0.6):
        assert separation_at_override(s_, floored, stopping) == pytest.approx(
            float(separation_at_override(0.6, PARAMS, stopping))
        )
    assert separation_at_override(0.9, floored, stopping) == pytest.approx(
        float(separation_at_override(0.9, PARAMS, stopping))
    )


def test_stop_time_in_both_regimes_by_hand(stopping) -> None:
    """a = 4, j = 40: T(1) = 1/4 + 4/40 = 0.35 s (trapezoid), T(0.1) = 2 sqrt(0.1/40) = 0.1 s."""
    assert stopping.stop_time(1.0) == pytest.approx(0.35)
    assert stopping.stop_time(0.4) == pytest.approx(0.2)  # the knee: both formulas agree
    assert stopping.stop_time(0.1) == pytest.approx(0.1)
    assert stopping.stop_time(0.0) == 0.0 and stopping.stop_time(-1.0) == 0.0
    assert stopping.stop_path_distance(1.0) == pytest.approx(0.175)


@pytest.mark.parametrize("s_true", [0.02, 0.1, 0.39, 0.4, 0.41, 0.7, 0.99, 0.12345, 0.67891])
def test_max_override_is_the_largest_grid_speed_within_the_separation(
    s_true: float, stopping
) -> None:
    """For separation S_p(s_true): the answer is the largest speed on the table's grid with
    S_p <= separation, so s_true itself on the grid, at most one grid step below it off the grid
    (never above: conservative)."""
    d = float(separation_at_override(s_true, PARAMS, stopping))
    s = max_override_for_separation(d, PARAMS, stopping)
    assert s_true - GRID_STEP - 1e-12 <= s <= s_true + 1e-12
    if abs(s_true / GRID_STEP - round(s_true / GRID_STEP)) < 1e-9:
        assert s == pytest.approx(s_true, abs=1e-12)
    assert separation_at_override(s, PARAMS, stopping) <= d
    assert separation_at_override(s + GRID_STEP, PARAMS, stopping) > d


def test_the_override_solve_is_a_table_lookup_not_a_search(
    stopping, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Once the stopping table exists, solving for s runs no worst-case search (it is done once
    per stopping behaviour, not every safety cycle)."""
    stopping.worst_case_table  # noqa: B018 - built (and cached) here

    def no_search(*args: object, **kwargs: object) -> None:
        raise AssertionError("a worst-case search ran during the override solve")

    monkeypatch.setattr(stopping_module, "worst_case_stop", no_search)
    for d in np.linspace(1.0, 3.0, 50):
        max_override_for_separation(float(d), PARAMS, stopping)


def test_max_override_saturates_and_fails_safe(stopping) -> None:
    """s = 1 beyond S_p(1), s = 0 below S_p(0) (and for negative or NaN separation)."""
    sp0 = float(separation_at_override(0.0, PARAMS, stopping))
    sp1 = float(separation_at_override(1.0, PARAMS, stopping))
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


def test_defaults_take_the_reaction_time_from_the_scanners_and_the_cycle(
    make_ssm, scanner_pair, stopping, scan_background
) -> None:
    """T_r unset = two scan periods of the slowest scanner + the context's safety cycle; C unset
    = ISO 13855:2024's 1.2 m; without a cycle from the cell T_r must be given."""
    g = make_ssm()
    assert g.t_r_s == pytest.approx(T_R_DEFAULT) and g.c_m == pytest.approx(1.2)
    assert g.settings()["derived"]["t_r_s"] == pytest.approx(T_R_DEFAULT)
    assert make_ssm(t_r_s=0.1).t_r_s == 0.1
    assert make_ssm(iso13855_edition="2010").c_m == pytest.approx(C_H02)
    no_cycle = SafeguardContext(scanner_pair, stopping, scan_background(scanner_pair))
    with pytest.raises(SafetyError, match="t_r_s is not set"):
        SsmSafeguard(SsmConfig(), no_cycle)
    assert SsmSafeguard(SsmConfig(t_r_s=0.1), no_cycle).t_r_s == 0.1


def test_far_worker_leaves_full_speed(make_ssm, step, worker_legs) -> None:
    """A worker 3 m from the arm: s = 1 with margin = separation - S_p(1) > 0."""
    g = make_ssm()
    d = step(g, 0.0, worker_legs(3.7, 0.0))
    assert d.override == 1.0 and d.reason == "separation_ok"
    assert d.info["distance_m"] is not None and d.info["margin_m"] > 0.4
    assert d.info["margin_m"] == pytest.approx(d.info["distance_m"] - g.required_separation(1.0))
    assert step(g, 0.01, []).reason == "clear"


def follower(robot_state, t: float, s: float):
    """The synthetic SCARA running at path speed ``s`` (a robot that follows its override):
    its links move ``s`` times as fast as at full speed."""
    return robot_state(t, path_speed=s, link_speeds=(0.5 * s, s, s))


def test_override_decreases_continuously_as_the_worker_approaches(
    make_ssm, step, worker_legs, robot_state, stopping
) -> None:
    """Walking in from 4 m at 2 m/s, the robot following the override: s goes 1 -> 0 through
    many intermediate values in small steps, with a positive margin (the headroom). The one
    larger step is the first: S_p is flat above the worst case's corner speed (the longest stop
    is the same for every bound above it), so s drops across that plateau at once."""
    g = make_ssm()
    xs = np.arange(4.0, 1.0, -0.02)
    out, s_prev = [], 1.0
    for k, x in enumerate(xs):
        d = step(g, k * 0.01, worker_legs(float(x), 0.0), follower(robot_state, k * 0.01, s_prev))
        out.append(d)
        s_prev = d.override
    s = np.array([d.override for d in out])
    assert s[0] == 1.0 and s[-1] == 0.0
    assert np.all(np.diff(s) <= 1e-3)  # never faster as the worker comes closer
    corner = stopping.worst_case(1.0).time_state[0]
    assert np.max(np.abs(np.diff(s))) < 1.0 - corner + 0.05  # no on/off switching
    below = np.flatnonzero(s < corner)
    assert np.max(np.abs(np.diff(s[below[0] :]))) < 0.05
    mid = [d for d in out if 0.0 < d.override < 1.0]
    assert len(mid) >= 20
    assert all(d.reason == "reduced_speed" for d in mid)
    headroom = 1.6 / 40  # v_h x one scan period [m]
    assert all(0.0 < d.info["margin_m"] <= headroom + 1e-3 for d in mid)
    assert g.protective_stops == 1


def test_the_headroom_keeps_the_command_below_the_boundary(
    make_ssm, step, worker_legs, robot_state
) -> None:
    """At rest, s is the largest feasible override for the separation minus v_h x headroom_s
    (default one scan period); headroom_s = 0 gives the largest feasible one itself."""
    worker = worker_legs(2.8, 0.0)
    rest = robot_state(0.0, path_speed=0.0)
    exact, default, wide = make_ssm(headroom_s=0.0), make_ssm(), make_ssm(headroom_s=0.1)
    d0, d1, d2 = (step(g, 0.0, worker, rest) for g in (exact, default, wide))
    sep = d0.info["distance_m"]
    params = exact.parameters()
    assert d0.override == max_override_for_separation(sep, params, exact.context.stopping)
    assert d1.override == max_override_for_separation(
        sep - 1.6 / 40, params, exact.context.stopping
    )
    assert 0.0 < d2.override < d1.override < d0.override < 1.0
    assert exact.required_separation(d0.override) <= sep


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
    make_ssm, step, worker_legs, robot_state
) -> None:
    """Leaving the stop (s > 0, the robot at rest) and entering it again counts a second stop."""
    g = make_ssm()
    step(g, 0.0, worker_legs(1.6, 0.0))
    assert step(g, 0.01, worker_legs(3.7, 0.0), robot_state(0.01, path_speed=0.0)).override == 1.0
    step(g, 0.02, worker_legs(1.6, 0.0))
    assert g.protective_stops == 2 and g.fault_stops == 0


def test_a_stop_runs_to_standstill_before_the_speed_is_recomputed(
    make_ssm, step, worker_legs, robot_state
) -> None:
    """After a protective stop, s stays 0 (reason 'stopping') while the robot still moves, even
    with the worker gone far; at rest (path speed < 1e-3) the override is computed afresh."""
    g = make_ssm()
    assert step(g, 0.0, worker_legs(1.6, 0.0)).reason == "protective_stop"
    far = worker_legs(3.7, 0.0)
    for k, ps in enumerate((0.8, 0.3, 0.01, 0.0011), start=1):
        d = step(g, k * 0.01, far, follower(robot_state, k * 0.01, ps))
        assert d.override == 0.0 and d.reason == "stopping" and d.info["margin_m"] > 0.0
    d = step(g, 0.05, far, follower(robot_state, 0.05, 0.0009))
    assert d.override == 1.0 and d.reason == "separation_ok"
    assert g.protective_stops == 1


def test_a_robot_still_speeding_up_needs_the_separation_of_the_speed_it_will_reach(
    make_ssm, step, worker_legs, robot_state
) -> None:
    """At path speed p with path acceleration a > 0 the robot may reach p + a^2/(2J) whatever
    the override: S_p is taken at that floor, so a worker for whom a steady robot slows down
    stops one that is still speeding up, and a robot at full speed gets s = 1 or 0 (apart from
    the headroom band)."""
    worker = worker_legs(2.9, 0.0)
    steady, speeding = make_ssm(), make_ssm()
    d0 = step(steady, 0.0, worker, follower(robot_state, 0.0, 0.3))
    rob = robot_state(0.0, path_speed=0.3, path_acceleration=4.0, link_speeds=(0.15, 0.3, 0.3))
    d1 = step(speeding, 0.0, worker, rob)
    floor = 0.3 + 4.0**2 / (2 * 40.0)
    assert speeding.parameters().speed_floor == pytest.approx(floor)
    assert steady.parameters().speed_floor == pytest.approx(0.3)
    assert speeding.required_separation(0.0) == pytest.approx(speeding.required_separation(floor))
    assert 0.0 < d0.override < floor < 1.0
    assert d1.override == 0.0 and d1.reason == "protective_stop"
    full = make_ssm()
    d = step(full, 0.0, worker, robot_state(0.0))  # path speed 1: S_p(s) = S_p(1) for every s
    assert full.required_separation(0.0) == pytest.approx(full.required_separation(1.0))
    assert d.override == 0.0 and d.reason == "protective_stop"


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
    """Links faster than the path's max point speed raise V and lower s for the same worker
    (the robot at path speed 0.3, its links at 1 and 2.4 m/s per unit path speed)."""
    g1, g2 = make_ssm(), make_ssm()
    worker = worker_legs(3.0, 0.0)
    s1 = step(g1, 0.0, worker, follower(robot_state, 0.0, 0.3)).override
    fast = robot_state(0.0, path_speed=0.3, link_speeds=(0.15, 0.72, 0.72))
    s2 = step(g2, 0.0, worker, fast).override
    assert g1.robot_speed_bound == pytest.approx(1.5)
    assert g2.robot_speed_bound == pytest.approx(2.4)
    assert 0.0 < s2 < s1 < 1.0
    assert g2.settings()["derived"]["robot_speed_bound_mps"] == pytest.approx(2.4)


def test_v_r_is_the_fastest_robot_point_not_the_tool(
    scanner_context, step, worker_legs, robot_state
):
    """v_r bounds every robot point: with the stopping behaviour's max point speed above its
    tool speed (the real cell: 1.98 against 1.71 m/s), or a link moving faster than the tool,
    the bound, and so S_p, follow the faster point, not the tool."""
    stop = scanner_context.stopping
    faster = dataclasses.replace(stop, max_point_speed=1.8)  # tool 1.5 m/s
    assert faster.max_tool_speed == pytest.approx(1.5)
    context = dataclasses.replace(scanner_context, stopping=faster)
    g = SsmSafeguard(SsmConfig(), context)
    assert g.robot_speed_bound == pytest.approx(1.8)
    worker = worker_legs(3.0, 0.0)
    # links: arm 2 at 0.9 m/s, the tool at 0.72 m/s, at path speed 0.3: V = 0.9 / 0.3 = 3 m/s
    elbow_fast = robot_state(0.0, path_speed=0.3, link_speeds=(0.15, 0.9, 0.72))
    assert elbow_fast.tool_speed == pytest.approx(0.72)
    tool_only = robot_state(0.0, path_speed=0.3, link_speeds=(0.15, 0.72, 0.72))
    g_fast, g_tool = SsmSafeguard(SsmConfig(), context), SsmSafeguard(SsmConfig(), context)
    s_fast = step(g_fast, 0.0, worker, elbow_fast).override
    s_tool = step(g_tool, 0.0, worker, tool_only).override
    assert g_fast.robot_speed_bound == pytest.approx(3.0)
    assert g_tool.robot_speed_bound == pytest.approx(2.4)
    assert s_fast < s_tool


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
    make_ssm, step, worker_legs, robot_state
) -> None:
    """Measured mode: a worker standing still reads v_h ~ 0, so s exceeds the 1.6 m/s case
    (the robot at rest)."""
    const, meas = make_ssm(), make_ssm(human_speed="measured")
    worker = worker_legs(2.45, 0.0)
    for k in range(5):
        rest = robot_state(k * 0.025, path_speed=0.0)
        d_const = step(const, k * 0.025, worker, rest)
        d_meas = step(meas, k * 0.025, worker, rest)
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
    context = SafeguardContext(
        [beam], stopping, {"arm_beam": np.array([np.inf])}, cycle_time_s=0.01
    )
    robot = robot_state(0.0)
    reading = {"arm_beam": SensorReading("arm_beam", 0.0, np.array([0.94]))}  # arm 1 surface
    one = {"scanners": ("arm_beam",), "min_object_beams": 1}  # a one-beam scanner
    on = SsmSafeguard(SsmConfig(**one, self_filter_margin_m=0.03), context)
    off = SsmSafeguard(SsmConfig(**one, self_filter_margin_m=None), context)
    assert on.update(Observation(0.0, reading, robot, planned_path())).override == 1.0
    assert off.update(Observation(0.0, reading, robot, planned_path())).override == 0.0
    assert on.c_m == pytest.approx(1.2)  # ISO 13855:2024: 1.2 m at any height
    old = SsmConfig(**one, iso13855_edition="2010")
    assert SsmSafeguard(old, context).c_m == pytest.approx(0.85)  # 2010: C clamps to 0.85 m


def test_oracle_points_give_the_exact_column_separation(make_ssm, robot_state, planned_path):
    """decide() on a ground-truth column: separation = centre distance - body - link radius."""
    g = make_ssm()
    seen = oracle_perception(0.0, column_points((2.55, 0.0), 0.25, 1.0, n=64))
    d = g.decide(0.0, seen, robot_state(0.0), planned_path())
    assert d.info["distance_m"] == pytest.approx(2.55 - 0.55 - 0.25 - 0.05)


# ---------------------------------------------------------------- no blind release


def test_a_worker_who_vanishes_near_the_robot_keeps_it_stopped(
    make_ssm, step, worker_legs, robot_state
) -> None:
    """Seen within S_p(1), then seen by no scanner: s = 0 (fault:lost_track, a protective stop,
    not a sensor fault) every cycle until someone is seen outside S_p(1)."""
    g = make_ssm()
    near = worker_legs(2.9, 0.0)
    rest = robot_state(0.0, path_speed=0.0)
    d = step(g, 0.0, near, rest)
    assert d.info["distance_m"] < g.required_separation(1.0) and d.override > 0.0
    for k in range(1, 100):
        d = step(g, k * 0.01, [], robot_state(k * 0.01, path_speed=0.0))
        assert d.override == 0.0 and d.reason == "fault:lost_track"
    assert g.protective_stops == 1 and g.fault_stops == 0
    d = step(g, 1.0, worker_legs(3.7, 0.0), robot_state(1.0, path_speed=0.0))
    assert d.override == 1.0
    assert step(g, 1.01, [], robot_state(1.01, path_speed=0.0)).reason == "clear"


def test_a_worker_seen_only_far_away_may_vanish_and_a_reset_releases_a_hold(
    make_ssm, step, worker_legs, robot_state
) -> None:
    """A worker seen only beyond S_p(1) who vanishes is gone (s = 1); a manual reset releases a
    lost-track hold."""
    g = make_ssm()
    assert step(g, 0.0, worker_legs(3.7, 0.0)).override == 1.0
    assert step(g, 0.01, []).reason == "clear"
    step(g, 0.02, worker_legs(2.9, 0.0), robot_state(0.02, path_speed=0.0))
    assert step(g, 0.03, [], robot_state(0.03, path_speed=0.0)).reason == "fault:lost_track"
    g.reset(0.04)
    d = step(g, 0.04, [], robot_state(0.04, path_speed=0.0))
    assert d.override == 1.0 and d.reason == "clear"


# ---------------------------------------------------------------- fail safe


@pytest.mark.parametrize("kind", FAULT_KINDS)
def test_a_faulty_reading_stops_within_one_cycle(
    kind: str, make_ssm, step, worker_legs, fault_readings, robot_state, planned_path
) -> None:
    """From full speed, a missing/stale/NaN/misshapen/misnamed reading, or one beyond the
    reference contour, gives s = 0 at once."""
    g = make_ssm()
    assert step(g, 0.0, worker_legs(3.7, 0.0)).override == 1.0
    d = g.update(Observation(0.01, fault_readings(kind, 0.01), robot_state(0.01), planned_path()))
    assert d.override == 0.0 and d.reason == f"fault:{kind}"
    assert g.fault_stops == 1 and g.protective_stops == 0
    g.update(Observation(0.02, fault_readings(kind, 0.02), robot_state(0.02), planned_path()))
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
    d = g.update(Observation(0.0, scan_readings(0.0, worker_legs(3.7, 0.0)), state, planned_path()))
    assert d.override == 0.0 and d.reason == "fault:invalid_robot_state"
    assert g.fault_stops == 1


# ---------------------------------------------------------------- the PFL floor

PFL_BAND = (0.73, 1.24)
"""Links' height band of a SCARA-like robot [m]: no head or neck reachable."""


@pytest.fixture
def make_pfl_ssm(scanner_context):
    """``make_pfl_ssm(band=PFL_BAND, energy_j=10.0, **settings)``: ssm with pfl on a context that
    knows the robot's kinetic energy and link heights."""

    def make(band=PFL_BAND, energy_j: float | None = 10.0, **settings: object) -> SsmSafeguard:
        ctx = dataclasses.replace(
            scanner_context, robot_kinetic_energy_j=energy_j, robot_height_band_m=band
        )
        return SsmSafeguard(SsmConfig(pfl=True, **settings), ctx)  # type: ignore[arg-type]

    return make


def test_pfl_raises_every_separation_slowdown_to_the_floor_and_changes_nothing_above_it(
    make_ssm, make_pfl_ssm, step, worker_legs
) -> None:
    """At every distance (a fresh safeguard each): s_pfl = max(s, floor), with floor = the
    permissible speed / V; reason pfl_floor exactly where it raised s; no protective stop."""
    raised = 0
    for x in np.linspace(1.3, 4.0, 28):
        off, on = make_ssm(), make_pfl_ssm()
        floor = on.pfl.speed_mps / on.robot_speed_bound
        assert 0.0 < floor < 1.0
        d_off, d_on = step(off, 0.0, worker_legs(x, 0.0)), step(on, 0.0, worker_legs(x, 0.0))
        assert d_on.override == max(d_off.override, floor)
        assert d_on.info["pfl_floor"] == floor
        assert (d_on.reason == "pfl_floor") == (d_off.override < floor)
        raised += d_on.reason == "pfl_floor"
        assert on.protective_stops == 0
    assert 0 < raised < 28  # both sides of the floor were visited


def test_pfl_keeps_a_fault_stop_and_a_lost_person_at_zero(
    make_pfl_ssm, step, worker_legs, fault_readings, robot_state, planned_path
) -> None:
    """With pfl, a sensor fault and a person lost from view near the robot still give s = 0
    (their fault reasons), and the stop after them runs to standstill at 0."""
    g = make_pfl_ssm()
    d = g.update(Observation(0.0, fault_readings("nan", 0.0), robot_state(0.0), planned_path()))
    assert d.override == 0.0 and d.reason == "fault:nan"
    d = step(g, 0.01, worker_legs(1.5, 0.0), robot_state(0.01, path_speed=0.5))
    assert d.override == 0.0 and d.reason == "stopping"
    h = make_pfl_ssm()
    rest = robot_state(0.0, path_speed=0.0)
    assert step(h, 0.0, worker_legs(2.9, 0.0), rest).override > 0.0
    d = step(h, 0.01, [], robot_state(0.01, path_speed=0.0))
    assert d.override == 0.0 and d.reason == "fault:lost_track"


def test_pfl_with_a_reachable_head_or_unknown_heights_is_plain_ssm(
    make_ssm, make_pfl_ssm, step, worker_legs
) -> None:
    """Links reaching 1.4 m (a short person's face) or unknown heights: floor 0, so the
    override and reason are plain ssm's (the separation stop stays a stop)."""
    for band in ((0.6, 1.4), None):
        off, on = make_ssm(), make_pfl_ssm(band=band)
        for x in (1.5, 2.5, 3.7):
            d_off, d_on = step(off, 0.0, worker_legs(x, 0.0)), step(on, 0.0, worker_legs(x, 0.0))
            assert (d_on.override, d_on.reason) == (d_off.override, d_off.reason)
            assert d_on.info["pfl_floor"] == 0.0


def test_pfl_off_adds_nothing_to_the_decision(make_ssm, step, worker_legs) -> None:
    """pfl = false (the default): no pfl_floor in info and none in the settings."""
    g = make_ssm()
    assert g.pfl is None
    assert "pfl_floor" not in step(g, 0.0, worker_legs(1.5, 0.0)).info
    assert "pfl_floor" not in g.settings()["derived"]  # type: ignore[operator]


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
    with pytest.raises(SafetyError, match=r"iso13855_edition='2015'"):
        SsmConfig(iso13855_edition="2015")
    with pytest.raises(SafetyError, match=r"headroom_s=-0\.1"):
        SsmConfig(headroom_s=-0.1)
    g = make_ssm()
    out = g.settings()
    json.dumps(out, allow_nan=False)
    assert out["name"] == "ssm"
    assert out["derived"]["c_m"] == pytest.approx(1.2)
    assert out["derived"]["t_r_s"] == pytest.approx(T_R_DEFAULT)
    assert make_ssm(c_m=0.5).c_m == 0.5
