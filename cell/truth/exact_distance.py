"""Exact robot-worker distances from the URDF primitives, when every one stands upright.

The SCARA turns about vertical axes and its quill slides vertically, and every collision
primitive of its URDF is a box or a cylinder whose z axis is along its link's z axis: at any
joint state each is an upright prism (a rectangle or a circle swept vertically). A worker whose
arms hang is upright boxes too. The distance between two upright prisms is exact in closed form:
``sqrt(gap_z² + gap_xy²)``, with ``gap_z`` the gap between their height intervals and ``gap_xy``
the distance between their footprints.

:class:`UprightRobot` checks that the robot qualifies (else the cell keeps PyBullet's queries)
and gives, per moving link, the distance to a set of upright boxes and a witness point on the
link (its point nearest to the worker, where the moving test takes the point speed). PyBullet's
GJK reports the same distances to within 1 mm (box-box 0.8 mm at most over 800 random
placements; a test cross-checks recorded states). The kernels (the prisms' distances, the
chain's forward kinematics and point speeds: :mod:`fenceless.cell.truth.exact_distance_kernels`) are
compiled by numba unless :mod:`fenceless.safety.jit` is off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from fenceless.cell.robot.kinematics import Kinematics
from fenceless.cell.truth.exact_distance_kernels import (
    BOX,
    CYLINDER,
    link_distances,
    worker_link_distances,
    world_shapes,
)

UPRIGHT_TOL = 1e-9
"""A z axis within this of the world's (component-wise) counts as upright."""


def _yaw_upright(R: np.ndarray) -> float | None:
    """The yaw [rad] of a rotation about z, or None if it is not one."""
    R = np.asarray(R, dtype=float)
    if abs(R[2, 2] - 1.0) > UPRIGHT_TOL or abs(R[0, 2]) + abs(R[1, 2]) > UPRIGHT_TOL:
        return None
    return math.atan2(R[1, 0], R[0, 0])


def _chain(model: Any, fids: list[int]) -> tuple[np.ndarray, np.ndarray] | None:
    """The rows of :func:`~fenceless.cell.truth.exact_distance_kernels.chain_poses` for ``model``,
    or None if a joint is not a rotation about or a slide along the vertical."""
    rows = [[0.0] * 8]
    for j in range(1, model.njoints):
        jm = model.joints[j]
        name = jm.shortname()
        if name in ("JointModelRZ", "JointModelPZ"):
            kind, sign = (0.0 if name == "JointModelRZ" else 1.0), 1.0
        elif name in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
            axis = np.asarray(jm.extract().axis, dtype=float)
            if abs(axis[0]) + abs(axis[1]) > UPRIGHT_TOL or abs(abs(axis[2]) - 1.0) > UPRIGHT_TOL:
                return None
            kind = 0.0 if name == "JointModelRevoluteUnaligned" else 1.0
            sign = float(np.sign(axis[2]))
        else:
            return None
        M = model.jointPlacements[j]
        yaw = _yaw_upright(M.rotation)
        if yaw is None:
            return None
        t = M.translation
        rows.append([float(model.parents[j]), kind, sign, float(jm.idx_q), t[0], t[1], t[2], yaw])
    frames = []
    for fid in fids:
        f = model.frames[fid]
        yaw = _yaw_upright(f.placement.rotation)
        if yaw is None:
            return None
        t = f.placement.translation
        frames.append([float(f.parentJoint), t[0], t[1], t[2], yaw])
    return np.array(rows, dtype=float), np.array(frames, dtype=float).reshape(-1, 5)


@dataclass(frozen=True)
class ExactDistances:
    """Exact distances from the workers to every robot link at one instant.

    Attributes:
        link_names: the links, (n,).
        moving: per link: it moves, (n,).
        distances: distance to the nearest worker [m], (n,).
        witnesses: each link's point nearest to the workers [m], (n, 3).
        speeds: that point's speed [m/s], (n,).
    """

    link_names: tuple[str, ...]
    moving: np.ndarray
    distances: np.ndarray
    witnesses: np.ndarray
    speeds: np.ndarray

    minimum: float = field(init=False)
    """Distance to the whole robot [m] (>= 0)."""
    minimum_moving: float = field(init=False)
    """Distance to the links that move [m] (inf if none)."""
    minimum_static: float = field(init=False)
    """Distance to the static links [m] (inf if none)."""

    def __post_init__(self) -> None:
        lo = lo_m = lo_s = math.inf
        for d, m in zip(self.distances.tolist(), self.moving.tolist(), strict=True):
            lo = min(lo, d)
            if m:
                lo_m = min(lo_m, d)
            else:
                lo_s = min(lo_s, d)
        object.__setattr__(self, "minimum", max(0.0, lo))
        object.__setattr__(self, "minimum_moving", max(0.0, lo_m))
        object.__setattr__(self, "minimum_static", max(0.0, lo_s))

    def minimum_moving_faster(self, speed: float) -> float:
        """Distance to the moving links whose witness point moves faster than ``speed``
        [m/s] [m] (inf if none)."""
        lo = math.inf
        for d, m, v in zip(
            self.distances.tolist(), self.moving.tolist(), self.speeds.tolist(), strict=True
        ):
            if m and v > speed:
                lo = min(lo, d)
        return max(0.0, lo)


