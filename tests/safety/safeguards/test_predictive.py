"""The predictive safeguard: localization, prediction, collision model, cost gating, fail safe."""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence

import numpy as np
import pytest

from fenceless.safety.base import Observation, SafeguardContext
from fenceless.safety.decision import Decision
from fenceless.safety.errors import SafetyError
from fenceless.safety.method.prediction import estimate_motion
from fenceless.safety.perception.foreground import column_points, oracle_perception
from fenceless.safety.safeguards.predictive import (
    PAPER_ATTENUATOR_A,
    PredictiveConfig,
    PredictiveSafeguard,
    calibrate_attenuator,
)
from fenceless.safety.sensing import SensorReading, SensorSpec

BODY = 0.15  # worker column radius seen by the range sensors [m]
SHELF = (-1.0, 0.0, 0.2)  # a fixture behind the robot, in the empty-cell reference
SHELF_BACK = (4.0, 0.0, 0.2)  # a fixture in front, seen by the rear pair
CYCLE_HZ = 100
PAPER_MOTION = {"smoothing_s": 0.0, "acceleration_deadband_mps2": 0.0, "acceleration_time_s": 10.0}
"""The paper's plain eqs 7-8 prediction (no smoothing, no deadband, acceleration all along)."""
TOOL_X = 0.55  # tool of the SCARA pointing along +x [m]
OVERLAP_X = TOOL_X + 0.15 + 0.25  # worker centre x where the default areas first overlap [m]

Tamper = Callable[[float, dict[str, SensorReading]], dict[str, SensorReading]]


def ultrasonic(
    name: str,
    position_xy: Sequence[float],
    aim_xy: Sequence[float],
    *,
    z: float = 1.0,
    fov_deg: float = 30.0,
    n_rays: int = 61,
    rate_hz: float = 20.0,
    noise_std: float = 0.0,
) -> SensorSpec:
    """A horizontal nearest-echo cone (a fan of ``n_rays``) at height z aimed at ``aim_xy``."""
    heading = math.atan2(aim_xy[1] - position_xy[1], aim_xy[0] - position_xy[0])
    a = heading + np.radians(np.linspace(-fov_deg / 2.0, fov_deg / 2.0, n_rays))
    return SensorSpec(
        name=name,
        kind="ultrasonic",
        position_in_world=np.array([position_xy[0], position_xy[1], z]),
        ray_directions_in_world=np.stack([np.cos(a), np.sin(a), np.zeros(n_rays)], axis=1),
        min_range=0.2,
        max_range=7.0,
        rate_hz=rate_hz,
        noise_std=noise_std,
        nearest_echo=True,
    )


def front_pair(noise_std: float = 0.0) -> list[SensorSpec]:
    """Two sensors in front of the robot (+x side), toed in towards (1, 0)."""
    return [
        ultrasonic("us_a", (4.0, 0.6), (1.0, 0.0), noise_std=noise_std),
        ultrasonic("us_b", (4.0, -0.6), (1.0, 0.0), noise_std=noise_std),
    ]


def rear_pair(noise_std: float = 0.0) -> list[SensorSpec]:
    """Two sensors behind the robot (-x side), toed in towards (-1, 0)."""
    return [
        ultrasonic("us_c", (-4.0, 0.6), (-1.0, 0.0), noise_std=noise_std),
        ultrasonic("us_d", (-4.0, -0.6), (-1.0, 0.0), noise_std=noise_std),
    ]


def approach(t: float) -> tuple[float, float]:
    """Worker walking at 1 m/s along the x axis straight at the tool, from x = 3 m."""
    return (3.0 - t, 0.0)


def sweep(tau: np.ndarray) -> np.ndarray:
    """The arm swings on the +x side, ±60 degrees, period 4 s."""
    return np.radians(60.0) * np.sin(2.0 * math.pi * np.asarray(tau, dtype=float) / 4.0)


