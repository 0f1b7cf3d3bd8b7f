"""Compiled kernels (numba) of :mod:`fenceless.safety.geometry`: point-to-segment distances
(:func:`segment_distances`) and the distance from points to the robot's capsules
(:func:`distances_to_robot`).

The reference's arithmetic per (point, segment) pair, as scalar loops: ``ab = b - a``,
``ap = p - a``, ``len2 = ab . ab``, ``dot = ap . ab``, ``u = clip(dot / len2, 0, 1)`` (0 for a
degenerate segment), the nearest point ``a + u ab`` and the distance ``sqrt(d . d)``. For planar
points (k = 2, the only case :func:`fenceless.safety.geometry.segment_distances` sends here)
each dot product is a sum of two products, the same in any order, so the results are
bit-identical to the numpy reference (``tests/safety/test_geometry_kernels.py``). Importing this
module compiles the kernels or loads them from numba's on-disk cache (``cache=True``).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import types

from fenceless.safety import jit

jit.use_user_cache()  # kept where a reinstall keeps them (jit.use_user_cache)

_F2 = types.Array(types.float64, 2, "A", readonly=True)
_F4 = types.Array(types.float64, 4, "A", readonly=True)
_F1 = types.Array(types.float64, 1, "A", readonly=True)
_F3 = types.Array(types.float64, 3, "A", readonly=True)
_B1 = types.Array(types.boolean, 1, "C")
_OUT = types.Tuple((types.Array(types.float64, 2, "C"), types.Array(types.float64, 3, "C")))

_OPTS = jit.NJIT_OPTIONS


@numba.njit(_OUT(_F2, _F4, types.float64), **_OPTS)
def segment_distances(
    points: np.ndarray, segments: np.ndarray, degenerate: float
) -> tuple[np.ndarray, np.ndarray]:
    """Distance from each point to each segment and the nearest segment points.

    Args:
        points: shape (n, k).
        segments: endpoints, shape (n, m, 2, k) (per point) or (1, m, 2, k) (the same for every
            point).
        degenerate: squared length [m²] below which a segment is a point.

    Returns:
        distances [m], shape (n, m), and nearest points [m], shape (n, m, k).
    """
    n, k = points.shape
    m = segments.shape[1]
    per_point = segments.shape[0] == n and n != 1
    dist = np.empty((n, m))
    nearest = np.empty((n, m, k))
    for i in range(n):
        s = i if per_point else 0
        for j in range(m):
            len2 = 0.0
            dot = 0.0
            for c in range(k):
                a = segments[s, j, 0, c]
                ab = segments[s, j, 1, c] - a
                len2 += ab * ab
                dot += (points[i, c] - a) * ab
            u = dot / len2 if len2 > degenerate else 0.0
            if u == u:  # np.clip keeps a NaN
                u = min(max(u, 0.0), 1.0)
            d2 = 0.0
            for c in range(k):
                a = segments[s, j, 0, c]
                q = a + u * (segments[s, j, 1, c] - a)
                nearest[i, j, c] = q
                e = points[i, c] - q
                d2 += e * e
            dist[i, j] = math.sqrt(d2)
    return dist, nearest


@numba.njit(
    types.void(_F2, _F1, _F3, types.boolean, types.float64, types.Array(types.float64, 1, "C")),
    **_OPTS,
)
def distances_to_robot(
    points: np.ndarray,
    tool: np.ndarray,
    segments: np.ndarray,
    links: bool,
    degenerate: float,
    out: np.ndarray,
) -> None:
    """:func:`fenceless.safety.geometry.distances_to_robot` into ``out`` (k,): ``np.hypot`` to the
    tool point, then (``links``) the minimum with every planar segment's distance (m, 2, 2),
    :func:`segment_distances`' arithmetic; NaN propagates as in ``np.minimum``."""
    for i in range(points.shape[0]):
        px = points[i, 0]
        py = points[i, 1]
        d = math.hypot(px - tool[0], py - tool[1])
        if links:
            for j in range(segments.shape[0]):
                len2 = 0.0
                dot = 0.0
                ax = segments[j, 0, 0]
                bx = segments[j, 1, 0] - ax
                len2 += bx * bx
                dot += (px - ax) * bx
                ay = segments[j, 0, 1]
                by = segments[j, 1, 1] - ay
                len2 += by * by
                dot += (py - ay) * by
                u = dot / len2 if len2 > degenerate else 0.0
                if u == u:
                    u = min(max(u, 0.0), 1.0)
                ex = px - (ax + u * (segments[j, 1, 0] - ax))
                ey = py - (ay + u * (segments[j, 1, 1] - ay))
                dl = math.sqrt(0.0 + ex * ex + ey * ey)
                if not (d <= dl or d != d):  # np.minimum: a NaN on either side wins
                    d = dl
        out[i] = d