class UprightRobot:
    """The robot's collision primitives as upright prisms, and their distances.

    Args:
        kinematics: the robot's kinematics (its spec's collision shapes, Pinocchio model).

    Attributes:
        upright: every primitive stays upright at any joint state (all joint axes and shape z
            axes vertical); when False, :meth:`distances` must not be used.
        link_names: the links with primitives (static and moving), in the order of the
            results.
    """

    def __init__(self, kinematics: Kinematics) -> None:
        self.kinematics = kinematics
        model = kinematics.model
        self._data = model.createData()
        spec = kinematics.spec
        static = set(kinematics.static_link_names())
        axes_up = all(
            abs(abs(float(a[2])) - 1.0) <= UPRIGHT_TOL and abs(a[0]) + abs(a[1]) <= UPRIGHT_TOL
            for a in np.asarray(spec.joint_axes, dtype=float)
        )
        names: list[str] = []
        fids: list[int] = []
        rows: list[list[float]] = []
        link_of: list[int] = []
        upright = axes_up
        for fid, frame in enumerate(model.frames):
            if frame.type != pin.FrameType.BODY:
                continue
            shapes = spec.collision_shapes.get(frame.name, ())
            if not shapes:
                continue
            names.append(frame.name)
            fids.append(fid)
            for sh in shapes:
                T = sh.transform_shape_to_link
                if abs(T[2, 2] - 1.0) > UPRIGHT_TOL or sh.kind not in ("box", "cylinder"):
                    upright = False
                    continue
                yaw = math.atan2(T[1, 0], T[0, 0])
                if sh.kind == "box":
                    hx, hy, hz = (0.5 * float(v) for v in sh.size)
                    kind = BOX
                else:
                    r, length = (float(v) for v in sh.size)
                    hx = hy = r
                    hz = 0.5 * length
                    kind = CYLINDER
                rows.append([kind, T[0, 3], T[1, 3], T[2, 3], yaw, hx, hy, hz])
                link_of.append(len(names) - 1)
        self.link_names = tuple(names)
        self.moving = np.array([n not in static for n in names], dtype=np.bool_)
        """Per link of :attr:`link_names`: it moves (False: a static link, speed 0)."""
        self.moving.setflags(write=False)
        self._fids = fids
        self._local = np.array(rows, dtype=float).reshape(-1, 8)
        self._link_of = np.array(link_of, dtype=np.int64)
        chain = _chain(model, fids)
        self.upright = upright and chain is not None and self._stays_upright()
        self._joints: np.ndarray
        self._frames: np.ndarray
        self._joints, self._frames = (
            chain if chain is not None else (np.zeros((1, 8)), np.zeros((0, 5)))
        )
        # ancestors[f, j]: joint j moves frame f
        self._ancestors = np.zeros((len(fids), self._joints.shape[0]), dtype=np.bool_)
        if chain is not None:
            for f, fid in enumerate(fids):
                j = int(model.frames[fid].parentJoint)
                while j > 0:
                    self._ancestors[f, j] = True
                    j = int(model.parents[j])

    def _stays_upright(self, samples: int = 32) -> bool:
        """Every moving link frame's z axis is vertical at random joint states (seeded)."""
        k = self.kinematics
        model, data = k.model, self._data
        rng = np.random.default_rng(0)
        lo = np.where(np.isfinite(model.lowerPositionLimit), model.lowerPositionLimit, -np.pi)
        hi = np.where(np.isfinite(model.upperPositionLimit), model.upperPositionLimit, np.pi)
        for _ in range(samples):
            pin.forwardKinematics(model, data, rng.uniform(lo, hi))
            for fid in self._fids:
                R = pin.updateFramePlacement(model, data, fid).rotation
                if abs(R[2, 2] - 1.0) > UPRIGHT_TOL:
                    return False
        return True

    def poses(self, q: np.ndarray) -> np.ndarray:
        """Each moving link's pose at joints ``q``: rows (x, y, z, cos yaw, sin yaw), (n, 5)."""
        k = self.kinematics
        model, data = k.model, self._data
        pin.forwardKinematics(model, data, k._q(np.asarray(q, dtype=float)))
        out = np.empty((len(self._fids), 5))
        for i, fid in enumerate(self._fids):
            M = pin.updateFramePlacement(model, data, fid)
            out[i, 0:3] = M.translation
            R = M.rotation
            out[i, 3] = R[0, 0]
            out[i, 4] = R[1, 0]
        return out

    def shapes(self, q: np.ndarray) -> np.ndarray:
        """The moving primitives in the world at joints ``q``, (s, 9) (see
        :func:`link_distances`)."""
        return world_shapes(self._local, self._link_of, self.poses(q))

    def worker_distances(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        body: tuple[np.ndarray, np.ndarray, np.ndarray],
        x: float,
        y: float,
        heading: float,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`distances` to a worker with hanging arms whose boxes in the body frame are
        ``body`` (centres (b, 3), yaws (b,), half extents (b, 3)), standing at (x, y) [m]
        facing ``heading`` [rad], and each witness point's speed [m/s] with the joints moving
        at ``qd``; one compiled call (the chain's forward kinematics and point velocities,
        which tests check against Pinocchio)."""
        c, yaw, h = body
        return worker_link_distances(
            np.asarray(q, dtype=float), np.asarray(qd, dtype=float), self._joints,
            self._frames, self._ancestors, self._local, self._link_of, c, yaw, h, float(x),
            float(y), float(heading),
        )  # fmt: skip

    def distances(self, q: np.ndarray, boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per moving link (:attr:`link_names`): the exact distance [m] to the upright
        ``boxes`` (b, 8) and the link's witness point [m] (n, 3)."""
        return link_distances(self.shapes(q), self._link_of, len(self.link_names), boxes)