class Rig:
    """Range readings of a worker column among fixtures, and closed-loop runs of a safeguard."""

    def __init__(self, cast, stopping, robot_state, planned_path) -> None:
        self.cast, self.stopping = cast, stopping
        self.robot_state, self.planned_path = robot_state, planned_path

    def echo(self, spec: SensorSpec, worker_xy: Sequence[float] | None) -> float:
        """The nearest echo over the cone [m] (inf: none), the worker a column of radius BODY."""
        cols = [SHELF, SHELF_BACK]
        if worker_xy is not None:
            cols.append((worker_xy[0], worker_xy[1], BODY))
        return float(self.cast(spec, cols).min())

    def background(self, sensors: Sequence[SensorSpec]) -> dict[str, np.ndarray]:
        return {s.name: np.array([self.echo(s, None)]) for s in sensors}

    def reading(
        self,
        spec: SensorSpec,
        t: float,
        worker_xy: Sequence[float] | None,
        rng: np.random.Generator | None = None,
    ) -> SensorReading:
        r = self.echo(spec, worker_xy)
        if rng is not None and spec.noise_std > 0.0 and math.isfinite(r):
            r += float(rng.normal(0.0, spec.noise_std))
        return SensorReading(spec.name, t, np.array([r]))

    def readings(self, sensors, t: float, worker_xy) -> dict[str, SensorReading]:
        return {s.name: self.reading(s, t, worker_xy) for s in sensors}

    def make(self, layout: Sequence[SensorSpec], **settings: object) -> PredictiveSafeguard:
        context = SafeguardContext(list(layout), self.stopping, self.background(layout))
        return PredictiveSafeguard(PredictiveConfig(**settings), context)  # type: ignore[arg-type]

    def robot(self, t: float, angle: float = 0.0, path_speed: float = 1.0):
        return self.robot_state(t, angle_rad=angle, path_speed=path_speed)

    def run(
        self,
        sg: PredictiveSafeguard,
        sensors: Sequence[SensorSpec],
        worker: Callable[[float], Sequence[float] | None],
        t_end: float,
        *,
        angle_of: Callable[[np.ndarray], np.ndarray] | None = None,
        rng: np.random.Generator | None = None,
        tamper: Tamper | None = None,
    ) -> list[tuple[float, Decision]]:
        """Closed-form episode at 100 Hz: sensors fire on their own schedule, the robot at 1.0."""
        angle_of = angle_of or (lambda tau: np.zeros_like(np.asarray(tau, dtype=float)))
        readings: dict[str, SensorReading] = {}
        out = []
        for k in range(round(t_end * CYCLE_HZ) + 1):
            t = k / CYCLE_HZ
            for s in sensors:
                if k % round(CYCLE_HZ / s.rate_hz) == 0:
                    readings[s.name] = self.reading(s, t, worker(t), rng)
            given = tamper(t, dict(readings)) if tamper else readings
            angle = float(angle_of(np.array([t]))[0])
            d = sg.update(
                Observation(t, given, self.robot(t, angle), self.planned_path(angle_of, t, 1.0))
            )
            out.append((t, d))
        return out

    def oracle_step(
        self,
        sg: PredictiveSafeguard,
        t: float,
        worker_xy: Sequence[float] | np.ndarray,
        *,
        angle: float = 0.0,
        path=None,
        path_speed: float = 1.0,
    ) -> Decision:
        seen = oracle_perception(t, column_points(worker_xy, 0.1, 1.0))
        return sg.decide(
            t, seen, self.robot(t, angle, path_speed), path or self.planned_path(angle, t, 1.0)
        )


@pytest.fixture
def rig(ray_cast, stopping, robot_state, planned_path) -> Rig:
    """Readings, safeguards and closed-loop runs for the predictive tests."""
    return Rig(ray_cast, stopping, robot_state, planned_path)


# ---------------------------------------------------------------- localization


def test_two_sensors_recover_a_known_position_and_pick_the_root_in_front(rig: Rig) -> None:
    """Noise-free ranges from two sensors give the worker centre within 5 mm, not its mirror."""
    sensors = front_pair()
    for true in [(2.5, 0.0), (2.0, 0.15), (1.6, -0.1)]:
        sg = rig.make(sensors)
        sg.update(
            Observation(0.0, rig.readings(sensors, 0.0, true), rig.robot(0.0), rig.planned_path())
        )
        assert sg.last_fix is not None
        assert np.allclose(sg.last_fix.position, true, atol=5e-3)
        assert sg.last_fix.sensors == ("us_a", "us_b")
        assert sg.last_fix.t == 0.0  # the mirror root (x > 4) lies behind the sensors
    # by default every nearest-echo range sensor is used
    assert sg.settings()["derived"]["sensors"] == ["us_a", "us_b"]  # type: ignore[index]


def test_three_sensors_locate_by_least_squares(rig: Rig) -> None:
    """With three seeing sensors the least-squares fix is the worker centre."""
    sensors = [*front_pair(), ultrasonic("us_e", (3.8, 1.4), (1.5, 0.0))]
    sg = rig.make(sensors)
    true = (2.2, 0.05)
    sg.update(
        Observation(0.0, rig.readings(sensors, 0.0, true), rig.robot(0.0), rig.planned_path())
    )
    assert sg.last_fix is not None and len(sg.last_fix.sensors) == 3
    assert np.allclose(sg.last_fix.position, true, atol=5e-3)
    assert sg.last_fix.residual < 5e-3


def test_a_body_only_partly_in_a_cone_gives_no_fix_and_no_fault(rig: Rig) -> None:
    """Centre outside one cone, body edge inside: the biased range is not used, s = 1."""
    sensors = front_pair()
    sg = rig.make(sensors)
    true = (2.85, 0.0)  # us_b's cone edge passes ~0.05 m from the centre
    readings = rig.readings(sensors, 0.0, true)
    assert all(r.ranges[0] < 4.0 for r in readings.values())  # both sensors hear an echo
    d = sg.update(Observation(0.0, readings, rig.robot(0.0), rig.planned_path()))
    assert sg.last_fix is None
    assert d.override == 1.0 and not d.is_fault


def _just_outside_a_cone(sensors: Sequence[SensorSpec], excess_deg: float) -> np.ndarray:
    """A worker centre 2 m from us_a whose body lies ``excess_deg`` beyond us_a's cone edge (the
    half-angle plus the body's angular radius), well inside us_b's cone."""
    a = sensors[0]
    p = a.position_in_world[:2]
    bore = a.ray_directions_in_world[:, :2].mean(axis=0)
    heading = math.atan2(bore[1], bore[0])
    dist = 2.0
    off = math.radians(15.0 + excess_deg) + math.asin(BODY / dist)
    return p + dist * np.array([math.cos(heading + off), math.sin(heading + off)])


def _surface_readings(sensors: Sequence[SensorSpec], centre: np.ndarray, t: float = 0.0):
    """Ranges to the surface of a body of radius BODY at ``centre`` (not cast: any direction)."""
    return {
        s.name: SensorReading(
            s.name, t, np.array([float(np.hypot(*(centre - s.position_in_world[:2]))) - BODY])
        )
        for s in sensors
    }


