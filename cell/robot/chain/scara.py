"""The SCARA's fast paths: three link capsules (arm 1, arm 2, the quill with the EOAT) and the
analytic inverse kinematics.

A chain is a SCARA here when its first three actuated joints turn about / slide along vertical
axes with J1 and J2 revolute and parallel to J3 (the URDF gives link lengths: see
:attr:`fenceless.cell.robot.model.RobotSpec.link_lengths`), every later joint turns about the J3
axis, and the tool frame lies on that axis. Then arm 1 is the segment from the J1 to the J2
axis, arm 2 from the J2 to the J3 axis, and the quill group runs along the J3 axis from the top
of its geometry to the tool tip; each radius holds the group's collision primitives
(:func:`fenceless.cell.robot.chain.capsules.shape_distance_to_segment`). The generic code
(:func:`fenceless.cell.robot.chain.capsules.per_body_capsules`, the bounded least-squares IK of
:mod:`fenceless.cell.robot.chain.ik`) gives the same tool poses and contains the same
primitives; the tests hold them to each other on the SCARA.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from fenceless.cell.errors import CellError
from fenceless.cell.robot.chain.capsules import CapsuleLayout, shape_distance_to_segment
from fenceless.cell.robot.model import CollisionShape, RobotSpec

SEGMENT_NAMES = ("arm1", "arm2", "quill")
"""Names of the SCARA's capsule segments, in order: J1→J2, J2→J3 axis, quill/EOAT along the J3
axis."""


class _NotScaraError(Exception):
    """Internal: the chain is not a SCARA (the generic code serves it)."""


def _wrap(a: float) -> float:
    """Angle wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _off_axis(p: np.ndarray, u: np.ndarray) -> float:
    """Distance [m] of point ``p`` from the line through the origin along unit ``u``."""
    return float(np.linalg.norm(p - (p @ u) * u))


