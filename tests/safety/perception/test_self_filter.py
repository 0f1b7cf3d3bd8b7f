"""The self-filter (fenceless.safety.perception.self_filter): the robot's own echoes removed by
its known pose at each reading's time, and nothing more than its stated tubes and margins."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation

from fenceless.safety import jit
from fenceless.safety.geometry import segment_distances
from fenceless.safety.perception.foreground import ForegroundFilter, Perception
from fenceless.safety.perception.self_filter import (
    BALL_GROWTH_M,
    SelfFilter,
    _far_from,
    beam_pyramid,
    capsule_balls,
    nearest_ball_range_in_pyramid,
    nearest_ball_range_on_rays,
)
from fenceless.safety.robot import RobotState
from fenceless.safety.sensing import SensorReading, SensorSpec
from fenceless.safety.stopping import StoppingBehaviour

ARM_Z = 0.9  # the synthetic SCARA's arm plane [m] (tests/conftest.py)


def arm_scanner() -> SensorSpec:
    """A 181-ray scanner in the arm's plane at (0.3, -1.2), looking along +y across arm 1."""
    a = math.pi / 2 + np.radians(np.linspace(-45.0, 45.0, 181))
    return SensorSpec(
        "scan_arm",
        "scanner",
        np.array([0.3, -1.2, ARM_Z]),
        np.stack([np.cos(a), np.sin(a), np.zeros(a.size)], axis=1),
        0.05,
        5.0,
        25.0,
    )


def arm_ultrasonic() -> SensorSpec:
    """A nearest-echo pyramid (30 x 10 degrees) at (0.3, -1.5) looking along +y across arm 1."""
    R = Rotation.from_euler("z", 90, degrees=True).as_matrix()
    return SensorSpec(
        "us_arm",
        "ultrasonic",
        np.array([0.3, -1.5, ARM_Z]),
        np.array([R[:, 0]]),
        0.2,
        7.0,
        40.0,
        nearest_echo=True,
        R_world_sensor=R,
        beam_half_angles_rad=(math.radians(15.0), math.radians(5.0)),
    )


def perception(spec: SensorSpec, t_read: float, points: np.ndarray) -> Perception:
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    return Perception(
        points,
        np.zeros(points.shape[0], dtype=np.intp),
        (spec.name,),
        (),
        t_read,
        reading_times={spec.name: t_read},
    )


def self_filter(spec: SensorSpec, stopping: StoppingBehaviour, margin: float = 0.05):
    return SelfFilter(
        [spec],
        margin,
        max_point_speed_mps=stopping.max_point_speed,
        max_path_acceleration=stopping.max_path_acceleration,
    )


def arm1_front_points(state: RobotState, xs: np.ndarray) -> np.ndarray:
    """Points on arm 1's capsule surface facing the scanner (y = -radius), at x = xs."""
    r = float(state.link_radii[0])
    return np.stack([xs, np.full_like(xs, -r), np.full_like(xs, ARM_Z)], axis=1)


# ------------------------------------------------------------------------------ geometry


def test_capsule_balls_cover_the_capsule_and_stick_out_at_most_the_growth() -> None:
    """Every point of a capsule is in some ball; no ball point is farther than radius + growth
    from the axis (random capsules, radius 0 included)."""
    rng = np.random.default_rng(0)
    for r in (0.0, 0.02, 0.08, 0.3):
        a, b = rng.normal(size=3), rng.normal(size=3)
        c, rho = capsule_balls(np.array([[a, b]]), np.array([r]))
        s = rng.uniform(0, 1, 2000)[:, None]
        v = rng.normal(size=(2000, 3))
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        inside = a + s * (b - a) + v * r * rng.uniform(0, 1, (2000, 1)) ** (1 / 3)
        d = np.linalg.norm(inside[:, None] - c[None], axis=2) - rho[None]
        assert (d.min(axis=1) <= 1e-12).all()
        u = (b - a) / np.linalg.norm(b - a)
        # the farthest point of each ball from the axis line is centre + rho (perpendicular)
        assert np.all(rho <= r + BALL_GROWTH_M + 1e-15)
        assert np.allclose(np.cross(c - a, u), 0.0, atol=1e-12)


