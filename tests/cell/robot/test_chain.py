"""The kinematics of any serial chain (cell/robot/chain): the generic code held to the SCARA's
fast paths on the SCARA (IK, hazard envelope), and the generic capsules containing every
collision primitive with speed bounds every primitive vertex respects, on both robots."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pinocchio as pin
import pytest

from fenceless.cell.assets import ROBOT_URDF, asset_path
from fenceless.cell.cellfile import load_cell
from fenceless.cell.robot.chain.capsules import fit_segment
from fenceless.cell.robot.chain.shadow import shadow_ratio
from fenceless.cell.robot.kinematics import Kinematics
from fenceless.cell.robot.urdf import read_robot_spec
from fenceless.safety.geometry import segment_distances


@pytest.fixture(scope="module")
def scara() -> Kinematics:
    """The SCARA with its fast paths."""
    return Kinematics(read_robot_spec(asset_path(ROBOT_URDF)))


@pytest.fixture(scope="module")
def scara_generic() -> Kinematics:
    """The SCARA through the generic code only."""
    return Kinematics(read_robot_spec(asset_path(ROBOT_URDF)), generic=True)


@pytest.fixture(scope="module")
def kr6() -> Kinematics:
    """The KR 6 R900 sixx on its pedestal, as the kr6 cell places it."""
    cell = load_cell("kr6")
    return Kinematics(cell.robot, base=cell.base_transform())


def test_the_fast_paths_serve_the_scara_only(scara, scara_generic, kr6) -> None:
    """The SCARA is detected (three capsules arm1, arm2, quill); ``generic=True`` and the KR 6
    get one capsule per moving body."""
    assert scara.scara is not None and scara.segment_names == ("arm1", "arm2", "quill")
    assert scara_generic.scara is None
    assert scara_generic.segment_names == ("arm1", "arm2", "quill", "flange")
    assert kr6.scara is None
    assert kr6.segment_names == ("link_1", "link_2", "link_3", "link_4", "link_5", "link_6")


def test_generic_ik_finds_the_scaras_analytic_solution(scara, scara_generic) -> None:
    """Bounded least squares on the whole tool pose, started near the analytic solution, ends
    on it (1e-9 rad | m) away from the stretched-arm singularity (|q2| > 0.1 rad, where the
    two elbow solutions meet); asked for the position only it reaches the target (1e-7 m)."""
    spec = scara.spec
    rng = np.random.default_rng(11)
    n = 0
    while n < 25:
        q = rng.uniform(spec.lower, spec.upper)
        if abs(q[1]) < 0.1:
            continue
        p = scara.tool_position(q)
        elbow = 1 if q[1] >= 0 else -1
        try:
            qa = scara.inverse_kinematics(p, 0.3, elbow)
        except Exception:  # beyond a limit once wrapped: draw again
            continue
        n += 1
        R = scara.transform_tool_to_world(qa)[:3, :3]
        start = np.clip(qa + rng.uniform(-0.05, 0.05, 4), spec.lower, spec.upper)
        qg = scara_generic.solve_ik(p, rotation=R, start=start)
        assert qg is not None and np.abs(qg - qa).max() < 1e-9
        qp = scara_generic.solve_ik(p, start=start)
        assert qp is not None and np.linalg.norm(scara.tool_position(qp) - p) < 1e-7


def test_generic_ik_refuses_a_target_out_of_reach(kr6) -> None:
    """A point 2 m from the A1 axis is out of the KR 6's reach: None, not a wrong pose."""
    assert kr6.solve_ik([2.0, 0.0, 0.9], z_axis=[0.0, 0.0, -1.0]) is None


def test_the_sampled_envelope_reach_equals_the_scaras_closed_form(scara) -> None:
    """Sampling the SCARA's capsule ends over its limits and refining gives L1 + L2 (1e-9 m)."""
    assert scara.sampled_envelope_reach() == pytest.approx(scara.scara.envelope_reach, abs=1e-9)
    assert scara.envelope_radius() == scara.spec.reach + float(np.max(scara.link_radii))


def test_the_kr6_envelope_holds_the_tool_over_its_whole_workspace(kr6) -> None:
    """No sampled joint state puts the tool centre point farther from the A1 axis than the
    envelope reach, and the reach is not far above the largest sampled one (2 cm)."""
    rng = np.random.default_rng(5)
    qs = rng.uniform(kr6.spec.lower, kr6.spec.upper, size=(3000, 6))
    tool = np.array([kr6.tool_position(q)[:2] for q in qs])
    radius = np.hypot(*(tool - kr6.base_axis_xy).T)
    reach = kr6.envelope_reach()
    assert radius.max() <= reach + 1e-9
    assert reach - radius.max() < 0.02
    assert kr6.envelope_radius() == pytest.approx(reach + float(kr6.link_radii.max()))