def test_the_fov_margin_accepts_a_body_just_beyond_a_cone_as_noise(rig: Rig) -> None:
    """A body 1.5 deg beyond a cone (margin 3 deg) is no fix and no fault; with margin 1 deg
    the fix is inconsistent (the robot slows)."""
    sensors = front_pair()
    centre = _just_outside_a_cone(sensors, excess_deg=1.5)
    readings = _surface_readings(sensors, centre)
    tolerant = rig.make(sensors, fov_margin_deg=3.0)
    d = tolerant.update(Observation(0.0, readings, rig.robot(0.0), rig.planned_path()))
    assert d.reason == "clear" and d.override == 1.0 and tolerant.last_fix is None
    strict = rig.make(sensors, fov_margin_deg=1.0)
    d = strict.update(Observation(0.0, readings, rig.robot(0.0), rig.planned_path()))
    assert d.reason == "inconsistent_fix" and d.override <= 0.5


def test_the_localizers_fov_excess_subtracts_the_body_and_the_margin(rig: Rig) -> None:
    """fov_excess: centre excess over the half-angle, and that minus asin(r/d) and the margin."""
    sensors = front_pair()
    sg = rig.make(sensors, fov_margin_deg=3.0)
    centre = _just_outside_a_cone(sensors, excess_deg=1.5)
    c, body = sg.localizer.fov_excess(0, centre)
    assert math.degrees(c) == pytest.approx(1.5 + math.degrees(math.asin(BODY / 2.0)), abs=1e-6)
    assert math.degrees(body) == pytest.approx(1.5 - 3.0, abs=1e-6)
    assert sg.localizer.fov_margin_rad == pytest.approx(math.radians(3.0))


def _arm_watcher() -> SensorSpec:
    """A nearest-echo sensor at arm height beside the arm, looking across it."""
    return ultrasonic("us_arm", (0.3, -1.5), (0.3, 0.0), z=0.9, fov_deg=10.0, n_rays=11)


def test_the_self_filter_drops_a_sensor_that_sees_the_arm(rig: Rig) -> None:
    """A sensor whose echo comes from an arm capsule is the robot, not a worker, with the
    self-filter on (the default); off, the same echo slows the robot as a nearby worker."""
    spec = _arm_watcher()
    robot = rig.robot(0.0)
    arm1_y_surface = -0.06  # arm 1 along +x at y = 0, radius 0.06
    reading = {spec.name: SensorReading(spec.name, 0.0, np.array([1.5 + arm1_y_surface]))}
    on = rig.make([spec])
    d_on = on.update(Observation(0.0, reading, robot, rig.planned_path()))
    assert d_on.reason == "clear" and d_on.override == 1.0
    assert on.self_filter is not None
    seen = on.self_filter(0.0, on.filter(0.0, reading), robot, rig.planned_path())
    assert on.localizer.seeing(seen) == [] and on.self_filter.removed == spec.n_rays
    off = rig.make([spec], self_filter_margin_m=None)
    d_off = off.update(Observation(0.0, reading, robot, rig.planned_path()))
    assert d_off.reason == "near_partial" and d_off.override < 1.0


def test_the_self_filter_keeps_a_worker_away_from_the_arm(rig: Rig) -> None:
    """The self-filter drops only echoes on the robot: a worker 1 m from the arm still counts."""
    spec = _arm_watcher()
    reading = {spec.name: SensorReading(spec.name, 0.0, np.array([0.5]))}  # 1 m short of the arm
    on = rig.make([spec])
    d = on.update(Observation(0.0, reading, rig.robot(0.0), rig.planned_path()))
    assert d.reason == "near_partial" and d.override < 1.0


# ---------------------------------------------------------------- prediction


def test_motion_estimate_is_the_corrected_backward_difference_and_prediction_is_eq_6(
    rig: Rig,
) -> None:
    """Even fixes: v, a equal fenceless.safety.method.prediction's; the prediction is P0 + v τ + a
    τ²/2."""
    sg = rig.make(front_pair(), **PAPER_MOTION, difference_dt_s=0.1)
    robot = rig.robot(0.0)

    def p(t: float) -> np.ndarray:
        return np.array([3.0 - 0.8 * t - 0.25 * t * t, 0.2 + 0.3 * t])

    for t in [0.0, 0.05, 0.1, 0.15, 0.2]:
        seen = oracle_perception(t, column_points(p(t), 0.1, 1.0))
        sg.decide(t, seen, robot, rig.planned_path(0.0, t))
    est = sg.tracker.estimate()
    ref = estimate_motion(np.array([p(0.0), p(0.1), p(0.2)]), 0.1)
    assert est is not None
    assert np.allclose(est.velocity, ref.velocity)
    assert np.allclose(est.acceleration, ref.acceleration)
    assert np.allclose(est.acceleration, [-0.5, 0.0])
    lag = 0.03
    pred = sg.tracker.predict(0.2 + lag)
    assert np.allclose(pred, ref.at(lag + sg.prediction_dt), atol=1e-12)
    assert sg.last_assessment is not None
    np.testing.assert_allclose(sg.last_assessment.worker_predicted, sg.tracker.predict(0.2))


def test_acceleration_and_predicted_speed_are_capped(rig: Rig) -> None:
    """A jerky history gives |a| <= cap and no predicted speed above max_speed_mps."""
    sg = rig.make(
        front_pair(),
        **PAPER_MOTION,
        difference_dt_s=0.05,
        max_acceleration_mps2=2.0,
        max_speed_mps=1.5,
    )
    for t, x in [(0.0, 3.0), (0.05, 3.0), (0.1, 2.9)]:  # 40 m/s² by the raw difference
        rig.oracle_step(sg, t, (x, 0.0))
    est = sg.tracker.estimate()
    assert est is not None
    assert np.hypot(*est.acceleration) == pytest.approx(2.0)
    pred = sg.tracker.predict(0.1)
    speeds = np.hypot(*np.diff(pred, axis=0).T) / np.diff(sg.prediction_dt)
    assert speeds.max() <= 1.5 + 1e-9


