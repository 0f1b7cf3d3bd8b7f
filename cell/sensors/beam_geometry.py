"""Exact beam and ray geometry against oriented boxes, in plain numpy (no PyBullet).

The worker's collision geometry is a handful of oriented boxes. Instead of casting a sparse grid
of PyBullet rays, a simulated sensor can compute the worker's contribution from the geometry:

* :func:`nearest_range_in_beam` — a wide-beam ranger (ultrasonic) reports the NEAREST echo
  anywhere in its beam: the smallest distance from the beam's apex to a point of the boxes that
  lies inside the beam (a :class:`~fenceless.cell.sensors.beam_shapes.Beam`, a rectangular pyramid).
  Exact, so a worker standing inside the beam is never missed between rays.
* :func:`ray_box_ranges` — a fan of rays (a safety laser scanner): per ray, the first hit on any
  box (slab method), like ``rayTestBatch`` on the same boxes.

Static fixtures still come from PyBullet rays, once (a static background); a sensor's reading is
then the smaller of the background and the worker's range.

The shapes are :class:`~fenceless.cell.sensors.beam_shapes.OrientedBoxes` and
:class:`~fenceless.cell.sensors.beam_shapes.Beam` (:mod:`fenceless.cell.sensors.beam_shapes`
describes the beam model and its relation to ray grids).

Ranges are in metres, ``inf`` = nothing within ``max_range``; frames are named which way
(``R_world_sensor`` maps sensor coordinates to world coordinates).

**Kernels.** The functions below are written, documented and tested in numpy (the reference);
after validating their inputs they run the same arithmetic compiled by numba
(:mod:`fenceless.cell.sensors.beam_kernels`), 2.5-40x faster (README), unless
:mod:`fenceless.safety.jit` selects the reference (``FENCELESS_NO_JIT=1``). The results agree to
rounding (see :mod:`fenceless.cell.sensors.beam_kernels`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from types import ModuleType

import numpy as np

from fenceless.cell.errors import CellError
from fenceless.cell.sensors.beam_shapes import Beam, OrientedBoxes, as_real
from fenceless.safety import jit

FEASIBILITY_TOL_M = 1e-9
"""A candidate point counts as inside a box or the beam if it violates each face plane by at most
this much [m] (all plane normals are unit vectors, so constraint values are distances)."""

START_INSIDE_CHOICES = ("ignore", "zero")
"""What :func:`ray_box_ranges` does with a box that contains a ray's origin."""

_EYE3 = np.eye(3)
_ONES3 = np.ones(3)
_SIDES = np.array([-1.0, 1.0])
# The 4 box edges along axis k start at side 0 along k; edge a (0-3) is on side a >> 1 of the
# lower other axis and a & 1 of the higher one. Index arrays [coordinate j, k, a] into the
# (axis, side) face offsets give the start corners.
_START_AXIS = np.broadcast_to(np.arange(3)[:, None, None], (3, 3, 4))
_START_SIDE = np.array(
    [
        [
            [0 if j == k else (a >> (1 - sorted({0, 1, 2} - {k}).index(j))) & 1 for a in range(4)]
            for k in range(3)
        ]
        for j in range(3)
    ]
)
_EYE_EDGE = _EYE3[:, :, None]  # (j, k, 1): moves a corner along axis k
_BOX_ROWS = np.repeat(np.eye(3), 2, axis=0) * np.array([1.0, -1.0] * 3)[:, None]  # (6, 3)
_BOUND_SIGNS = np.array([1.0, -1.0] * 3)  # face offsets (lo0, hi0, lo1, ...) -> lo0, -hi0, ...
# The edge rays (rows 4-7 of Beam._planes_and_edges: y, z signs ++, +-, -+, --) on each face
# plane (rows 0-3: y = +x tan, y = -x tan, z = +x tan, z = -x tan).
_ADJACENT_RAYS = np.array([[0, 1], [2, 3], [0, 2], [1, 3]])


_KERNELS: ModuleType | None = None


def _kernels() -> ModuleType:
    """:mod:`fenceless.cell.sensors.beam_kernels`, imported (so compiled or loaded from the cache)
    at the first use."""
    global _KERNELS
    if _KERNELS is None:
        from fenceless.cell.sensors import beam_kernels as kernels

        _KERNELS = kernels
    return _KERNELS


