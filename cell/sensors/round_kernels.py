"""Compiled kernels (numba) of :mod:`fenceless.cell.sensors.round_geometry`: ray ranges and a
beam's nearest range against cylinders and balls.

Each kernel is the numpy reference's arithmetic as scalar loops over plain float64 arrays: the
same candidates in the same constructions, the same feasibility tests against the same
tolerances (passed in, never copied), the same bounding-sphere culls. The references compute a
few small matrix products with BLAS; the kernels sum left to right, so values agree to rounding
and a decision can differ only where a constraint lies within rounding of its threshold (a ray
grazing a surface, a candidate on the feasibility tolerance).
``tests/cell/sensors/test_round_geometry.py`` compares them.

Array arguments are typed read-only with any layout (one compiled version for every caller).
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
_OUT1 = types.Array(types.float64, 1, "C")


class _Options(TypedDict):
    cache: bool
    fastmath: bool
    error_model: Literal["python", "numpy"]
    nogil: bool


_OPTS: _Options = {"cache": True, "fastmath": False, "error_model": "numpy", "nogil": True}
"""``error_model="numpy"``: a division by zero gives inf/NaN as in numpy, never an exception."""

_PARALLEL_TOL = 1e-9  # fenceless.cell.sensors.round_geometry.PARALLEL_TOL (checked by a test)
_ELLIPSE_MAX_ITERATIONS = 1100  # round_geometry.ELLIPSE_MAX_ITERATIONS (checked by a test)


@numba.njit(inline="always", **_OPTS)
def _roots(A: float, B: float, C: float) -> tuple[float, float]:
    """``round_geometry._quadratic_roots`` for one equation: (t0, t1), NaN where none."""
    disc = B * B - A * C
    if not (A > 0.0 and disc >= 0.0):
        return math.nan, math.nan
    root = math.sqrt(disc)
    q = -(B + (root if B >= 0.0 else -root))
    ta = q / A
    tb = C / q if q != 0.0 else ta
    return min(ta, tb), max(ta, tb)


@numba.njit(inline="always", **_OPTS)
def _meets_sphere(
    ox: float, oy: float, oz: float, c: np.ndarray, b: int, bound: float, max_range: float
) -> tuple[bool, float, float, float, float]:
    """Whether the bounding sphere is within range; its centre minus the origin and the
    threshold of a ray's dot product (``round_geometry._ray_pairs``)."""
    dx, dy, dz = c[b, 0] - ox, c[b, 1] - oy, c[b, 2] - oz
    dist2 = dx * dx + dy * dy + dz * dz
    r = bound * (1.0 + 1e-9) + 1e-12
    near = dist2 <= (max_range + r) * (max_range + r)
    thr = math.sqrt(abs(dist2 - r * r)) if dist2 > r * r else -math.inf
    return near, dx, dy, dz, thr


@numba.njit(inline="always", **_OPTS)
def _keep(t_near: float, t_far: float, max_range: float, zero: bool) -> float:
    """``round_geometry._slab_hits`` for one pair: the range, or inf for no hit."""
    if zero:
        t = max(t_near, 0.0)
        return t if (t_near <= t_far and t_far >= 0.0 and t <= max_range) else math.inf
    if t_near <= t_far and t_near >= 0.0 and t_near <= max_range:
        return t_near
    return math.inf


