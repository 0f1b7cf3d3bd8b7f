"""Compiled kernels (numba) of :class:`fenceless.safety.method.localization.RangeLocalizer`: the
field-of-view tests of candidate fixes and a whole fix from the seeing sensors.

Each repeats the Python code's arithmetic operation for operation: differences elementwise,
``np.hypot`` as ``math.hypot`` (both the C library's ``hypot``), the dot product with the
boresight by ``np.dot`` (the same BLAS ``ddot`` as ``v @ boresight``: a plain
``x0 * y0 + x1 * y1`` differs in the last bit in ~1 of 4 cases), numpy's pairwise sum for the
RMS residual, the Gauss-Newton iteration (:func:`gauss_newton_fix`, also the trilateration's
own fix, :func:`fenceless.safety.method.trilateration.gauss_newton_fix`), the clamps and ``max``
/ ``argmin`` with Python's and numpy's tie and NaN rules. So the fixes are the same bits as the
localizer's Python code (``tests/safety/test_fast_paths.py``); the Gauss-Newton iteration is
checked against an independent solver (``scipy.optimize.least_squares``) in
``tests/safety/method/test_localization_kernels.py``. Importing this module compiles the kernels or
loads them from numba's on-disk cache (``cache=True``). Every compiled helper a kernel here calls
lives in this file (numba's cache checks a kernel against its own file only): numpy's pairwise
sum (:func:`_pairwise_sum`) is repeated in :mod:`fenceless.safety.method.prediction_kernels`.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import types

from fenceless.safety import jit

jit.use_user_cache()  # kept where a reinstall keeps them (jit.use_user_cache)

_OPTS = jit.NJIT_OPTIONS

_F1 = types.Array(types.float64, 1, "A", readonly=True)
_F2 = types.Array(types.float64, 2, "A", readonly=True)
_I1 = types.Array(types.int64, 1, "A", readonly=True)
_OUT1 = types.Array(types.float64, 1, "C")
_OUT3 = types.Array(types.float64, 3, "C")


@numba.njit(
    types.Tuple((types.boolean, types.float64, types.float64))(
        _F1, _F1, _F1, types.float64, types.float64, types.int64, types.float64
    ),
    **_OPTS,
)
def gauss_newton_fix(
    sx: np.ndarray,
    sy: np.ndarray,
    r: np.ndarray,
    x: float,
    y: float,
    max_iterations: int,
    step_m: float,
) -> tuple[bool, float, float]:
    """:func:`fenceless.safety.method.localization.gauss_newton_fix`'s iteration (the arithmetic of
    its closed-form 2x2 normal equations; the independent numpy reference is
    ``fenceless.safety.method.trilateration._gauss_newton_reference``)."""
    n = r.shape[0]
    for _ in range(max_iterations):
        a11 = 0.0
        a12 = 0.0
        a22 = 0.0
        g1 = 0.0
        g2 = 0.0
        for i in range(n):
            dx = x - sx[i]
            dy = y - sy[i]
            dist = math.sqrt(dx * dx + dy * dy)
            if not dist > 1e-12:
                return False, x, y
            jx = dx / dist
            jy = dy / dist
            e = dist - r[i]
            a11 += jx * jx
            a12 += jx * jy
            a22 += jy * jy
            g1 += jx * e
            g2 += jy * e
        det = a11 * a22 - a12 * a12
        if not det > 1e-12 * (a11 * a22):
            return False, x, y
        step_x = (a12 * g2 - a22 * g1) / det
        step_y = (a12 * g1 - a11 * g2) / det
        if not (math.isfinite(step_x) and math.isfinite(step_y)):
            return False, x, y
        x += step_x
        y += step_y
        if step_x * step_x + step_y * step_y <= step_m * step_m:
            return True, x, y
    return False, x, y


@numba.njit(types.float64(_F1, types.int64, types.int64), **_OPTS)
def _pairwise_sum(a: np.ndarray, lo: int, n: int) -> float:
    """``np.add.reduce(a[lo : lo + n])``: numpy's pairwise summation (``pairwise_sum_DOUBLE``:
    a plain loop below 8 terms, 8 running sums up to 128, halves beyond)."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    if n <= 128:
        r = np.empty(8)
        for j in range(8):
            r[j] = a[lo + j]
        i = 8
        while i < n - (n % 8):
            for j in range(8):
                r[j] += a[lo + i + j]
            i += 8
        res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
        while i < n:
            res += a[lo + i]
            i += 1
        return res
    n2 = n // 2
    n2 -= n2 % 8
    return _pairwise_sum(a, lo, n2) + _pairwise_sum(a, lo + n2, n - n2)


FIX = 0
""":func:`locate_fix`: a fix (``out`` holds x, y and the RMS residual)."""
PARTLY_IN_VIEW = 1
"""The body is only partly in a seeing sensor's cone: no fix."""
RESIDUAL = 2
"""The RMS residual exceeds ``max_residual`` (``out[2]`` holds it): inconsistent."""
OUT_OF_VIEW = 3
"""The fix is outside a seeing sensor's field of view: inconsistent."""
FALLBACK = -1
"""A case the kernel leaves to the Python code (both roots in view: the caller's distance to the
robot decides; no root or no Gauss-Newton convergence: scipy's least squares)."""