def test_with_fewer_than_three_fixes_the_prediction_is_constant_velocity_or_position(
    rig: Rig,
) -> None:
    """One fix: the worker stays put; two fixes: straight line at the measured velocity."""
    sg = rig.make(front_pair(), **PAPER_MOTION, difference_dt_s=0.1)
    rig.oracle_step(sg, 0.0, (3.0, 0.0))
    assert np.allclose(sg.tracker.predict(0.0), [3.0, 0.0])
    rig.oracle_step(sg, 0.1, (2.9, 0.0))
    pred = sg.tracker.predict(0.1)
    assert np.allclose(pred[:, 0], 2.9 - sg.prediction_dt) and np.allclose(pred[:, 1], 0.0)


def test_prediction_times_follow_the_horizon_and_step(rig: Rig) -> None:
    """prediction_dt = 0, Δt_p, ..., horizon_s (read-only), reported in the settings."""
    sg = rig.make(front_pair(), horizon_s=1.0, prediction_step_s=0.1)
    np.testing.assert_allclose(sg.prediction_dt, 0.1 * np.arange(11))
    assert not sg.prediction_dt.flags.writeable
    assert sg.settings()["derived"]["prediction_samples"] == 11  # type: ignore[index]


# ---------------------------------------------------------------- closed loop behaviour


def test_worker_walking_at_the_tool_gets_right_time_to_impact_and_a_stop_before_contact(
    rig: Rig,
) -> None:
    """Straight approach at 1 m/s: t_c - t = (x - 0.95)/1; s falls monotonically, 0 before it."""
    sensors = front_pair()
    sg = rig.make(sensors)
    out = rig.run(sg, sensors, approach, 2.2)
    t_overlap = 3.0 - OVERLAP_X
    checked = 0
    prev = 1.0
    t_stop = None
    for t, d in out:
        if 0.35 <= t < t_overlap:
            assert d.reason == "predicted_collision", (t, d)
            assert d.info["time_to_impact_s"] == pytest.approx(t_overlap - t, abs=0.025)
            checked += 1
        if t >= 0.35:
            assert d.override <= prev + 1e-12
            prev = d.override
        if d.override == 0.0 and t_stop is None:
            t_stop = t
    assert checked > 100
    assert t_stop is not None and t_stop < t_overlap - 0.3
    assert out[0][1].override == 1.0  # far and no overlap within the horizon at first
    assert all(d.override == 0.0 for t, d in out if t_stop <= t <= t_overlap)
    assert sg.protective_stops == 1 and sg.fault_stops == 0


def test_noisy_sensors_still_stop_the_robot_before_contact(rig: Rig) -> None:
    """1 cm range noise (seeded): the override reaches 0 before the areas overlap and stays 0."""
    sensors = front_pair(noise_std=0.01)
    sg = rig.make(sensors)
    out = rig.run(sg, sensors, approach, 2.2, rng=np.random.default_rng(7))
    t_overlap = 3.0 - OVERLAP_X
    stops = [t for t, d in out if d.override == 0.0]
    assert stops and stops[0] < t_overlap - 0.25
    assert all(d.override == 0.0 for t, d in out if stops[0] <= t <= t_overlap)
    assert not any(d.is_fault for _, d in out)


def test_worker_crossing_behind_the_working_arm_leaves_full_speed(rig: Rig) -> None:
    """Crossing 1.6 m behind the base while the arm works in front: paths never meet, s = 1."""
    sensors = rear_pair(noise_std=0.01)
    sg = rig.make(sensors)

    def cross(t: float) -> tuple[float, float]:
        return (-1.6, -0.5 + 1.2 * t)

    out = rig.run(sg, sensors, cross, 0.8, angle_of=sweep, rng=np.random.default_rng(11))
    assert sum(d.reason == "clear" for _, d in out) == len(out)
    assert all(d.override == 1.0 for _, d in out)
    assert sg.last_fix is not None  # the worker was located, not unseen
    assert sg.protective_stops == 0


def test_far_standing_worker_leaves_full_speed(rig: Rig) -> None:
    """A worker standing 2 m from the tool, noisy sensors: s = 1 every cycle."""
    sensors = front_pair(noise_std=0.01)
    sg = rig.make(sensors)
    out = rig.run(
        sg, sensors, lambda t: (2.6, 0.1), 3.0, angle_of=sweep, rng=np.random.default_rng(5)
    )
    assert all(d.override == 1.0 and d.reason == "clear" for _, d in out)
    assert sg.last_fix is not None


def test_empty_cell_is_clear(rig: Rig) -> None:
    """Nobody in front of the sensors: s = 1, reason 'clear', no distance."""
    sensors = front_pair(noise_std=0.01)
    out = rig.run(rig.make(sensors), sensors, lambda t: None, 0.5, rng=np.random.default_rng(1))
    assert all(
        d.override == 1.0 and d.reason == "clear" and d.info["distance_m"] is None for _, d in out
    )


