"""The worker's body in a PyBullet world, moved kinematically from a motion model's state."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from fenceless.cell.errors import CellError
from fenceless.cell.people.arm import ARM_JOINT_ORDER
from fenceless.cell.people.heading import MIN_HEADING_SPEED_MPS, heading_step
from fenceless.cell.people.motion.base import WorkerMotion, as_xy, nonneg
from fenceless.cell.sim.bullet import CollisionShapeData, DynamicsInfo, JointInfo, LinkState
from fenceless.cell.sim.world import World

_EPS = 1e-12

HEADING_MODES = ("velocity", "fixed")


class WorkerBody:
    """The worker URDF in a world, moved kinematically.

    The URDF's root link frame is the worker's feet on the floor, z up, facing +x. After loading
    (free base), every link's mass is set to 0 with ``changeDynamics``: Bullet then treats the body
    as kinematic — gravity and contacts never move it, and between two :meth:`set_state` calls it
    coasts at the velocity last set (a first-order hold; Bullet integrates a zero-mass base's
    velocity), so calling :meth:`set_state` every physics step gives the model's motion exactly.

    Args:
        world: the world to load into.
        urdf_path: the worker URDF.
        heading_mode: ``"velocity"`` — turn toward the velocity (or a given facing) at a
            bounded yaw rate (:mod:`fenceless.cell.people.heading`: a slow step back keeps the
            heading); ``"fixed"`` — always ``initial_heading``.
        initial_heading: yaw about world z [rad] (0 = facing +x).
        min_heading_speed: speed below which the heading is held [m/s].

    Raises:
        CellError: bad heading mode, missing or unloadable URDF.
    """

    def __init__(
        self,
        world: World,
        urdf_path: str | Path,
        heading_mode: str = "velocity",
        initial_heading: float = 0.0,
        min_heading_speed: float = MIN_HEADING_SPEED_MPS,
    ) -> None:
        if heading_mode not in HEADING_MODES:
            raise CellError(f"heading_mode={heading_mode!r}: expected one of {HEADING_MODES}")
        if not math.isfinite(initial_heading):
            raise CellError(f"initial_heading={initial_heading!r}: expected a finite angle [rad]")
        nonneg(min_heading_speed, "min_heading_speed")
        self.world = world
        self.heading_mode = heading_mode
        self.min_heading_speed = float(min_heading_speed)
        self.heading = float(initial_heading)
        c = world.client
        self.body_id = world.load_urdf(urdf_path, fixed_base=False)
        for link in range(-1, c.getNumJoints(self.body_id)):
            c.changeDynamics(self.body_id, link, mass=0.0)
        # PyBullet's base pose is the base's inertial frame, not the URDF link frame.
        info = c.getDynamicsInfo(self.body_id, -1)
        self._pos_base_inertial = tuple(
            float(v) for v in info[DynamicsInfo.LOCAL_INERTIAL_POSITION]
        )
        self._quat_base_inertial = tuple(
            float(v) for v in info[DynamicsInfo.LOCAL_INERTIAL_ORIENTATION]
        )
        self._position_xy = np.zeros(2)
        self._velocity_xy = np.zeros(2)
        by_name = {}
        for j in range(c.getNumJoints(self.body_id)):
            info = c.getJointInfo(self.body_id, j)
            by_name[info[JointInfo.NAME].decode()] = j
        missing = [n for n in ARM_JOINT_ORDER if n not in by_name]
        if missing:
            raise CellError(f"worker URDF {str(urdf_path)!r}: arm joints {missing} not found")
        self._arm_joints = [by_name[n] for n in ARM_JOINT_ORDER]
        links = {}
        for j in range(c.getNumJoints(self.body_id)):
            links[c.getJointInfo(self.body_id, j)[JointInfo.CHILD_LINK_NAME].decode()] = j
        self._hand_links = [links["hand_left"], links["hand_right"]]
        self._init_boxes()
        self._arms_hanging = True
        self.set_state(np.zeros(2), np.zeros(2))

    def next_heading(
        self,
        heading: float,
        velocity_xy: np.ndarray | tuple[float, float],
        facing: float | None = None,
    ) -> float:
        """The heading [rad] one physics step after ``heading`` at ``velocity_xy`` [m/s]
        (``"velocity"`` mode): toward ``facing`` [rad] if given, else the velocity, at the
        bounded yaw rate (:func:`fenceless.cell.people.heading.heading_step`); ``"fixed"``
        mode: kept."""
        if self.heading_mode != "velocity":
            return heading
        vx, vy = float(velocity_xy[0]), float(velocity_xy[1])
        if facing is None and math.hypot(vx, vy) <= max(self.min_heading_speed, _EPS):
            return heading
        return heading_step(heading, vx, vy, self.world.time_step, facing)

    def set_state(self, position_xy: np.ndarray, velocity_xy: np.ndarray) -> None:
        """Put the feet at ``position_xy`` [m], shape (2,), moving at ``velocity_xy`` [m/s]
        (the heading follows the velocity, see :meth:`next_heading`)."""
        v = as_xy(velocity_xy, "velocity_xy")
        self.set_pose(position_xy, v, self.next_heading(self.heading, v))

    def set_pose(self, position_xy: np.ndarray, velocity_xy: np.ndarray, heading: float) -> None:
        """Put the feet at ``position_xy`` [m], moving at ``velocity_xy`` [m/s], facing
        ``heading`` [rad]."""
        p = as_xy(position_xy, "position_xy")
        v = as_xy(velocity_xy, "velocity_xy")
        self.heading = float(heading)
        # The base's inertial frame in the world: (p, yaw) composed with the inertial offset,
        # in closed form (what getQuaternionFromEuler + multiplyTransforms give).
        half = 0.5 * self.heading
        sh, ch = math.sin(half), math.cos(half)
        cy, sy = math.cos(self.heading), math.sin(self.heading)
        bx, by, bz = self._pos_base_inertial
        qx, qy, qz, qw = self._quat_base_inertial
        pos_com = (float(p[0]) + cy * bx - sy * by, float(p[1]) + sy * bx + cy * by, bz)
        quat_com = (ch * qx - sh * qy, ch * qy + sh * qx, ch * qz + sh * qw, ch * qw - sh * qz)
        c = self.world.client
        c.resetBasePositionAndOrientation(self.body_id, pos_com, quat_com)
        c.resetBaseVelocity(self.body_id, (float(v[0]), float(v[1]), 0.0), (0.0, 0.0, 0.0))
        self._position_xy = p.copy()
        self._velocity_xy = v.copy()

    def set_arms(self, angles: np.ndarray | None, rates: np.ndarray | None = None) -> None:
        """Set the six arm joints [rad] and rates [rad/s] (order
        ``fenceless.cell.people.arm.ARM_JOINT_ORDER``);
        None: both arms hang (zero)."""
        if angles is None:
            if self._arms_hanging:
                return
            angles = np.zeros(len(self._arm_joints))
            rates = None
        r = np.zeros(len(self._arm_joints)) if rates is None else rates
        self.world.client.resetJointStatesMultiDof(
            self.body_id,
            self._arm_joints,
            [[float(a)] for a in angles],
            targetVelocities=[[float(w)] for w in r],
        )
        self._arms_hanging = not np.any(angles)

    def _init_boxes(self) -> None:
        """The collision boxes of every link, in the link's inertial frame (PyBullet's)."""
        c = self.world.client
        links: list[int] = []
        pos: list[tuple[float, ...]] = []
        quat: list[tuple[float, ...]] = []
        half: list[np.ndarray] = []
        for link in range(-1, c.getNumJoints(self.body_id)):
            for d in c.getCollisionShapeData(self.body_id, link):
                if d[CollisionShapeData.GEOMETRY_TYPE] != c.GEOM_BOX:
                    raise CellError(
                        f"worker link {link}: collision geometry type "
                        f"{d[CollisionShapeData.GEOMETRY_TYPE]}, expected boxes only"
                    )
                links.append(link)
                half.append(0.5 * np.asarray(d[CollisionShapeData.DIMENSIONS], dtype=float))
                pos.append(tuple(d[CollisionShapeData.LOCAL_POSITION]))
                quat.append(tuple(d[CollisionShapeData.LOCAL_ORIENTATION]))
        self._box_links = links
        self._box_half = np.array(half)
        self._box_local_R = _rotations(np.array(quat))
        self._box_local_p = np.array(pos)
        self._box_half.setflags(write=False)
        self._moving_links = sorted({k for k in links if k >= 0})

    def collision_boxes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every collision box in the world now: centres [m] (k, 3), rotations
        ``R_world_box`` (k, 3, 3), half extents [m] (k, 3) (from PyBullet's link states)."""
        c = self.world.client
        frames = {-1: c.getBasePositionAndOrientation(self.body_id)}
        states = c.getLinkStates(self.body_id, self._moving_links, computeForwardKinematics=True)
        for link, st in zip(self._moving_links, states, strict=True):
            frames[link] = (st[LinkState.COM_POSITION], st[LinkState.COM_ORIENTATION])
        p_link = np.array([frames[k][0] for k in self._box_links])
        R_link = _rotations(np.array([frames[k][1] for k in self._box_links]))
        centers = p_link + np.einsum("kij,kj->ki", R_link, self._box_local_p)
        return centers, R_link @ self._box_local_R, self._box_half

    def hand_positions(self) -> np.ndarray:
        """The fingertips (left, right) in the world [m], shape (2, 3) (the hand link frames)."""
        c = self.world.client
        return np.array(
            [
                c.getLinkState(self.body_id, j, computeForwardKinematics=True)[
                    LinkState.LINK_FRAME_POSITION
                ]
                for j in self._hand_links
            ],
            dtype=float,
        )

    def follow(self, motion: WorkerMotion, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Set the body to ``motion.state(t)`` and return that state."""
        p, v = motion.state(t)
        self.set_state(p, v)
        return p, v

    def pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The feet frame as Bullet has it now: position [m], shape (3,), quat_xyzw, shape (4,)."""
        c = self.world.client
        pos_com, quat_com = c.getBasePositionAndOrientation(self.body_id)
        inv_pos, inv_quat = c.invertTransform(self._pos_base_inertial, self._quat_base_inertial)
        pos, quat = c.multiplyTransforms(pos_com, quat_com, inv_pos, inv_quat)
        return np.array(pos, dtype=float), np.array(quat, dtype=float)

    def velocity(self) -> np.ndarray:
        """Linear velocity of the body as Bullet has it now [m/s], shape (3,)."""
        lin, _ = self.world.client.getBaseVelocity(self.body_id)
        return np.array(lin, dtype=float)

    @property
    def position_xy(self) -> np.ndarray:
        """The floor position last set [m], shape (2,)."""
        return self._position_xy.copy()

    @property
    def velocity_xy(self) -> np.ndarray:
        """The velocity last set [m/s], shape (2,)."""
        return self._velocity_xy.copy()


def _rotations(quat_xyzw: np.ndarray) -> np.ndarray:
    """Rotation matrices, shape (k, 3, 3), from unit quaternions (x, y, z, w), shape (k, 4)."""
    x, y, z, w = quat_xyzw.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=1,
    )