@numba.njit(_OUT1(_F1, _F2, _F2, _F2, _F1, _F1, _F1, types.float64, types.boolean), **_OPTS)
def ray_cylinders(
    origin: np.ndarray,
    D: np.ndarray,
    centers: np.ndarray,
    axes: np.ndarray,
    radii: np.ndarray,
    half: np.ndarray,
    bound: np.ndarray,
    max_range: float,
    zero: bool,
) -> np.ndarray:
    """:func:`fenceless.cell.sensors.round_geometry.ray_cylinder_ranges` [m], shape (n,)."""
    n = D.shape[0]
    out = np.full(n, math.inf)
    ox, oy, oz = origin[0], origin[1], origin[2]
    for b in range(centers.shape[0]):
        near, dx, dy, dz, thr = _meets_sphere(ox, oy, oz, centers, b, bound[b], max_range)
        if not near:
            continue
        ux, uy, uz = axes[b, 0], axes[b, 1], axes[b, 2]
        wx, wy, wz = -dx, -dy, -dz
        r, h = radii[b], half[b]
        wp = wx * ux + wy * uy + wz * uz
        ww = wx * wx + wy * wy + wz * wz
        for i in range(n):
            Dx, Dy, Dz = D[i, 0], D[i, 1], D[i, 2]
            if not dx * Dx + dy * Dy + dz * Dz >= thr:
                continue
            a = Dx * ux + Dy * uy + Dz * uz
            A = 1.0 - a * a
            B = (Dx * wx + Dy * wy + Dz * wz) - wp * a
            C = ww - wp * wp - r * r
            if A > 0.0:
                t0, t1 = _roots(A, B, C)
            elif C <= 0.0:
                t0, t1 = -math.inf, math.inf
            else:
                t0, t1 = math.nan, math.nan
            if a != 0.0:
                s0, s1 = (-h - wp) / a, (h - wp) / a
                lo, hi = min(s0, s1), max(s0, s1)
            elif abs(wp) <= h:
                lo, hi = -math.inf, math.inf
            else:
                lo, hi = math.nan, math.nan
            # numpy's maximum/minimum propagate NaN: a NaN bound drops the pair
            if t0 != t0 or t1 != t1 or lo != lo or hi != hi:
                continue
            t = _keep(max(t0, lo), min(t1, hi), max_range, zero)
            if t < out[i]:
                out[i] = t
    return out


@numba.njit(_OUT1(_F1, _F2, _F2, _F1, types.float64, types.boolean), **_OPTS)
def ray_spheres(
    origin: np.ndarray,
    D: np.ndarray,
    centers: np.ndarray,
    radii: np.ndarray,
    max_range: float,
    zero: bool,
) -> np.ndarray:
    """:func:`fenceless.cell.sensors.round_geometry.ray_sphere_ranges` [m], shape (n,)."""
    n = D.shape[0]
    out = np.full(n, math.inf)
    ox, oy, oz = origin[0], origin[1], origin[2]
    for b in range(centers.shape[0]):
        near, dx, dy, dz, thr = _meets_sphere(ox, oy, oz, centers, b, radii[b], max_range)
        if not near:
            continue
        wx, wy, wz = -dx, -dy, -dz
        C = (wx * wx + wy * wy + wz * wz) - radii[b] * radii[b]
        for i in range(n):
            Dx, Dy, Dz = D[i, 0], D[i, 1], D[i, 2]
            if not dx * Dx + dy * Dy + dz * Dz >= thr:
                continue
            t0, t1 = _roots(1.0, Dx * wx + Dy * wy + Dz * wz, C)
            if t0 != t0:
                continue
            t = _keep(t0, t1, max_range, zero)
            if t < out[i]:
                out[i] = t
    return out


# ------------------------------------------------------------------------------ beams


@numba.njit(inline="always", **_OPTS)
def _put(a: np.ndarray, i: int, x: float, y: float, z: float) -> None:
    a[i, 0] = x
    a[i, 1] = y
    a[i, 2] = z


@numba.njit(inline="always", **_OPTS)
def _kept(cull_t: np.ndarray, sphere_h: np.ndarray, b: int) -> bool:
    """The bounding-sphere cull: every row of ``cull_t @ [c, 1, r]`` >= 0."""
    for i in range(5):
        s = 0.0
        for j in range(5):
            s += cull_t[i, j] * sphere_h[j, b]
        if not s >= 0.0:
            return False
    return True


@numba.njit(inline="always", **_OPTS)
def _in_pyramid(g: np.ndarray, p0: float, p1: float, p2: float, tol: float) -> bool:
    """Whether p is on the inner side of the four face planes (rows 0-3 of ``g``) within tol."""
    ok = True
    for i in range(4):
        ok = ok and g[i, 0] * p0 + g[i, 1] * p1 + g[i, 2] * p2 >= -tol
    return ok


@numba.njit(inline="always", **_OPTS)
def _perpendicular(ux: float, uy: float, uz: float) -> tuple[float, float, float]:
    """``round_geometry._perpendicular`` for one unit vector."""
    ax, ay = (1.0, 0.0) if abs(ux) < 0.9 else (0.0, 1.0)
    d = ax * ux + ay * uy + 0.0 * uz
    vx, vy, vz = ax - d * ux, ay - d * uy, 0.0 - d * uz
    n = math.sqrt(vx * vx + vy * vy + vz * vz)
    return vx / n, vy / n, vz / n


