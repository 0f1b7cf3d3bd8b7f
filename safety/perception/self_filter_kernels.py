"""Compiled kernels (numba) of the self-filter (:mod:`fenceless.safety.perception.self_filter`):
its two quick rejections, run every safety cycle someone is seen.

* :func:`far_from` — the points' bounding box is farther than the tubes from the robot's.
* :func:`outside_beam` — every link capsule is outside one face plane of a pyramid beam.
* :func:`robot_range_in_pyramid` — the nearest-echo test's robot range: the capsules' balls
  (``self_filter.capsule_balls``) and their nearest point inside a pyramid beam
  (``self_filter.nearest_ball_range_in_pyramid``), the same candidates and tests one ball at a
  time (run when a ranger's echo may be the arm's: the slowest safety cycles' largest cost).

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

jit.use_user_cache()  # kept where a reinstall keeps them (jit.use_user_cache)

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


@numba.njit(**_OPTS)
def _candidate(
    p0: float, p1: float, p2: float, c0: float, c1: float, c2: float, rho: float,
    normals: np.ndarray, tol: float, best: float,
) -> float:  # fmt: skip
    """``best`` lowered to ``|p|`` if p is finite, in the ball (centre c, radius rho) and in
    the pyramid, within ``tol``."""
    if not (math.isfinite(p0) and math.isfinite(p1) and math.isfinite(p2)):
        return best
    d0, d1, d2 = p0 - c0, p1 - c1, p2 - c2
    if not math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) <= rho + tol:
        return best
    for f in range(4):
        if not p0 * normals[f, 0] + p1 * normals[f, 1] + p2 * normals[f, 2] >= -tol:
            return best
    return min(best, math.sqrt(p0 * p0 + p1 * p1 + p2 * p2))


@numba.njit(**_OPTS)
def _ball_in_pyramid(
    c0: float, c1: float, c2: float, rho: float, normals: np.ndarray, edges: np.ndarray,
    tol: float, best: float,
) -> float:  # fmt: skip
    """``best`` lowered by one ball's candidates (the reference's three kinds: the ball's
    point nearest the apex, each face plane's disc point, each edge ray's entry)."""
    norm_c = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
    w = _maximum(0.0, 1.0 - rho / norm_c)
    best = _candidate(c0 * w, c1 * w, c2 * w, c0, c1, c2, rho, normals, tol, best)
    for f in range(4):
        n0, n1, n2 = normals[f, 0], normals[f, 1], normals[f, 2]
        d = c0 * n0 + c1 * n1 + c2 * n2
        disc = rho * rho - d * d
        f0, f1, f2 = c0 - d * n0, c1 - d * n1, c2 - d * n2
        r_disc = math.sqrt(disc) if disc >= 0.0 else math.nan
        norm_f = math.sqrt(f0 * f0 + f1 * f1 + f2 * f2)
        w = _maximum(0.0, 1.0 - r_disc / norm_f)
        best = _candidate(f0 * w, f1 * w, f2 * w, c0, c1, c2, rho, normals, tol, best)
    for f in range(4):
        g0, g1, g2 = edges[f, 0], edges[f, 1], edges[f, 2]
        b = c0 * g0 + c1 * g1 + c2 * g2
        q = b * b - (norm_c * norm_c - rho * rho)
        t = _maximum(b - (math.sqrt(q) if q >= 0.0 else math.nan), 0.0)
        best = _candidate(t * g0, t * g1, t * g2, c0, c1, c2, rho, normals, tol, best)
    return best


@numba.njit(**_OPTS)
def _maximum(a: float, b: float) -> float:
    """``np.maximum`` of two floats: NaN if either is NaN (Python's ``max`` may drop it)."""
    if a != a or b != b:
        return math.nan
    return a if a >= b else b


@numba.njit(types.float64(_F3, _F1, types.float64, _F2, _F2), **_OPTS)
def robot_range_in_pyramid(
    segs: np.ndarray, radii: np.ndarray, growth: float, normals: np.ndarray, edges: np.ndarray
) -> float:
    """``nearest_ball_range_in_pyramid(normals, edges, *capsule_balls(segs, radii))`` with the
    balls' growth ``growth`` [m] (``BALL_GROWTH_M``): the capsules' (axes (m, 2, 3) relative to
    the apex, ``radii`` (m,)) nearest point inside the pyramid [m], inf if none; one pass over the
    balls, none stored (the reference builds every ball and candidate as arrays)."""
    best = math.inf
    tol = 1e-9
    for k in range(segs.shape[0]):
        a0, a1, a2 = segs[k, 0, 0], segs[k, 0, 1], segs[k, 0, 2]
        e0, e1, e2 = segs[k, 1, 0] - a0, segs[k, 1, 1] - a1, segs[k, 1, 2] - a2
        r = radii[k]
        length = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
        h_max = 2.0 * math.sqrt((r + growth) ** 2 - r * r)
        n = max(2, math.ceil(length / h_max) + 1)
        h = length / (n - 1)
        rho = math.sqrt(r * r + 0.25 * h * h)
        step = 1.0 / (n - 1)
        for i in range(n):
            s = 1.0 if i == n - 1 else i * step  # np.linspace(0, 1, n)
            c0, c1, c2 = a0 + s * e0, a1 + s * e1, a2 + s * e2
            best = _ball_in_pyramid(c0, c1, c2, rho, normals, edges, tol, best)
    return best
