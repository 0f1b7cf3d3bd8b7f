"""Link capsules of any serial chain, fitted to the URDF's collision primitives.

A capsule (a segment and a radius) bounds one moving rigid body: the links a joint carries
(Pinocchio merges the links joined by fixed joints onto their joint). Its axis is the principal
direction of the body's primitive points (the hull points of :meth:`CollisionShape.
points_in_link`: box corners, the circumscribed polygons of cylinder ends, sphere centres with
their radius), its ends the tightest ones for the smallest radius about that axis, and its
radius the largest distance of any primitive from the segment (distance to a segment is convex,
so over a polytope it is largest at a vertex; a sphere adds its radius): every primitive lies
inside. The SCARA's three capsules (arm 1, arm 2, the quill with the EOAT) are a special layout
of the same record (:mod:`fenceless.cell.robot.chain.scara`).

:class:`CapsuleLayout` is what :class:`fenceless.cell.robot.kinematics.Kinematics` evaluates
each step (:func:`fenceless.cell.robot.kinematics_kernels.capsules_and_speeds`): per capsule,
the joint frame it rides on (its carrier), the joints whose bodies it covers (its group: their
fastest angular speed bounds the rotation term of its speed bound), the segment in the carrier
frame and the radius.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from fenceless.cell.errors import CellError
from fenceless.cell.robot.model import CollisionShape
from fenceless.safety.geometry import segment_distances


@dataclass(frozen=True, eq=False)
class CapsuleLayout:
    """The moving links as capsules, in their carrier joint frames.

    Attributes:
        names: one name per capsule (the SCARA's ``arm1``, ``arm2``, ``quill``; else the first
            link with geometry the capsule covers).
        links: the links each capsule covers.
        carriers: Pinocchio joint id each capsule rides on, (m,).
        groups: the Pinocchio joint ids whose bodies each capsule covers.
        segments_local: segment ends in the carrier frame [m], (m, 2, 3).
        radii: radii [m], (m,).
    """

    names: tuple[str, ...]
    links: tuple[tuple[str, ...], ...]
    carriers: tuple[int, ...]
    groups: tuple[tuple[int, ...], ...]
    segments_local: np.ndarray
    radii: np.ndarray

    def __post_init__(self) -> None:
        m = len(self.names)
        if m == 0:
            raise CellError("a robot without moving collision geometry has no link capsules")
        for name in ("segments_local", "radii"):
            a = np.array(getattr(self, name), dtype=float)
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        if self.segments_local.shape != (m, 2, 3) or self.radii.shape != (m,):
            raise CellError(
                f"capsule layout: segments {self.segments_local.shape}, radii "
                f"{self.radii.shape}, expected ({m}, 2, 3) and ({m},)"
            )

    @property
    def group_joints(self) -> list[int]:
        """Every group's joints, group after group (the rows of the speed kernel's ``V``)."""
        return [j for g in self.groups for j in g]

    @property
    def carrier_rows(self) -> np.ndarray:
        """Row of each capsule's carrier in :attr:`group_joints` (each group's first joint
        carries it), (m,)."""
        return np.cumsum([0] + [len(g) for g in self.groups[:-1]]).astype(np.int64)

    @property
    def group_of_row(self) -> np.ndarray:
        """The capsule of each row of :attr:`group_joints`, (g,)."""
        return np.array([k for k, g in enumerate(self.groups) for _ in g], dtype=np.int64)


def body_shapes(
    model: Any, shapes: Mapping[str, Sequence[CollisionShape]], joints: Sequence[int]
) -> tuple[tuple[str, ...], list[tuple[np.ndarray, CollisionShape]]]:
    """The links carried by ``joints`` (Pinocchio ids) and their collision primitives, each
    with the pose of its link frame in its joint's frame (4, 4)."""
    links: list[str] = []
    out: list[tuple[np.ndarray, CollisionShape]] = []
    for frame in model.frames:
        if frame.type != pin.FrameType.BODY or frame.parentJoint not in joints:
            continue
        links.append(frame.name)
        for shape in shapes.get(frame.name, ()):
            out.append((frame.placement.homogeneous.copy(), shape))
    return tuple(links), out