@numba.njit(**_OPTS)
def _ellipse_nearest(e0: float, e1: float, y0: float, y1: float) -> tuple[float, float]:
    """``round_geometry._ellipse_nearest`` for one point (Eberly's DistancePointEllipse)."""
    z0, z1 = y0 / e0, y1 / e1
    g = z0 * z0 + z1 * z1 - 1.0
    r0 = (e0 / e1) * (e0 / e1)
    if y1 > 0.0 and y0 > 0.0 and g != 0.0 and math.isfinite(g) and math.isfinite(r0):
        n0 = r0 * z0
        m = max(abs(n0), abs(z1))
        length = m * math.sqrt((n0 / m) * (n0 / m) + (z1 / m) * (z1 / m))
        s0 = z1 - 1.0
        s1 = 0.0 if g < 0.0 else length - 1.0
        s = 0.0
        for _ in range(_ELLIPSE_MAX_ITERATIONS):
            s = (s0 + s1) * 0.5
            if (s == s0) | (s == s1):
                break
            ratio0, ratio1 = n0 / (s + r0), z1 / (s + 1.0)
            gg = ratio0 * ratio0 + ratio1 * ratio1 - 1.0
            if gg > 0.0:
                s0 = s
            elif gg < 0.0:
                s1 = s
            else:
                break
        return r0 * y0 / (s + r0), y1 / (s + 1.0)
    if y1 > 0.0:
        if y0 <= 0.0:
            return 0.0, e1
        return y0, y1
    numer0, denom0 = e0 * y0, e0 * e0 - e1 * e1
    if numer0 < denom0:
        xde0 = numer0 / denom0
        return e0 * xde0, e1 * math.sqrt(1.0 - xde0 * xde0)
    return e0, 0.0


@numba.njit(inline="always", **_OPTS)
def _in_cylinder(
    p0: float, p1: float, p2: float, c: np.ndarray, u: np.ndarray, r: float, h: float, tol: float
) -> bool:
    rx, ry, rz = p0 - c[0], p1 - c[1], p2 - c[2]
    ax = rx * u[0] + ry * u[1] + rz * u[2]
    qx, qy, qz = rx - ax * u[0], ry - ax * u[1], rz - ax * u[2]
    return abs(ax) <= h + tol and math.sqrt(qx * qx + qy * qy + qz * qz) <= r + tol