def _random_pyramid(rng: np.random.Generator, spec: SensorSpec) -> tuple[np.ndarray, tuple]:
    """A ranger with ``spec``'s beam at the origin, turned at random: its rotation and its
    beam pyramid (normals, edges)."""
    R = Rotation.random(random_state=rng).as_matrix()
    s = SensorSpec(
        "p", "ultrasonic", np.zeros(3), R[:, :1].T, 0.2, 7.0, 40.0, nearest_echo=True,
        R_world_sensor=R, beam_half_angles_rad=spec.beam_half_angles_rad,
    )  # fmt: skip
    pyramid = beam_pyramid(s)
    assert pyramid is not None
    return R, pyramid


def test_nearest_ball_range_in_a_pyramid_matches_a_generic_qp_solver() -> None:
    """Random balls in front of a random pyramid: the closed form equals SLSQP's minimum."""
    rng = np.random.default_rng(1)
    spec = arm_ultrasonic()
    compared = 0
    for _ in range(200):
        R, pyramid = _random_pyramid(rng, spec)
        normals, edges = pyramid
        c = R @ np.array([rng.uniform(0.3, 3.0), *rng.normal(scale=0.4, size=2)])
        rho = rng.uniform(0.02, 0.4)
        got = nearest_ball_range_in_pyramid(normals, edges, c[None], np.array([rho]))
        cons = [{"type": "ineq", "fun": lambda p, n=n: n @ p} for n in normals]
        cons.append({"type": "ineq", "fun": lambda p, c=c, rho=rho: rho**2 - np.sum((p - c) ** 2)})
        res = minimize(lambda p: np.sum(p * p), c, constraints=cons, method="SLSQP",
                       options={"ftol": 1e-14, "maxiter": 500})  # fmt: skip
        if res.success and all(np.min(k["fun"](res.x)) > -1e-7 for k in cons):
            compared += 1
            assert got == pytest.approx(math.sqrt(res.fun), abs=1e-5)
    assert compared >= 40


def test_nearest_ball_range_on_rays_is_the_first_entry() -> None:
    """Along rays: the nearest entry; 0 from inside a ball; inf when every ball is missed."""
    D = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    c, r = np.array([[2.0, 0.0, 0.0], [0.0, 3.0, 0.0]]), np.array([0.5, 0.25])
    assert nearest_ball_range_on_rays(D, c, r) == pytest.approx(1.5)
    assert nearest_ball_range_on_rays(D, c - [[2.0, 0.0, 0.0], [0, 0, 0]], r) == 0.0
    assert nearest_ball_range_on_rays(-D, c, r) == math.inf


# ------------------------------------------------------------------------------ the filter


def test_scanner_echoes_off_the_arm_are_removed_and_a_worker_beside_it_is_kept(
    stopping, robot_state, planned_path
) -> None:
    """A scanner in the arm's plane: points on arm 1 go, a leg column 0.3 m off it stays."""
    spec, state = arm_scanner(), robot_state(0.0)
    arm = arm1_front_points(state, np.linspace(0.05, 0.3, 6))
    worker = np.array([[0.3, -0.4, ARM_Z], [0.32, -0.41, ARM_Z]])
    sf = self_filter(spec, stopping)
    out = sf(0.0, perception(spec, 0.0, np.concatenate([arm, worker])), state, planned_path())
    np.testing.assert_array_equal(out.points_in_world, worker)
    assert sf.removed == arm.shape[0]


def test_the_arm_is_placed_where_it_was_when_the_reading_was_taken(
    stopping, robot_state, planned_path
) -> None:
    """The arm turning at 4 rad/s: a 50 ms old echo off arm 2's tip is the robot at the
    reading's time (removed), but stamped now, where the arm has moved 0.1 m on, it is kept."""
    omega, age = 4.0, 0.05
    path = planned_path(lambda tau: omega * np.asarray(tau), tau=1.0)
    state_now = robot_state(1.0, angle_rad=omega * 1.0)
    a = omega * (1.0 - age)  # the arm's angle at the reading
    tip = np.array([[0.5 * math.cos(a), 0.5 * math.sin(a), ARM_Z]])
    spec = arm_scanner()
    sf = self_filter(spec, stopping, margin=0.02)
    old = sf(1.0, perception(spec, 1.0 - age, tip), state_now, path)
    assert old.points_in_world.shape[0] == 0
    fresh = sf(1.0, perception(spec, 1.0, tip), state_now, path)
    assert fresh.points_in_world.shape[0] == 1
    assert sf.grow_m(age) == pytest.approx(
        0.02 + 0.5 * stopping.max_point_speed * stopping.max_path_acceleration * age**2
    )