def test_same_inputs_give_the_same_decisions(rig: Rig) -> None:
    """Two safeguards fed the same seeded episode decide identically."""
    sensors = front_pair(noise_std=0.01)
    a = rig.run(rig.make(sensors), sensors, approach, 1.5, rng=np.random.default_rng(3))
    b = rig.run(rig.make(sensors), sensors, approach, 1.5, rng=np.random.default_rng(3))
    assert a == b


# ---------------------------------------------------------------- collision model and cost


def test_stationary_worker_inside_the_monitored_distance_costs_only_x2(rig: Rig) -> None:
    """No predicted overlap: D <= R_e gives s = 1 - x2²/A ('near'); D > R_e gives s = 1."""
    sg = rig.make(front_pair(), monitored_distance_m=1.0)
    for k in range(3):
        d = rig.oracle_step(sg, 0.1 * k, (TOOL_X + 0.8, 0.3))
    D = math.hypot(0.8, 0.3)
    assert d.reason == "near" and d.info["distance_m"] == pytest.approx(D)
    assert d.override == pytest.approx(1.0 - (1.0 / (D + math.pi / 40)) ** 2 / PAPER_ATTENUATOR_A)
    sg = rig.make(front_pair(), monitored_distance_m=0.8)
    for k in range(3):
        d = rig.oracle_step(sg, 0.1 * k, (TOOL_X + 0.8, 0.3))
    assert d.reason == "clear" and d.override == 1.0 and d.info["cost"] == 0.0


def test_a_worker_exactly_at_the_monitored_distance_is_near(rig: Rig) -> None:
    """The monitored distance R_e is inclusive: D = R_e still costs x2."""
    sg = rig.make(front_pair(), monitored_distance_m=0.75, include_links=False, distance_to="tool")
    for k in range(3):
        d = rig.oracle_step(sg, 0.1 * k, (TOOL_X + 0.75, 0.0))
    assert d.info["distance_m"] == pytest.approx(0.75, abs=1e-12)
    assert d.info["distance_m"] <= 0.75
    assert d.reason == "near" and d.override < 1.0


def test_links_are_part_of_the_collision_model_when_enabled(rig: Rig) -> None:
    """A worker walking at the elbow, away from the tool: a link hit only with include_links."""
    results = {}
    for links in (True, False):
        sg = rig.make(front_pair(), include_links=links)
        for k in range(5):
            d = rig.oracle_step(sg, 0.05 * k, (0.1, 1.2 - 0.05 * k))  # 1 m/s towards arm 1
        results[links] = (d, sg.last_assessment)
    d, a = results[True]
    assert d.reason == "predicted_collision" and a is not None and a.part == "link0"
    # centre reaches 0.06 + 0.25 of arm 1 (y = 0.31) from y = 1.0 at 1 m/s
    assert d.info["time_to_impact_s"] == pytest.approx(0.69, abs=0.021)
    d, a = results[False]
    assert d.reason != "predicted_collision" and a is not None and not a.impact


def test_distance_to_tool_ignores_the_links(rig: Rig) -> None:
    """distance_to='tool' measures D_c to the tool point; 'robot' to the nearest part."""
    worker = (0.1, 0.8)  # 0.8 m from arm 1's axis, farther from the tool
    d_robot = rig.oracle_step(rig.make(front_pair()), 0.0, worker)
    d_tool = rig.oracle_step(rig.make(front_pair(), distance_to="tool"), 0.0, worker)
    assert d_robot.info["distance_m"] == pytest.approx(0.8)
    assert d_tool.info["distance_m"] == pytest.approx(math.hypot(TOOL_X - 0.1, 0.8))


def test_a_stopped_robot_is_judged_at_nominal_timing_so_it_does_not_restart_into_the_worker(
    rig: Rig,
) -> None:
    """Path speed 0 and a worker ahead on the path: predicted collision at nominal timing."""
    sg = rig.make(front_pair())
    tau = 0.0  # arm at 0 rad, swinging towards +y at 1.6 rad/s nominal
    ahead = 0.55 * np.array([math.cos(1.0), math.sin(1.0)])
    for k in range(3):
        path = rig.planned_path(sweep, tau, 0.0)  # stopped: current-timing look-ahead is frozen
        d = rig.oracle_step(sg, 0.05 * k, ahead, angle=0.0, path=path, path_speed=0.0)
    assert path.asked and all(s == 1.0 for s in path.asked)
    assert d.reason == "predicted_collision" and d.override == 0.0
    # the current timing (what the safeguard deliberately does not use) sees no overlap
    frozen = path.tool_positions(sg.prediction_dt)[:, :2]
    assert np.all(np.hypot(*(frozen - ahead).T) > 0.4)


def test_cost_uses_the_configured_weights_and_attenuator(rig: Rig) -> None:
    """C = X W Xᵀ with any W; s = 1 - C/A with a calibrated A, recorded in the settings."""
    W = ((2.0, 0.0, 0.0, 0.0), (0.0, 3.0, 0.0, 0.0), (0.0, 0.0, 50.0, 0.0), (0.0, 0.0, 0.0, 0.0))
    sg = rig.make(front_pair(), weights=W, attenuator_A=20.0, attenuator_source="calibrated")
    for k in range(3):
        d = rig.oracle_step(sg, 0.05 * k, (TOOL_X + 0.6, 0.0))
    D = 0.6
    assert d.reason == "near"
    assert d.info["cost"] == pytest.approx(3.0 / (D + math.pi / 40) ** 2)
    assert d.override == pytest.approx(1.0 - d.info["cost"] / 20.0)
    settings = sg.settings()
    json.dumps(settings, allow_nan=False)
    assert settings["attenuator_source"] == "calibrated" and settings["attenuator_A"] == 20.0
    assert settings["derived"]["weights"][1][1] == 3.0  # type: ignore[index]