def shape_distance_to_segment(shape: CollisionShape, T: np.ndarray, seg: np.ndarray) -> float:
    """Radius [m] a capsule on ``seg`` (2, 3) needs to contain ``shape`` placed by ``T`` (4, 4)
    (its link frame in the segment's frame).

    Boxes and cylinders: the farthest point of a polytope containing the shape (distance to a
    segment is convex, so its maximum over a convex set is at a vertex). Spheres: centre
    distance plus radius.
    """
    if shape.kind == "sphere":
        c = (T @ shape.transform_shape_to_link)[:3, 3]
        return float(_point_segment_distance(c[None, :], seg)[0] + shape.size[0])
    pts = shape.points_in_link() @ T[:3, :3].T + T[:3, 3]
    return float(_point_segment_distance(pts, seg).max())


def _point_segment_distance(pts: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """Distances [m] of points (k, 3) from the segment ``seg`` (2, 3)."""
    return segment_distances(pts, seg[None])[0][:, 0]


def _hull_points(placed: list[tuple[np.ndarray, CollisionShape]]) -> tuple[np.ndarray, np.ndarray]:
    """Points (k, 3) whose balls of radius ``pad`` (k,) hold every primitive: hull points
    with pad 0, sphere centres padded by their radius."""
    pts: list[np.ndarray] = []
    pads: list[np.ndarray] = []
    for T, shape in placed:
        if shape.kind == "sphere":
            c = (T @ shape.transform_shape_to_link)[:3, 3]
            pts.append(c[None, :])
            pads.append(np.array([float(shape.size[0])]))
        else:
            p = shape.points_in_link() @ T[:3, :3].T + T[:3, 3]
            pts.append(p)
            pads.append(np.zeros(p.shape[0]))
    return np.concatenate(pts), np.concatenate(pads)


def fit_segment(points: np.ndarray, pads: np.ndarray) -> np.ndarray:
    """A capsule axis (2, 3) for points (k, 3) padded by ``pads`` (k,): along their principal
    direction through their mean, with the ends pulled in as far as the smallest radius about
    that line allows (a point beyond an end must still lie within the radius of it)."""
    c = points.mean(axis=0)
    X = points - c
    if points.shape[0] == 1 or float(np.abs(X).max()) < 1e-15:
        return np.stack([c, c])
    _, _, vt = np.linalg.svd(X, full_matrices=False)
    u = vt[0] / np.linalg.norm(vt[0])
    s = X @ u
    d = np.linalg.norm(X - s[:, None] * u, axis=1)
    r = float(np.max(d + pads))
    slack = np.sqrt(np.maximum(0.0, (r - pads) ** 2 - d * d))
    s0 = float(np.min(s + slack))
    s1 = float(np.max(s - slack))
    if s0 > s1:  # a short body: one point
        s0 = s1 = 0.5 * (s0 + s1)
    return np.stack([c + s0 * u, c + s1 * u])


def per_body_capsules(
    model: Any, shapes: Mapping[str, Sequence[CollisionShape]], moving_joints: Sequence[int]
) -> CapsuleLayout:
    """One capsule per moving body with collision geometry (the links one joint carries, in
    the order of ``moving_joints``, Pinocchio ids).

    Raises:
        CellError: no moving body has collision geometry.
    """
    names: list[str] = []
    links: list[tuple[str, ...]] = []
    carriers: list[int] = []
    segs: list[np.ndarray] = []
    radii: list[float] = []
    for jid in moving_joints:
        body_links, placed = body_shapes(model, shapes, (jid,))
        if not placed:
            continue
        pts, pads = _hull_points(placed)
        seg = fit_segment(pts, pads)
        r = max(shape_distance_to_segment(shape, T, seg) for T, shape in placed)
        with_geometry = [lk for lk in body_links if shapes.get(lk)]
        names.append(with_geometry[0])
        links.append(body_links)
        carriers.append(int(jid))
        segs.append(seg)
        radii.append(r)
    if not names:
        raise CellError(
            "no moving link has collision geometry; expected at least one primitive on a link "
            "an actuated joint carries"
        )
    return CapsuleLayout(
        names=tuple(names),
        links=tuple(links),
        carriers=tuple(carriers),
        groups=tuple((c,) for c in carriers),
        segments_local=np.array(segs),
        radii=np.array(radii),
    )
