"""Compiled kernels (numba) of the self-filter (:mod:`fenceless.safety.perception.self_filter`):
its two quick rejections, run every safety cycle someone is seen.

* :func:`far_from` — the points' bounding box is farther than the tubes from the robot's.
* :func:`outside_beam` — every link capsule is outside one face plane of a pyramid beam.

Each is the reference's arithmetic (``self_filter._far_from`` and
``SelfFilter._may_be_in_beam``) as scalar loops: comparisons of the same sums, so the answers
are the same (``tests/safety/perception/test_self_filter.py`` compares them); a numpy reduction
costs about a microsecond and the references make a dozen. Importing this module compiles the
kernels or loads them from numba's on-disk cache.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import types

from fenceless.safety import jit

_F1 = types.Array(types.float64, 1, "A", readonly=True)
_F2 = types.Array(types.float64, 2, "A", readonly=True)
_F3 = types.Array(types.float64, 3, "A", readonly=True)

_OPTS = jit.NJIT_OPTIONS


@numba.njit(types.boolean(_F2, _F3, _F1, types.float64), **_OPTS)
def far_from(points: np.ndarray, segs: np.ndarray, radii: np.ndarray, pad: float) -> bool:
    """Whether the points' (n, 3) box is farther than ``pad`` + the largest radius from the
    box of the capsule axes (m, 2, 3) along some axis (False for NaN)."""
    reach = -math.inf
    for r in radii:
        reach = max(reach, r)
    reach += pad
    for k in range(3):
        lo, hi = math.inf, -math.inf
        for i in range(segs.shape[0]):
            for j in range(2):
                lo = min(lo, segs[i, j, k])
                hi = max(hi, segs[i, j, k])
        p_lo, p_hi = math.inf, -math.inf
        for i in range(points.shape[0]):
            p_lo = min(p_lo, points[i, k])
            p_hi = max(p_hi, points[i, k])
        if p_hi < lo - reach or p_lo > hi + reach:
            return True
    return False


@numba.njit(types.boolean(_F3, _F1, _F2, _F1, types.float64), **_OPTS)
def outside_beam(
    segs: np.ndarray, origin: np.ndarray, normals: np.ndarray, radii: np.ndarray, pad: float
) -> bool:
    """Whether every capsule (axes (m, 2, 3), radii + ``pad``) lies beyond one of the beam's
    face planes (inward unit ``normals`` (4, 3) through ``origin``)."""
    for i in range(segs.shape[0]):
        reach = radii[i] + pad
        inside = True
        for f in range(4):
            far = -math.inf
            for j in range(2):
                s = (
                    (segs[i, j, 0] - origin[0]) * normals[f, 0]
                    + (segs[i, j, 1] - origin[1]) * normals[f, 1]
                    + (segs[i, j, 2] - origin[2]) * normals[f, 2]
                )
                far = max(far, s)
            if not far >= -reach:
                inside = False
                break
        if inside:
            return False
    return True