def warm_up() -> None:
    """Compile the kernels (or load them from numba's cache) now, if they are on (else nothing);
    the analytic sensors call it when they are built, so no control cycle pays it."""
    if jit.ENABLED:
        _kernels()


def _in_beam(beam: Beam, boxes: OrientedBoxes) -> np.ndarray:
    """Which boxes' bounding spheres may meet the beam (conservative), bool shape (k,)."""
    return (beam._cull_t @ boxes._sphere_h).min(axis=0) >= 0.0


def _plane_sq(
    M: np.ndarray, E: np.ndarray, f: np.ndarray, box: np.ndarray, plane: np.ndarray
) -> np.ndarray:
    """Per (box, pyramid plane) pair, the squared nearest range [m^2] over the candidates (2a),
    (2b) on that plane and (3) on its two edge rays (see :func:`nearest_range_in_beam`); ``inf``
    where none is in the box and the pyramid.

    In each box's axes with the apex at 0: ``M``, ``E``: plane normals and edge rays, (n, 4, 3);
    ``f``: face offsets [box, axis, side (lo, hi)], (n, 3, 2); ``box``, ``plane``: the pairs,
    (p,). Candidates are laid out (pair, coordinate, candidate) so that numpy's inner loops run
    over candidates. Shape (p,).
    """
    n_pairs = box.shape[0]
    fb, m = f[box], M[box, plane]  # (p, 3, 2), (p, 3)
    e = E[box[:, None], _ADJACENT_RAYS[plane]]  # (p, 2, 3): the plane's two edge rays
    cand = np.empty((n_pairs, 3, 30))  # candidates (2a) 0-5, (2b) 6-17, (3) 18-29
    c2a, c2b, c3 = cand[:, :, :6], cand[:, :, 6:18], cand[:, :, 18:]
    # (2a) the plane meets face (k, s) in a line; its point nearest the apex is
    # f (e_k - m_k m) / (1 - m_k^2).
    w = (_EYE3 - m[:, :, None] * m[:, None, :]) / (1.0 - m * m)[:, None, :]  # [pair, j, k]
    np.multiply(w[..., None], fb[:, None], out=c2a.reshape(n_pairs, 3, 3, 2))
    # (2b) the plane meets the edge along axis k from corner a: the corner moved along k by
    # -(m . corner) / m_k.
    starts = fb[:, _START_AXIS, _START_SIDE]  # (p, 3, 3, 4) [pair, coordinate j, k, a]
    shift = (m[:, None, :] @ starts.reshape(n_pairs, 3, 12)).reshape(n_pairs, 3, 4) / m[:, :, None]
    np.subtract(starts, shift[:, None] * _EYE_EDGE, out=c2b.reshape(n_pairs, 3, 3, 4))
    # (3) edge ray l meets the plane of face (k, s) at distance f / e_lk along it.
    t3 = fb[:, None] / e[..., None]  # (p, 2, 3, 2) [pair, l, k, s]
    np.multiply(
        t3[:, None], e.transpose(0, 2, 1)[..., None, None], out=c3.reshape(n_pairs, 3, 2, 3, 2)
    )
    # Keep the candidates in the box and in the pyramid: [I; -I; m_i] p >= [lo; -hi; 0] - tol.
    A = np.concatenate((np.broadcast_to(_BOX_ROWS, (n_pairs, 6, 3)), M[box]), axis=1)  # (p, 10, 3)
    b = np.concatenate((fb.reshape(n_pairs, 6) * _BOUND_SIGNS, np.zeros((n_pairs, 4))), axis=1)
    ok = ((A @ cand) >= (b - FEASIBILITY_TOL_M)[:, :, None]).all(axis=1)
    r2 = (cand * cand).sum(axis=1)
    return np.where(ok, r2, math.inf).min(axis=1)