@numba.njit(**_OPTS)
def _cylinder_sq(g: np.ndarray, c: np.ndarray, u: np.ndarray, r: float, h: float, tol: float):
    """The smallest ``|p|^2`` over one cylinder's counted candidates (apex at 0; ``c`` its
    centre relative to the apex), inf if none (``round_geometry._cylinder_candidates``)."""
    best = math.inf
    cand = np.empty((60, 3))
    m = 0
    uc = u[0] * c[0] + u[1] * c[1] + u[2] * c[2]
    fx, fy, fz = c[0] - uc * u[0], c[1] - uc * u[1], c[2] - uc * u[2]
    nf = math.sqrt(fx * fx + fy * fy + fz * fz)
    k1 = max(0.0, 1.0 - r / nf)
    _put(cand, m, fx * k1, fy * k1, fz * k1)
    m += 1
    px, py, pz = _perpendicular(u[0], u[1], u[2])
    for s in (-1.0, 1.0):
        ks = uc + s * h
        _put(cand, m, ks * u[0], ks * u[1], ks * u[2])  # the foot on the cap plane
        m += 1
    for s in (-1.0, 1.0):
        ks = uc + s * h
        qx, qy, qz = c[0] + (s * h) * u[0], c[1] + (s * h) * u[1], c[2] + (s * h) * u[2]
        vx, vy, vz = ks * u[0] - qx, ks * u[1] - qy, ks * u[2] - qz
        nv = math.sqrt(vx * vx + vy * vy + vz * vz)
        if nv > 0.0:
            vx, vy, vz = vx / nv, vy / nv, vz / nv
        else:
            vx, vy, vz = px, py, pz
        _put(cand, m, qx + r * vx, qy + r * vy, qz + r * vz)  # the rim's nearest point
        m += 1
    for i in range(4):
        n0, n1, n2 = g[i, 0], g[i, 1], g[i, 2]
        un = u[0] * n0 + u[1] * n1 + u[2] * n2
        nc = n0 * c[0] + n1 * c[1] + n2 * c[2]
        if abs(un) <= _PARALLEL_TOL:  # two lines P ∩ S; the feet of the apex on them
            sx, sy, sz = n1 * u[2] - n2 * u[1], n2 * u[0] - n0 * u[2], n0 * u[1] - n1 * u[0]
            rho = math.sqrt(r * r - nc * nc) if abs(nc) <= r else math.nan
            for sign in (-1.0, 1.0):
                ax = c[0] - nc * n0 + (sign * rho) * sx
                ay = c[1] - nc * n1 + (sign * rho) * sy
                az = c[2] - nc * n2 + (sign * rho) * sz
                d = u[0] * ax + u[1] * ay + u[2] * az
                _put(cand, m, ax - d * u[0], ay - d * u[1], az - d * u[2])
                m += 1
        else:  # the ellipse P ∩ S
            mx, my, mz = c[0] - (nc / un) * u[0], c[1] - (nc / un) * u[1], c[2] - (nc / un) * u[2]
            ix, iy, iz = u[0] - un * n0, u[1] - un * n1, u[2] - un * n2
            n_in = math.sqrt(ix * ix + iy * iy + iz * iz)
            if n_in <= _PARALLEL_TOL:
                ax, ay, az = _perpendicular(n0, n1, n2)
            else:
                ax, ay, az = ix / n_in, iy / n_in, iz / n_in
            bx, by, bz = n1 * az - n2 * ay, n2 * ax - n0 * az, n0 * ay - n1 * ax
            e0 = max(r / abs(un), r)
            y0 = -(mx * ax + my * ay + mz * az)
            y1 = -(mx * bx + my * by + mz * bz)
            x0, x1 = _ellipse_nearest(e0, r, abs(y0), abs(y1))
            x0, x1 = math.copysign(x0, y0), math.copysign(x1, y1)
            _put(cand, m, mx + x0 * ax + x1 * bx, my + x0 * ay + x1 * by, mz + x0 * az + x1 * bz)
            _put(cand, m + 1, math.nan, math.nan, math.nan)
            m += 2
        denom = 1.0 - un * un
        inv = 1.0 / math.sqrt(denom)
        lx = (n1 * u[2] - n2 * u[1]) * inv
        ly = (n2 * u[0] - n0 * u[2]) * inv
        lz = (n0 * u[1] - n1 * u[0]) * inv
        for s in (-1.0, 1.0):
            ks = uc + s * h
            if denom > _PARALLEL_TOL:  # the foot on the line P ∩ cap, and the rim's crossings
                f5 = ks / denom
                ax, ay, az = (u[0] - un * n0) * f5, (u[1] - un * n1) * f5, (u[2] - un * n2) * f5
            else:
                ax, ay, az = math.nan, math.nan, math.nan
            _put(cand, m, ax, ay, az)
            dx = ax - (c[0] + (s * h) * u[0])
            dy = ay - (c[1] + (s * h) * u[1])
            dz = az - (c[2] + (s * h) * u[2])
            bq = lx * dx + ly * dy + lz * dz
            disc = bq * bq - ((dx * dx + dy * dy + dz * dz) - r * r)
            root = math.sqrt(disc) if disc >= 0.0 else math.nan
            for tau in (-bq - root, -bq + root):
                _put(cand, m + 1, ax + tau * lx, ay + tau * ly, az + tau * lz)
                m += 1
            m += 1
    for i in range(4):
        e0, e1, e2 = g[4 + i, 0], g[4 + i, 1], g[4 + i, 2]
        a = e0 * u[0] + e1 * u[1] + e2 * u[2]
        wp = -uc
        B = -(e0 * c[0] + e1 * c[1] + e2 * c[2]) - wp * a
        C = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]) - wp * wp - r * r
        t0, t1 = _roots(1.0 - a * a, B, C)
        _put(cand, m, t0 * e0, t0 * e1, t0 * e2)
        _put(cand, m + 1, t1 * e0, t1 * e1, t1 * e2)
        m += 2
        for s in (-1.0, 1.0):
            t = (uc + s * h) / a
            _put(cand, m, t * e0, t * e1, t * e2)
            m += 1
    for j in range(m):
        p0, p1, p2 = cand[j, 0], cand[j, 1], cand[j, 2]
        r2 = p0 * p0 + p1 * p1 + p2 * p2
        if (
            r2 < best
            and _in_pyramid(g, p0, p1, p2, tol)
            and _in_cylinder(p0, p1, p2, c, u, r, h, tol)
        ):
            best = r2
    return best