class ScaraChain:
    """A SCARA's capsule layout and analytic inverse kinematics (built by :meth:`detect`).

    Attributes:
        capsules: the three capsules.
        envelope_reach: the J3 axis's largest horizontal distance from the J1 axis [m]
            (L1 + L2).
    """

    def __init__(
        self, model: Any, data: Any, spec: RobotSpec, jids: Sequence[int], tool_fid: int
    ) -> None:
        self.spec = spec
        self._jid = list(jids)
        if spec.link_lengths is None or len(self._jid) < 3:
            raise _NotScaraError
        self._build_segments(model, data, spec, tool_fid)
        self._build_ik_constants(model, data, spec, tool_fid)
        self.envelope_reach = float(spec.link_lengths.sum())

    @classmethod
    def detect(
        cls, model: Any, data: Any, spec: RobotSpec, jids: Sequence[int], tool_fid: int
    ) -> ScaraChain | None:
        """The SCARA layout of the chain, or None when it is not a SCARA (module docstring)."""
        try:
            return cls(model, data, spec, jids, tool_fid)
        except _NotScaraError:
            return None

    @property
    def base_axis_xy(self) -> np.ndarray:
        """The J1 axis in the world floor plane [m], shape (2,)."""
        return self._j1_xy.copy()

    def inverse(
        self,
        tool_position: Callable[[np.ndarray], np.ndarray],
        position_in_world: np.ndarray | Sequence[float],
        tool_yaw: float = 0.0,
        elbow: int = 1,
    ) -> np.ndarray:
        """Joint positions that put the tool tip at a point with a given yaw.

        Uses the link lengths and joint axes read from the URDF (``RobotSpec``), the J1 axis
        position and the tool offset of the model; ``tool_position(q)`` (the forward
        kinematics) checks the solution.

        Args:
            tool_position: the tool frame origin [m] (3,) for joints q.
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
        assert self.spec.link_lengths is not None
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
        if self.spec.n_joints >= 4:
            q[3] = _wrap((tool_yaw - self._yaw0 - s1 * q[0] - s2 * q[1]) / s4)
        if not self.spec.within_limits(q, tol=1e-12):
            raise CellError(
                f"tool target {p.round(4).tolist()} (yaw {tool_yaw:.4f} rad, elbow {elbow:+d}) "
                f"needs q = {q.round(4).tolist()}, outside the joint limits "
                f"lower={self.spec.lower.tolist()}, upper={self.spec.upper.tolist()}"
            )
        q = np.clip(q, self.spec.lower, self.spec.upper)
        check = tool_position(q)
        if np.linalg.norm(check - p) > 1e-9:
            raise CellError(
                f"URDF {str(self.spec.urdf_path)!r}: analytic SCARA IK misses the target by "
                f"{np.linalg.norm(check - p):.3g} m; the model is not a planar SCARA"
            )
        return q

    # ------------------------------------------------------------------ construction

    def _build_segments(self, model: Any, data: Any, spec: RobotSpec, tool_fid: int) -> None:
        """Segments in their carrier joint frames and radii from the collision primitives."""
        j1, j2, j3 = self._jid[:3]
        q0 = np.zeros(model.nq)
        pin.forwardKinematics(model, data, q0)
        pin.updateFramePlacements(model, data)
        carrier = (j1, j2, j3)
        group: tuple[tuple[int, ...], ...] = ((j1,), (j2,), tuple(self._jid[2:]))
        seg_local = np.zeros((3, 2, 3))
        seg_local[0, 1] = model.jointPlacements[j2].translation
        seg_local[1, 1] = model.jointPlacements[j3].translation
        # quill group: along the J3 axis, from the top of its geometry to the tool tip
        u = np.asarray(spec.joint_axes[2], dtype=float)
        M3inv = data.oMi[j3].inverse()
        _, shapes = _group_shapes(model, spec, group[2])
        tool_local = (M3inv * data.oMf[tool_fid]).translation
        for jid in self._jid[3:]:
            M = M3inv * data.oMi[jid]
            axis = M.rotation @ spec.joint_axes[self._jid.index(jid)]
            if abs(abs(float(axis @ u)) - 1.0) > 1e-9 or _off_axis(M.translation, u) > 1e-9:
                raise _NotScaraError  # J4 does not turn about the J3 axis
        if _off_axis(tool_local, u) > 1e-9:
            raise _NotScaraError  # the tool frame is off the J3 axis
        s_tool = float(tool_local @ u)
        s_pts = [s_tool]
        for fid, shape in shapes:
            T = (M3inv * data.oMf[fid]).homogeneous
            s_pts.extend((shape.points_in_link() @ T[:3, :3].T @ u + T[:3, 3] @ u).tolist())
        # from the top of the quill geometry to the tool tip (or the lowest geometry point)
        seg_local[2, 0] = u * min(s_pts)
        seg_local[2, 1] = u * max(s_pts)

        radii = np.zeros(3)
        names: list[tuple[str, ...]] = []
        for k in range(3):
            jid = carrier[k]
            Minv = data.oMi[jid].inverse()
            links, shapes = _group_shapes(model, spec, group[k])
            names.append(links)
            r = 0.0
            for fid, shape in shapes:
                T = (Minv * data.oMf[fid]).homogeneous
                r = max(r, shape_distance_to_segment(shape, T, seg_local[k]))
            if r <= 0.0:
                raise _NotScaraError  # a group without geometry: the generic capsules skip it
            radii[k] = r
        self._seg_local = seg_local
        self.capsules = CapsuleLayout(
            names=SEGMENT_NAMES,
            links=tuple(names),
            carriers=carrier,
            groups=group,
            segments_local=seg_local,
            radii=radii,
        )

    def _build_ik_constants(self, model: Any, data: Any, spec: RobotSpec, tool_fid: int) -> None:
        j1, j2, j3 = self._jid[:3]
        pin.forwardKinematics(model, data, np.zeros(model.nq))
        M_tool = pin.updateFramePlacement(model, data, tool_fid)
        self._j1_xy = data.oMi[j1].translation[:2].copy()
        self._z_tool0 = float(M_tool.translation[2])
        a1 = data.oMi[j1].rotation @ self._seg_local[0, 1]
        a2 = data.oMi[j2].rotation @ self._seg_local[1, 1]
        self._phi1 = math.atan2(a1[1], a1[0])
        self._phi2 = _wrap(math.atan2(a2[1], a2[0]) - self._phi1)
        self._yaw0 = math.atan2(M_tool.rotation[1, 0], M_tool.rotation[0, 0])
        signs = []
        for i in (0, 1, 3) if spec.n_joints >= 4 else (0, 1):
            jid = self._jid[i]
            if spec.joint_types[i] != "revolute":
                raise _NotScaraError
            az = float((data.oMi[jid].rotation @ spec.joint_axes[i])[2])
            if abs(abs(az) - 1.0) > 1e-9:
                raise _NotScaraError  # a joint axis that is not vertical
            signs.append(az)
        if len(signs) == 2:
            signs.append(1.0)
        self._yaw_signs = (signs[0], signs[1], signs[2])
        dz = float((data.oMi[j3].rotation @ spec.joint_axes[2])[2])
        if abs(abs(dz) - 1.0) > 1e-9 or spec.joint_types[2] != "prismatic":
            raise _NotScaraError  # J3 is not a vertical slide
        self._j3_dz = dz


def _group_shapes(
    model: Any, spec: RobotSpec, joints: tuple[int, ...]
) -> tuple[tuple[str, ...], list[tuple[int, CollisionShape]]]:
    links: list[str] = []
    shapes: list[tuple[int, CollisionShape]] = []
    for fid, frame in enumerate(model.frames):
        if frame.type != pin.FrameType.BODY or frame.parentJoint not in joints:
            continue
        links.append(frame.name)
        for shape in spec.collision_shapes.get(frame.name, ()):
            shapes.append((fid, shape))
    return tuple(links), shapes