def _inside_points(shape, rng: np.random.Generator, n: int = 40) -> np.ndarray:
    """Points filling a primitive (corners and random inner points), shape frame, (k, 3)."""
    if shape.kind == "box":
        h = 0.5 * shape.size
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * h
        return np.concatenate([corners, rng.uniform(-h, h, size=(n, 3))])
    if shape.kind == "cylinder":
        r, length = shape.size
        a = rng.uniform(0, 2 * np.pi, n)
        rho = r * np.sqrt(rng.uniform(0, 1, n))
        z = rng.uniform(-length / 2, length / 2, n)
        rim = np.stack([r * np.cos(a), r * np.sin(a), np.sign(z) * length / 2], axis=1)
        return np.concatenate([np.stack([rho * np.cos(a), rho * np.sin(a), z], axis=1), rim])
    d = rng.normal(size=(n, 3))
    return shape.size[0] * d / np.linalg.norm(d, axis=1, keepdims=True)


def _capsule_points(kin: Kinematics, q: np.ndarray, rng: np.random.Generator) -> Iterator:
    """(capsule index, world points of one of its primitives, link name) at joints ``q``."""
    pin.forwardKinematics(kin.model, kin.data, kin._q(q))
    for k, links in enumerate(kin.segment_links):
        for link in links:
            fid = kin.model.getFrameId(link)
            M = pin.updateFramePlacement(kin.model, kin.data, fid).homogeneous
            for shape in kin.spec.collision_shapes.get(link, ()):
                T = M @ shape.transform_shape_to_link
                yield k, _inside_points(shape, rng) @ T[:3, :3].T + T[:3, 3], link


@pytest.mark.parametrize("robot", ["scara", "scara_generic", "kr6"])
def test_every_collision_primitive_lies_inside_its_capsule(robot: str, request) -> None:
    """At random joint states within the limits, every corner and inner point of every moving
    link's primitives is within its capsule's radius of the capsule axis (1e-12 m)."""
    kin = request.getfixturevalue(robot)
    rng = np.random.default_rng(2)
    for _ in range(20):
        q = rng.uniform(kin.spec.lower, kin.spec.upper)
        segs = kin.link_segments(q)
        for k, pts, _ in _capsule_points(kin, q, rng):
            d = segment_distances(pts, segs[k][None])[0][:, 0]
            assert d.max() <= kin.link_radii[k] + 1e-12


@pytest.mark.parametrize("robot", ["scara_generic", "kr6"])
def test_capsule_speed_bounds_hold_for_every_primitive_point(robot: str, request) -> None:
    """The speed bound of each capsule is at least the speed of every point of its primitives
    (Pinocchio's point velocities) at random joint states and velocities."""
    kin = request.getfixturevalue(robot)
    rng = np.random.default_rng(4)
    for _ in range(20):
        q = rng.uniform(kin.spec.lower, kin.spec.upper)
        qd = rng.uniform(-kin.spec.max_velocity, kin.spec.max_velocity)
        bounds = kin.link_speeds(q, qd)
        for k, pts, link in _capsule_points(kin, q, rng):
            speeds = [kin.point_speed(q, qd, link, p) for p in pts]
            assert max(speeds) <= bounds[k] * (1 + 1e-12) + 1e-12


def test_a_capsule_axis_runs_along_the_points_and_ends_where_its_caps_still_hold_them() -> None:
    """Rings along x (radius 0.1 at x = 0, 0.05 at x = +-0.3): the axis is the x axis, radius
    0.1, its ends pulled in to where the hemispherical caps still hold the end rings
    (0.3 - sqrt(0.1² - 0.05²) = 0.2134); a cylinder's rim keeps the axis at full length."""
    a = np.linspace(0, 2 * np.pi, 64, endpoint=False)

    def ring(x: float, r: float) -> np.ndarray:
        return np.stack([np.full(64, x), r * np.cos(a), r * np.sin(a)], axis=1)

    pts = np.concatenate([ring(-0.3, 0.05), ring(0.0, 0.1), ring(0.3, 0.05)])
    seg = fit_segment(pts, np.zeros(len(pts)))
    end = 0.3 - np.sqrt(0.1**2 - 0.05**2)
    assert np.allclose(sorted(seg[:, 0]), [-end, end], atol=1e-9)
    assert np.allclose(seg[:, 1:], 0.0, atol=1e-9)
    cylinder = np.concatenate([ring(-0.3, 0.1), ring(0.3, 0.1)])
    assert np.allclose(sorted(fit_segment(cylinder, np.zeros(128))[:, 0]), [-0.3, 0.3])


@pytest.mark.parametrize(("robot", "low", "high"), [("scara", 1.0, 1.4), ("kr6", 1.0, 1.6)])
def test_the_floor_projection_contains_the_true_shadow(robot, low, high, request) -> None:
    """On a 1 cm raster at a few joint states the capsules' floor projection covers the
    primitives' shadow entirely and exceeds it by a bounded factor (the predictive
    safeguard's planar simplification, measured in full by tools/shadow_ratio.py)."""
    kin = request.getfixturevalue(robot)
    rng = np.random.default_rng(8)
    qs = [rng.uniform(kin.spec.lower, kin.spec.upper) for _ in range(4)]
    r = shadow_ratio(kin, qs, step_m=0.01)
    assert r.uncovered_m2 == 0.0
    assert low < r.instant_ratio_min <= r.instant_ratio_max < high
