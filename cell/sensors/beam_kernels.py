"""Compiled kernels (numba) of :mod:`fenceless.cell.sensors.beam_geometry`: the beam's nearest
range, ray ranges.

Each kernel is the numpy reference's arithmetic written as scalar loops over plain float64
arrays: the same candidates, the same feasibility tests against the same tolerance (passed in,
never copied), the same shortcuts, in the same order where the order decides. The references
compute their small matrix products with BLAS (which may fuse multiply-adds); the kernels sum
left to right. So values agree to rounding (~1e-16 relative), and a decision can differ only
where a constraint value lies within rounding of its threshold (the feasibility tolerance
``FEASIBILITY_TOL_M``, a ray exactly grazing a box edge): where the reference is documented as
going either way. ``tests/cell/sensors/test_beam_kernels.py`` compares them on random and hard
cases.

Importing this module compiles the kernels, or loads them from numba's on-disk cache
(``cache=True``): :mod:`fenceless.cell.sensors.beam_geometry` imports it at its first kernel call,
or ahead of time in :func:`fenceless.cell.sensors.beam_geometry.warm_up` (called when an analytic
sensor is built). Switch to the references with :mod:`fenceless.safety.jit`
(``FENCELESS_NO_JIT=1``).

Array arguments are typed read-only with any layout, so one compiled version serves every
caller (frozen box arrays, broadcast or sliced views) without copies.
"""

from __future__ import annotations

import math
from typing import Literal, TypedDict

import numba
import numpy as np
from numba import types

from fenceless.safety import jit

jit.use_user_cache()  # kept where a reinstall keeps them (jit.use_user_cache)

_F1 = types.Array(types.float64, 1, "A", readonly=True)
_F2 = types.Array(types.float64, 2, "A", readonly=True)
_F3 = types.Array(types.float64, 3, "A", readonly=True)
_OUT1 = types.Array(types.float64, 1, "C")


class _Options(TypedDict):
    cache: bool
    fastmath: bool
    error_model: Literal["python", "numpy"]
    nogil: bool


_OPTS: _Options = {"cache": True, "fastmath": False, "error_model": "numpy", "nogil": True}
"""``error_model="numpy"``: a division by zero gives inf/NaN as in numpy (the references rely on
it: degenerate constructions are dropped by their NaN/inf), never an exception."""

# The edge rays (rows 4-7 of the beam's planes and edges) on each face plane (rows 0-3), as in
# fenceless.cell.sensors.beam_geometry._ADJACENT_RAYS.
_ADJ = np.array([[0, 1], [2, 3], [0, 2], [1, 3]], dtype=np.int64)


@numba.njit(inline="always", **_OPTS)
def _better(
    p0: float, p1: float, p2: float, best: float, f: np.ndarray, m: np.ndarray, tol: float
) -> float:
    """``|p|^2`` if it is below ``best`` and p is in the box (face offsets ``f[axis, lo/hi]``)
    and the pyramid (normals ``m[0:4]``) within ``tol`` (``_plane_sq``'s ``A @ cand >= b -
    tol``), else ``best``: the running minimum over the feasible candidates, exactly.

    The eleven tests are combined without branches (``&``): a branch per test mispredicts
    often enough to double the kernel's time.
    """
    r2 = p0 * p0 + p1 * p1 + p2 * p2
    ok = (
        (r2 < best)
        & (p0 >= f[0, 0] - tol)
        & (-p0 >= -f[0, 1] - tol)
        & (p1 >= f[1, 0] - tol)
        & (-p1 >= -f[1, 1] - tol)
        & (p2 >= f[2, 0] - tol)
        & (-p2 >= -f[2, 1] - tol)
        & (m[0, 0] * p0 + m[0, 1] * p1 + m[0, 2] * p2 >= -tol)
        & (m[1, 0] * p0 + m[1, 1] * p1 + m[1, 2] * p2 >= -tol)
        & (m[2, 0] * p0 + m[2, 1] * p1 + m[2, 2] * p2 >= -tol)
        & (m[3, 0] * p0 + m[3, 1] * p1 + m[3, 2] * p2 >= -tol)
    )
    return r2 if ok else best