def _nearest_sq(
    g: np.ndarray, R: np.ndarray, h: np.ndarray, d: np.ndarray, beam_of: np.ndarray | None
) -> np.ndarray:
    """Squared nearest range [m^2] per beam, ``inf`` if none, over (beam, box) pairs.

    ``g``: the beams' ``_planes_and_edges``, (8, 3) for one beam or (n, 8, 3) per pair; ``R``:
    ``R_world_box``, (n, 3, 3); ``h``: half extents, (n, 3); ``d``: box centre minus apex in the
    world, (n, 3); ``beam_of``: each pair's beam index (``None``: one beam). Shape (n_beams,).
    """
    q = (d[:, None, :] @ R)[:, 0, :]  # (n, 3) box centres in box axes, apex at 0
    ge = g @ R  # (n, 8, 3): plane normals (rows 0-3) and edge rays (4-7) in box axes
    c1 = q - np.minimum(np.maximum(q, -h), h)  # (1) the apex clamped into the box
    r1 = (c1 * c1).sum(axis=1)
    s1 = (ge[:, :4] @ c1[:, :, None])[:, :, 0]  # (n, 4): (1) against the pyramid's planes
    ok1 = s1.min(axis=1) >= -FEASIBILITY_TOL_M
    exact = np.where(ok1, r1, math.inf)
    other = np.where(ok1, math.inf, r1)  # lower bounds of the boxes still open
    if beam_of is None:
        best = exact.min(keepdims=True)
        if not other.min() < best[0]:
            return best
        need = np.flatnonzero(other < best[0])
    else:
        best = np.full(int(beam_of.max()) + 1, math.inf)
        np.minimum.at(best, beam_of, exact)
        need = np.flatnonzero(other < best[beam_of])
        if need.size == 0:
            return best
    # p* lies on a plane that (1) violates (moving from p* towards (1) stays in the box and
    # gets nearer, so it must leave the pyramid through a plane active at p*).
    box, plane = np.nonzero(s1[need] < FEASIBILITY_TOL_M)
    f = q[need, :, None] + h[need, :, None] * _SIDES  # (m, 3, 2) face offsets per box
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        r_pairs = _plane_sq(ge[need, :4], ge[need, 4:], f, box, plane)
    if beam_of is None:
        best = np.minimum(best, r_pairs.min())
    else:
        np.minimum.at(best, beam_of[need[box]], r_pairs)
    return best


def nearest_range_in_beam(beam: Beam, boxes: OrientedBoxes) -> float:
    """Smallest distance [m] from the beam's apex to a point of (union of boxes) ∩ beam.

    Exact (up to rounding and ``FEASIBILITY_TOL_M``); ``inf`` if no box point in the beam is
    within ``beam.max_range_m``; 0 if the apex is in (or on) a box.

    Algorithm. For one box ``B`` the candidates are (1) the nearest point of ``B`` (the apex
    clamped into the box); (2) on a pyramid face plane ``P_i``, (2a) the feet of the
    perpendiculars from the apex on the lines ``P_i ∩ box face`` and (2b) the points
    ``P_i ∩ box edge``; (3) the points where an edge ray of the pyramid crosses a box face
    plane. A candidate counts if it is in ``B`` and in ``K`` (all 10 planes, within
    ``FEASIBILITY_TOL_M``); the answer is the nearest one, all boxes at once. Shortcuts that
    change nothing: a box whose bounding sphere cannot meet the pyramid is skipped (if none
    can, ``inf`` after one 5x5 product); a box whose (1) counts is done, and one whose (1) is no
    nearer than the best range so far cannot do better ((1) is a lower bound); the others get
    (2) on the planes that (1) violates and (3) on those planes' edge rays: 6 + 12 + 12
    candidates per violated plane.

    Proof. ``C = B ∩ K`` is a convex polytope (6 box half-spaces; the pyramid's 4,
    ``n_i . p >= 0``), so ``|p|^2`` has one minimiser ``p*`` on it. Every counted candidate is a
    point of ``C``, so none is nearer than ``p*``; it remains to show that ``p*`` is a
    candidate. If (1) is in ``K`` it is ``p*``. Otherwise (1) is nearer than ``p*``, so along the
    segment from ``p*`` to (1) (inside ``B``) the range drops at once and the segment must leave
    ``K`` at once, through a plane ``P_i`` active at ``p*`` with ``n_i . (1) < 0``: ``p*`` is on
    a plane that (1) violates, and it is the nearest point of the polygon ``Q = C ∩ P_i``. In
    ``P_i`` (which contains the apex), by the KKT conditions and Carathéodory's theorem for
    cones, ``p*`` is the point nearest the apex of the intersection ``L`` of at most two lines
    of ``Q``'s constraints that are active at ``p*`` and independent:

    * none: ``p* = 0``, then (1) would be the apex, which is in ``K``: excluded;
    * one box face: ``L = P_i ∩ face``, ``p*`` its foot (2a); one pyramid plane: ``L`` passes
      through the apex, ``p* = 0``, excluded;
    * two box faces: ``L = P_i ∩`` their edge (2b); a box face and the adjacent plane ``P_l``:
      ``L`` is where the edge ray ``P_i ∩ P_l`` crosses the face plane (3) (the ray's entry point
      into ``B``); a box face and the opposite plane, or two pyramid planes: they meet ``K``
      only at the apex, excluded.

    Degenerate constructions (a face or edge parallel to ``P_i``, an edge ray parallel to a
    face) give inf/NaN and are dropped: they belong to dependent line pairs, which ``L`` never
    is. Over several boxes the nearest point of the union is the nearest per-box answer.

    Args:
        beam: the beam (apex, axes, half angles, max range).
        boxes: the boxes (world frame).
    """
    if jit.ENABLED:
        return float(
            _kernels().nearest_range(
                beam._planes_and_edges,
                beam._cull_t,
                beam.origin_in_world,
                beam.max_range_m,
                boxes.centers,
                boxes.rotations,
                boxes.half_extents,
                boxes._sphere_h,
                FEASIBILITY_TOL_M,
            )
        )
    keep = _in_beam(beam, boxes)
    if not keep.any():
        return math.inf
    R, h, c = boxes.rotations, boxes.half_extents, boxes.centers
    if not keep.all():
        R, h, c = R[keep], h[keep], c[keep]
    r2 = _nearest_sq(beam._planes_and_edges, R, h, c - beam.origin_in_world, None)
    r = math.sqrt(r2[0])
    return r if r <= beam.max_range_m else math.inf


