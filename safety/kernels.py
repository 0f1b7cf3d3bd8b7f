"""Compiled kernel (numba) of :func:`safety.geometry.segment_distances`.

The reference's arithmetic per (point, segment) pair, as scalar loops: ``ab = b - a``,
``ap = p - a``, ``len2 = ab . ab``, ``dot = ap . ab``, ``u = clip(dot / len2, 0, 1)`` (0 for a
degenerate segment), the nearest point ``a + u ab`` and the distance ``sqrt(d . d)``. For planar
points (k = 2, the only case :func:`safety.geometry.segment_distances` sends here) each dot
product is a sum of two products, the same in any order, so the results are bit-identical
(``tests/safety/test_collision_kernels.py``). Importing this module compiles the kernel or loads
it from numba's on-disk cache (``cache=True``).
"""

from __future__ import annotations

import math
from typing import Literal, TypedDict

import numba
import numpy as np
from numba import types

_F2 = types.Array(types.float64, 2, "A", readonly=True)
_F4 = types.Array(types.float64, 4, "A", readonly=True)
_OUT = types.Tuple((types.Array(types.float64, 2, "C"), types.Array(types.float64, 3, "C")))


class _Options(TypedDict):
    cache: bool
    fastmath: bool
    error_model: Literal["python", "numpy"]
    nogil: bool


_OPTS: _Options = {"cache": True, "fastmath": False, "error_model": "numpy", "nogil": True}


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