@numba.njit(inline="always", **_OPTS)
def _side(j: int, k: int, a: int) -> int:
    """The side (0 = lo, 1 = hi) along axis j of the start corner of box edge a (0-3) along
    axis k: side 0 along k; a >> 1 of the lower other axis, a & 1 of the higher one
    (``fenceless.cell.sensors.beam_geometry._START_SIDE``)."""
    if j == k:
        return 0
    if j == (1 if k == 0 else 0):
        return (a >> 1) & 1
    return a & 1


@numba.njit(inline="always", **_OPTS)
def _plane_sq(ge: np.ndarray, f: np.ndarray, plane: int, best: float, tol: float) -> float:
    """``best`` lowered to the smallest squared range [m^2] over the candidates (2a), (2b), (3)
    of one (box, pyramid plane) pair that count (``fenceless.cell.sensors.beam_geometry._plane_sq``,
    one pair).

    ``ge``: the plane normals (rows 0-3) and edge rays (4-7) in box axes, apex at 0, (8, 3);
    ``f``: face offsets [axis, lo/hi] [m], (3, 2).
    """
    m0, m1, m2 = ge[plane, 0], ge[plane, 1], ge[plane, 2]
    m = (m0, m1, m2)
    # (2a): the foot f (e_k - m_k m) / (1 - m_k^2) on the line plane ∩ face (k, s).
    for k in range(3):
        mk = m[k]
        den = 1.0 - mk * mk
        w0 = ((1.0 if k == 0 else 0.0) - m0 * mk) / den
        w1 = ((1.0 if k == 1 else 0.0) - m1 * mk) / den
        w2 = ((1.0 if k == 2 else 0.0) - m2 * mk) / den
        for s in range(2):
            fk = f[k, s]
            best = _better(w0 * fk, w1 * fk, w2 * fk, best, f, ge, tol)
    # (2b): the plane meets the edge along axis k from corner a, moved by -(m . corner) / m_k.
    for k in range(3):
        for a in range(4):
            s0, s1, s2 = _side(0, k, a), _side(1, k, a), _side(2, k, a)
            c0, c1, c2 = f[0, s0], f[1, s1], f[2, s2]
            shift = (m0 * c0 + m1 * c1 + m2 * c2) / m[k]
            # starts - shift * e_k, as the reference (an inf shift makes the other coordinates NaN)
            q0 = c0 - shift * (1.0 if k == 0 else 0.0)
            q1 = c1 - shift * (1.0 if k == 1 else 0.0)
            q2 = c2 - shift * (1.0 if k == 2 else 0.0)
            best = _better(q0, q1, q2, best, f, ge, tol)
    # (3): edge ray l meets the plane of face (k, s) at distance f / e_lk along it.
    for li in range(2):
        row = 4 + _ADJ[plane, li]
        e0, e1, e2 = ge[row, 0], ge[row, 1], ge[row, 2]
        e = (e0, e1, e2)
        for k in range(3):
            for s in range(2):
                t = f[k, s] / e[k]
                best = _better(t * e0, t * e1, t * e2, best, f, ge, tol)
    return best