@numba.njit(inline="always", **_OPTS)
def _fov(
    px: float,
    py: float,
    j: int,
    positions: np.ndarray,
    bores: np.ndarray,
    half_angles: np.ndarray,
    body_radius: float,
    margin: float,
    v: np.ndarray,
    bore: np.ndarray,
) -> tuple[float, float]:
    """:meth:`RangeLocalizer.fov_excess` of point (px, py) for sensor j (v, bore: scratch)."""
    v[0] = px - positions[j, 0]
    v[1] = py - positions[j, 1]
    dist = math.hypot(v[0], v[1])
    if dist < 1e-9:
        return math.inf, math.inf
    bore[0] = bores[j, 0]
    bore[1] = bores[j, 1]
    c = np.dot(v, bore) / dist
    c = c if c < 1.0 else 1.0  # max(-1.0, min(1.0, c)), NaN included
    c = c if c > -1.0 else -1.0
    centre = math.acos(c) - half_angles[j]
    s = body_radius / dist
    s = s if s < 1.0 else 1.0  # min(1.0, s)
    return centre, centre - math.asin(s) - margin


@numba.njit(types.void(_F2, _F2, _F2, _F1, types.float64, types.float64, _OUT3), **_OPTS)
def fov_excess_many(
    points: np.ndarray,
    positions: np.ndarray,
    bores: np.ndarray,
    half_angles: np.ndarray,
    body_radius: float,
    margin: float,
    out: np.ndarray,
) -> None:
    """:meth:`fenceless.safety.method.localization.RangeLocalizer.fov_excess` of every point (p, 2)
    for every sensor (positions and unit boresights (k, 2), half-angles (k,)) into ``out`` (p, k,
    2)."""
    v = np.empty(2)
    bore = np.empty(2)
    for a in range(points.shape[0]):
        for j in range(positions.shape[0]):
            c, b = _fov(
                points[a, 0],
                points[a, 1],
                j,
                positions,
                bores,
                half_angles,
                body_radius,
                margin,
                v,
                bore,
            )
            out[a, j, 0] = c
            out[a, j, 1] = b


@numba.njit(inline="always", **_OPTS)
def _views(
    px: float,
    py: float,
    idx: np.ndarray,
    positions: np.ndarray,
    bores: np.ndarray,
    half_angles: np.ndarray,
    body_radius: float,
    margin: float,
    v: np.ndarray,
    bore: np.ndarray,
) -> tuple[float, float]:
    """``(max(centre excess), max(body excess))`` over the seeing sensors ``idx`` (Python's
    ``max``: the first value kept unless a later one is greater, so a NaN first stays)."""
    worst_c, worst_b = _fov(
        px, py, idx[0], positions, bores, half_angles, body_radius, margin, v, bore
    )
    for k in range(1, idx.shape[0]):
        c, b = _fov(px, py, idx[k], positions, bores, half_angles, body_radius, margin, v, bore)
        if c > worst_c:
            worst_c = c
        if b > worst_b:
            worst_b = b
    return worst_c, worst_b