def nearest_ranges_in_beams(beams: Sequence[Beam], boxes: OrientedBoxes) -> np.ndarray:
    """:func:`nearest_range_in_beam` for several beams at once, shape (len(beams),) [m].

    Same results; one pass over all (beam, box) pairs that pass the bounding-sphere cull, so
    the per-call overhead of numpy is paid once (use it when several sensors fire together).
    """
    m = len(beams)
    out = np.full(m, math.inf)
    if m == 0 or len(boxes) == 0:
        return out
    if jit.ENABLED:
        return np.asarray(
            _kernels().nearest_ranges(
                np.stack([b._planes_and_edges for b in beams]),
                np.stack([b._cull_t for b in beams]),
                np.stack([b.origin_in_world for b in beams]),
                np.array([b.max_range_m for b in beams]),
                boxes.centers,
                boxes.rotations,
                boxes.half_extents,
                boxes._sphere_h,
                FEASIBILITY_TOL_M,
            )
        )
    cull = np.stack([b._cull_t for b in beams]) @ boxes._sphere_h  # (m, 5, k)
    beam_of, box = np.nonzero(cull.min(axis=1) >= 0.0)
    if beam_of.size == 0:
        return out
    g = np.stack([b._planes_and_edges for b in beams])[beam_of]
    origins = np.stack([b.origin_in_world for b in beams])
    d = boxes.centers[box] - origins[beam_of]
    R, h = boxes.rotations[box], boxes.half_extents[box]
    r2 = _nearest_sq(g, R, h, d, beam_of)
    out[: r2.shape[0]] = np.sqrt(r2)
    max_range = np.array([b.max_range_m for b in beams])
    return np.where(out <= max_range, out, math.inf)


def check_rays(
    origin_in_world: np.ndarray,
    directions_in_world: np.ndarray,
    max_range_m: float,
    start_inside: str,
) -> tuple[np.ndarray, np.ndarray]:
    """A ray fan's origin (3,) and unit directions (n, 3) as float arrays, after the checks of
    :func:`ray_box_ranges` (a CellError naming the bad value otherwise)."""
    o = np.asarray(origin_in_world, dtype=float)
    D = np.asarray(directions_in_world, dtype=float)
    if o.shape != (3,) or not np.isfinite(o).all():
        raise CellError(f"origin_in_world={origin_in_world!r}: expected finite (3,) [m]")
    if D.ndim != 2 or D.shape[1] != 3:
        raise CellError(f"directions_in_world has shape {D.shape}, expected (n, 3)")
    if jit.ENABLED:
        unit = bool(_kernels().unit_rows(D, 1e-6))
    else:
        n2 = (D * D) @ _ONES3
        unit = not D.shape[0] or bool(n2.min() >= 1.0 - 1e-6 and n2.max() <= 1.0 + 1e-6)
    if not unit:
        raise CellError("directions_in_world: expected finite unit vectors (|d| = 1 within 1e-6)")
    if not 0.0 < as_real(max_range_m) < math.inf:
        raise CellError(f"max_range_m={max_range_m!r}: expected a finite range > 0 [m]")
    if start_inside not in START_INSIDE_CHOICES:
        raise CellError(f"start_inside={start_inside!r}: expected one of {START_INSIDE_CHOICES}")
    return o, D