@numba.njit(
    types.float64(_F2, _F2, _F1, types.float64, _F2, _F2, _F1, _F1, _F2, types.float64),
    **_OPTS,
)
def nearest_cylinders(
    g: np.ndarray,
    cull_t: np.ndarray,
    origin: np.ndarray,
    max_range: float,
    centers: np.ndarray,
    axes: np.ndarray,
    radii: np.ndarray,
    half: np.ndarray,
    sphere_h: np.ndarray,
    tol: float,
) -> float:
    """:func:`fenceless.cell.sensors.round_geometry.nearest_range_to_cylinders` [m]."""
    best = math.inf
    c = np.empty(3)
    u = np.empty(3)
    for b in range(centers.shape[0]):
        if not _kept(cull_t, sphere_h, b):
            continue
        for j in range(3):
            c[j] = centers[b, j] - origin[j]
            u[j] = axes[b, j]
        best = min(best, _cylinder_sq(g, c, u, radii[b], half[b], tol))
    r = math.sqrt(best)
    return r if r <= max_range else math.inf


@numba.njit(types.float64(_F2, _F2, _F1, types.float64, _F2, _F1, _F2, types.float64), **_OPTS)
def nearest_spheres(
    g: np.ndarray,
    cull_t: np.ndarray,
    origin: np.ndarray,
    max_range: float,
    centers: np.ndarray,
    radii: np.ndarray,
    sphere_h: np.ndarray,
    tol: float,
) -> float:
    """:func:`fenceless.cell.sensors.round_geometry.nearest_range_to_spheres` [m]."""
    best = math.inf
    for b in range(centers.shape[0]):
        if not _kept(cull_t, sphere_h, b):
            continue
        cx, cy, cz = centers[b, 0] - origin[0], centers[b, 1] - origin[1], centers[b, 2] - origin[2]
        rho = radii[b]
        cands = np.empty((9, 3))
        nc = math.sqrt(cx * cx + cy * cy + cz * cz)
        k1 = max(0.0, 1.0 - rho / nc)
        _put(cands, 0, cx * k1, cy * k1, cz * k1)
        for i in range(4):
            d = g[i, 0] * cx + g[i, 1] * cy + g[i, 2] * cz
            ix, iy, iz = cx - d * g[i, 0], cy - d * g[i, 1], cz - d * g[i, 2]
            q = rho * rho - d * d
            ri = math.sqrt(q) if q >= 0.0 else math.nan
            nci = math.sqrt(ix * ix + iy * iy + iz * iz)
            k2 = max(0.0, 1.0 - ri / nci) if ri == ri else math.nan
            _put(cands, 1 + i, ix * k2, iy * k2, iz * k2)
            e0, e1, e2 = g[4 + i, 0], g[4 + i, 1], g[4 + i, 2]
            B = e0 * cx + e1 * cy + e2 * cz
            t0, t1 = _roots(1.0, -B, (cx * cx + cy * cy + cz * cz) - rho * rho)
            t = max(t0, 0.0) if t0 == t0 else math.nan
            t = t if t <= t1 else math.nan
            _put(cands, 5 + i, t * e0, t * e1, t * e2)
        for j in range(9):
            p0, p1, p2 = cands[j, 0], cands[j, 1], cands[j, 2]
            r2 = p0 * p0 + p1 * p1 + p2 * p2
            dx, dy, dz = p0 - cx, p1 - cy, p2 - cz
            if (
                r2 < best
                and _in_pyramid(g, p0, p1, p2, tol)
                and math.sqrt(dx * dx + dy * dy + dz * dz) <= rho + tol
            ):
                best = r2
    r = math.sqrt(best)
    return r if r <= max_range else math.inf