@numba.njit(
    types.int64(
        _I1,
        _F1,
        _F2,
        _F2,
        _F1,
        types.float64,
        types.float64,
        types.float64,
        types.float64,
        types.int64,
        types.float64,
        _OUT1,
    ),
    **_OPTS,
)
def locate_fix(
    idx: np.ndarray,
    ranges: np.ndarray,
    positions: np.ndarray,
    bores: np.ndarray,
    half_angles: np.ndarray,
    body_radius: float,
    margin: float,
    tangent_tolerance: float,
    max_residual: float,
    gn_iterations: int,
    gn_step: float,
    out: np.ndarray,
) -> int:
    """:meth:`fenceless.safety.method.localization.RangeLocalizer.locate` after its cache look-up:
    the fix of the seeing sensors ``idx`` (k >= 2, into the sensors' positions, boresights (n, 2)
    and half-angles (n,)) with ranges to the body surface ``ranges`` (k,). Returns ``FIX``,
    ``PARTLY_IN_VIEW``, ``RESIDUAL``, ``OUT_OF_VIEW`` or ``FALLBACK``; writes x, y and the
    residual into ``out`` (3,)."""
    k = idx.shape[0]
    r = np.empty(k)
    for i in range(k):
        r[i] = ranges[i] + body_radius
    # the pair of sensors that gives the mirror roots: the farthest apart (first of equal
    # ones, row-major; numpy's argmax), (0, 1) for two unless they coincide
    if k == 2:
        bx = positions[idx[1], 0] - positions[idx[0], 0]
        by = positions[idx[1], 1] - positions[idx[0], 1]
        a, b = (0, 1) if math.hypot(bx, by) > 0.0 else (0, 0)
    else:
        a, b = 0, 0
        best = -math.inf
        for i in range(k):
            for j in range(k):
                d = math.hypot(
                    positions[idx[i], 0] - positions[idx[j], 0],
                    positions[idx[i], 1] - positions[idx[j], 1],
                )
                if d != d:
                    return FALLBACK  # numpy's argmax would take the first NaN
                if d > best:
                    best = d
                    a, b = i, j
    # RangeLocalizer._roots
    si, sj = idx[a], idx[b]
    r1, r2 = r[a], r[b]
    if not (math.isfinite(r1) and r1 > 0.0 and math.isfinite(r2) and r2 > 0.0):
        return FALLBACK
    bx = positions[sj, 0] - positions[si, 0]
    by = positions[sj, 1] - positions[si, 1]
    d = math.hypot(bx, by)
    if d <= 1e-12:
        return FALLBACK
    ux = bx / d
    uy = by / d
    nx, ny = -uy, ux
    aa = (r1 * r1 - r2 * r2 + d * d) / (2.0 * d)
    h2 = r1 * r1 - aa * aa
    if h2 < 0.0:
        gap = d - (r1 + r2)
        inner = abs(r1 - r2) - d
        worst = inner if inner > gap else gap  # max(gap, inner)
        scale = r1
        if r2 > scale:
            scale = r2
        if d > scale:
            scale = d
        if worst > tangent_tolerance * scale:
            return FALLBACK
        h2 = 0.0
    fx = positions[si, 0] + aa * ux
    fy = positions[si, 1] + aa * uy
    h = math.sqrt(h2)
    roots = np.empty((2, 2))
    roots[0, 0] = fx + h * nx
    roots[0, 1] = fy + h * ny
    roots[1, 0] = fx + -h * nx
    roots[1, 1] = fy + -h * ny
    v = np.empty(2)
    bore = np.empty(2)
    c0, e0 = _views(
        roots[0, 0], roots[0, 1], idx, positions, bores, half_angles, body_radius, margin, v, bore
    )
    c1, e1 = _views(
        roots[1, 0], roots[1, 1], idx, positions, bores, half_angles, body_radius, margin, v, bore
    )
    if e0 <= 0.0 and e1 <= 0.0:
        return FALLBACK  # both in view: the caller's distance to the robot picks one
    pick = 0 if e0 != e0 else (1 if e1 < e0 or e1 != e1 else 0)  # np.argmin([e0, e1])
    x, y = roots[pick, 0], roots[pick, 1]
    worst_c = c1 if pick else c0
    worst_b = e1 if pick else e0
    residual = 0.0
    if k > 2:
        sx = np.empty(k)
        sy = np.empty(k)
        for i in range(k):
            sx[i] = positions[idx[i], 0]
            sy[i] = positions[idx[i], 1]
            if not (math.isfinite(r[i]) and r[i] > 0.0):
                return FALLBACK
        ok, x, y = gauss_newton_fix(sx, sy, r, x, y, gn_iterations, gn_step)
        if not ok:
            return FALLBACK
        sq = np.empty(k)
        for i in range(k):
            e = math.hypot(sx[i] - x, sy[i] - y) - r[i]
            sq[i] = e * e
        residual = math.sqrt(_pairwise_sum(sq, 0, k) / k)
    out[0] = x
    out[1] = y
    out[2] = residual
    if residual > max_residual:
        return RESIDUAL
    if k > 2:
        worst_c, worst_b = _views(
            x, y, idx, positions, bores, half_angles, body_radius, margin, v, bore
        )
    if worst_b > 0.0:
        return OUT_OF_VIEW
    if worst_c > 0.0:
        return PARTLY_IN_VIEW
    return FIX


@numba.njit(
    types.int64(
        _F2,
        types.Array(types.int64, 1, "A", readonly=True),
        _F2,
        types.Array(types.int64, 1, "C"),
        _OUT1,
    ),
    **_OPTS,
)
def seeing_ranges(
    points: np.ndarray,
    index: np.ndarray,
    origins: np.ndarray,
    out_index: np.ndarray,
    out_range: np.ndarray,
) -> int:
    """:meth:`fenceless.safety.method.localization.RangeLocalizer.seeing` without the self-filter:
    for every sensor (origins (s, 3)) with a point (points (n, 3), their sensor ``index`` (n,)), its
    index and the distance from its origin to its first point, ``sqrt(v . v)`` (the dot by
    ``np.dot``, as ``v.dot(v)``), in sensor order into ``out_index``, ``out_range`` (s,).
    Returns how many sensors have a point."""
    s = origins.shape[0]
    first = np.full(s, -1, dtype=np.int64)
    for k in range(points.shape[0]):
        i = index[k]
        if 0 <= i < s and first[i] < 0:
            first[i] = k
    v = np.empty(3)
    count = 0
    for i in range(s):
        k = first[i]
        if k >= 0:
            for c in range(3):
                v[c] = points[k, c] - origins[i, c]
            out_index[count] = i
            out_range[count] = math.sqrt(np.dot(v, v))
            count += 1
    return count
