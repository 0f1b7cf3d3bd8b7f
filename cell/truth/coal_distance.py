"""Exact robot-worker distances for any link geometry: the URDF's primitives and the workers'
boxes with coal (the collision library that ships with Pinocchio).

The SCARA's primitives stay upright at any joint state, so their distances have a closed form
(:mod:`fenceless.cell.truth.exact_distance`); an arm such as the KR 6 R900 sixx tilts its links,
and here every (robot primitive, worker box) pair is measured by coal's GJK/EPA on the exact
boxes, cylinders and spheres (a cylinder is a cylinder, not its convex hull). Per link it gives
the distance to the nearest worker box, the witness point on the link and that point's speed from
the commanded joints (:meth:`fenceless.cell.robot.kinematics.Kinematics.point_speed`): the same
:class:`~fenceless.cell.truth.exact_distance.ExactDistances` the upright fast path gives, so ground
truth's moving-contact rule is unchanged. Any arm pose of the worker is measured (a reach too).

Pairs whose bounding spheres are farther apart than the link's best distance so far are not
measured (the spheres hold the shapes, so the bound is true). A test holds this module to the
upright closed form on the SCARA and to PyBullet's closest points on the KR 6.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import coal
import numpy as np
import pinocchio as pin

from fenceless.cell.errors import CellError
from fenceless.cell.robot.kinematics import Kinematics
from fenceless.cell.robot.model import CollisionShape
from fenceless.cell.truth.coal_distance_kernels import placements_and_bounds
from fenceless.cell.truth.exact_distance import ExactDistances

GJK_TOLERANCE = 1e-8
"""coal's GJK stopping tolerance: the distances agree with the SCARA's closed form to within
1e-8 m (the default 1e-6 leaves errors of about 1e-6 m on cylinders)."""

Boxes = tuple[np.ndarray, np.ndarray, np.ndarray]
"""Box centres (b, 3) [m], rotations ``R_world_box`` (b, 3, 3), half extents (b, 3) [m]."""


def coal_shape(shape: CollisionShape) -> tuple[coal.CollisionGeometry, float]:
    """The coal geometry of a URDF primitive and the radius of a sphere about its centre that
    holds it [m].

    Raises:
        CellError: a kind coal is not given here (the spec only holds boxes, cylinders and
            spheres).
    """
    s = [float(v) for v in shape.size]
    if shape.kind == "box":
        return coal.Box(s[0], s[1], s[2]), 0.5 * math.sqrt(s[0] ** 2 + s[1] ** 2 + s[2] ** 2)
    if shape.kind == "cylinder":
        return coal.Cylinder(s[0], s[1]), math.hypot(s[0], 0.5 * s[1])
    if shape.kind == "sphere":
        return coal.Sphere(s[0]), s[0]
    raise CellError(f"link {shape.link!r}: collision kind {shape.kind!r} has no coal geometry")


class CoalRobot:
    """The robot's collision primitives as coal geometry, and their distances to boxes.

    Args:
        kinematics: the robot's kinematics (its spec's primitives, its Pinocchio model and base
            pose).

    Attributes:
        link_names: the links with primitives (static and moving), in Pinocchio's frame order.
        moving: per link: a joint carries it.
    """

    def __init__(self, kinematics: Kinematics) -> None:
        self.kinematics = kinematics
        model = kinematics.model
        self._data = model.createData()
        static = set(kinematics.static_link_names())
        names: list[str] = []
        self._shapes: list[tuple[int, int, coal.CollisionGeometry, pin.SE3, float]] = []
        for fid, frame in enumerate(model.frames):
            if frame.type != pin.FrameType.BODY:
                continue
            shapes = kinematics.spec.collision_shapes.get(frame.name, ())
            if not shapes:
                continue
            names.append(frame.name)
            for sh in shapes:
                geom, radius = coal_shape(sh)
                T = sh.transform_shape_to_link
                local = pin.SE3(np.array(T[:3, :3]), np.array(T[:3, 3]))
                self._shapes.append((len(names) - 1, fid, geom, local, radius))
        self.link_names = tuple(names)
        self.moving = np.array([n not in static for n in names], dtype=np.bool_)
        self.moving.setflags(write=False)
        # each primitive in its joint's frame: frame placement (fixed) times shape pose
        on_joint = [
            (int(model.frames[fid].parentJoint), model.frames[fid].placement * local)
            for _, fid, _, local, _ in self._shapes
        ]
        self._joints = sorted({j for j, _ in on_joint})
        self._joint_of = np.array([self._joints.index(j) for j, _ in on_joint], dtype=np.int64)
        self._link_list = [link for link, _, _, _, _ in self._shapes]
        self._geoms = [geom for _, _, geom, _, _ in self._shapes]
        self._radii = np.array([r for _, _, _, _, r in self._shapes])
        self._local_R = np.array([m.rotation for _, m in on_joint])
        self._local_t = np.array([m.translation for _, m in on_joint])
        self._request = coal.DistanceRequest()
        self._request.gjk_tolerance = GJK_TOLERANCE
        self._request.enable_signed_distance = False  # an overlap is distance 0 (no EPA)
        self._signed = coal.DistanceRequest()
        self._signed.gjk_tolerance = GJK_TOLERANCE
        self._result = coal.DistanceResult()
        self._box_geoms: dict[bytes, coal.Box] = {}

    def _box(self, half: np.ndarray) -> coal.Box:
        key = half.tobytes()
        box = self._box_geoms.get(key)
        if box is None:
            box = coal.Box(*(2.0 * float(v) for v in half))
            self._box_geoms[key] = box
        return box

    def distances(
        self, q: np.ndarray, boxes: Sequence[Boxes], cap: float = math.inf
    ) -> tuple[np.ndarray, np.ndarray]:
        """Per link (:attr:`link_names`): the distance [m] to the nearest of the boxes (every
        worker's, ``boxes``: one :data:`Boxes` per worker) and the link's witness point [m]
        (its point nearest to them, NaN where none was measured), shapes (n,) and (n, 3); a
        link that overlaps a box is at distance 0. A link all of whose primitives are at least
        ``cap`` [m] from the boxes (by a bound: the distance from the primitive's bounding
        sphere to the box, :func:`~fenceless.cell.truth.coal_distance_kernels.
        placements_and_bounds`) gets that lower bound instead (>= ``cap``)."""
        k = self.kinematics
        model, data = k.model, self._data
        pin.forwardKinematics(model, data, k._q(np.asarray(q, dtype=float)))
        H = np.array([data.oMi[j].homogeneous for j in self._joints])
        n = len(self.link_names)
        best = [math.inf] * n
        bound = [math.inf] * n
        witness = np.full((n, 3), np.nan)
        req, res = self._request, self._result
        link_of = self._link_list
        shape_tfs: dict[int, coal.Transform3s] = {}
        for centers, box_rots, halves in boxes:
            rots, centres, gaps = placements_and_bounds(
                H, self._joint_of, self._local_R, self._local_t, self._radii,
                np.ascontiguousarray(centers), np.ascontiguousarray(box_rots),
                np.ascontiguousarray(halves),
            )  # fmt: skip
            for s, row in enumerate(gaps.min(axis=1).tolist()):
                bound[link_of[s]] = min(bound[link_of[s]], row)
            flat = gaps.reshape(-1)
            near = np.flatnonzero(flat < cap)
            if near.size == 0:
                continue
            nb = gaps.shape[1]
            order = near[np.argsort(flat[near])]
            box_tfs: dict[int, coal.Transform3s] = {}
            for idx, g in zip(order.tolist(), flat[order].tolist(), strict=True):
                s, j = divmod(idx, nb)
                link = link_of[s]
                if g >= best[link]:
                    continue
                tf_s = shape_tfs.get(s)
                if tf_s is None:
                    tf_s = shape_tfs[s] = coal.Transform3s(rots[s], centres[s])
                tf_b = box_tfs.get(j)
                if tf_b is None:
                    tf_b = box_tfs[j] = coal.Transform3s(box_rots[j], centers[j])
                res.clear()
                box = self._box(halves[j])
                d = coal.distance(self._geoms[s], tf_s, box, tf_b, req, res)
                if d <= 0.0:  # an overlap: EPA for a witness inside both (unsigned GJK has none)
                    res.clear()
                    coal.distance(self._geoms[s], tf_s, box, tf_b, self._signed, res)
                if d < best[link]:
                    best[link] = max(0.0, d)
                    witness[link] = res.getNearestPoint1()
        # A link measured below cap is exact (every pair whose bound is below its distance
        # was measured); at or beyond cap only the bound is known.
        out = np.array(best)
        for link in range(n):
            if not best[link] < cap:
                out[link] = max(cap, bound[link])
                witness[link] = np.nan
        return out, witness

    def worker_distances(
        self, q: np.ndarray, qd: np.ndarray, boxes: Sequence[Boxes], cap: float = math.inf
    ) -> ExactDistances:
        """:meth:`distances` with each witness point's speed [m/s] (the joints moving at
        ``qd``; 0 on a static link; infinite where no witness was measured, so the moving
        separation counts such a link's bound), as ground truth reads them."""
        d, w = self.distances(q, boxes, cap)
        speeds = np.zeros(len(self.link_names))
        k = self.kinematics
        for i, name in enumerate(self.link_names):
            if not self.moving[i]:
                continue
            speeds[i] = math.inf if np.isnan(w[i, 0]) else k.point_speed(q, qd, name, w[i])
        return ExactDistances(self.link_names, self.moving, d, w, speeds)