def test_the_auxiliary_input_adds_to_the_cost_through_its_weight(rig: Rig) -> None:
    """x4 enters C with W[3][3]: a clear cell with auxiliary 1 and W44 = 2 costs 2."""
    W = ((1.0, 0, 0, 0), (0, 1.0, 0, 0), (0, 0, 100.0, 0), (0, 0, 0, 2.0))
    sensors = front_pair()
    sg = rig.make(sensors, weights=W, auxiliary=1.0, attenuator_A=4.0, attenuator_source="manual")
    d = sg.update(
        Observation(0.0, rig.readings(sensors, 0.0, None), rig.robot(0.0), rig.planned_path())
    )
    assert d.reason == "clear" and d.info["cost"] == pytest.approx(2.0)
    assert d.override == pytest.approx(0.5)


def test_calibrate_attenuator_is_the_largest_cost() -> None:
    """A = max C over a run, skipping cycles without a cost; bad series raise."""
    assert calibrate_attenuator([None, 1.0, 3.5, 2.0]) == pytest.approx(3.5)
    for bad in ([], [None], [1.0, math.nan], [0.0, 0.0]):
        with pytest.raises(SafetyError):
            calibrate_attenuator(bad)


# ---------------------------------------------------------------- fail safe


def _fault_tamper(kind: str, at: float) -> Tamper:
    def tamper(t: float, r: dict[str, SensorReading]) -> dict[str, SensorReading]:
        if t < at - 1e-9:
            return r
        a = r["us_a"]
        if kind == "missing":
            del r["us_a"]
        elif kind == "stale":
            r["us_a"] = SensorReading("us_a", t - 0.15, a.ranges)
        elif kind == "nan":
            r["us_a"] = SensorReading("us_a", a.t, np.array([math.nan]))
        elif kind == "wrong_shape":
            r["us_a"] = SensorReading("us_a", a.t, np.array([2.0, 2.0]))
        elif kind == "inconsistent":
            r["us_a"] = SensorReading("us_a", a.t, np.array([0.05]))  # below min_range
        elif kind == "inconsistent_fix":  # circles that do not meet
            r["us_a"] = SensorReading("us_a", a.t, np.array([0.3]))
            r["us_b"] = SensorReading("us_b", r["us_b"].t, np.array([0.3]))
        elif kind == "outside_view":  # circles meet, but on the baseline, beside both sensors
            r["us_a"] = SensorReading("us_a", a.t, np.array([0.46]))
            r["us_b"] = SensorReading("us_b", r["us_b"].t, np.array([0.46]))
        return r

    return tamper


@pytest.mark.parametrize(
    ("kind", "reason"),
    [
        ("missing", "fault:missing"),
        ("stale", "fault:stale"),
        ("nan", "fault:nan"),
        ("wrong_shape", "fault:wrong_shape"),
        ("inconsistent", "fault:inconsistent"),
        ("inconsistent_fix", "fault:inconsistent_fix"),
        ("outside_view", "fault:inconsistent_fix"),
    ],
)
def test_a_bad_reading_or_fix_stops_the_robot_in_the_same_cycle(
    kind: str, reason: str, rig: Rig
) -> None:
    """From full speed, the first faulty cycle gives s = 0 with the fault's reason."""
    sensors = front_pair(noise_std=0.01)
    sg = rig.make(sensors, inconsistent_fix_override=0.0)
    at = 0.5
    out = rig.run(
        sg,
        sensors,
        lambda t: (3.0, 0.0),
        0.7,
        tamper=_fault_tamper(kind, at),
        rng=np.random.default_rng(2),
    )
    before = [d for t, d in out if t < at - 1e-9]
    after = [d for t, d in out if t >= at - 1e-9]
    assert all(d.override == 1.0 for d in before)
    assert all(d.override == 0.0 and d.reason == reason for d in after)
    assert sg.fault_stops == 1 and sg.protective_stops == 0


def test_a_fault_never_speeds_up_a_slowed_robot(rig: Rig) -> None:
    """Slowed by a near worker, a NaN reading drops s to 0 (not up)."""
    sensors = front_pair()
    sg = rig.make(sensors)
    out = rig.run(sg, sensors, lambda t: (1.5, 0.0), 0.6, tamper=_fault_tamper("nan", 0.3))
    slowed = [d.override for t, d in out if 0.1 < t < 0.3]
    assert slowed and max(slowed) < 1.0
    assert all(d.override == 0.0 for t, d in out if t >= 0.3)


def test_invalid_robot_state_or_path_stops(rig: Rig, robot_state) -> None:
    """A NaN tool position or a malformed planned path gives s = 0."""
    sensors = front_pair()
    sg = rig.make(sensors)
    readings = rig.readings(sensors, 0.0, (2.0, 0.0))
    bad = robot_state(0.0, tool_position=[np.nan, 0.0, 0.9])
    d = sg.update(Observation(0.0, readings, bad, rig.planned_path()))
    assert d.override == 0.0 and d.reason == "fault:invalid_robot_state"

    class NanPath(rig.planned_path):  # type: ignore[misc, name-defined]
        def tool_positions(self, dt: np.ndarray, path_speed: float | None = None) -> np.ndarray:
            return np.full((len(dt), 3), np.nan)

    class ShortPath(rig.planned_path):  # type: ignore[misc, name-defined]
        def link_segments(self, dt: np.ndarray, path_speed: float | None = None) -> np.ndarray:
            return super().link_segments(dt, path_speed)[:, :2]

    for path in (NanPath(), ShortPath()):
        d = sg.update(Observation(0.0, readings, rig.robot(0.0), path))
        assert d.override == 0.0 and d.reason == "fault:invalid_path"


