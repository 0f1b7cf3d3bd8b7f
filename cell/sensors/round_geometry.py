"""Exact beam and ray geometry against cylinders and balls (a robot link's round primitives),
in plain numpy (no PyBullet): the companion of :mod:`fenceless.cell.sensors.beam_geometry`
(which does the same for oriented boxes), with the same conventions.

* :func:`ray_cylinder_ranges`, :func:`ray_sphere_ranges` — per ray of a fan, the first hit on any
  cylinder or ball (closed form: the quadratic of the curved surface, intersected with the slab
  between a cylinder's end caps), like ``rayTestBatch`` on exact shapes (PyBullet itself loads
  a URDF cylinder as a convex hull of its circles: about a millimetre shorter or longer).
* :func:`nearest_range_to_cylinders`, :func:`nearest_range_to_spheres` — a wide beam's nearest
  echo: the smallest distance from the beam's apex to a point of the shapes inside the beam's
  pyramid (:class:`~fenceless.cell.sensors.beam_shapes.Beam`), ``inf`` if none within range.

**Nearest point of a cylinder in the pyramid.** ``C = Cyl ∩ K`` is convex (the cylinder: its
curved surface S and the two cap planes; the pyramid: four planes through the apex), so ``|p|``
has one minimiser ``p*`` on it. At ``p*`` some constraints are active; by the KKT conditions
and Carathéodory's theorem for cones, ``p*`` is also the minimiser of ``|p|`` over the set cut
by at most three of them with independent normals, a problem in closed form. The candidates
(apex at 0), one per such set:

1. none, or S alone: the point of the infinite cylinder nearest the apex (0 if the apex is in
   it);
2. a cap alone: the foot of the apex on the cap plane;
3. S and a cap: the nearest point of the rim circle;
4. a pyramid plane P and S: the nearest point of the ellipse P ∩ S (P contains the apex;
   Eberly's bisection, "Distance from a point to an ellipse", 2013), or of the two lines P ∩ S
   when the axis is parallel to P;
5. P and a cap: the foot of the apex on the line P ∩ cap plane; P, S and a cap: the two points
   where that line crosses the rim;
6. two adjacent pyramid planes (an edge ray of the pyramid) and S or a cap: where the edge ray
   crosses the curved surface (two roots) or the cap plane.

Sets whose only solution is the apex (a pyramid plane alone, two planes, opposite planes) are
case 1 with the apex inside. A candidate counts if it lies in the cylinder and the pyramid
within ``FEASIBILITY_TOL_M``; the answer is the nearest one. Every counted candidate is a
point of ``C`` and ``p*`` is a candidate, so the answer is ``|p*|``. A ball is the same with
fewer sets: the ball alone (its point nearest the apex), a plane and the ball (the nearest
point of the disc ``P ∩ ball``), an edge ray and the ball (its entry point).

Degenerate constructions (a cap plane parallel to a pyramid plane, an edge ray parallel to a
cap) give NaN and are dropped; they belong to dependent constraint sets, which the minimiser's
reduced set never is. Ranges are in metres, ``inf`` = nothing within ``max_range``.

**Kernels.** After validating their inputs the functions below run the same arithmetic
compiled by numba (:mod:`fenceless.cell.sensors.round_kernels`) unless :mod:`fenceless.safety.jit`
selects this numpy reference; ``tests/cell/sensors/test_round_geometry.py`` compares both.
"""

from __future__ import annotations

import math
from types import ModuleType

import numpy as np

from fenceless.cell.sensors.beam_geometry import FEASIBILITY_TOL_M, check_rays
from fenceless.cell.sensors.beam_shapes import Beam, Cylinders, Spheres
from fenceless.safety import jit

PARALLEL_TOL = 1e-9
"""A cylinder axis with ``|axis . n| <= PARALLEL_TOL`` counts as parallel to a pyramid plane of
normal ``n`` (the plane then cuts the curved surface in two lines, not an ellipse)."""

ELLIPSE_MAX_ITERATIONS = 1100
"""Bisection steps of the nearest point on an ellipse: enough to exhaust a double's bits
(53 + 1021, Eberly's bound); the bisection stops when the midpoint no longer moves."""

_KERNELS: ModuleType | None = None


def _kernels() -> ModuleType:
    """:mod:`fenceless.cell.sensors.round_kernels`, imported at the first use."""
    global _KERNELS
    if _KERNELS is None:
        from fenceless.cell.sensors import round_kernels as kernels

        _KERNELS = kernels
    return _KERNELS


