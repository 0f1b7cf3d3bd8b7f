"""SCARA kinematics with Pinocchio, built from the same URDF as the simulation.

``Kinematics(spec)`` gives the tool pose and velocity and a capsule description of the moving
links for the safety code: each moving link group (arm 1, arm 2, the quill with the EOAT) is a
segment with a radius such that the capsule contains every collision primitive of the group
(radii computed from the URDF collision geometry, not hand constants), and a bound on the speed
of any of its points. All positions are in the world frame (= the URDF root frame), SI units.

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
from fenceless.cell.robot.kinematics_kernels import capsules_and_speeds
from fenceless.cell.robot.model import CollisionShape, RobotSpec
from fenceless.safety.geometry import segment_distances

SEGMENT_NAMES = ("arm1", "arm2", "quill")
"""Names of the capsule segments, in order: J1→J2, J2→J3 axis, quill/EOAT along the J3 axis."""

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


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
    """Forward kinematics, velocities, link capsules and a SCARA inverse for one robot.

    Args:
        spec: the robot, read from its URDF by :meth:`RobotSpec.from_urdf`.

    Raises:
        CellError: if Pinocchio cannot build the model, its joints differ from the spec's, or
            the robot is not a SCARA with the J3/J4 axes coaxial and the tool on them.
    """

    def __init__(self, spec: RobotSpec) -> None:
        self.spec = spec
        where = f"URDF {str(spec.urdf_path)!r}"
        try:
            self.model = pin.buildModelFromUrdf(str(spec.urdf_path))
        except Exception as exc:
            raise CellError(f"{where}: Pinocchio could not build the model ({exc})") from None
        model = self.model
        self.data = model.createData()
        self._fids: dict[str, int] = {}
        self._speed_data = model.createData()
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
        self._build_segments(where)
        self._build_ik_constants(where)

    # ------------------------------------------------------------------ public queries

    @property
    def segment_names(self) -> tuple[str, ...]:
        """Names of the capsule segments (``SEGMENT_NAMES``)."""
        return SEGMENT_NAMES

    @property
    def segment_links(self) -> tuple[tuple[str, ...], ...]:
        """Links covered by each capsule segment."""
        return self._segment_links

    @property
    def link_radii(self) -> np.ndarray:
        """Capsule radius of each segment [m], shape (m,) (a copy)."""
        return self._radii.copy()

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
        """A vertical capsule around the J1 axis holding every collision primitive of the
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
        axis = self._j1_xy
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

        Row 0: arm 1 from the J1 axis to the J2 axis (arm plane); row 1: arm 2 from the J2 axis
        to the J3 axis; row 2: the quill and EOAT along the J3 axis, from the top of the spline
        shaft to the tool tip. Radii: :attr:`link_radii`.
        """
        pin.forwardKinematics(self.model, self.data, self._q(q))
        return self._segments_from_data()

    def link_speeds(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Upper bound of the speed of any point of each capsule [m/s], shape (m,).

        The speed of a rigid body's point is convex in the point, so over a capsule it is at
        most ``max(|v(a)|, |v(b)|) + |omega| r`` (endpoints a, b, radius r); for the quill group
        ``|omega|`` is the fastest of its bodies (the EOAT also turns with J4).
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
        """Joint positions that put the tool tip at a point with a given yaw (analytic SCARA IK).

        Uses the link lengths and joint axes read from the URDF (``RobotSpec``), the J1 axis
        position and the tool offset of the model.

        Args:
            position_in_world: tool tip target (x, y, z) [m].
            tool_yaw: rotation of the tool frame about world z [rad].
            elbow: +1 for the solution with q2 >= 0, -1 for q2 <= 0.

        Returns:
            q [rad, rad, m, rad], shape (n,), within the joint limits (q1, q2, q4 wrapped to
            [-pi, pi]).

        Raises:
            CellError: if the point is out of reach or the solution violates a joint limit.
        """
        if elbow not in (1, -1):
            raise CellError(f"elbow={elbow!r}, expected +1 or -1")
        p = np.asarray(position_in_world, dtype=float)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise CellError(f"position_in_world={p.tolist()}, expected 3 finite values [m]")
        L1, L2 = (float(v) for v in self.spec.link_lengths)
        dx, dy = p[0] - self._j1_xy[0], p[1] - self._j1_xy[1]
        r2 = dx * dx + dy * dy
        c = (r2 - L1 * L1 - L2 * L2) / (2.0 * L1 * L2)
        if not -1.0 <= c <= 1.0:
            raise CellError(
                f"tool target {p.round(4).tolist()} is {math.sqrt(r2):.4f} m from the J1 axis, "
                f"expected within [{abs(L1 - L2):.4f}, {L1 + L2:.4f}] m"
            )
        beta = elbow * math.acos(c)  # arm-2 angle relative to arm 1
        theta1 = math.atan2(dy, dx) - math.atan2(L2 * math.sin(beta), L1 + L2 * math.cos(beta))
        s1, s2, s4 = self._yaw_signs
        q = np.zeros(self.spec.n_joints)
        q[0] = _wrap((theta1 - self._phi1) / s1)
        q[1] = _wrap((beta - self._phi2) / s2)
        q[2] = (p[2] - self._z_tool0) / self._j3_dz
        q[3] = _wrap((tool_yaw - self._yaw0 - s1 * q[0] - s2 * q[1]) / s4)
        if not self.spec.within_limits(q, tol=1e-12):
            raise CellError(
                f"tool target {p.round(4).tolist()} (yaw {tool_yaw:.4f} rad, elbow {elbow:+d}) "
                f"needs q = {q.round(4).tolist()}, outside the joint limits "
                f"lower={self.spec.lower.tolist()}, upper={self.spec.upper.tolist()}"
            )
        q = np.clip(q, self.spec.lower, self.spec.upper)
        check = self.tool_position(q)
        if np.linalg.norm(check - p) > 1e-9:
            raise CellError(
                f"URDF {str(self.spec.urdf_path)!r}: analytic SCARA IK misses the target by "
                f"{np.linalg.norm(check - p):.3g} m; the model is not a planar SCARA"
            )
        return q

    # ------------------------------------------------------------------ internals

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

    def _build_segments(self, where: str) -> None:
        """Segments in their carrier joint frames and radii from the collision primitives."""
        model, data = self.model, self.data
        if len(self._jid) < 3:
            raise CellError(f"{where}: expected at least 3 actuated joints for the link capsules")
        j1, j2, j3 = self._jid[:3]
        q0 = np.zeros(model.nq)
        pin.forwardKinematics(model, data, q0)
        pin.updateFramePlacements(model, data)
        self._carrier = (j1, j2, j3)
        self._group: tuple[tuple[int, ...], ...] = ((j1,), (j2,), tuple(self._jid[2:]))
        self._all_group_joints = [j for g in self._group for j in g]
        self._group_starts = np.cumsum([0] + [len(g) for g in self._group[:-1]])
        self._carrier_rows = self._group_starts.copy()  # each group's first joint carries it
        self._group_of_row = np.array(
            [k for k, g in enumerate(self._group) for _ in g], dtype=np.int64
        )
        seg_local = np.zeros((3, 2, 3))
        seg_local[0, 1] = model.jointPlacements[j2].translation
        seg_local[1, 1] = model.jointPlacements[j3].translation
        # quill group: along the J3 axis, from the top of its geometry to the tool tip
        u = np.asarray(self.spec.joint_axes[2], dtype=float)
        M3inv = data.oMi[j3].inverse()
        _, shapes = self._group_shapes(self._group[2])
        tool_local = (M3inv * data.oMf[self._tool_fid]).translation
        for jid in self._jid[3:]:
            M = M3inv * data.oMi[jid]
            axis = M.rotation @ self.spec.joint_axes[self._jid.index(jid)]
            if abs(abs(float(axis @ u)) - 1.0) > 1e-9 or _off_axis(M.translation, u) > 1e-9:
                raise CellError(
                    f"{where}: joint {model.names[jid]!r} is not coaxial with the J3 axis, "
                    "expected a SCARA whose J4 turns about the J3 axis"
                )
        if _off_axis(tool_local, u) > 1e-9:
            raise CellError(
                f"{where}: tool frame {self.spec.tool_frame!r} is "
                f"{_off_axis(tool_local, u):.4g} m off the J3 axis, expected on it"
            )
        s_tool = float(tool_local @ u)
        s_pts = [s_tool]
        for fid, shape in shapes:
            T = (M3inv * data.oMf[fid]).homogeneous
            s_pts.extend((shape.points_in_link() @ T[:3, :3].T @ u + T[:3, 3] @ u).tolist())
        # from the top of the quill geometry to the tool tip (or the lowest geometry point)
        seg_local[2, 0] = u * min(s_pts)
        seg_local[2, 1] = u * max(s_pts)
        self._seg_local = seg_local

        radii = np.zeros(3)
        names: list[tuple[str, ...]] = []
        for k in range(3):
            jid = self._carrier[k]
            Minv = data.oMi[jid].inverse()
            links, shapes = self._group_shapes(self._group[k])
            names.append(links)
            r = 0.0
            for fid, shape in shapes:
                T = (Minv * data.oMf[fid]).homogeneous
                r = max(r, _shape_distance_to_segment(shape, T, seg_local[k]))
            if r <= 0.0:
                raise CellError(
                    f"{where}: links {list(links)} (segment {SEGMENT_NAMES[k]!r}) have no "
                    "collision geometry, expected at least one primitive"
                )
            radii[k] = r
        self._radii = radii
        self._segment_links = tuple(names)

    def _group_shapes(
        self, joints: tuple[int, ...]
    ) -> tuple[tuple[str, ...], list[tuple[int, CollisionShape]]]:
        links: list[str] = []
        shapes: list[tuple[int, CollisionShape]] = []
        for fid, frame in enumerate(self.model.frames):
            if frame.type != pin.FrameType.BODY or frame.parentJoint not in joints:
                continue
            links.append(frame.name)
            for shape in self.spec.collision_shapes.get(frame.name, ()):
                shapes.append((fid, shape))
        return tuple(links), shapes

    def _build_ik_constants(self, where: str) -> None:
        model, data = self.model, self.data
        j1, j2, j3 = self._jid[:3]
        pin.forwardKinematics(model, data, np.zeros(model.nq))
        M_tool = pin.updateFramePlacement(model, data, self._tool_fid)
        self._j1_xy = data.oMi[j1].translation[:2].copy()
        self._z_tool0 = float(M_tool.translation[2])
        a1 = data.oMi[j1].rotation @ self._seg_local[0, 1]
        a2 = data.oMi[j2].rotation @ self._seg_local[1, 1]
        self._phi1 = math.atan2(a1[1], a1[0])
        self._phi2 = _wrap(math.atan2(a2[1], a2[0]) - self._phi1)
        self._yaw0 = math.atan2(M_tool.rotation[1, 0], M_tool.rotation[0, 0])
        signs = []
        for i in (0, 1, 3) if self.spec.n_joints >= 4 else (0, 1):
            jid = self._jid[i]
            az = float((data.oMi[jid].rotation @ self.spec.joint_axes[i])[2])
            if abs(abs(az) - 1.0) > 1e-9:
                raise CellError(f"{where}: joint {model.names[jid]!r} axis is not vertical")
            signs.append(az)
        if len(signs) == 2:
            signs.append(1.0)
        self._yaw_signs = (signs[0], signs[1], signs[2])
        dz = float((data.oMi[j3].rotation @ self.spec.joint_axes[2])[2])
        if abs(abs(dz) - 1.0) > 1e-9:
            raise CellError(f"{where}: joint {model.names[j3]!r} axis is not vertical")
        self._j3_dz = dz


def _wrap(a: float) -> float:
    """Angle wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _off_axis(p: np.ndarray, u: np.ndarray) -> float:
    """Distance [m] of point ``p`` from the line through the origin along unit ``u``."""
    return float(np.linalg.norm(p - (p @ u) * u))


def _point_segment_distance(pts: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """Distances [m] of points (k, 3) from the segment ``seg`` (2, 3)."""
    return segment_distances(pts, seg[None])[0][:, 0]


def _shape_distance_to_segment(shape: CollisionShape, T: np.ndarray, seg: np.ndarray) -> float:
    """Radius [m] a capsule on ``seg`` needs to contain ``shape`` (placed by ``T`` (4, 4)).

    Boxes and cylinders: the farthest point of a polytope containing the shape (distance to a
    segment is convex, so its maximum over a convex set is at a vertex). Spheres: centre
    distance plus radius.
    """
    if shape.kind == "sphere":
        c = (T @ shape.transform_shape_to_link)[:3, 3]
        return float(_point_segment_distance(c[None, :], seg)[0] + shape.size[0])
    pts = shape.points_in_link() @ T[:3, :3].T + T[:3, 3]
    return float(_point_segment_distance(pts, seg).max())