def test_a_vanished_fix_is_held_then_released(rig: Rig) -> None:
    """Mid-approach one sensor loses the worker: the prediction is kept for hold_s, then dropped."""
    sensors = front_pair()
    sg = rig.make(sensors, hold_s=0.3, single_sensor_proximity=False)
    lost = 1.0
    bg_b = rig.background(sensors)["us_b"]

    def tamper(t: float, r: dict[str, SensorReading]) -> dict[str, SensorReading]:
        if t >= lost - 1e-9:
            r["us_b"] = SensorReading("us_b", r["us_b"].t, bg_b.copy())
        return r

    out = rig.run(sg, sensors, approach, 1.6, tamper=tamper)
    last_fix_t = lost - 0.05  # the last reading of us_b that saw the worker
    held = [(t, d) for t, d in out if lost <= t <= last_fix_t + 0.3 - 1e-9]
    assert held and all(d.reason == "predicted_collision" for _, d in held)
    assert all(d.override < 0.7 for _, d in held)
    assert sg.last_assessment is None or not sg.last_assessment.held
    assert sg.last_fix is not None and sg.last_fix.t == pytest.approx(last_fix_t)
    released = [d for t, d in out if t > last_fix_t + 0.3 + 1e-9]
    assert released and all(d.override == 1.0 and d.reason == "clear" for d in released)


def test_a_held_prediction_is_marked_as_held(rig: Rig) -> None:
    """While a vanished fix is held the assessment says so; a fresh fix clears the mark."""
    sensors = front_pair()
    sg = rig.make(sensors, hold_s=0.3, single_sensor_proximity=False)
    robot = rig.robot(0.0)
    sg.update(Observation(0.0, rig.readings(sensors, 0.0, (2.0, 0.0)), robot, rig.planned_path()))
    assert sg.last_assessment is not None and not sg.last_assessment.held
    empty = rig.readings(sensors, 0.1, None)
    sg.update(Observation(0.1, empty, rig.robot(0.1), rig.planned_path(0.0, 0.1)))
    assert sg.last_assessment is not None and sg.last_assessment.held
    empty = rig.readings(sensors, 0.31, None)
    d = sg.update(Observation(0.31, empty, rig.robot(0.31), rig.planned_path(0.0, 0.31)))
    assert sg.last_assessment is None and d.reason == "clear"


def test_a_single_seeing_sensor_bounds_the_distance(rig: Rig) -> None:
    """No fix, one sensor sees something close: x2 from its echo arc ('near_partial')."""
    sensors = front_pair()
    sg = rig.make(sensors)
    bg_b = rig.background(sensors)["us_b"]
    readings = {
        "us_a": rig.reading(sensors[0], 0.0, (1.3, 0.0)),
        "us_b": SensorReading("us_b", 0.0, bg_b),
    }
    d = sg.update(Observation(0.0, readings, rig.robot(0.0), rig.planned_path()))
    assert d.reason == "near_partial" and 0.0 < d.override < 1.0
    assert d.info["distance_m"] <= 1.3 - TOOL_X + 1e-6
    off = rig.make(sensors, single_sensor_proximity=False)
    d = off.update(Observation(0.0, readings, rig.robot(0.0), rig.planned_path()))
    assert d.reason == "clear" and d.override == 1.0


# ---------------------------------------------------------------- config


def test_config_validation_names_the_bad_value() -> None:
    """Invalid settings raise SafetyError with the received value and the valid choices."""
    with pytest.raises(SafetyError, match="horizon_s=-1"):
        PredictiveConfig(horizon_s=-1.0)
    with pytest.raises(SafetyError, match=r"robot_shape='hexagon'.*circle"):
        PredictiveConfig(robot_shape="hexagon")
    with pytest.raises(SafetyError, match=r"attenuator_source='paper'.*calibrated"):
        PredictiveConfig(attenuator_A=3.0)
    with pytest.raises(SafetyError, match="attenuator_source='guess'"):
        PredictiveConfig(attenuator_source="guess")
    with pytest.raises(SafetyError, match="weights and alpha"):
        PredictiveConfig(alpha=10.0, weights=((1.0,) * 4,) * 4)
    with pytest.raises(SafetyError, match="semidefinite"):
        PredictiveConfig(weights=((-1.0, 0, 0, 0), (0, 1.0, 0, 0), (0, 0, 1.0, 0), (0, 0, 0, 0)))
    with pytest.raises(SafetyError, match="distance_to='elbow'"):
        PredictiveConfig(distance_to="elbow")
    with pytest.raises(SafetyError, match="inconsistent_fix_override"):
        PredictiveConfig(inconsistent_fix_override=1.0)
    with pytest.raises(SafetyError, match="exceeds horizon_s"):
        PredictiveConfig(horizon_s=0.1, prediction_step_s=0.2)
    assert PredictiveConfig(alpha=50.0).weight_matrix()[2][2] == 50.0


def test_sensor_choice_is_validated(scanner_pair, stopping, rig: Rig) -> None:
    """Scanners cannot be used; stale_after_s below a sensor's period is rejected."""
    context = SafeguardContext(
        scanner_pair, stopping, {s.name: np.full(s.n_rays, np.inf) for s in scanner_pair}
    )
    with pytest.raises(SafetyError, match="one range per sensor"):
        PredictiveSafeguard(PredictiveConfig(sensors=("scan_a",)), context)
    with pytest.raises(SafetyError, match="no sensors to use"):
        PredictiveSafeguard(PredictiveConfig(), context)
    with pytest.raises(SafetyError, match="update period"):
        rig.make(front_pair(), stale_after_s=0.03)
    assert PredictiveConfig().stale_after_s >= 0.1
    sg = rig.make([*front_pair(), *rear_pair()], sensors=("us_c", "us_d"))
    assert sg.filter.sensor_names == ("us_c", "us_d")