def warm_up() -> None:
    """Compile the kernels (or load them from numba's cache) now, if they are on."""
    if jit.ENABLED:
        _kernels()


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot products over the last axis, summed left to right (as the kernels do)."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.stack(
        (
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ),
        axis=-1,
    )


def _perpendicular(u: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to each unit row of ``u`` (..., 3), the same rule as the
    kernels: the x axis made perpendicular, or the y axis when ``|u_x| >= 0.9``."""
    a = np.zeros_like(u)
    use_x = np.abs(u[..., 0]) < 0.9
    a[..., 0] = np.where(use_x, 1.0, 0.0)
    a[..., 1] = np.where(use_x, 0.0, 1.0)
    v = a - _dot(a, u)[..., None] * u
    return v / np.sqrt(_dot(v, v))[..., None]


def _quadratic_roots(
    A: np.ndarray, B: np.ndarray, C: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Roots ``t0 <= t1`` of ``A t^2 + 2 B t + C = 0`` for ``A > 0`` (NaN where none), in the
    stable form ``q = -(B + sign(B) sqrt(B^2 - A C))``, ``t = q / A, C / q``; and a mask of
    where they exist."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        disc = B * B - A * C
        ok = (A > 0.0) & (disc >= 0.0)
        root = np.sqrt(np.where(ok, disc, 0.0))
        q = -(B + np.where(B >= 0.0, root, -root))
        ta = q / A
        tb = np.where(q != 0.0, C / q, ta)
        t0 = np.where(ok, np.minimum(ta, tb), math.nan)
        t1 = np.where(ok, np.maximum(ta, tb), math.nan)
    return t0, t1, ok


# ---------------------------------------------------------------------------------- rays


def _slab_hits(
    t_near: np.ndarray, t_far: np.ndarray, max_range: float, zero_inside: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Range and hit mask from a pair's entry and exit distances (``ray_box_ranges``' rule)."""
    if zero_inside:
        t = np.maximum(t_near, 0.0)
        return t, (t_near <= t_far) & (t_far >= 0.0) & (t <= max_range)
    return t_near, (t_near <= t_far) & (t_near >= 0.0) & (t_near <= max_range)


def _cylinder_interval(
    w: np.ndarray, D: np.ndarray, u: np.ndarray, r: np.ndarray, h: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Entry and exit distances (NaN: none) of rays ``t D`` from ``w`` (the origin minus the
    centre) through cylinders of axis ``u``, radius ``r``, half length ``h`` (all (p, ...))."""
    a = _dot(D, u)
    wp = _dot(w, u)
    A = 1.0 - a * a
    B = _dot(D, w) - wp * a
    C = _dot(w, w) - wp * wp - r * r
    t0, t1, _ = _quadratic_roots(A, B, C)
    inside = C <= 0.0  # a ray parallel to the axis: inside the curved surface or never
    t0 = np.where(A > 0.0, t0, np.where(inside, -math.inf, math.nan))
    t1 = np.where(A > 0.0, t1, np.where(inside, math.inf, math.nan))
    with np.errstate(divide="ignore", invalid="ignore"):
        s0 = (-h - wp) / a
        s1 = (h - wp) / a
    in_slab = np.abs(wp) <= h
    lo = np.where(a != 0.0, np.minimum(s0, s1), np.where(in_slab, -math.inf, math.nan))
    hi = np.where(a != 0.0, np.maximum(s0, s1), np.where(in_slab, math.inf, math.nan))
    return np.maximum(t0, lo), np.minimum(t1, hi)


def _ray_pairs(
    o: np.ndarray, D: np.ndarray, centers: np.ndarray, bound: np.ndarray, max_range: float
) -> tuple[np.ndarray, np.ndarray]:
    """The (shape, ray) pairs whose ray meets the shape's (slightly inflated) bounding sphere
    within range (as ``ray_box_ranges`` culls)."""
    d = centers - o
    dist2 = _dot(d, d)
    r = bound * (1.0 + 1e-9) + 1e-12
    near = dist2 <= (max_range + r) * (max_range + r)
    thr = np.where(dist2 > r * r, np.sqrt(np.abs(dist2 - r * r)), -math.inf)
    meets = (d[:, None, :] * D[None, :, :]).sum(axis=2) >= thr[:, None]
    shape, ray = np.nonzero(meets & near[:, None])
    return shape, ray


def ray_cylinder_ranges(
    origin_in_world: np.ndarray,
    directions_in_world: np.ndarray,
    cylinders: Cylinders,
    max_range_m: float,
    *,
    start_inside: str = "ignore",
) -> np.ndarray:
    """Per ray, the distance [m] to its first hit on any cylinder; ``inf`` if none in range.

    Args and ``start_inside``: as :func:`fenceless.cell.sensors.beam_geometry.ray_box_ranges`.

    Returns:
        ranges [m], shape (n,). Rays grazing the curved surface or a rim exactly may go either
        way.
    """
    o, D = check_rays(origin_in_world, directions_in_world, max_range_m, start_inside)
    zero = start_inside == "zero"
    cyl = cylinders
    if jit.ENABLED:
        return np.asarray(
            _kernels().ray_cylinders(
                o, D, cyl.centers, cyl.axes, cyl.radii, cyl.half_lengths, cyl.bounding_radii,
                float(max_range_m), zero,
            )
        )  # fmt: skip
    out = np.full(D.shape[0], math.inf)
    shape, ray = _ray_pairs(o, D, cyl.centers, cyl.bounding_radii, float(max_range_m))
    if shape.size == 0:
        return out
    w = o - cyl.centers[shape]
    t_near, t_far = _cylinder_interval(
        w, D[ray], cyl.axes[shape], cyl.radii[shape], cyl.half_lengths[shape]
    )
    t, hit = _slab_hits(t_near, t_far, float(max_range_m), zero)
    np.minimum.at(out, ray[hit], t[hit])
    return out


def ray_sphere_ranges(
    origin_in_world: np.ndarray,
    directions_in_world: np.ndarray,
    spheres: Spheres,
    max_range_m: float,
    *,
    start_inside: str = "ignore",
) -> np.ndarray:
    """Per ray, the distance [m] to its first hit on any ball; ``inf`` if none in range (args
    as :func:`ray_cylinder_ranges`)."""
    o, D = check_rays(origin_in_world, directions_in_world, max_range_m, start_inside)
    zero = start_inside == "zero"
    if jit.ENABLED:
        return np.asarray(
            _kernels().ray_spheres(o, D, spheres.centers, spheres.radii, float(max_range_m), zero)
        )
    out = np.full(D.shape[0], math.inf)
    shape, ray = _ray_pairs(o, D, spheres.centers, spheres.radii, float(max_range_m))
    if shape.size == 0:
        return out
    w = o - spheres.centers[shape]
    r = spheres.radii[shape]
    t0, t1, _ = _quadratic_roots(np.ones(shape.size), _dot(D[ray], w), _dot(w, w) - r * r)
    t, hit = _slab_hits(t0, t1, float(max_range_m), zero)
    np.minimum.at(out, ray[hit], t[hit])
    return out


# ---------------------------------------------------------------------------------- beams


def _ellipse_root(r0: np.ndarray, z0: np.ndarray, z1: np.ndarray, g: np.ndarray) -> np.ndarray:
    """Eberly's ``GetRoot``: the root ``s`` of ``(r0 z0 / (s + r0))^2 + (z1 / (s + 1))^2 = 1``
    by bisection, every element at once (each stops where the kernel's loop would)."""
    n0 = r0 * z0
    m = np.maximum(np.abs(n0), np.abs(z1))
    length = m * np.sqrt((n0 / m) * (n0 / m) + (z1 / m) * (z1 / m))  # m > 0: z1 > 0
    s0 = z1 - 1.0
    s1 = np.where(g < 0.0, 0.0, length - 1.0)
    s = np.zeros_like(z0)
    active = np.ones(z0.shape, dtype=bool)
    for _ in range(ELLIPSE_MAX_ITERATIONS):
        if not active.any():
            break
        mid = (s0 + s1) * 0.5
        s = np.where(active, mid, s)
        active &= (mid != s0) & (mid != s1)
        ratio0, ratio1 = n0 / (s + r0), z1 / (s + 1.0)
        gg = ratio0 * ratio0 + ratio1 * ratio1 - 1.0
        s0 = np.where(active & (gg > 0.0), s, s0)
        s1 = np.where(active & (gg < 0.0), s, s1)
        active &= gg != 0.0
    return s


def _ellipse_nearest(
    e0: np.ndarray, e1: np.ndarray, y0: np.ndarray, y1: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Eberly's ``DistancePointEllipse``: the point (x0, x1) of the ellipse with semi-axes
    ``e0 >= e1 > 0`` nearest to (y0, y1), y0, y1 >= 0 (first quadrant)."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        z0, z1 = y0 / e0, y1 / e1
        g = z0 * z0 + z1 * z1 - 1.0
        r0 = (e0 / e1) * (e0 / e1)
        general = (y1 > 0.0) & (y0 > 0.0) & (g != 0.0) & np.isfinite(g) & np.isfinite(r0)
        sbar = np.zeros_like(y0)
        if general.any():
            sbar[general] = _ellipse_root(r0[general], z0[general], z1[general], g[general])
        x0 = np.where(general, r0 * y0 / (sbar + r0), y0)
        x1 = np.where(general, y1 / (sbar + 1.0), y1)
        on_minor = (y1 > 0.0) & (y0 <= 0.0)
        x0 = np.where(on_minor, 0.0, x0)
        x1 = np.where(on_minor, e1, x1)
        numer0, denom0 = e0 * y0, e0 * e0 - e1 * e1
        inner = numer0 < denom0
        xde0 = numer0 / denom0
        on_major = y1 <= 0.0
        x0 = np.where(on_major, np.where(inner, e0 * xde0, e0), x0)
        x1 = np.where(on_major, np.where(inner, e1 * np.sqrt(1.0 - xde0 * xde0), 0.0), x1)
    return x0, x1


def _cylinder_candidates(
    c: np.ndarray, u: np.ndarray, r: np.ndarray, h: np.ndarray, N: np.ndarray, E: np.ndarray
) -> np.ndarray:
    """Every candidate of the module docstring, apex at 0: shape (k, 53, 3), NaN where a
    construction does not exist. ``c``, ``u``, ``r``, ``h``: the cylinders, (k, 3), (k, 3),
    (k,), (k,); ``N``: the pyramid's inward unit normals (4, 3); ``E``: its edge rays (4, 3)."""
    k = c.shape[0]
    uc = _dot(u, c)
    f = c - uc[:, None] * u  # 1: the foot of the apex on the axis, then clamped to the surface
    nf = np.sqrt(_dot(f, f))
    with np.errstate(divide="ignore", invalid="ignore"):
        c1 = f * np.maximum(0.0, 1.0 - r / nf)[:, None]
    caps = np.array([-1.0, 1.0])
    ks = uc[:, None] + caps * h[:, None]  # (k, 2): the cap planes u . p = ks
    c2 = ks[:, :, None] * u[:, None, :]  # 2: feet on the cap planes
    q = c[:, None, :] + (caps[None, :, None] * h[:, None, None]) * u[:, None, :]  # cap centres
    v = c2 - q
    nv = np.sqrt(_dot(v, v))
    perp = np.broadcast_to(_perpendicular(u)[:, None, :], v.shape)
    with np.errstate(divide="ignore", invalid="ignore"):
        radial = np.where((nv > 0.0)[..., None], v / nv[..., None], perp)
    c3 = q + r[:, None, None] * radial  # 3: the rims' nearest points
    un = u @ N.T  # (k, 4)
    Nk = np.broadcast_to(N, (k, 4, 3))
    uk = np.broadcast_to(u[:, None, :], (k, 4, 3))
    c4 = _plane_surface(c, u, r, un, Nk, uk)  # (k, 4, 2, 3)
    denom = 1.0 - un * un
    u_in = uk - un[..., None] * Nk
    with np.errstate(divide="ignore", invalid="ignore"):
        ok = denom > PARALLEL_TOL
        c5 = np.where(
            ok[:, :, None, None],
            ks[:, None, :, None] * (u_in / denom[..., None])[:, :, None, :],
            math.nan,
        )  # (k, 4, 2, 3): plane and cap
        line = _cross(Nk, uk) / np.sqrt(denom)[..., None]  # (k, 4, 3)
        d = c5 - q[:, None, :, :]
        bq = _dot(line[:, :, None, :], d)
        cq = _dot(d, d) - (r * r)[:, None, None]
        disc = bq * bq - cq
        root = np.sqrt(np.where(disc >= 0.0, disc, math.nan))
        tau = np.stack((-bq - root, -bq + root), axis=-1)  # (k, 4, 2, 2)
        c6 = c5[..., None, :] + tau[..., None] * line[:, :, None, None, :]  # plane, S, cap
    c7 = _edge_surface(c, u, r, E)  # (k, 4, 2, 3): edge ray and the curved surface
    eu = u @ E.T  # (k, 4)
    with np.errstate(divide="ignore", invalid="ignore"):
        t8 = ks[:, None, :] / eu[:, :, None]  # (k, 4, 2): edge ray and cap
    c8 = t8[..., None] * E[None, :, None, :]
    return np.concatenate(
        [
            c1[:, None, :],
            c2,
            c3,
            c4.reshape(k, 8, 3),
            c5.reshape(k, 8, 3),
            c6.reshape(k, 16, 3),
            c7.reshape(k, 8, 3),
            c8.reshape(k, 8, 3),
        ],
        axis=1,
    )


def _plane_surface(
    c: np.ndarray, u: np.ndarray, r: np.ndarray, un: np.ndarray, N: np.ndarray, uk: np.ndarray
) -> np.ndarray:
    """Candidate 4: per (cylinder, pyramid plane), the nearest point of the ellipse P ∩ S (slot
    0) or, for an axis parallel to P, of the two lines P ∩ S (slots 0, 1); (k, 4, 2, 3)."""
    k = c.shape[0]
    out = np.full((k, 4, 2, 3), math.nan)
    nc = _dot(N, c[:, None, :])  # (k, 4): the centre's distance from P
    parallel = np.abs(un) <= PARALLEL_TOL
    with np.errstate(divide="ignore", invalid="ignore"):
        m = c[:, None, :] - (nc / un)[..., None] * uk  # the axis meets P here
        u_in = uk - un[..., None] * N
        n_in = np.sqrt(_dot(u_in, u_in))
        round_ = n_in <= PARALLEL_TOL  # the axis along the normal: a circle
        major = np.where(
            round_[..., None], _perpendicular(N), u_in / np.where(round_, 1.0, n_in)[..., None]
        )
        minor = _cross(N, major)
        e1 = np.broadcast_to(r[:, None], un.shape)
        e0 = np.maximum(e1 / np.abs(un), e1)
        y0, y1 = -_dot(m, major), -_dot(m, minor)
        x0, x1 = _ellipse_nearest(e0, e1, np.abs(y0), np.abs(y1))
        x0, x1 = np.copysign(x0, y0), np.copysign(x1, y1)
        ellipse = m + x0[..., None] * major + x1[..., None] * minor
        out[:, :, 0] = np.where(parallel[..., None], math.nan, ellipse)
        # parallel: the lines c - (n.c) n ± sqrt(r^2 - (n.c)^2) (n x u) + s u, feet on them
        rho = np.sqrt(np.where(parallel & (np.abs(nc) <= r[:, None]), r[:, None] ** 2 - nc**2, -1))
        side = _cross(N, uk)
        for j, sign in enumerate((-1.0, 1.0)):
            p0 = c[:, None, :] - nc[..., None] * N + (sign * rho)[..., None] * side
            foot = p0 - _dot(uk, p0)[..., None] * uk
            out[:, :, j] = np.where(parallel[..., None], foot, out[:, :, j])
    return out


def _edge_surface(c: np.ndarray, u: np.ndarray, r: np.ndarray, E: np.ndarray) -> np.ndarray:
    """Candidate 6 on the curved surface: per (cylinder, edge ray), the two points where the
    ray's line crosses the infinite cylinder, (k, 4, 2, 3) (NaN: it does not)."""
    w = -c[:, None, :]  # the apex minus the centre
    uk = u[:, None, :]
    a = _dot(E[None], uk)
    wp = _dot(w, uk)
    A = 1.0 - a * a
    B = _dot(E[None], w) - wp * a
    C = _dot(w, w) - wp * wp - (r * r)[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        t0, t1, _ = _quadratic_roots(A, B, C)
    t = np.stack((t0, t1), axis=-1)  # (k, 4, 2)
    return t[..., None] * E[None, :, None, :]


def _sphere_candidates(c: np.ndarray, rho: np.ndarray, N: np.ndarray, E: np.ndarray) -> np.ndarray:
    """The ball's candidates, apex at 0: (k, 9, 3) (its point nearest the apex; per pyramid
    plane the disc's nearest point; per edge ray its entry point), NaN where none."""
    nc = np.sqrt(_dot(c, c))
    with np.errstate(divide="ignore", invalid="ignore"):
        c1 = c * np.maximum(0.0, 1.0 - rho / nc)[:, None]
        d = c @ N.T  # (k, 4)
        ci = c[:, None, :] - d[..., None] * N[None]
        ri = np.sqrt(
            np.where(rho[:, None] ** 2 - d * d >= 0.0, rho[:, None] ** 2 - d * d, math.nan)
        )
        nci = np.sqrt(_dot(ci, ci))
        c2 = ci * np.maximum(0.0, 1.0 - ri / nci)[..., None]
        c2 = np.where(np.isnan(ri)[..., None], math.nan, c2)
        B = c @ E.T
        t0, t1, _ = _quadratic_roots(
            np.ones_like(B), -B, np.broadcast_to((_dot(c, c) - rho * rho)[:, None], B.shape)
        )
        t = np.maximum(t0, 0.0)
        t = np.where(t <= t1, t, math.nan)
    c3 = t[..., None] * E[None]
    return np.concatenate([c1[:, None, :], c2, c3], axis=1)


def _nearest(cand: np.ndarray, inside: np.ndarray, N: np.ndarray) -> float:
    """The smallest ``|p|^2`` over the candidates (k, M, 3) that are in their shape (``inside``,
    (k, M) bool) and in the pyramid (normals ``N``), within the tolerance; inf if none."""
    s = cand @ N.T  # (k, M, 4)
    ok = inside & (s >= -FEASIBILITY_TOL_M).all(axis=-1)
    r2 = _dot(cand, cand)
    return float(np.where(ok, r2, math.inf).min(initial=math.inf))


def _beam_kept(beam: Beam, sphere_h: np.ndarray) -> np.ndarray:
    """The shapes whose bounding spheres may meet the beam (the boxes' cull)."""
    return np.asarray((beam._cull_t @ sphere_h).min(axis=0) >= 0.0)


def nearest_range_to_cylinders(beam: Beam, cylinders: Cylinders) -> float:
    """Smallest distance [m] from the beam's apex to a point of (union of cylinders) ∩ beam:
    exact (module docstring), ``inf`` if none within ``beam.max_range_m``, 0 if the apex is in
    a cylinder."""
    cyl = cylinders
    if len(cyl) == 0:
        return math.inf
    if jit.ENABLED:
        return float(
            _kernels().nearest_cylinders(
                beam._planes_and_edges, beam._cull_t, beam.origin_in_world, beam.max_range_m,
                cyl.centers, cyl.axes, cyl.radii, cyl.half_lengths, cyl._sphere_h,
                FEASIBILITY_TOL_M,
            )
        )  # fmt: skip
    keep = _beam_kept(beam, cyl._sphere_h)
    if not keep.any():
        return math.inf
    c = cyl.centers[keep] - beam.origin_in_world
    u, r, h = cyl.axes[keep], cyl.radii[keep], cyl.half_lengths[keep]
    g = beam._planes_and_edges
    cand = _cylinder_candidates(c, u, r, h, g[:4], g[4:])
    rel = cand - c[:, None, :]
    axial = _dot(rel, u[:, None, :])
    perp = rel - axial[..., None] * u[:, None, :]
    with np.errstate(invalid="ignore"):
        inside = (np.abs(axial) <= (h + FEASIBILITY_TOL_M)[:, None]) & (
            np.sqrt(_dot(perp, perp)) <= (r + FEASIBILITY_TOL_M)[:, None]
        )
        r2 = _nearest(cand, inside, g[:4])
    out = math.sqrt(r2)
    return out if out <= beam.max_range_m else math.inf


def nearest_range_to_spheres(beam: Beam, spheres: Spheres) -> float:
    """:func:`nearest_range_to_cylinders` for balls [m]."""
    if len(spheres) == 0:
        return math.inf
    if jit.ENABLED:
        return float(
            _kernels().nearest_spheres(
                beam._planes_and_edges, beam._cull_t, beam.origin_in_world, beam.max_range_m,
                spheres.centers, spheres.radii, spheres._sphere_h, FEASIBILITY_TOL_M,
            )
        )  # fmt: skip
    keep = _beam_kept(beam, spheres._sphere_h)
    if not keep.any():
        return math.inf
    c = spheres.centers[keep] - beam.origin_in_world
    rho = spheres.radii[keep]
    g = beam._planes_and_edges
    cand = _sphere_candidates(c, rho, g[:4], g[4:])
    rel = cand - c[:, None, :]
    with np.errstate(invalid="ignore"):
        inside = np.sqrt(_dot(rel, rel)) <= (rho + FEASIBILITY_TOL_M)[:, None]
        r2 = _nearest(cand, inside, g[:4])
    out = math.sqrt(r2)
    return out if out <= beam.max_range_m else math.inf