@numba.njit(**_OPTS)
def _beam_sq(
    g: np.ndarray,
    cull_t: np.ndarray,
    origin: np.ndarray,
    centers: np.ndarray,
    rotations: np.ndarray,
    half: np.ndarray,
    sphere_h: np.ndarray,
    tol: float,
) -> float:
    """Squared nearest range [m^2] of one beam over the boxes, inf if none (the reference's
    ``_in_beam`` cull and ``_nearest_sq`` for one beam)."""
    k = centers.shape[0]
    kept = np.empty(k, dtype=np.int64)
    n_kept = 0
    for b in range(k):  # bounding-sphere cull: every row of cull_t @ [c, 1, r] >= 0
        ok = True
        for i in range(5):
            s = 0.0
            for j in range(5):
                s += cull_t[i, j] * sphere_h[j, b]
            if not s >= 0.0:
                ok = False
                break
        if ok:
            kept[n_kept] = b
            n_kept += 1
    if n_kept == 0:
        return math.inf
    ge = np.empty((n_kept, 8, 3))
    f = np.empty((n_kept, 3, 2))
    s1 = np.empty((n_kept, 4))
    r1 = np.empty(n_kept)
    ok1 = np.empty(n_kept, dtype=np.bool_)
    c1 = np.empty(3)
    best = math.inf
    for i in range(n_kept):
        b = kept[i]
        d0 = centers[b, 0] - origin[0]
        d1 = centers[b, 1] - origin[1]
        d2 = centers[b, 2] - origin[2]
        for j in range(3):
            R0, R1, R2 = rotations[b, 0, j], rotations[b, 1, j], rotations[b, 2, j]
            q = d0 * R0 + d1 * R1 + d2 * R2  # box centre in box axes, apex at 0
            for r in range(8):
                ge[i, r, j] = g[r, 0] * R0 + g[r, 1] * R1 + g[r, 2] * R2
            h = half[b, j]
            c1[j] = q - min(max(q, -h), h)  # (1): the apex clamped into the box
            f[i, j, 0] = q + h * -1.0
            f[i, j, 1] = q + h * 1.0
        r1[i] = c1[0] * c1[0] + c1[1] * c1[1] + c1[2] * c1[2]
        smin = math.inf
        for r in range(4):
            s1[i, r] = ge[i, r, 0] * c1[0] + ge[i, r, 1] * c1[1] + ge[i, r, 2] * c1[2]
            smin = min(smin, s1[i, r])
        ok1[i] = smin >= -tol
        if ok1[i]:
            best = min(best, r1[i])
    exact = best
    for i in range(n_kept):
        # (1) outside the pyramid and nearer than the best exact (1): the planes (1) violates
        if not ok1[i] and r1[i] < exact:
            for r in range(4):
                if s1[i, r] < tol:
                    best = _plane_sq(ge[i], f[i], r, best, tol)
    return best


@numba.njit(types.float64(_F2, _F2, _F1, types.float64, _F2, _F3, _F2, _F2, types.float64), **_OPTS)
def nearest_range(
    g: np.ndarray,
    cull_t: np.ndarray,
    origin: np.ndarray,
    max_range: float,
    centers: np.ndarray,
    rotations: np.ndarray,
    half: np.ndarray,
    sphere_h: np.ndarray,
    tol: float,
) -> float:
    """:func:`fenceless.cell.sensors.beam_geometry.nearest_range_in_beam` [m] from the beam's and
    the boxes' arrays.

    Args:
        g: the beam's ``_planes_and_edges``, (8, 3); cull_t: its ``_cull_t``, (5, 5); origin:
            its apex [m], (3,); max_range: its max range [m].
        centers, rotations, half: the boxes [m], (k, 3), (k, 3, 3), (k, 3); sphere_h: their
            ``_sphere_h``, (5, k).
        tol: ``FEASIBILITY_TOL_M`` [m].
    """
    r = math.sqrt(_beam_sq(g, cull_t, origin, centers, rotations, half, sphere_h, tol))
    return r if r <= max_range else math.inf


@numba.njit(
    _OUT1(
        types.Array(types.float64, 3, "A", readonly=True),
        _F3,
        _F2,
        _F1,
        _F2,
        _F3,
        _F2,
        _F2,
        types.float64,
    ),
    **_OPTS,
)
def nearest_ranges(
    g: np.ndarray,
    cull_t: np.ndarray,
    origins: np.ndarray,
    max_ranges: np.ndarray,
    centers: np.ndarray,
    rotations: np.ndarray,
    half: np.ndarray,
    sphere_h: np.ndarray,
    tol: float,
) -> np.ndarray:
    """:func:`nearest_range` per beam: ``g`` (b, 8, 3), ``cull_t`` (b, 5, 5), ``origins``
    (b, 3), ``max_ranges`` (b,); ranges [m], shape (b,)."""
    out = np.empty(g.shape[0])
    for i in range(g.shape[0]):
        sq = _beam_sq(g[i], cull_t[i], origins[i], centers, rotations, half, sphere_h, tol)
        r = math.sqrt(sq)
        out[i] = r if r <= max_ranges[i] else math.inf
    return out