@pytest.mark.parametrize("kind", ["inconsistent_fix", "outside_view"])
def test_an_inconsistent_fix_slows_the_robot_by_default(kind: str, rig: Rig) -> None:
    """By default ranges that give no consistent fix cap s at 0.5 in the same cycle, never 1."""
    sensors = front_pair(noise_std=0.01)
    sg = rig.make(sensors)
    at = 0.5
    out = rig.run(
        sg,
        sensors,
        lambda t: (3.0, 0.0),
        0.7,
        tamper=_fault_tamper(kind, at),
        rng=np.random.default_rng(2),
    )
    after = [d for t, d in out if t >= at - 1e-9]
    assert after and all(d.override <= 0.5 and d.reason == "inconsistent_fix" for d in after)
    assert any(d.override == 0.5 for d in after)  # the cap itself, for a far inconsistency


def test_an_inconsistent_fix_near_the_robot_slows_further(rig: Rig) -> None:
    """An inconsistent fix whose echo arcs come near the robot slows below the cap."""
    sensors = front_pair()
    sg = rig.make(sensors, inconsistent_fix_override=0.9)
    near = {
        "us_a": SensorReading("us_a", 0.0, np.array([2.75])),  # arcs ~0.5 m from the tool
        "us_b": SensorReading("us_b", 0.0, np.array([0.3])),
    }
    d = sg.update(Observation(0.0, near, rig.robot(0.0), rig.planned_path()))
    assert d.reason == "inconsistent_fix"
    assert d.override < 0.9
    assert d.info["distance_m"] is not None and d.info["distance_m"] < 1.0


# ---------------------------------------------------------------- the PFL floor


def _pfl(
    rig: Rig, layout: Sequence[SensorSpec], energy_j: float = 10.0, **settings: object
) -> PredictiveSafeguard:
    """A predictive safeguard with pfl on a context that knows the robot's kinetic energy
    (``energy_j``) and link heights (0.73-1.24 m: no head reachable)."""
    context = SafeguardContext(
        list(layout),
        rig.stopping,
        rig.background(layout),
        robot_kinetic_energy_j=energy_j,
        robot_height_band_m=(0.73, 1.24),
    )
    config = PredictiveConfig(pfl=True, **settings)  # type: ignore[arg-type]
    return PredictiveSafeguard(config, context)


def test_pfl_raises_a_predicted_collision_stop_to_the_floor_cycle_by_cycle(rig: Rig) -> None:
    """The straight approach that stops plain predictive: with pfl every cycle's override is
    max(plain, floor) (reason pfl_floor where raised), never 0, and no protective stop."""
    sensors = front_pair()
    plain, pfl = rig.make(sensors), _pfl(rig, sensors)
    floor = pfl.pfl.override  # type: ignore[union-attr]
    assert 0.0 < floor < 1.0
    out_plain = rig.run(plain, sensors, approach, 2.2)
    out_pfl = rig.run(pfl, sensors, approach, 2.2)
    assert any(d.override == 0.0 for _, d in out_plain)
    for (_, a), (_, b) in zip(out_plain, out_pfl, strict=True):
        assert b.override == max(a.override, floor)
        assert (b.reason == "pfl_floor") == (a.override < floor)
        assert b.info["pfl_floor"] == floor
    assert pfl.protective_stops == 0


def test_pfl_keeps_faults_and_inconsistent_fixes_as_they_are(rig: Rig) -> None:
    """With pfl (a light robot: the floor is 1) a NaN reading still stops (fault:nan) and an
    inconsistent fix still caps at the plain value: the floor lifts only the cost's
    slow-downs."""
    sensors = front_pair(noise_std=0.01)
    light = _pfl(rig, sensors, energy_j=0.05, pfl_clamping=False)
    assert light.pfl is not None and light.pfl.override == 1.0
    for kind, reason in (("nan", "fault:nan"), ("inconsistent_fix", "inconsistent_fix")):
        runs = []
        for sg in (rig.make(sensors), _pfl(rig, sensors, energy_j=0.05, pfl_clamping=False)):
            runs.append(
                rig.run(
                    sg,
                    sensors,
                    lambda t: (1.2, 0.0),
                    0.7,
                    tamper=_fault_tamper(kind, 0.5),
                    rng=np.random.default_rng(2),
                )
            )
        for (t, a), (_, b) in zip(*runs, strict=True):
            if t >= 0.5 - 1e-9:
                assert b.reason == a.reason == reason
                assert b.override == a.override < 1.0
    near = {  # echo arcs ~0.5 m from the tool: slowed below the cap by their distance
        "us_a": SensorReading("us_a", 0.0, np.array([2.75])),
        "us_b": SensorReading("us_b", 0.0, np.array([0.3])),
    }
    obs = Observation(0.0, near, rig.robot(0.0), rig.planned_path())
    a = rig.make(sensors, inconsistent_fix_override=0.9).update(obs)
    b = _pfl(rig, sensors, 0.05, pfl_clamping=False, inconsistent_fix_override=0.9).update(obs)
    assert a.reason == b.reason == "inconsistent_fix"
    assert b.override == a.override < 0.9