def test_an_echo_the_arm_explains_is_removed_and_a_nearer_one_is_kept(
    stopping, robot_state, planned_path
) -> None:
    """A nearest-echo pyramid across arm 1: its echo at the arm's surface (1.5 - 0.06 m) is the
    robot; an echo 0.2 m nearer (someone in front of the arm) is a worker."""
    spec, state = arm_ultrasonic(), robot_state(0.0)
    sf = self_filter(spec, stopping)

    def echo(r: float) -> Perception:
        return perception(spec, 0.0, spec.position_in_world + r * spec.ray_directions_in_world)

    assert sf(0.0, echo(1.44), state, planned_path()).points_in_world.shape[0] == 0
    assert sf(0.0, echo(1.44 - 0.2), state, planned_path()).points_in_world.shape[0] == 1
    # the filter's edge: the capsule's nearest point in the beam minus the margin
    assert sf(0.0, echo(1.44 - 0.05 + 1e-4), state, planned_path()).points_in_world.size == 0
    assert sf(0.0, echo(1.44 - 0.05 - 2e-3), state, planned_path()).points_in_world.size == 3


def test_a_person_touching_the_arm_is_still_seen_by_the_beams_off_its_tube(
    stopping, robot_state, planned_path, ray_cast
) -> None:
    """A 0.15 m column touching arm 2's tip, in the arm's plane: the beams that meet it within
    the tube (capsule radius + margin) are removed, the others stay, and the nearest point left
    is just beyond the margin from the arm's capsules (the safeguard sees the person at the arm)."""
    spec, state = arm_scanner(), robot_state(0.0)
    r2 = float(state.link_radii[1])
    column = (0.55 + r2 + 0.15, 0.0, 0.15)  # touching arm 2's capsule at its tip
    ranges = ray_cast(spec, [column])
    hit = np.isfinite(ranges)
    pts = spec.position_in_world + ranges[hit, None] * spec.ray_directions_in_world[hit]
    sf = self_filter(spec, stopping)
    out = sf(0.0, perception(spec, 0.0, pts), state, planned_path())
    assert 0 < sf.removed < pts.shape[0]
    segs, radii = state.link_segments_in_world, state.link_radii
    gap = (segment_distances(out.points_in_world, segs)[0] - radii[None]).min()
    assert 0.05 < gap < 0.08


def test_a_malformed_path_or_state_leaves_the_perception_unfiltered(
    stopping, robot_state, planned_path
) -> None:
    """Non-finite planned links or a malformed robot state: nothing is removed (the safeguard
    then stops for the state)."""
    spec, state = arm_scanner(), robot_state(0.0)
    seen = perception(spec, 0.0, arm1_front_points(state, np.array([0.1, 0.2])))
    sf = self_filter(spec, stopping)

    class NanPath:
        def tool_positions(self, dt, path_speed=None):
            return np.full((len(dt), 3), np.nan)

        def link_segments(self, dt, path_speed=None):
            return np.full((len(dt), 3, 2, 3), np.nan)

    assert sf(0.0, seen, state, NanPath()) is seen
    bad = robot_state(0.0, link_segments=np.full((3, 2, 3), np.nan))
    assert sf(0.0, seen, bad, planned_path()) is seen