@numba.njit(_OUT1(_F1, _F2, _F2, _F3, _F2, _F1, types.float64, types.boolean), **_OPTS)
def ray_ranges(
    origin: np.ndarray,
    directions: np.ndarray,
    centers: np.ndarray,
    rotations: np.ndarray,
    half: np.ndarray,
    radii: np.ndarray,
    max_range: float,
    zero_inside: bool,
) -> np.ndarray:
    """:func:`fenceless.cell.sensors.beam_geometry.ray_box_ranges` [m] per ray, shape (n,), inputs
    validated.

    Per box whose inflated bounding sphere is within range, per ray that meets it: the slab
    method, ``t = face * (1 / d)`` per axis (NaN from ``0 * inf`` drops the pair, as numpy's
    NaN-propagating min/max do), entry ``max_c min``, exit ``min_c max``.

    Args:
        origin: ray origin [m], (3,); directions: unit rays, (n, 3).
        centers, rotations, half, radii: the boxes [m], (k, 3), (k, 3, 3), (k, 3), (k,).
        max_range: longest range [m]; zero_inside: ``start_inside == "zero"``.
    """
    n = directions.shape[0]
    out = np.full(n, math.inf)
    # The rays coordinate-major (contiguous), so the sphere test below runs vectorised.
    Dx = np.empty(n)
    Dy = np.empty(n)
    Dz = np.empty(n)
    for ray in range(n):
        Dx[ray] = directions[ray, 0]
        Dy[ray] = directions[ray, 1]
        Dz[ray] = directions[ray, 2]
    meets = np.empty(n, dtype=np.bool_)
    lo = np.empty(3)
    hi = np.empty(3)
    for b in range(centers.shape[0]):
        dx = centers[b, 0] - origin[0]
        dy = centers[b, 1] - origin[1]
        dz = centers[b, 2] - origin[2]
        dist2 = dx * dx + dy * dy + dz * dz
        r = radii[b] * (1.0 + 1e-9) + 1e-12  # a hair larger: tangent rays stay in
        reach = max_range + r
        if not dist2 <= reach * reach:
            continue
        thr = math.sqrt(abs(dist2 - r * r)) if dist2 > r * r else -math.inf
        first = n  # the rays that meet the sphere, and the first and last of them
        last = -1
        for ray in range(n):
            meet = dx * Dx[ray] + dy * Dy[ray] + dz * Dz[ray] >= thr
            meets[ray] = meet
            first = min(first, ray if meet else n)
            last = max(last, ray if meet else -1)
        R = rotations[b]
        for c in range(3):
            q = dx * R[0, c] + dy * R[1, c] + dz * R[2, c]
            lo[c] = q + half[b, c] * -1.0
            hi[c] = q + half[b, c] * 1.0
        for ray in range(first, last + 1):
            if not meets[ray]:
                continue
            D0, D1, D2 = Dx[ray], Dy[ray], Dz[ray]
            t_near = -math.inf
            t_far = math.inf
            nan = False
            for c in range(3):
                inv = 1.0 / (R[0, c] * D0 + R[1, c] * D1 + R[2, c] * D2)
                t0 = lo[c] * inv
                t1 = hi[c] * inv
                if t0 != t0 or t1 != t1:
                    nan = True
                    break
                t_near = max(t_near, min(t0, t1))
                t_far = min(t_far, max(t0, t1))
            if nan or not t_near <= t_far:
                continue
            if zero_inside:
                t = max(t_near, 0.0)
                if t_far >= 0.0 and t <= max_range and t < out[ray]:
                    out[ray] = t
            elif t_near >= 0.0 and t_near <= max_range and t_near < out[ray]:
                out[ray] = t_near
    return out


@numba.njit(types.boolean(_F2, types.float64), **_OPTS)
def unit_rows(directions: np.ndarray, tol: float) -> bool:
    """Whether every row's squared norm is within ``tol`` of 1 (False for NaN/inf)."""
    for i in range(directions.shape[0]):
        x, y, z = directions[i, 0], directions[i, 1], directions[i, 2]
        n2 = x * x + y * y + z * z
        if not (n2 >= 1.0 - tol and n2 <= 1.0 + tol):
            return False
    return True
