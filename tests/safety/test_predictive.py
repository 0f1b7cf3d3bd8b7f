"""The predictive safeguard: localization, prediction, collision model, cost gating, fail safe."""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence

import numpy as np
import pytest
from safety.predictive import (
    PAPER_ATTENUATOR_A,
    PredictiveConfig,
    PredictiveSafeguard,
    calibrate_attenuator,
)

from safety.base import Decision, RobotState, SafeguardContext, SensorReading, SensorSpec
from safety.errors import SafetyError
from safety.perception import column_points, oracle_perception
from safety.prediction import estimate_motion
from tests.safety.test_perception import cast, scanner_pair, stopping

BODY = 0.15  # worker column radius seen by the range sensors [m]
SHELF = (-1.0, 0.0, 0.2)  # a fixture behind the robot, in the empty-cell reference
SHELF_BACK = (4.0, 0.0, 0.2)  # a fixture in front, seen by the rear pair
CYCLE_HZ = 100
PAPER_MOTION = {"smoothing_s": 0.0, "acceleration_deadband_mps2": 0.0, "acceleration_time_s": 10.0}
"""The paper's plain eqs 7-8 prediction (no smoothing, no deadband, acceleration all along)."""
TOOL_X = 0.55  # tool of the SCARA pointing along +x [m]
OVERLAP_X = TOOL_X + 0.15 + 0.25  # worker centre x where the default areas first overlap [m]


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
    """A horizontal ultrasonic cone (a fan of ``n_rays``) at height z aimed at ``aim_xy``."""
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


def fixtures() -> list[tuple[float, float, float]]:
    return [SHELF, SHELF_BACK]


def echo(spec: SensorSpec, worker_xy: Sequence[float] | None) -> float:
    """The nearest echo over the cone [m] (inf: none) with the worker as a column of radius BODY."""
    cols = fixtures() + ([] if worker_xy is None else [(worker_xy[0], worker_xy[1], BODY)])
    return float(cast(spec, cols).min())


def background(sensors: Sequence[SensorSpec]) -> dict[str, np.ndarray]:
    return {s.name: np.array([echo(s, None)]) for s in sensors}


def reading(
    spec: SensorSpec,
    t: float,
    worker_xy: Sequence[float] | None,
    rng: np.random.Generator | None = None,
) -> SensorReading:
    r = echo(spec, worker_xy)
    if rng is not None and spec.noise_std > 0.0 and math.isfinite(r):
        r += float(rng.normal(0.0, spec.noise_std))
    return SensorReading(spec.name, t, np.array([r]))


