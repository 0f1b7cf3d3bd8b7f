"""How conservative the floor projection of the link capsules is: their projected area against
the true shadow of the links' collision primitives.

The predictive safeguard's collision check is planar (the paper's model): each moving link is its
capsule (:mod:`fenceless.cell.robot.chain.capsules`) projected on the floor, a stadium of the
capsule's radius around its projected axis. The shadow of a 3-D capsule on the floor is exactly
that stadium, and a capsule contains its link's primitives, so the stadium contains the
primitives' shadow at every instant, and the union of stadiums over any time window contains the
shadow of the links' swept volume over it: the planar check never misses a part of the arm that
is over the worker's floor area; it over-reports by how much the stadiums exceed the shadow.

:func:`shadow_ratio` measures that on a raster of the floor (``step_m``): the true shadow is the
union of each primitive's shadow (the convex hull of its projected vertices: a box's 8 corners,
``N_RIM`` points on each end circle of a cylinder, a sphere's projected disc as a polygon), the
projected area the union of the stadiums; both at each sampled joint state and as unions over
the samples (the swept areas). The raster under-counts neither: a cell counts when its centre
is inside, so the figures are accurate to about a cell's area times the outlines' length.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from scipy.spatial import ConvexHull

from fenceless.cell.robot.model import CollisionShape

N_RIM = 96
"""Points on a cylinder's end circle (or a sphere's outline) of its shadow polygon."""


class _Kinematics(Protocol):
    """What :func:`shadow_ratio` needs of :class:`fenceless.cell.robot.kinematics.Kinematics`."""

    @property
    def link_radii(self) -> np.ndarray: ...

    def link_segments(self, q: np.ndarray) -> np.ndarray: ...

    def moving_link_shapes(self, q: np.ndarray) -> list[tuple[CollisionShape, np.ndarray]]: ...


@dataclass(frozen=True)
class ShadowRatio:
    """Projected capsule area against the primitives' true shadow over a set of joint states.

    Attributes:
        instant_ratio_mean, instant_ratio_max, instant_ratio_min: the projected area over the
            true shadow at each joint state [-]: mean, largest, smallest.
        swept_ratio: the union of the projected areas over the states against the union of the
            shadows (the swept areas) [-].
        swept_true_m2, swept_projected_m2: those two areas [m²].
        uncovered_m2: the largest shadow area outside the projected one at any state [m²]
            (0 up to the raster's accuracy: the projection contains the shadow).
        step_m: the raster's cell size [m].
    """

    instant_ratio_mean: float
    instant_ratio_max: float
    instant_ratio_min: float
    swept_ratio: float
    swept_true_m2: float
    swept_projected_m2: float
    uncovered_m2: float
    step_m: float


def shape_outline(shape: CollisionShape, T_world_link: np.ndarray) -> np.ndarray:
    """The floor shadow of a primitive placed by ``T_world_link`` (4, 4): a convex polygon,
    counter-clockwise vertices [m] (k, 2)."""
    T = T_world_link @ shape.transform_shape_to_link
    if shape.kind == "box":
        h = 0.5 * np.asarray(shape.size)
        pts = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * h
    elif shape.kind == "cylinder":
        r, length = (float(v) for v in shape.size)
        a = np.linspace(0.0, 2.0 * np.pi, N_RIM, endpoint=False)
        ring = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
        pts = np.concatenate(
            [np.column_stack([ring, np.full(N_RIM, z)]) for z in (-0.5 * length, 0.5 * length)]
        )
    else:  # a sphere's shadow is a disc around its projected centre
        r = float(shape.size[0])
        a = np.linspace(0.0, 2.0 * np.pi, N_RIM, endpoint=False)
        c = T[:2, 3]
        return np.stack([c[0] + r * np.cos(a), c[1] + r * np.sin(a)], axis=1)
    xy = (pts @ T[:3, :3].T + T[:3, 3])[:, :2]
    return xy[ConvexHull(xy).vertices]


def _in_polygon(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Which points (p, 2) lie inside the convex counter-clockwise polygon (k, 2)."""
    inside = np.ones(points.shape[0], dtype=bool)
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        cross = (b[0] - a[0]) * (points[:, 1] - a[1]) - (b[1] - a[1]) * (points[:, 0] - a[0])
        inside &= cross >= 0.0
    return inside


def _in_stadium(points: np.ndarray, seg: np.ndarray, r: float) -> np.ndarray:
    """Which points (p, 2) lie within ``r`` of the segment ``seg`` (2, 2)."""
    d = seg[1] - seg[0]
    L2 = float(d @ d)
    t = np.zeros(points.shape[0]) if L2 <= 1e-18 else np.clip((points - seg[0]) @ d / L2, 0, 1)
    nearest = seg[0] + t[:, None] * d
    return np.einsum("ij,ij->i", points - nearest, points - nearest) <= r * r


def shadow_ratio(
    kinematics: _Kinematics, qs: Sequence[np.ndarray], step_m: float = 0.01
) -> ShadowRatio:
    """Projected capsule area against the primitives' true shadow (module docstring) over the
    joint states ``qs`` (each (n,)) on a raster of ``step_m`` [m]."""
    radii = kinematics.link_radii
    segs = [np.asarray(kinematics.link_segments(q))[:, :, :2] for q in qs]
    lo = np.min([s.reshape(-1, 2).min(axis=0) for s in segs], axis=0) - radii.max() - step_m
    hi = np.max([s.reshape(-1, 2).max(axis=0) for s in segs], axis=0) + radii.max() + step_m
    xs = np.arange(lo[0], hi[0], step_m) + 0.5 * step_m
    ys = np.arange(lo[1], hi[1], step_m) + 0.5 * step_m
    X, Y = np.meshgrid(xs, ys)
    grid = np.column_stack([X.ravel(), Y.ravel()])
    cell = step_m * step_m
    swept_true = np.zeros(grid.shape[0], dtype=bool)
    swept_proj = np.zeros(grid.shape[0], dtype=bool)
    ratios = []
    uncovered = 0.0
    for q, seg in zip(qs, segs, strict=True):
        true = np.zeros(grid.shape[0], dtype=bool)
        for shape, T in kinematics.moving_link_shapes(q):
            true |= _in_polygon(grid, shape_outline(shape, T))
        proj = np.zeros(grid.shape[0], dtype=bool)
        for k in range(seg.shape[0]):
            proj |= _in_stadium(grid, seg[k], float(radii[k]))
        ratios.append(proj.sum() / max(true.sum(), 1))
        uncovered = max(uncovered, float((true & ~proj).sum()) * cell)
        swept_true |= true
        swept_proj |= proj
    r = np.array(ratios, dtype=float)
    return ShadowRatio(
        instant_ratio_mean=float(r.mean()),
        instant_ratio_max=float(r.max()),
        instant_ratio_min=float(r.min()),
        swept_ratio=float(swept_proj.sum() / max(swept_true.sum(), 1)),
        swept_true_m2=float(swept_true.sum()) * cell,
        swept_projected_m2=float(swept_proj.sum()) * cell,
        uncovered_m2=uncovered,
        step_m=float(step_m),
    )
