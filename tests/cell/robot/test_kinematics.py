"""Pinocchio kinematics of the SCARA against PyBullet, finite differences and the URDF geometry."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pinocchio as pin
import pytest

from fenceless.cell.assets import ROBOT_URDF, asset_path
from fenceless.cell.errors import CellError
from fenceless.cell.robot.kinematics import SEGMENT_NAMES, Kinematics
from fenceless.cell.robot.model import RobotSpec
from fenceless.cell.robot.urdf import read_robot_spec
from fenceless.cell.sim.world import World

SCARA = asset_path(ROBOT_URDF)
N_CONFIGS = 40


@pytest.fixture(scope="module")
def spec() -> RobotSpec:
    """The SCARA read from its URDF."""
    return read_robot_spec(SCARA)


@pytest.fixture(scope="module")
def kin(spec: RobotSpec) -> Kinematics:
    """The SCARA's Pinocchio kinematics."""
    return Kinematics(spec)


class _Bullet:
    """The SCARA in a PyBullet world, joints and links by name."""

    def __init__(self, spec: RobotSpec) -> None:
        self.world = World()
        self.c = self.world.client
        self.body = self.world.load_urdf(SCARA)
        self.joint = {}
        self.link = {}
        for i in range(self.c.getNumJoints(self.body)):
            info = self.c.getJointInfo(self.body, i)
            self.joint[info[1].decode()] = i
            self.link[info[12].decode()] = i
        self.spec = spec

    def set(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        qd = np.zeros(len(q)) if qd is None else qd
        for name, v, w in zip(self.spec.joint_names, q, qd, strict=True):
            self.c.resetJointState(self.body, self.joint[name], float(v), float(w))

    def frame(self, link: str) -> tuple[np.ndarray, np.ndarray]:
        """Link frame position (3,) and rotation (3, 3) in the world."""
        s = self.c.getLinkState(self.body, self.link[link], computeForwardKinematics=True)
        R = np.array(self.c.getMatrixFromQuaternion(s[5])).reshape(3, 3)
        return np.array(s[4]), R

    def frame_velocity(self, link: str) -> np.ndarray:
        """Linear velocity of the link's centre of mass [m/s], shape (3,)."""
        s = self.c.getLinkState(
            self.body, self.link[link], computeLinkVelocity=True, computeForwardKinematics=True
        )
        return np.array(s[6])


@pytest.fixture
def bullet(spec: RobotSpec) -> Iterator[_Bullet]:
    """The SCARA alone in a fresh PyBullet world."""
    b = _Bullet(spec)
    yield b
    b.world.close()


def _random_q(spec: RobotSpec, rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.uniform(spec.lower, spec.upper, size=(n, spec.n_joints))


def _random_qd(spec: RobotSpec, rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.uniform(-spec.max_velocity, spec.max_velocity, size=(n, spec.n_joints))


# ------------------------------------------------------------------------ against PyBullet


def test_tool_frame_matches_pybullet_link_frame(
    kin: Kinematics, spec: RobotSpec, bullet: _Bullet
) -> None:
    """Pinocchio's tool pose equals PyBullet's tool link frame to 1e-6 m / 1e-6 over random
    configurations within the limits."""
    rng = np.random.default_rng(20240501)
    for q in _random_q(spec, rng, N_CONFIGS):
        bullet.set(q)
        p_bullet, R_bullet = bullet.frame(spec.tool_frame)
        T = kin.transform_tool_to_world(q)
        np.testing.assert_allclose(T[:3, 3], p_bullet, atol=1e-6)
        np.testing.assert_allclose(T[:3, :3], R_bullet, atol=1e-6)
        np.testing.assert_allclose(kin.tool_position(q), p_bullet, atol=1e-6)


def test_every_link_frame_matches_pybullet(
    kin: Kinematics, spec: RobotSpec, bullet: _Bullet
) -> None:
    """frame_positions gives PyBullet's link frame of every moving link to 1e-6 m."""
    names = ["arm1", "arm2", "quill", "flange", "eoat", "tool"]
    rng = np.random.default_rng(7)
    for q in _random_q(spec, rng, 10):
        bullet.set(q)
        expected = np.array([bullet.frame(n)[0] for n in names])
        np.testing.assert_allclose(kin.frame_positions(q, names), expected, atol=1e-6)


def test_tool_velocity_matches_pybullet(kin: Kinematics, spec: RobotSpec, bullet: _Bullet) -> None:
    """The tool's linear velocity equals PyBullet's (the tool link's mass sits at its frame)."""
    rng = np.random.default_rng(11)
    for q, qd in zip(_random_q(spec, rng, 15), _random_qd(spec, rng, 15), strict=True):
        bullet.set(q, qd)
        np.testing.assert_allclose(
            kin.tool_velocity(q, qd)[:3], bullet.frame_velocity(spec.tool_frame), atol=1e-6
        )


# ------------------------------------------------------------------------ velocities


def test_tool_velocity_matches_finite_differences(kin: Kinematics, spec: RobotSpec) -> None:
    """Linear and angular tool velocity equal central differences of the tool pose along qd."""
    rng = np.random.default_rng(5)
    h = 1e-6
    for q, qd in zip(_random_q(spec, rng, 20), _random_qd(spec, rng, 20), strict=True):
        Tp = kin.transform_tool_to_world(q + h * qd)
        Tm = kin.transform_tool_to_world(q - h * qd)
        v_fd = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        w_fd = pin.log3(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * h)
        v = kin.tool_velocity(q, qd)
        np.testing.assert_allclose(v[:3], v_fd, atol=1e-5 * (1 + float(np.linalg.norm(v_fd))))
        np.testing.assert_allclose(v[3:], w_fd, atol=1e-5 * (1 + float(np.linalg.norm(w_fd))))


def test_j4_turns_the_tool_about_the_vertical_without_moving_it(kin: Kinematics) -> None:
    """Moving only J4 gives zero linear and a purely vertical angular tool velocity."""
    v = kin.tool_velocity(np.array([0.4, -0.7, 0.1, 0.3]), np.array([0.0, 0.0, 0.0, 2.0]))
    np.testing.assert_allclose(v, [0, 0, 0, 0, 0, 2.0], atol=1e-12)


def test_evaluate_agrees_with_the_single_queries(kin: Kinematics, spec: RobotSpec) -> None:
    """evaluate() returns what tool_position, tool_velocity, link_segments, link_speeds give."""
    rng = np.random.default_rng(13)
    for q, qd in zip(_random_q(spec, rng, 5), _random_qd(spec, rng, 5), strict=True):
        s = kin.evaluate(q, qd)
        np.testing.assert_array_equal(s.tool_position, kin.tool_position(q))
        np.testing.assert_array_equal(s.tool_velocity, kin.tool_velocity(q, qd))
        np.testing.assert_array_equal(s.link_segments, kin.link_segments(q))
        np.testing.assert_array_equal(s.link_speeds, kin.link_speeds(q, qd))
        assert s.tool_speed == pytest.approx(np.linalg.norm(s.tool_velocity[:3]))


# ------------------------------------------------------------------------ link capsules


def test_link_segments_end_at_the_right_joints(
    kin: Kinematics, spec: RobotSpec, bullet: _Bullet
) -> None:
    """Arm 1 runs J1→J2, arm 2 runs J2→the J3 axis in the arm plane, the quill runs down the J3
    axis from above the arm to the tool tip (PyBullet joint frames)."""
    rng = np.random.default_rng(17)
    assert kin.segment_names == SEGMENT_NAMES
    for q in _random_q(spec, rng, 15):
        bullet.set(q)
        seg = kin.link_segments(q)
        assert seg.shape == (3, 2, 3)
        j1, _ = bullet.frame("arm1")
        j2, _ = bullet.frame("arm2")
        quill, _ = bullet.frame("quill")
        tool, _ = bullet.frame("tool")
        j3_in_arm_plane = np.array([quill[0], quill[1], j2[2]])
        np.testing.assert_allclose(seg[0], [j1, j2], atol=1e-6)
        np.testing.assert_allclose(seg[1], [j2, j3_in_arm_plane], atol=1e-6)
        np.testing.assert_allclose(seg[2, 1], tool, atol=1e-6)
        np.testing.assert_allclose(seg[2, 0, :2], tool[:2], atol=1e-6)
        assert seg[2, 0, 2] > j2[2] + kin.link_radii[1] - 1e-9 - q[2]  # shaft top above the arm
        assert np.linalg.norm(seg[0, 1] - seg[0, 0]) == pytest.approx(spec.link_lengths[0])
        assert np.linalg.norm(seg[1, 1] - seg[1, 0]) == pytest.approx(spec.link_lengths[1])


def _shape_points_in_world(bullet: _Bullet, spec: RobotSpec, link: str) -> np.ndarray:
    p, R = bullet.frame(link)
    pts = [s.points_in_link() for s in spec.collision_shapes[link]]
    if not pts:
        return np.zeros((0, 3))
    return np.concatenate(pts) @ R.T + p


def _distance_to_segment(pts: np.ndarray, seg: np.ndarray) -> np.ndarray:
    d = seg[1] - seg[0]
    t = np.clip((pts - seg[0]) @ d / (d @ d), 0.0, 1.0)
    return np.linalg.norm(pts - (seg[0] + t[:, None] * d), axis=1)


def test_capsules_contain_the_collision_geometry_tightly(
    kin: Kinematics, spec: RobotSpec, bullet: _Bullet
) -> None:
    """Every collision vertex of a link group (placed by PyBullet) lies inside its capsule, and
    the farthest one is on the capsule surface (radii are not padded)."""
    rng = np.random.default_rng(19)
    for q in _random_q(spec, rng, 10):
        bullet.set(q)
        seg = kin.link_segments(q)
        for k, links in enumerate(kin.segment_links):
            pts = np.concatenate([_shape_points_in_world(bullet, spec, lk) for lk in links])
            d = _distance_to_segment(pts, seg[k])
            assert d.max() <= kin.link_radii[k] + 1e-7  # PyBullet frames: ~1e-8 m rounding
            assert d.max() == pytest.approx(kin.link_radii[k], abs=1e-6)


def test_capsule_radii_come_from_the_collision_geometry(kin: Kinematics) -> None:
    """Arm 1's radius is the half-diagonal of its 0.14 x 0.08 m cross-section (from the URDF
    boxes/cylinders), arm 2's that of 0.11 x 0.08 m; the quill covers the 0.05 x 0.07 m gripper."""
    r = kin.link_radii
    assert kin.segment_links[0] == ("arm1",)
    assert kin.segment_links[1] == ("arm2",)
    assert set(kin.segment_links[2]) == {"quill", "flange", "eoat", "tool"}
    c = math.cos(math.pi / 64)  # end cylinders are enclosed by circumscribed 64-gons
    assert r[0] == pytest.approx(math.hypot(0.07 / c, 0.04), rel=1e-9)
    assert r[1] == pytest.approx(math.hypot(0.055 / c, 0.04), rel=1e-9)
    assert r[2] == pytest.approx(math.hypot(0.025, 0.035), rel=1e-9)


def test_link_speeds_bound_every_collision_vertex_speed(
    kin: Kinematics, spec: RobotSpec, bullet: _Bullet
) -> None:
    """No collision vertex of a link group moves faster than the group's speed bound."""
    rng = np.random.default_rng(23)
    h = 1e-4  # PyBullet link frames carry ~1e-9 m of rounding; keep it out of the difference
    for q, qd in zip(_random_q(spec, rng, 10), _random_qd(spec, rng, 10), strict=True):
        bounds = kin.link_speeds(q, qd)
        moved = {}
        for sign in (1, -1):
            bullet.set(q + sign * h * qd)
            for links in kin.segment_links:
                for lk in links:
                    moved[(lk, sign)] = _shape_points_in_world(bullet, spec, lk)
        for k, links in enumerate(kin.segment_links):
            for lk in links:
                speed = np.linalg.norm(moved[(lk, 1)] - moved[(lk, -1)], axis=1) / (2 * h)
                if len(speed):
                    assert speed.max() <= bounds[k] + 1e-4


def test_link_speeds_are_exact_for_single_joint_motions(kin: Kinematics, spec: RobotSpec) -> None:
    """At rest all bounds are 0; J3 alone moves only the quill, at its speed; J1 alone moves
    arm 1's far capsule end at w (L1 + r1)."""
    q = np.array([0.2, 0.9, 0.05, -0.4])
    np.testing.assert_array_equal(kin.link_speeds(q, np.zeros(4)), [0.0, 0.0, 0.0])
    np.testing.assert_allclose(kin.link_speeds(q, np.array([0, 0, 0.8, 0])), [0, 0, 0.8])
    w = 1.5
    s = kin.link_speeds(q, np.array([w, 0, 0, 0]))
    assert s[0] == pytest.approx(w * (spec.link_lengths[0] + kin.link_radii[0]))


def test_kinetic_energy_bounds_every_points_effective_mass_times_its_speed_squared(
    kin: Kinematics, spec: RobotSpec
) -> None:
    """m_R(p, n) (v_p·n)² <= 2 T for any point p of a moving link and any direction n: the bound
    the PFL floor rests on (fenceless.safety.pfl); T is ½ q̇ᵀ M q̇ (a finite-difference check of
    T at a single-joint motion: ½ I q̇² about J1 grows with the arm's reach)."""
    rng = np.random.default_rng(31)
    for q, qd in zip(_random_q(spec, rng, 12), _random_qd(spec, rng, 12), strict=True):
        two_t = 2.0 * kin.kinetic_energy(q, qd)
        segs = kin.link_segments(q)
        for k, links in enumerate(kin.segment_links):
            for f in (0.0, 0.5, 1.0):
                p = segs[k, 0] + f * (segs[k, 1] - segs[k, 0])
                v = kin.point_velocity(q, qd, links[-1], p)
                for n in (v, *rng.normal(size=(3, 3))):
                    if np.linalg.norm(n) < 1e-9:
                        continue
                    n = n / np.linalg.norm(n)
                    m = kin.effective_mass(q, links[-1], p, n)
                    vn = float(v @ n)
                    if math.isfinite(m):
                        assert m * vn * vn <= two_t * (1 + 1e-9) + 1e-12
    q = np.array([0.0, 0.0, 0.0, 0.0])
    e_straight = kin.kinetic_energy(q, np.array([1.0, 0, 0, 0]))
    e_folded = kin.kinetic_energy(np.array([0.0, 2.0, 0, 0]), np.array([1.0, 0, 0, 0]))
    assert e_straight > e_folded > 0.0
    assert kin.kinetic_energy(q, np.zeros(4)) == 0.0


# ------------------------------------------------------------------------ inverse kinematics


def test_inverse_kinematics_round_trips_within_the_limits(kin: Kinematics, spec: RobotSpec) -> None:
    """For random reachable targets and yaws, FK(IK(p)) = p with the requested tool yaw."""
    rng = np.random.default_rng(29)
    z_top = kin.tool_position(np.zeros(4))[2]
    for _ in range(30):
        r = rng.uniform(0.2, 0.54)
        a = rng.uniform(-math.pi / 2, math.pi / 2)
        p = np.array([r * math.cos(a), r * math.sin(a), z_top - rng.uniform(0.0, 0.2)])
        yaw = rng.uniform(-math.pi, math.pi)
        for elbow in (1, -1):
            q = kin.inverse_kinematics(p, yaw, elbow)
            assert spec.within_limits(q)
            assert elbow * q[1] >= 0.0
            T = kin.transform_tool_to_world(q)
            np.testing.assert_allclose(T[:3, 3], p, atol=1e-9)
            assert math.atan2(T[1, 0], T[0, 0]) == pytest.approx(yaw, abs=1e-9)


@pytest.mark.parametrize(
    ("target", "pattern"),
    [((0.7, 0.0, 0.85), "from the J1 axis"), ((0.4, 0.0, 0.5), "outside the joint limits")],
)
def test_inverse_kinematics_refuses_unreachable_targets(
    kin: Kinematics, target: tuple[float, float, float], pattern: str
) -> None:
    """A target beyond the reach or below the J3 stroke is refused with the reason."""
    with pytest.raises(CellError, match=pattern):
        kin.inverse_kinematics(target)


def test_bad_joint_vector_is_refused(kin: Kinematics) -> None:
    """A joint vector of the wrong length is a CellError naming the expected shape."""
    with pytest.raises(CellError, match=r"expected \(4,\)"):
        kin.tool_position(np.zeros(3))


def test_unknown_frame_is_refused(kin: Kinematics) -> None:
    """Asking for a frame that does not exist lists the valid ones."""
    with pytest.raises(CellError, match=r"no frame 'elbow'.*'arm1'"):
        kin.frame_positions(np.zeros(4), ["elbow"])