def scara_geometry(angle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tool positions (n, 3) and link segments (n, 3, 2, 3) of the test SCARA at arm angles."""
    ang = np.atleast_1d(np.asarray(angle, dtype=float))
    c, s = np.cos(ang), np.sin(ang)
    z = np.full_like(ang, 0.9)
    base = np.stack([np.zeros_like(ang), np.zeros_like(ang), z], axis=1)
    elbow = np.stack([0.325 * c, 0.325 * s, z], axis=1)
    tip = np.stack([0.55 * c, 0.55 * s, z], axis=1)
    down, up = np.array([0.0, 0.0, 0.3]), np.array([0.0, 0.0, 0.1])
    segs = np.stack(
        [
            np.stack([base, elbow], 1),
            np.stack([elbow, tip], 1),
            np.stack([tip - down, tip + up], 1),
        ],
        axis=1,
    )
    return tip - down, segs


RADII = np.array([0.06, 0.05, 0.02])


class ScaraPath:
    """Planned path of the test SCARA: arm angle ``angle_of(tau)``, path time ``tau`` now.

    Honours ``path_speed`` like the cell's view (default: the current path speed) and records
    the path speeds it was asked for.
    """

    def __init__(
        self, angle_of: Callable[[np.ndarray], np.ndarray], tau: float, path_speed: float
    ) -> None:
        self.angle_of, self.tau, self.path_speed = angle_of, tau, path_speed
        self.asked: list[float | None] = []

    def _angles(self, dt: np.ndarray, path_speed: float | None) -> np.ndarray:
        self.asked.append(path_speed)
        s = self.path_speed if path_speed is None else path_speed
        return self.angle_of(self.tau + s * np.asarray(dt, dtype=float))

    def tool_positions(self, dt: np.ndarray, path_speed: float | None = None) -> np.ndarray:
        return scara_geometry(self._angles(dt, path_speed))[0]

    def link_segments(self, dt: np.ndarray, path_speed: float | None = None) -> np.ndarray:
        return scara_geometry(self._angles(dt, path_speed))[1]


def still(angle: float = 0.0) -> Callable[[np.ndarray], np.ndarray]:
    return lambda tau: np.full_like(np.asarray(tau, dtype=float), angle)


def robot_at(t: float, angle: float, path_speed: float = 1.0) -> RobotState:
    tool, segs = scara_geometry(np.array([angle]))
    return RobotState(
        t=t,
        q=np.zeros(4),
        qd=np.zeros(4),
        path_speed=path_speed,
        tool_position_in_world=tool[0],
        tool_speed=1.0,
        link_segments_in_world=segs[0],
        link_radii=RADII,
        link_speeds=np.array([0.5, 1.0, 1.0]),
    )


def make(sensors: Sequence[SensorSpec], **settings: object) -> PredictiveSafeguard:
    context = SafeguardContext(list(sensors), stopping(), background(sensors))
    return PredictiveSafeguard(PredictiveConfig(**settings), context)  # type: ignore[arg-type]


def run(
    sg: PredictiveSafeguard,
    sensors: Sequence[SensorSpec],
    worker: Callable[[float], Sequence[float] | None],
    t_end: float,
    *,
    angle_of: Callable[[np.ndarray], np.ndarray] | None = None,
    rng: np.random.Generator | None = None,
    tamper: Callable[[float, dict[str, SensorReading]], dict[str, SensorReading]] | None = None,
) -> list[tuple[float, Decision]]:
    """Closed-form episode at 100 Hz: sensors fire on their own schedule, the robot at 1.0."""
    angle_of = angle_of or still()
    readings: dict[str, SensorReading] = {}
    out = []
    for k in range(round(t_end * CYCLE_HZ) + 1):
        t = k / CYCLE_HZ
        for s in sensors:
            if k % round(CYCLE_HZ / s.rate_hz) == 0:
                readings[s.name] = reading(s, t, worker(t), rng)
        given = tamper(t, dict(readings)) if tamper else readings
        angle = float(angle_of(np.array([t]))[0])
        d = sg.update(t, given, robot_at(t, angle), ScaraPath(angle_of, t, 1.0))
        out.append((t, d))
    return out


def approach(t: float) -> tuple[float, float]:
    """Worker walking at 1 m/s along the x axis straight at the tool, from x = 3 m."""
    return (3.0 - t, 0.0)


# ---------------------------------------------------------------- localization


def test_two_sensors_recover_a_known_position_and_pick_the_root_in_front() -> None:
    """Noise-free ranges from two sensors give the worker centre within 5 mm, not its mirror."""
    sensors = front_pair()
    sg = make(sensors)
    for true in [(2.5, 0.0), (2.0, 0.15), (1.6, -0.1)]:
        sg2 = make(sensors)
        readings = {s.name: reading(s, 0.0, true) for s in sensors}
        sg2.update(0.0, readings, robot_at(0.0, 0.0), ScaraPath(still(), 0.0, 1.0))
        assert sg2.last_fix is not None
        assert np.allclose(sg2.last_fix.position, true, atol=5e-3)
        assert sg2.last_fix.sensors == ("us_a", "us_b")
    # the mirror root across the baseline (x = 4) lies behind the sensors
    assert sg.settings()["derived"]["sensors"] == ["us_a", "us_b"]  # type: ignore[index]


def test_three_sensors_locate_by_least_squares() -> None:
    """With three seeing sensors the least-squares fix is the worker centre."""
    sensors = [*front_pair(), ultrasonic("us_e", (3.8, 1.4), (1.5, 0.0))]
    sg = make(sensors)
    true = (2.2, 0.05)
    readings = {s.name: reading(s, 0.0, true) for s in sensors}
    sg.update(0.0, readings, robot_at(0.0, 0.0), ScaraPath(still(), 0.0, 1.0))
    assert sg.last_fix is not None and len(sg.last_fix.sensors) == 3
    assert np.allclose(sg.last_fix.position, true, atol=5e-3)
    assert sg.last_fix.residual < 5e-3


def test_a_body_only_partly_in_a_cone_gives_no_fix_and_no_fault() -> None:
    """Centre outside one cone, body edge inside: the biased range is not used, s = 1."""
    sensors = front_pair()
    sg = make(sensors)
    true = (2.85, 0.0)  # us_b's cone edge passes ~0.05 m from the centre
    readings = {s.name: reading(s, 0.0, true) for s in sensors}
    assert all(r.ranges[0] < 4.0 for r in readings.values())  # both sensors hear an echo
    d = sg.update(0.0, readings, robot_at(0.0, 0.0), ScaraPath(still(), 0.0, 1.0))
    assert sg.last_fix is None
    assert d.override == 1.0 and not d.reason.startswith("fault")


# ---------------------------------------------------------------- prediction


def test_motion_estimate_is_the_corrected_backward_difference_and_prediction_is_eq_6() -> None:
    """Even fixes: v, a equal safety.prediction's; the prediction is P0 + v τ + a τ²/2."""
    sg = make(front_pair(), **PAPER_MOTION, difference_dt_s=0.1)
    robot = robot_at(0.0, 0.0)

    def p(t: float) -> np.ndarray:
        return np.array([3.0 - 0.8 * t - 0.25 * t * t, 0.2 + 0.3 * t])

    times = [0.0, 0.05, 0.1, 0.15, 0.2]
    for t in times:
        seen = oracle_perception(t, column_points(p(t), 0.1, 1.0))
        sg.decide(t, seen, robot, ScaraPath(still(), t, 1.0))
    est = sg.motion_estimate()
    ref = estimate_motion(np.array([p(0.0), p(0.1), p(0.2)]), 0.1)
    assert est is not None
    assert np.allclose(est.velocity, ref.velocity) and np.allclose(
        est.acceleration, ref.acceleration
    )
    assert np.allclose(est.acceleration, [-0.5, 0.0])
    lag = 0.03
    pred = sg.predict(0.2 + lag)
    assert np.allclose(pred, ref.at(lag + sg._dt), atol=1e-12)


def test_acceleration_and_predicted_speed_are_capped() -> None:
    """A jerky history gives |a| <= cap and no predicted speed above max_speed_mps."""
    sg = make(
        front_pair(),
        **PAPER_MOTION,
        difference_dt_s=0.05,
        max_acceleration_mps2=2.0,
        max_speed_mps=1.5,
    )
    robot = robot_at(0.0, 0.0)
    for t, x in [(0.0, 3.0), (0.05, 3.0), (0.1, 2.9)]:  # 40 m/s² by the raw difference
        sg.decide(
            t,
            oracle_perception(t, column_points((x, 0.0), 0.1, 1.0)),
            robot,
            ScaraPath(still(), t, 1.0),
        )
    est = sg.motion_estimate()
    assert est is not None
    assert np.hypot(*est.acceleration) == pytest.approx(2.0)
    pred = sg.predict(0.1)
    speeds = np.hypot(*np.diff(pred, axis=0).T) / np.diff(sg._dt)
    assert speeds.max() <= 1.5 + 1e-9


def test_with_fewer_than_three_fixes_the_prediction_is_constant_velocity_or_position() -> None:
    """One fix: the worker stays put; two fixes: straight line at the measured velocity."""
    sg = make(front_pair(), **PAPER_MOTION, difference_dt_s=0.1)
    robot = robot_at(0.0, 0.0)
    sg.decide(
        0.0,
        oracle_perception(0.0, column_points((3.0, 0.0), 0.1, 1.0)),
        robot,
        ScaraPath(still(), 0.0, 1.0),
    )
    assert np.allclose(sg.predict(0.0), [3.0, 0.0])
    sg.decide(
        0.1,
        oracle_perception(0.1, column_points((2.9, 0.0), 0.1, 1.0)),
        robot,
        ScaraPath(still(), 0.1, 1.0),
    )
    pred = sg.predict(0.1)
    assert np.allclose(pred[:, 0], 2.9 - sg._dt) and np.allclose(pred[:, 1], 0.0)


# ---------------------------------------------------------------- closed loop behaviour


def test_worker_walking_at_the_tool_gets_right_time_to_impact_and_a_stop_before_contact() -> None:
    """Straight approach at 1 m/s: t_c - t = (x - 0.95)/1; s falls monotonically, 0 before it."""
    sensors = front_pair()
    sg = make(sensors)
    out = run(sg, sensors, approach, 2.2)
    t_overlap = 3.0 - OVERLAP_X
    checked = 0
    prev = 1.0
    t_stop = None
    for t, d in out:
        if t >= 0.35 and t < t_overlap:
            assert d.reason == "predicted_collision", (t, d)
            assert d.time_to_impact_s is not None
            assert d.time_to_impact_s == pytest.approx(t_overlap - t, abs=0.025)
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


def test_noisy_sensors_still_stop_the_robot_before_contact() -> None:
    """1 cm range noise (seeded): the override reaches 0 before the areas overlap and stays 0."""
    sensors = front_pair(noise_std=0.01)
    sg = make(sensors)
    out = run(sg, sensors, approach, 2.2, rng=np.random.default_rng(7))
    t_overlap = 3.0 - OVERLAP_X
    stops = [t for t, d in out if d.override == 0.0]
    assert stops and stops[0] < t_overlap - 0.25
    assert all(d.override == 0.0 for t, d in out if stops[0] <= t <= t_overlap)
    assert not any(d.reason.startswith("fault") for _, d in out)


def sweep(tau: np.ndarray) -> np.ndarray:
    """The arm swings on the +x side, ±60 degrees, period 4 s."""
    return np.radians(60.0) * np.sin(2.0 * math.pi * np.asarray(tau, dtype=float) / 4.0)


def test_worker_crossing_behind_the_working_arm_leaves_full_speed() -> None:
    """Crossing 1.6 m behind the base while the arm works in front: paths never meet, s = 1."""
    sensors = rear_pair(noise_std=0.01)
    sg = make(sensors)

    def cross(t: float) -> tuple[float, float]:
        return (-1.6, -0.5 + 1.2 * t)

    out = run(sg, sensors, cross, 0.8, angle_of=sweep, rng=np.random.default_rng(11))
    assert sum(d.reason == "clear" for _, d in out) == len(out)
    assert all(d.override == 1.0 for _, d in out)
    assert sg.last_fix is not None  # the worker was located, not unseen
    assert sg.protective_stops == 0


def test_far_standing_worker_leaves_full_speed() -> None:
    """A worker standing 2 m from the tool, noisy sensors: s = 1 every cycle."""
    sensors = front_pair(noise_std=0.01)
    sg = make(sensors)
    out = run(sg, sensors, lambda t: (2.6, 0.1), 3.0, angle_of=sweep, rng=np.random.default_rng(5))
    assert all(d.override == 1.0 and d.reason == "clear" for _, d in out)
    assert sg.last_fix is not None


def test_empty_cell_is_clear() -> None:
    """Nobody in front of the sensors: s = 1, reason 'clear', no distance."""
    sensors = front_pair(noise_std=0.01)
    out = run(make(sensors), sensors, lambda t: None, 0.5, rng=np.random.default_rng(1))
    assert all(d.override == 1.0 and d.reason == "clear" and d.distance_m is None for _, d in out)


def test_same_inputs_give_the_same_decisions() -> None:
    """Two safeguards fed the same seeded episode decide identically."""
    sensors = front_pair(noise_std=0.01)
    a = run(make(sensors), sensors, approach, 1.5, rng=np.random.default_rng(3))
    b = run(make(sensors), sensors, approach, 1.5, rng=np.random.default_rng(3))
    assert a == b


# ---------------------------------------------------------------- collision model and cost


def oracle_step(
    sg: PredictiveSafeguard,
    t: float,
    worker_xy: Sequence[float] | np.ndarray,
    *,
    angle: float = 0.0,
    path: ScaraPath | None = None,
    path_speed: float = 1.0,
) -> Decision:
    seen = oracle_perception(t, column_points(worker_xy, 0.1, 1.0))
    return sg.decide(
        t, seen, robot_at(t, angle, path_speed), path or ScaraPath(still(angle), t, 1.0)
    )


def test_stationary_worker_inside_the_monitored_distance_costs_only_x2() -> None:
    """No predicted overlap: D <= R_e gives s = 1 - x2²/A ('near'); D > R_e gives s = 1."""
    sg = make(front_pair(), monitored_distance_m=1.0)
    for k in range(3):
        d = oracle_step(sg, 0.1 * k, (TOOL_X + 0.8, 0.3))
    D = math.hypot(0.8, 0.3)
    assert d.reason == "near" and d.distance_m == pytest.approx(D)
    assert d.override == pytest.approx(1.0 - (1.0 / (D + math.pi / 40)) ** 2 / PAPER_ATTENUATOR_A)
    sg = make(front_pair(), monitored_distance_m=0.8)
    for k in range(3):
        d = oracle_step(sg, 0.1 * k, (TOOL_X + 0.8, 0.3))
    assert d.reason == "clear" and d.override == 1.0 and d.cost == 0.0


def test_links_are_part_of_the_collision_model_when_enabled() -> None:
    """A worker walking at the elbow, away from the tool: a link hit only with include_links."""
    results = {}
    for links in (True, False):
        sg = make(front_pair(), include_links=links)
        for k in range(5):
            d = oracle_step(sg, 0.05 * k, (0.1, 1.2 - 0.05 * k))  # 1 m/s towards arm 1
        results[links] = (d, sg.last_assessment)
    d, a = results[True]
    assert d.reason == "predicted_collision" and a is not None and a.part == "link0"
    # centre reaches 0.06 + 0.25 of arm 1 (y = 0.31) from y = 1.0 at 1 m/s
    assert d.time_to_impact_s == pytest.approx(0.69, abs=0.021)
    d, a = results[False]
    assert d.reason != "predicted_collision" and a is not None and not a.impact


def test_a_stopped_robot_is_judged_at_nominal_timing_so_it_does_not_restart_into_the_worker() -> (
    None
):
    """Path speed 0 and a worker ahead on the path: predicted collision at nominal timing."""
    sg = make(front_pair())
    angle_of = sweep
    tau = 0.0  # arm at 0 rad, swinging towards +y at 1.6 rad/s nominal
    ahead = 0.55 * np.array([math.cos(1.0), math.sin(1.0)])
    for k in range(3):
        path = ScaraPath(angle_of, tau, 0.0)  # stopped: current-timing look-ahead is frozen
        d = oracle_step(sg, 0.05 * k, ahead, angle=0.0, path=path, path_speed=0.0)
    assert path.asked and all(s == 1.0 for s in path.asked)
    assert d.reason == "predicted_collision" and d.override == 0.0
    # the current timing (what the safeguard deliberately does not use) sees no overlap
    frozen = path.tool_positions(sg._dt)[:, :2]
    assert np.all(np.hypot(*(frozen - ahead).T) > 0.4)


def test_cost_uses_the_configured_weights_and_attenuator() -> None:
    """C = X W Xᵀ with any W; s = 1 - C/A with a calibrated A, recorded in the settings."""
    W = ((2.0, 0.0, 0.0, 0.0), (0.0, 3.0, 0.0, 0.0), (0.0, 0.0, 50.0, 0.0), (0.0, 0.0, 0.0, 0.0))
    sg = make(front_pair(), weights=W, attenuator_A=20.0, attenuator_source="calibrated")
    for k in range(3):
        d = oracle_step(sg, 0.05 * k, (TOOL_X + 0.6, 0.0))
    D = 0.6
    assert d.reason == "near"
    assert d.cost == pytest.approx(3.0 / (D + math.pi / 40) ** 2)
    assert d.cost is not None and d.override == pytest.approx(1.0 - d.cost / 20.0)
    settings = sg.settings()
    json.dumps(settings, allow_nan=False)
    assert settings["attenuator_source"] == "calibrated" and settings["attenuator_A"] == 20.0


def test_calibrate_attenuator_is_the_largest_cost() -> None:
    """A = max C over a run, skipping cycles without a cost; bad series raise."""
    assert calibrate_attenuator([None, 1.0, 3.5, 2.0]) == pytest.approx(3.5)
    for bad in ([], [None], [1.0, math.nan], [0.0, 0.0]):
        with pytest.raises(SafetyError):
            calibrate_attenuator(bad)


# ---------------------------------------------------------------- fail safe


def _fault_tamper(
    kind: str, at: float
) -> Callable[[float, dict[str, SensorReading]], dict[str, SensorReading]]:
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
def test_a_bad_reading_or_fix_stops_the_robot_in_the_same_cycle(kind: str, reason: str) -> None:
    """From full speed, the first faulty cycle gives s = 0 with the fault's reason."""
    sensors = front_pair(noise_std=0.01)
    sg = make(sensors, inconsistent_fix_override=0.0)
    at = 0.5
    out = run(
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


def test_a_fault_never_speeds_up_a_slowed_robot() -> None:
    """Slowed by a near worker, a NaN reading drops s to 0 (not up)."""
    sensors = front_pair()
    sg = make(sensors)
    out = run(sg, sensors, lambda t: (1.5, 0.0), 0.6, tamper=_fault_tamper("nan", 0.3))
    slowed = [d.override for t, d in out if 0.1 < t < 0.3]
    assert slowed and max(slowed) < 1.0
    assert all(d.override == 0.0 for t, d in out if t >= 0.3)


def test_invalid_robot_state_or_path_stops() -> None:
    """A NaN tool position or a malformed planned path gives s = 0."""
    sensors = front_pair()
    sg = make(sensors)
    readings = {s.name: reading(s, 0.0, (2.0, 0.0)) for s in sensors}
    bad = robot_at(0.0, 0.0)
    bad = RobotState(**{**bad.__dict__, "tool_position_in_world": np.array([np.nan, 0.0, 0.9])})
    d = sg.update(0.0, readings, bad, ScaraPath(still(), 0.0, 1.0))
    assert d.override == 0.0 and d.reason == "fault:invalid_robot_state"

    class NanPath(ScaraPath):
        def tool_positions(self, dt: np.ndarray, path_speed: float | None = None) -> np.ndarray:
            return np.full((len(dt), 3), np.nan)

    d = sg.update(0.0, readings, robot_at(0.0, 0.0), NanPath(still(), 0.0, 1.0))
    assert d.override == 0.0 and d.reason == "fault:invalid_path"


def test_a_vanished_fix_is_held_then_released() -> None:
    """Mid-approach one sensor loses the worker: the prediction is kept for hold_s, then dropped."""
    sensors = front_pair()
    sg = make(sensors, hold_s=0.3, single_sensor_proximity=False)
    lost = 1.0
    bg_b = background(sensors)["us_b"]

    def tamper(t: float, r: dict[str, SensorReading]) -> dict[str, SensorReading]:
        if t >= lost - 1e-9:
            r["us_b"] = SensorReading("us_b", r["us_b"].t, bg_b.copy())
        return r

    out = run(sg, sensors, approach, 1.6, tamper=tamper)
    last_fix_t = lost - 0.05  # the last reading of us_b that saw the worker
    held = [(t, d) for t, d in out if lost <= t <= last_fix_t + 0.3 - 1e-9]
    assert held and all(d.reason == "predicted_collision" for _, d in held)
    assert all(d.override < 0.7 for _, d in held)
    assert sg.last_fix is not None and sg.last_fix.t == pytest.approx(last_fix_t)
    released = [d for t, d in out if t > last_fix_t + 0.3 + 1e-9]
    assert released and all(d.override == 1.0 and d.reason == "clear" for d in released)


def test_a_single_seeing_sensor_bounds_the_distance() -> None:
    """No fix, one sensor sees something close: x2 from its echo arc ('near_partial')."""
    sensors = front_pair()
    sg = make(sensors)
    bg_b = background(sensors)["us_b"]
    readings = {
        "us_a": reading(sensors[0], 0.0, (1.3, 0.0)),
        "us_b": SensorReading("us_b", 0.0, bg_b),
    }
    d = sg.update(0.0, readings, robot_at(0.0, 0.0), ScaraPath(still(), 0.0, 1.0))
    assert d.reason == "near_partial" and 0.0 < d.override < 1.0
    assert d.distance_m is not None and d.distance_m <= 1.3 - TOOL_X + 1e-6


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
    assert PredictiveConfig(alpha=50.0).weight_matrix()[2][2] == 50.0


def test_sensor_choice_is_validated() -> None:
    """Scanners cannot be used; stale_after_s below a sensor's period is rejected."""
    scanners = scanner_pair()
    context = SafeguardContext(
        scanners, stopping(), {s.name: np.full(s.n_rays, np.inf) for s in scanners}
    )
    with pytest.raises(SafetyError, match="one range per sensor"):
        PredictiveSafeguard(PredictiveConfig(sensors=("scan_a",)), context)
    with pytest.raises(SafetyError, match="no sensors to use"):
        PredictiveSafeguard(PredictiveConfig(), context)
    with pytest.raises(SafetyError, match="update period"):
        make(front_pair(), stale_after_s=0.03)
    assert PredictiveConfig().stale_after_s >= 0.1


@pytest.mark.parametrize("kind", ["inconsistent_fix", "outside_view"])
def test_an_inconsistent_fix_slows_the_robot_by_default(kind: str) -> None:
    """By default ranges that give no consistent fix cap s at 0.5 in the same cycle, never 1."""
    sensors = front_pair(noise_std=0.01)
    sg = make(sensors)
    at = 0.5
    out = run(
        sg,
        sensors,
        lambda t: (3.0, 0.0),
        0.7,
        tamper=_fault_tamper(kind, at),
        rng=np.random.default_rng(2),
    )
    after = [d for t, d in out if t >= at - 1e-9]
    assert after and all(d.override <= 0.5 and d.reason == "inconsistent_fix" for d in after)