def ray_box_ranges(
    origin_in_world: np.ndarray,
    directions_in_world: np.ndarray,
    boxes: OrientedBoxes,
    max_range_m: float,
    *,
    start_inside: str = "ignore",
) -> np.ndarray:
    """Per ray, the distance [m] to its first hit on any box; ``inf`` if none within range.

    Slab method in each box's axes. Only (ray, box) pairs whose ray meets the box's bounding
    sphere are tested: boxes whose sphere is beyond ``max_range_m`` are dropped first, then one
    matrix product of the rays with the boxes' centres (and axes) picks the pairs — the exact
    per-ray form of "the box is in the fan's angular span".

    Args:
        origin_in_world: common ray origin [m], shape (3,).
        directions_in_world: unit ray directions, shape (n, 3).
        boxes: the boxes (world frame).
        max_range_m: longest range [m], > 0 (hits at exactly this range count).
        start_inside: a box containing the origin strictly inside: ``"ignore"`` — the ray does
            not see that box (PyBullet's ``rayTestBatch`` ignores the body a ray starts in; a
            ray starting on a box's surface hits it at 0 in both); ``"zero"`` — range 0 (what
            :func:`nearest_range_in_beam` gives for an apex inside a box).

    Returns:
        ranges [m], shape (n,). Rays grazing a box edge or face exactly may go either way.
    """
    o, D = check_rays(origin_in_world, directions_in_world, max_range_m, start_inside)
    if jit.ENABLED:
        return np.asarray(
            _kernels().ray_ranges(
                o,
                D,
                boxes.centers,
                boxes.rotations,
                boxes.half_extents,
                boxes.radii,
                float(max_range_m),
                start_inside == "zero",
            )
        )
    n_rays = D.shape[0]
    out = np.full(n_rays, math.inf)
    d = boxes.centers - o
    dist2 = (d * d).sum(axis=1)
    r = boxes.radii * (1.0 + 1e-9) + 1e-12  # a hair larger: tangent rays stay in
    near = dist2 <= (max_range_m + r) ** 2
    if n_rays == 0 or not near.any():
        return out
    R, h = boxes.rotations, boxes.half_extents
    if not near.all():
        R, h, d, dist2, r = R[near], h[near], d[near], dist2[near], r[near]
    k = d.shape[0]
    # A ray {t D, t >= 0} meets a sphere iff the origin is inside it or D . d >= sqrt(|d|^2 -
    # r^2). One product gives these dot products (rows 0..k-1) and the rays in box axes (rows
    # k + c k + b: axis c of box b), laid out (row, ray).
    thr = np.where(dist2 > r * r, np.sqrt(np.abs(dist2 - r * r)), -math.inf)
    X = np.concatenate((d, R.transpose(2, 0, 1).reshape(3 * k, 3))) @ D.T  # (4k, n_rays)
    pairs = np.flatnonzero(X[:k] >= thr[:, None])  # box-major: pair = box * n_rays + ray
    if pairs.size == 0:
        return out
    box, ray = np.divmod(pairs, n_rays)
    dl = X[k:].reshape(3, k, n_rays)[:, box, ray]  # (3, p) ray directions in box axes
    q = (d[:, None, :] @ R)[:, 0, :].T  # (3, k) box centres in box axes, ray origin at 0
    faces = (q + h.T * _SIDES[:, None, None])[:, :, box]  # (2, 3, p): [lo, hi] per pair
    with np.errstate(divide="ignore", invalid="ignore"):
        t = faces * (1.0 / dl)  # slab entry/exit distances
    t_near = np.minimum(t[0], t[1]).max(axis=0)
    t_far = np.maximum(t[0], t[1]).min(axis=0)
    if start_inside == "ignore":
        t = t_near
        hit = (t_near <= t_far) & (t_near >= 0.0) & (t_near <= max_range_m)
    else:
        t = np.maximum(t_near, 0.0)
        hit = (t_near <= t_far) & (t_far >= 0.0) & (t <= max_range_m)
    np.minimum.at(out, ray[hit], t[hit])
    return out
