"""Kinematics of any serial robot with Pinocchio, built from the same URDF as the simulation.

``Kinematics(spec, base)`` gives the tool pose and velocity and a capsule description of the
moving links for the safety code: each capsule holds every collision primitive of the bodies it
covers (radii from the URDF collision geometry, not hand constants,
:mod:`fenceless.cell.robot.chain.capsules`), with a bound on the speed of any of its points.
A SCARA gets its fast paths (:mod:`fenceless.cell.robot.chain.scara`: three capsules arm 1,
arm 2 and the quill with the EOAT, and the analytic inverse kinematics); every other chain (or
any chain with ``generic=True``) one capsule per moving body and the bounded least-squares
inverse kinematics of :mod:`fenceless.cell.robot.chain.ik`. All positions are in the world
frame: the URDF root placed at the cell's base pose, SI units.

Everything is cheap enough for a 1 kHz loop: one ``forwardKinematics`` per call, see
:meth:`Kinematics.evaluate` to get everything the safety code needs from one pass.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from fenceless.cell.errors import CellError
from fenceless.cell.robot.chain.capsules import per_body_capsules
from fenceless.cell.robot.chain.envelope import sampled_reach
from fenceless.cell.robot.chain.ik import IkTarget, solve, task_error
from fenceless.cell.robot.chain.scara import SEGMENT_NAMES, ScaraChain
from fenceless.cell.robot.effective_mass import effective_mass_kg, point_velocity
from fenceless.cell.robot.kinematics_kernels import capsules_and_speeds
from fenceless.cell.robot.model import CollisionShape, RobotSpec

__all__ = ["SEGMENT_NAMES", "KinematicState", "Kinematics"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

_REACH: dict[tuple[object, ...], float] = {}


@dataclass(frozen=True, eq=False)
class KinematicState:
    """Everything the safety code needs about the robot at one instant (world frame).

    Attributes:
        tool_position: tool frame origin [m], shape (3,).
        tool_velocity: tool frame velocity [linear m/s; angular rad/s], shape (6,),
            LOCAL_WORLD_ALIGNED (at the tool origin, world axes).
        link_segments: capsule axis of each moving link group [m], shape (m, 2, 3).
        link_speeds: upper bound of the speed of any point of each capsule [m/s], shape (m,).
    """

    tool_position: np.ndarray
    tool_velocity: np.ndarray
    link_segments: np.ndarray
    link_speeds: np.ndarray

    @property
    def tool_speed(self) -> float:
        """Tool speed [m/s]."""
        return float(np.linalg.norm(self.tool_velocity[:3]))


class Kinematics:
    """Forward kinematics, velocities, link capsules and inverse kinematics of one robot.

    Args:
        spec: the robot, read from its URDF (:func:`fenceless.cell.robot.urdf.read_robot_spec`).
        base: the pose of the URDF's root in the world, (4, 4) (None: the world origin).
        generic: use the generic capsules and inverse kinematics even for a SCARA (to hold the
            fast paths to the generic code).

    Attributes:
        scara: the SCARA fast paths (None: not a SCARA, or ``generic``).
        capsules: the link capsules.
        key: what identifies the model (URDF, base pose, layout) for caches.

    Raises:
        CellError: if Pinocchio cannot build the model, or its joints differ from the spec's.
    """

    def __init__(
        self, spec: RobotSpec, base: np.ndarray | None = None, generic: bool = False
    ) -> None:
        self.spec = spec
        where = f"URDF {str(spec.urdf_path)!r}"
        try:
            model = pin.buildModelFromUrdf(str(spec.urdf_path))
            if spec.locked_joints:
                locked = [model.getJointId(n) for n in spec.locked_joints]
                model = pin.buildReducedModel(model, locked, pin.neutral(model))
        except Exception as exc:
            raise CellError(f"{where}: Pinocchio could not build the model ({exc})") from None
        self.base = np.eye(4) if base is None else np.array(base, dtype=float)
        if self.base.shape != (4, 4) or not np.all(np.isfinite(self.base)):
            raise CellError(f"base pose {self.base.tolist()}, expected a finite (4, 4) transform")
        if not np.array_equal(self.base, np.eye(4)):
            _place_base(model, pin.SE3(self.base))
        self.base.setflags(write=False)
        self.model = model
        self.data = model.createData()
        self._fids: dict[str, int] = {}
        self._speed_data = model.createData()
        self._mass_data = model.createData()
        self._speed_key: tuple[bytes, bytes] | None = None
        self._speed_frames: dict[str, tuple[float, ...]] = {}
        n = spec.n_joints
        if model.nq != n or model.nv != n:
            raise CellError(
                f"{where}: Pinocchio model has nq={model.nq}, nv={model.nv}, expected {n} "
                "(one coordinate per actuated joint)"
            )
        self._jid = []
        idx_q = []
        for name in spec.joint_names:
            if not model.existJointName(name):
                raise CellError(f"{where}: Pinocchio model has no joint {name!r}")
            jid = model.getJointId(name)
            self._jid.append(jid)
            idx_q.append(model.joints[jid].idx_q)
        self._perm = np.array(idx_q)
        self._identity_order = bool(np.all(self._perm == np.arange(n)))
        self._tool_fid = self._frame_id(spec.tool_frame)
        self.scara = (
            None
            if generic
            else ScaraChain.detect(model, self.data, spec, self._jid, self._tool_fid)
        )
        if self.scara is not None:
            self.capsules = self.scara.capsules
        else:
            try:
                self.capsules = per_body_capsules(model, spec.collision_shapes, self._jid)
            except CellError as exc:
                raise CellError(f"{where}: {exc}") from None
        self._carrier = list(self.capsules.carriers)
        self._all_group_joints = self.capsules.group_joints
        self._seg_local = np.array(self.capsules.segments_local)
        self._carrier_rows = self.capsules.carrier_rows
        self._group_of_row = self.capsules.group_of_row
        self._radii = np.array(self.capsules.radii)
        pin.forwardKinematics(model, self.data, np.zeros(model.nq))
        self._base_xy = self.data.oMi[self._jid[0]].translation[:2].copy()
        self.key = (
            str(spec.urdf_path),
            spec.tool_frame,
            tuple(spec.joint_names),
            self.base.tobytes(),
            self.scara is not None,
        )

    # ------------------------------------------------------------------ public queries

    @property
    def segment_names(self) -> tuple[str, ...]:
        """Names of the capsule segments (the SCARA's ``SEGMENT_NAMES``; else a link each)."""
        return self.capsules.names

    @property
    def segment_links(self) -> tuple[tuple[str, ...], ...]:
        """Links covered by each capsule segment."""
        return self.capsules.links

    @property
    def link_radii(self) -> np.ndarray:
        """Capsule radius of each segment [m], shape (m,) (a copy)."""
        return self._radii.copy()

    @property
    def base_axis_xy(self) -> np.ndarray:
        """The base (J1) axis in the world floor plane [m], shape (2,): the first actuated
        joint's origin (a copy)."""
        return self._base_xy.copy()

    def static_link_names(self) -> tuple[str, ...]:
        """The links carried by no joint (they never move: base, pedestal, ...)."""
        model = self.model
        return tuple(
            f.name for f in model.frames if f.type == pin.FrameType.BODY and f.parentJoint == 0
        )

    def static_boxes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The collision boxes of the links that do not move, in the world: centres [m]
        (k, 3), rotations ``R_world_box`` (k, 3, 3), half extents [m] (k, 3); None if one of
        those links has a primitive that is not a box."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, np.zeros(model.nq))
        pin.updateFramePlacements(model, data)
        centers, rots, halves = [], [], []
        for fid, frame in enumerate(model.frames):
            if frame.type != pin.FrameType.BODY or frame.parentJoint != 0:
                continue
            T = data.oMf[fid].homogeneous
            for shape in self.spec.collision_shapes.get(frame.name, ()):
                if shape.kind != "box":
                    return None
                Tw = T @ shape.transform_shape_to_link
                centers.append(Tw[:3, 3])
                rots.append(Tw[:3, :3])
                halves.append(0.5 * np.asarray(shape.size, dtype=float))
        if not centers:
            return None
        return np.array(centers), np.array(rots), np.array(halves)

    def static_capsule(self) -> tuple[np.ndarray, np.ndarray, float]:
        """A vertical capsule around the base axis holding every collision primitive of the
        robot's links that do not move (pedestal, base, floor plate): axis endpoints [m], each
        shape (3,), and radius [m]."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, np.zeros(model.nq))
        pin.updateFramePlacements(model, data)
        pts = []
        for fid, frame in enumerate(model.frames):
            if frame.type != pin.FrameType.BODY or frame.parentJoint != 0:
                continue
            T = data.oMf[fid].homogeneous
            for shape in self.spec.collision_shapes.get(frame.name, ()):
                pts.append(shape.points_in_link() @ T[:3, :3].T + T[:3, 3])
        if not pts:
            raise CellError(f"robot {self.spec.name!r}: no static collision geometry")
        p = np.concatenate(pts)
        axis = self._base_xy
        r = float(np.hypot(p[:, 0] - axis[0], p[:, 1] - axis[1]).max())
        a = np.array([axis[0], axis[1], float(p[:, 2].min())])
        b = np.array([axis[0], axis[1], float(p[:, 2].max())])
        return a, b, r

    def moving_shapes(self) -> tuple[CollisionShape, ...]:
        """The collision primitives of the links a joint carries (they move), in the order of
        :meth:`moving_placements`."""
        return self._moving[0]

    def moving_placements(self, q: np.ndarray) -> np.ndarray:
        """World pose ``T_world_shape`` of each of :meth:`moving_shapes` at joints ``q``
        (shape (n,)), shape (k, 4, 4) [m] (one Pinocchio pass)."""
        _, joints, row, T_joint_shape = self._moving
        pin.forwardKinematics(self.model, self.data, self._q(q))
        oMi = self.data.oMi
        H = np.array([oMi[j].homogeneous for j in joints]).reshape(-1, 4, 4)
        return H[row] @ T_joint_shape

    @functools.cached_property
    def _moving(self) -> tuple[tuple[CollisionShape, ...], list[int], np.ndarray, np.ndarray]:
        """The moving primitives, their carrier joints, each primitive's row in them and its
        pose in its joint's frame (k, 4, 4)."""
        shapes: list[CollisionShape] = []
        carriers: list[int] = []
        T: list[np.ndarray] = []
        for frame in self.model.frames:
            if frame.type != pin.FrameType.BODY or frame.parentJoint == 0:
                continue
            for shape in self.spec.collision_shapes.get(frame.name, ()):
                shapes.append(shape)
                carriers.append(int(frame.parentJoint))
                T.append(frame.placement.homogeneous @ shape.transform_shape_to_link)
        joints = sorted(set(carriers))
        row = np.array([joints.index(j) for j in carriers], dtype=np.intp)
        return tuple(shapes), joints, row, np.array(T).reshape(-1, 4, 4)

    def moving_link_shapes(self, q: np.ndarray) -> list[tuple[CollisionShape, np.ndarray]]:
        """Every collision primitive of the links a joint carries, with its link frame's world
        pose ``T_world_link`` (4, 4), at joints ``q`` (:meth:`moving_placements` gives the
        shapes' own poses)."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, self._q(q))
        out = []
        for fid, frame in enumerate(model.frames):
            if frame.type != pin.FrameType.BODY or frame.parentJoint == 0:
                continue
            shapes = self.spec.collision_shapes.get(frame.name, ())
            if shapes:
                T = pin.updateFramePlacement(model, data, fid).homogeneous.copy()
                out += [(sh, T) for sh in shapes]
        return out

    def envelope_reach(self) -> float:
        """Largest horizontal distance of a capsule axis from the base axis over every joint
        state within the limits [m]: the SCARA's closed form L1 + L2, else sampled and refined
        (:func:`fenceless.cell.robot.chain.envelope.sampled_reach`)."""
        if self.scara is not None:
            return self.scara.envelope_reach
        return self.sampled_envelope_reach()

    def sampled_envelope_reach(self) -> float:
        """:meth:`envelope_reach` by the generic sampling, whatever the chain [m] (once per
        process for each robot and capsule layout)."""
        key = (*self.key, self._seg_local.tobytes(), self.spec.lower.tobytes())
        if key not in _REACH:
            _REACH[key] = sampled_reach(
                self.link_segments, self._base_xy, self.spec.lower, self.spec.upper
            )
        return _REACH[key]

    def envelope_radius(self) -> float:
        """The hazard envelope's radius around the base axis [m]: :meth:`envelope_reach` plus
        the largest capsule radius (it holds every point of every capsule)."""
        return float(self.envelope_reach() + np.max(self._radii))

    def transform_tool_to_world(self, q: np.ndarray) -> np.ndarray:
        """Tool frame pose in the world for joint positions ``q`` (shape (n,)), shape (4, 4)."""
        qp = self._q(q)
        pin.forwardKinematics(self.model, self.data, qp)
        return pin.updateFramePlacement(self.model, self.data, self._tool_fid).homogeneous.copy()

    def tool_position(self, q: np.ndarray) -> np.ndarray:
        """Tool frame origin in the world [m], shape (3,)."""
        pin.forwardKinematics(self.model, self.data, self._q(q))
        return pin.updateFramePlacement(self.model, self.data, self._tool_fid).translation.copy()

    def tool_velocity(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Tool velocity [linear m/s; angular rad/s], shape (6,), LOCAL_WORLD_ALIGNED.

        Args:
            q: joint positions [rad, rad, m, rad], shape (n,).
            qd: joint velocities [rad/s, rad/s, m/s, rad/s], shape (n,).
        """
        pin.forwardKinematics(self.model, self.data, self._q(q), self._q(qd))
        pin.updateFramePlacement(self.model, self.data, self._tool_fid)
        return pin.getFrameVelocity(self.model, self.data, self._tool_fid, _LWA).vector.copy()

    def point_speed(
        self, q: np.ndarray, qd: np.ndarray, link: str, point_in_world: Sequence[float]
    ) -> float:
        """Speed [m/s] of the material point of ``link`` at ``point_in_world`` [m], shape (3,).

        From the commanded joints (not from PyBullet's post-step velocities, which a contact
        impulse can disturb): ``|v_o + ω × (p − o)|`` with ``v_o``, ``ω`` the link frame's
        velocity in LOCAL_WORLD_ALIGNED. A fixed link (base, pedestal) gives 0. The forward
        kinematics and each link frame's motion are computed once per ``(q, qd)`` (in a data
        object of their own), so many points of one state cost one Pinocchio pass.
        """
        qa = np.asarray(q, dtype=float)
        qda = np.asarray(qd, dtype=float)
        key = (qa.tobytes(), qda.tobytes())
        if key != self._speed_key:
            pin.forwardKinematics(self.model, self._speed_data, self._q(qa), self._q(qda))
            self._speed_key = key
            self._speed_frames.clear()
        m = self._speed_frames.get(link)
        if m is None:
            fid = self._frame_id(link)
            o = pin.updateFramePlacement(self.model, self._speed_data, fid).translation
            v = pin.getFrameVelocity(self.model, self._speed_data, fid, _LWA)
            lin, ang = v.linear, v.angular
            m = (
                float(o[0]), float(o[1]), float(o[2]),
                float(lin[0]), float(lin[1]), float(lin[2]),
                float(ang[0]), float(ang[1]), float(ang[2]),
            )  # fmt: skip
            self._speed_frames[link] = m
        ox, oy, oz, vx, vy, vz, wx, wy, wz = m
        rx = float(point_in_world[0]) - ox
        ry = float(point_in_world[1]) - oy
        rz = float(point_in_world[2]) - oz
        sx = vx + wy * rz - wz * ry
        sy = vy + wz * rx - wx * rz
        sz = vz + wx * ry - wy * rx
        return math.sqrt(sx * sx + sy * sy + sz * sz)

    def effective_mass(
        self,
        q: np.ndarray,
        link: str,
        point_in_world: Sequence[float],
        direction: Sequence[float] | np.ndarray,
    ) -> float:
        """The robot's effective mass [kg] at ``link``'s point ``point_in_world`` [m] along
        ``direction`` (:func:`fenceless.cell.robot.effective_mass.effective_mass_kg`)."""
        data = self._mass_data
        fid = self._frame_id(link)
        p, d = np.asarray(point_in_world, float), np.asarray(direction, float)
        return effective_mass_kg(self.model, data, self._q(q), fid, p, d)

    def kinetic_energy(self, q: np.ndarray, qd: np.ndarray) -> float:
        """The robot's kinetic energy ``½ q̇ᵀ M(q) q̇`` [J] from the URDF's link inertias (no
        rotor inertias, see :mod:`fenceless.cell.robot.effective_mass`)."""
        return float(pin.computeKineticEnergy(self.model, self._mass_data, self._q(q), self._q(qd)))

    def point_velocity(
        self, q: np.ndarray, qd: np.ndarray, link: str, point_in_world: Sequence[float]
    ) -> np.ndarray:
        """The world velocity [m/s] (3,) of ``link``'s material point at ``point_in_world``."""
        fid = self._frame_id(link)
        return point_velocity(
            self.model,
            self._mass_data,
            self._q(q),
            self._q(qd),
            fid,
            np.asarray(point_in_world, dtype=float),
        )

    def frame_positions(self, q: np.ndarray, frame_names: Sequence[str]) -> np.ndarray:
        """World positions of the named link frames [m], shape (k, 3).

        Raises:
            CellError: if a name is not a frame of the model.
        """
        fids = [self._frame_id(name) for name in frame_names]
        pin.forwardKinematics(self.model, self.data, self._q(q))
        out = np.empty((len(fids), 3))
        for i, fid in enumerate(fids):
            out[i] = pin.updateFramePlacement(self.model, self.data, fid).translation
        return out

    def link_segments(self, q: np.ndarray) -> np.ndarray:
        """Capsule axis of each moving link group in the world [m], shape (m, 2, 3).

        One row per capsule (:attr:`segment_names`). The SCARA's: row 0 arm 1 from the J1 axis
        to the J2 axis (arm plane); row 1 arm 2 from the J2 axis to the J3 axis; row 2 the quill
        and EOAT along the J3 axis, from the top of the spline shaft to the tool tip. Radii:
        :attr:`link_radii`.
        """
        pin.forwardKinematics(self.model, self.data, self._q(q))
        return self._segments_from_data()

    def link_speeds(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Upper bound of the speed of any point of each capsule [m/s], shape (m,).

        The speed of a rigid body's point is convex in the point, so over a capsule it is at
        most ``max(|v(a)|, |v(b)|) + |omega| r`` (endpoints a, b, radius r); for a capsule that
        covers several bodies (the SCARA's quill group) ``|omega|`` is the fastest of them (the
        EOAT also turns with J4).
        """
        pin.forwardKinematics(self.model, self.data, self._q(q), self._q(qd))
        return self._speeds_from_data()

    def tool_motion(
        self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tool position [m], linear velocity [m/s] and classical linear acceleration [m/s²],
        each shape (3,), world frame, at joints ``q`` moving at ``qd`` and accelerating at
        ``qdd`` (one Pinocchio pass)."""
        pin.forwardKinematics(self.model, self.data, self._q(q), self._q(qd), self._q(qdd))
        pos = pin.updateFramePlacement(self.model, self.data, self._tool_fid).translation.copy()
        vel = pin.getFrameVelocity(self.model, self.data, self._tool_fid, _LWA).linear.copy()
        acc = pin.getFrameClassicalAcceleration(
            self.model, self.data, self._tool_fid, _LWA
        ).linear.copy()
        return pos, vel, acc

    def evaluate(self, q: np.ndarray, qd: np.ndarray) -> KinematicState:
        """Tool position and velocity, link segments and link speeds from one kinematics pass."""
        pin.forwardKinematics(self.model, self.data, self._q(q), self._q(qd))
        pos = pin.updateFramePlacement(self.model, self.data, self._tool_fid).translation.copy()
        vel = pin.getFrameVelocity(self.model, self.data, self._tool_fid, _LWA).vector.copy()
        segments, speeds = self._capsules_from_data()
        return KinematicState(
            tool_position=pos,
            tool_velocity=vel,
            link_segments=segments,
            link_speeds=speeds,
        )

    def inverse_kinematics(
        self, position_in_world: np.ndarray | Sequence[float], tool_yaw: float = 0.0, elbow: int = 1
    ) -> np.ndarray:
        """The SCARA's analytic inverse kinematics (:meth:`ScaraChain.inverse`): joint positions
        that put the tool tip at a point with a given yaw about world z [rad], ``elbow`` +1
        (q2 >= 0) or -1.

        Raises:
            CellError: not a SCARA (use :meth:`solve_ik`), out of reach or beyond a limit.
        """
        if self.scara is None:
            raise CellError(
                f"robot {self.spec.name!r}: the analytic inverse kinematics is the SCARA's; "
                "expected solve_ik for this chain"
            )
        return self.scara.inverse(self.tool_position, position_in_world, tool_yaw, elbow)

    def solve_ik(
        self,
        position_in_world: np.ndarray | Sequence[float],
        *,
        z_axis: np.ndarray | Sequence[float] | None = None,
        rotation: np.ndarray | None = None,
        start: np.ndarray | None = None,
    ) -> np.ndarray | None:
        """Joint positions within the limits that put the tool frame at ``position_in_world``
        [m] (with its z axis along ``z_axis``, or at ``rotation``, if given), nearest to
        ``start`` (default: the middle of the limits); None if unreachable
        (:func:`fenceless.cell.robot.chain.ik.solve`)."""
        p = np.asarray(position_in_world, dtype=float)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise CellError(f"position_in_world={p.tolist()}, expected 3 finite values [m]")
        z = None
        if z_axis is not None:
            z = np.asarray(z_axis, dtype=float)
            if z.shape != (3,) or not np.linalg.norm(z) > 0.0:
                raise CellError(f"z_axis={z.tolist()}, expected a non-zero 3-vector")
            z = z / np.linalg.norm(z)
        R = None if rotation is None else np.asarray(rotation, dtype=float)
        target = IkTarget(p, z, R)
        q0 = 0.5 * (self.spec.lower + self.spec.upper) if start is None else np.asarray(start)
        return solve(self._forward, target, self.spec.lower, self.spec.upper, q0)

    def ik_error(
        self,
        q: np.ndarray,
        position_in_world: np.ndarray,
        z_axis: np.ndarray | None = None,
    ) -> tuple[float, float]:
        """The position error [m] and z-axis error at ``q`` for a :meth:`solve_ik` target."""
        z = None if z_axis is None else np.asarray(z_axis, float) / np.linalg.norm(z_axis)
        return task_error(self._forward, IkTarget(np.asarray(position_in_world, float), z), q)

    # ------------------------------------------------------------------ internals

    def _forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tool position, rotation and world-aligned Jacobian (6, n; spec joint order)."""
        model, data = self.model, self.data
        qp = self._q(q)
        pin.computeJointJacobians(model, data, qp)
        M = pin.updateFramePlacement(model, data, self._tool_fid)
        J = pin.getFrameJacobian(model, data, self._tool_fid, _LWA)[:, self._perm]
        return M.translation.copy(), M.rotation.copy(), J

    def _q(self, q: np.ndarray) -> np.ndarray:
        qa = np.asarray(q, dtype=float)
        if qa.shape != (self.spec.n_joints,):
            raise CellError(
                f"joint vector has shape {qa.shape}, expected ({self.spec.n_joints},) "
                f"for joints {list(self.spec.joint_names)}"
            )
        if self._identity_order:
            return qa
        out = np.empty_like(qa)
        out[self._perm] = qa
        return out

    def _frame_id(self, name: str) -> int:
        cached = self._fids.get(name)
        if cached is not None:
            return cached
        fid = self.model.getFrameId(name)
        if fid >= self.model.nframes:
            raise CellError(
                f"robot {self.spec.name!r} has no frame {name!r}; "
                f"valid frames: {list(self.spec.link_names)}"
            )
        self._fids[name] = int(fid)
        return int(fid)

    def _segments_from_data(self) -> np.ndarray:
        return self._capsules_from_data()[0]

    def _speeds_from_data(self) -> np.ndarray:
        return self._capsules_from_data()[1]

    def _capsules_from_data(self) -> tuple[np.ndarray, np.ndarray]:
        """Capsule axes (m, 2, 3) and speed bounds (m,) from the last forward kinematics
        (:func:`fenceless.cell.robot.kinematics_kernels.capsules_and_speeds`)."""
        oMi = self.data.oMi
        v = self.data.v  # spatial velocities of the joint frames, local axes: [linear; angular]
        H = np.array([oMi[j].homogeneous for j in self._carrier])
        V = np.array([v[j].vector for j in self._all_group_joints])
        return capsules_and_speeds(
            H, V, self._seg_local, self._carrier_rows, self._group_of_row, self._radii
        )


def _place_base(model: pin.Model, base: pin.SE3) -> None:
    """Put the model's root at ``base`` in the world: the joints and frames on the root."""
    for j in range(1, model.njoints):
        if model.parents[j] == 0:
            model.jointPlacements[j] = base * model.jointPlacements[j]
    for i in range(1, len(model.frames)):
        if model.frames[i].parentJoint == 0:
            model.frames[i].placement = base * model.frames[i].placement