def test_the_filter_runs_in_update_after_the_foreground_filter(
    stopping, robot_state, planned_path
) -> None:
    """Through ``Safeguard.update``: the arm seen by an extra scanner leaves zones at full
    speed with the default margin, and stops it with the self-filter off."""
    from fenceless.safety.base import Observation, SafeguardContext
    from fenceless.safety.safeguards.zones import ZonesConfig, ZonesSafeguard

    spec, state = arm_scanner(), robot_state(0.0)
    ranges = np.full(spec.n_rays, np.inf)
    arm = spec.ray_directions_in_world[:, 0] ** 2 < 0.01  # the beams within ~6 deg of +y
    ranges[arm] = (1.2 - float(state.link_radii[0])) / spec.ray_directions_in_world[arm, 1]
    reading = {spec.name: SensorReading(spec.name, 0.0, ranges)}
    ctx = SafeguardContext([spec], stopping, {spec.name: np.full(spec.n_rays, np.inf)},
                           envelope_radius_m=0.7, cycle_time_s=0.01)  # fmt: skip
    obs = Observation(0.0, reading, state, planned_path())
    assert ZonesSafeguard(ZonesConfig(), ctx).update(obs).override == 1.0
    off = ZonesSafeguard(ZonesConfig(self_filter_margin_m=None), ctx)
    assert off.self_filter is None and off.update(obs).override == 0.0
    f = ForegroundFilter(
        [spec], ctx.background, names=[spec.name], margin_m=0.05, stale_after_s=0.05
    )
    assert f(0.0, reading).points_in_world.shape[0] == int(arm.sum())


@pytest.mark.skipif(not jit.enabled(), reason="the kernels are switched off")
def test_the_quick_rejections_kernels_equal_their_numpy_references(stopping, robot_state) -> None:
    """Points far from or near the arm, capsules in or out of a pyramid: the compiled quick
    rejections answer as the numpy references do (each answer seen both ways)."""
    rng = np.random.default_rng(7)
    spec = arm_ultrasonic()
    sf = self_filter(spec, stopping)
    answers: dict[str, set[bool]] = {"far": set(), "beam": set()}
    for _ in range(300):
        state = robot_state(0.0, angle_rad=float(rng.uniform(-math.pi, math.pi)))
        pts = rng.normal(scale=0.4, size=(int(rng.integers(1, 40)), 3)) + rng.normal(
            scale=1.0, size=3
        )
        pad = float(rng.uniform(0.0, 0.2))
        segs = state.link_segments_in_world + rng.normal(scale=0.5, size=3)
        got = (_far_from(pts, state, pad), sf._may_be_in_beam(0, segs, state.link_radii, pad))
        with jit.reference():
            ref = (_far_from(pts, state, pad), sf._may_be_in_beam(0, segs, state.link_radii, pad))
        assert got == ref
        answers["far"].add(got[0])
        answers["beam"].add(got[1])
    assert answers == {"far": {True, False}, "beam": {True, False}}


@pytest.mark.skipif(not jit.enabled(), reason="the kernels are switched off")
def test_the_echo_range_kernel_equals_the_balls_and_pyramid_reference() -> None:
    """Random capsules around random pyramid beams (in front, behind, straddling the apex,
    radius 0 included): the compiled robot range equals ``nearest_ball_range_in_pyramid`` over
    ``capsule_balls`` (to rounding; inf exactly when the reference says inf), both ways seen."""
    from fenceless.safety.perception import self_filter_kernels as kernels

    rng = np.random.default_rng(11)
    spec = arm_ultrasonic()
    seen = {"finite": 0, "inf": 0}
    for _ in range(400):
        R, pyramid = _random_pyramid(rng, spec)
        m = int(rng.integers(1, 4))
        segs = rng.normal(scale=1.0, size=(m, 2, 3)) + R[:, 0] * rng.uniform(-0.5, 2.0)
        radii = rng.choice([0.0, 0.04, 0.08, 0.3], size=m)
        ref = nearest_ball_range_in_pyramid(*pyramid, *capsule_balls(segs, radii))
        got = kernels.robot_range_in_pyramid(segs, radii, BALL_GROWTH_M, *pyramid)
        if math.isinf(ref):
            assert math.isinf(got)
            seen["inf"] += 1
        else:
            assert got == pytest.approx(ref, rel=1e-12, abs=1e-12)
            seen["finite"] += 1
    assert seen["finite"] >= 40 and seen["inf"] >= 40
