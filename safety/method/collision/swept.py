"""Swept areas over the horizon's sample intervals: closed forms in numpy, vectorised.

The live horizon check samples the robot's planned parts and the worker's predicted area at
``dt = 0, Δt_p, ..., horizon``; a link moving 1.8 m/s and a worker moving 2 m/s each jump
3.6-4 cm per 20 ms sample, so two areas can pass through each other between samples. Here the
check is made over each interval ``[t_k, t_{k+1}]`` instead (floor plane, world frame [m]):

* a robot **part** is the tool or a link. Its *core* at a sample is a segment: the link's axis
  projected on the floor, or the degenerate segment ``[c, c]`` at the tool area's centre ``c``.
  Its *swept core* over interval k is the convex hull of the four endpoints at ``t_k`` and
  ``t_{k+1}`` (a convex quadrilateral, triangle, segment or point), its swept area that hull
  dilated by the part's radius: the link's capsule radius; for the tool, the radius of a circle
  or the half-diagonal of a square (its circumscribed disc: conservative);
* the worker's swept area is the segment ``centre(t_k) - centre(t_{k+1})`` dilated by the worker
  reach (the radius of a circle, the half-diagonal of a square: conservative);
* interval k overlaps part p iff ``dist(hull, segment) < radius_p + reach - tolerance``.

Containment: if the endpoints move linearly between samples, the axis at any intermediate time
is the segment between convex combinations of the endpoints, so it lies in the hull, and the
worker's centre lies on its segment; the swept sets contain every intermediate area. A sampled
overlap at sample j lies inside the swept sets of interval j (and j - 1): the axis at ``t_j``
is an edge of the hull and the worker's centre at ``t_j`` an endpoint of its segment. The
planned path is not linear between 20 ms samples (it interpolates a 5 ms table): over the cell's
whole cycle its link endpoints leave the interval's hull by at most 0.35 mm (measured at 1 ms);
the worker's prediction bends by at most ``a Δt² / 8 = 0.13 mm`` (2.5 m/s², 20 ms).

Distance between a segment S and the hull of four points Q (no hull is built): S meets the hull
iff an endpoint of S lies inside one of the four triangles of Q (Carathéodory: the hull is their
union) or S crosses one of the six segments between points of Q (the hull's edges are among
them); otherwise the distance is the smallest of the 16 point-segment distances from S's
endpoints to the six segments and from Q's points to S (two disjoint convex polygons are
closest at a vertex of one of them; the six segments lie inside the hull, so the extra ones
never undercut). The test ignores timing (the link at ``t_k`` against the worker at
``t_{k+1}`` counts): conservative.

Evaluation (:func:`first_swept_interval`): the sampled distances give a lower bound of every
interval's swept distance (:func:`scan`); intervals next to a sampled overlap are known to
overlap; only intervals before the first known one whose bound is below the threshold are
computed exactly, vectorised. A horizon with no part near the worker costs the sampled distances
and the bound only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

OVERLAP_TOLERANCE_M = 1e-12
"""Penetration depth [m] below which two areas count as touching, not overlapping."""

PREFILTER_SLACK_M = 1e-9
"""Margin [m] added to the prefilter's threshold, far above its rounding error (~1e-15 m)."""

_DEGENERATE = 1e-18
"""Squared segment length [m²] below which a segment is a point (as
:mod:`fenceless.safety.geometry`)."""

# The six segments between the four points q0 = a_k, q1 = b_k, q2 = a_{k+1}, q3 = b_{k+1}.
_I = np.array([0, 0, 0, 1, 1, 2])
_J = np.array([1, 2, 3, 2, 3, 3])
# The 16 point-segment pairs over V = [q0, q1, q2, q3, w0, w1]: w0, then w1, against the six
# segments (offset worker - robot = point - nearest), then q0..q3 against [w0, w1] (offset =
# nearest - point). The cross products of the same pairs give w0's and w1's side of each of the
# six segments and each q's side of the worker's segment.
_PT = np.array([4] * 6 + [5] * 6 + [0, 1, 2, 3])
_SA = np.concatenate([_I, _I, [4, 4, 4, 4]])
_SB = np.concatenate([_J, _J, [5, 5, 5, 5]])
_SIGN = np.array([1.0] * 12 + [-1.0] * 4)
# The four triangles of Q as (segment index, orientation) triples: triangle (i, j, l) holds w0
# strictly when w0's sides of its edges i->j, j->l, l->i share one strict sign; l->i is the
# segment (i, l) reversed.
_TRI = np.array([[0, 3, 1], [0, 4, 2], [1, 5, 2], [3, 5, 4]])
_TRI_SIGN = np.array([1.0, 1.0, -1.0])


def part_cores(tool_c: np.ndarray, links_xy: np.ndarray | None) -> np.ndarray:
    """The robot parts' core segments, coordinate-major: the tool centre as ``[c, c]``, then the
    link axes.

    Args:
        tool_c: tool area centres [m], shape (n, 2).
        links_xy: link axes on the floor [m], shape (n, m, 2, 2), or None.

    Returns:
        ``C[e, c, i, p]``: endpoint e (a, b), coordinate c (x, y), sample i, part p (0 = tool)
        [m], shape (2, 2, n, 1 + m).
    """
    m = 0 if links_xy is None else links_xy.shape[1]
    cores = np.empty((2, 2, tool_c.shape[0], 1 + m))
    cores[:, :, :, 0] = tool_c.T
    if links_xy is not None:
        cores[:, :, :, 1:] = links_xy.transpose(2, 3, 0, 1)
    return cores


@dataclass(frozen=True)
class SweptScan:
    """One horizon's sampled distances and the prefilter's bounds.

    Attributes:
        sampled: worker centre to part core distance at every sample [m], shape (n, P); for the
            links bit-identical to :func:`fenceless.safety.geometry.segment_distances` (the sampled
            rule).
        nearest_x, nearest_y: the core points nearest the worker centre [m], shape (n, P) each
            (bit-identical to ``segment_distances``' too).
        lower: a lower bound of each interval's swept-core distance [m], shape (n - 1, P).
        move: the largest step of any part's endpoint between two samples, ``δ`` [m].
        worker_move: the largest step of the worker's centre, ``|Δw|`` [m].
    """

    sampled: np.ndarray
    nearest_x: np.ndarray
    nearest_y: np.ndarray
    lower: np.ndarray
    move: float
    worker_move: float


def scan(cores: np.ndarray, worker_c: np.ndarray) -> SweptScan:
    """Sampled distances and the prefilter's lower bounds.

    Every point of a part's hull over interval k is within ``δ = max(|Δa|, |Δb|)`` of its core at
    ``t_k`` (map each point at ``t_{k+1}`` to its counterpart at ``t_k``) and every point of the
    worker's segment within ``|Δw|`` of its centre at ``t_k``; so the swept cores are at least
    ``max(d_k, d_{k+1}) - δ - |Δw|`` apart, ``d_k`` the sampled distance (δ and ``|Δw|`` taken as
    their largest over the horizon and the parts). The distances use the arithmetic, so the bits,
    of :func:`fenceless.safety.geometry.segment_distances`.

    Args:
        cores: part cores [m], shape (2, 2, n, P) (see :func:`part_cores`).
        worker_c: worker area centres [m], shape (n, 2).
    """
    a, b = cores  # (2, n, P) each: coordinate, sample, part
    w = worker_c.T[:, :, None]
    ab = b - a
    ap = w - a
    sq = ab * ab
    len2 = sq[0] + sq[1]
    sq = ap * ab
    dot = sq[0] + sq[1]
    ok = len2 > _DEGENERATE
    u = np.minimum(np.maximum(np.where(ok, dot / np.where(ok, len2, 1.0), 0.0), 0.0), 1.0)
    nearest = a + u * ab
    diff = w - nearest
    diff *= diff
    d = np.sqrt(diff[0] + diff[1])
    step = cores[:, :, 1:] - cores[:, :, :-1]
    step *= step
    move = math.sqrt(float((step[:, 0] + step[:, 1]).max(initial=0.0)))
    dw = worker_c[1:] - worker_c[:-1]
    dw *= dw
    wmove = math.sqrt(float((dw[:, 0] + dw[:, 1]).max(initial=0.0)))
    lower = np.maximum(d[:-1], d[1:])
    lower -= move + wmove
    return SweptScan(d, nearest[0], nearest[1], lower, move, wmove)


def _gather(cores: np.ndarray, worker_c: np.ndarray, k: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Rows ``V = [a_k, b_k, a_{k+1}, b_{k+1}, w_k, w_{k+1}]`` of parts p over intervals k, as
    ``V[c, row, point]`` [m], shape (2, N, 6)."""
    v = np.empty((2, k.size, 6))
    v[:, :, 0:2] = cores[:, :, k, p].transpose(1, 2, 0)
    v[:, :, 2:4] = cores[:, :, k + 1, p].transpose(1, 2, 0)
    v[:, :, 4] = worker_c[k].T
    v[:, :, 5] = worker_c[k + 1].T
    return v


def _pairs(v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The 16 point-segment distances of V rows (N, 16), the point - nearest vectors (x, y) and
    the cross products ``(b - a) x (point - a)``."""
    vx, vy = v
    px, py, ax, ay = vx[:, _PT], vy[:, _PT], vx[:, _SA], vy[:, _SA]
    abx, aby = vx[:, _SB] - ax, vy[:, _SB] - ay
    apx, apy = px - ax, py - ay
    len2 = abx * abx + aby * aby
    dot = apx * abx + apy * aby
    ok = len2 > _DEGENERATE
    u = np.minimum(np.maximum(np.where(ok, dot / np.where(ok, len2, 1.0), 0.0), 0.0), 1.0)
    dx, dy = apx - u * abx, apy - u * aby
    return np.sqrt(dx * dx + dy * dy), dx, dy, abx * apy - aby * apx


def core_distances(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance between a part's swept core (hull of four points) and the worker's (a segment).

    Args:
        v: rows ``[q0, q1, q2, q3, w0, w1]`` as ``V[c, row, point]`` [m], shape (2, N, 6): the
            hull's four points (repeats allowed) and the segment's ends (equal allowed).

    Returns:
        distances [m], shape (N,) (0 when the sets meet), and the offsets from the hull's nearest
        point to the segment's [m], shape (N, 2) (zero when they meet).
    """
    d, dx, dy, cross = _pairs(v)
    best = np.argmin(d, axis=1)
    rows = np.arange(d.shape[0])
    dist = d[rows, best]
    offset = _SIGN[best, None] * np.stack([dx[rows, best], dy[rows, best]], axis=1)
    c0, c1, side = cross[:, 0:6], cross[:, 6:12], cross[:, 12:16]
    crosses = np.any((c0 * c1 < 0.0) & (side[:, _I] * side[:, _J] < 0.0), axis=1)
    tri = c0[:, _TRI] * _TRI_SIGN  # w0's sides of the four triangles' edges, (N, 4, 3)
    inside = np.any(np.all(tri > 0.0, axis=2) | np.all(tri < 0.0, axis=2), axis=1)
    meet = crosses | inside
    dist[meet] = 0.0
    offset[meet] = 0.0
    return dist, offset


def swept_hits(v: np.ndarray, threshold: np.ndarray, exact_min: bool) -> np.ndarray:
    """Whether each row's swept cores are closer than ``threshold`` [m], shape (N,) bool.

    With ``exact_min`` (every row's part step ``δ < threshold`` and worker step ``|Δw| < 2
    threshold``) the smallest of the 16 point-segment distances decides alone: a worker segment
    crossing a hull segment has an end within ``|Δw| / 2`` of it, and a worker segment inside the
    hull an end within the hull's half-width of its boundary, at most ``δ`` (the hull lies within
    ``δ`` of a segment).
    """
    if not exact_min:
        return core_distances(v)[0] < threshold
    return np.asarray(_pairs(v)[0].min(axis=1) < threshold)


def first_swept_interval(
    cores: np.ndarray,
    worker_c: np.ndarray,
    threshold: np.ndarray,
    sc: SweptScan,
    certain: np.ndarray,
) -> int | None:
    """The first interval whose swept areas overlap, or None.

    Only intervals before the first *certain* one (a sampled overlap at either end: its swept
    sets contain the sampled ones) whose lower bound is below the threshold are computed exactly.

    Args:
        cores: part cores [m], shape (2, 2, n, P).
        worker_c: worker area centres [m], shape (n, 2).
        threshold: overlap threshold per part, radius + reach - tolerance [m], shape (P,).
        sc: the horizon's :func:`scan`.
        certain: intervals known to overlap, shape (n - 1,) bool.

    Returns:
        The interval index k (overlap within ``[t_k, t_{k+1}]``), or None.
    """
    sure = np.flatnonzero(certain)
    limit = int(sure[0]) if sure.size else sc.lower.shape[0]
    k, p = np.nonzero(sc.lower[:limit] < threshold + PREFILTER_SLACK_M)
    if k.size:
        thr = threshold[p]
        tmin = float(thr.min())
        exact_min = sc.move < tmin and sc.worker_move < 2.0 * tmin
        hit = swept_hits(_gather(cores, worker_c, k, p), thr, exact_min)
        if hit.any():
            return int(k[np.argmax(hit)])  # k is sorted (row-major nonzero)
    return limit if sure.size else None


def interval_distances(cores: np.ndarray, worker_c: np.ndarray) -> np.ndarray:
    """Distance between every part's swept core and the worker's, shape (n - 1, P) [m].

    The brute-force reference of :func:`first_swept_interval` (no prefilter, no shortcut).

    Args:
        cores: part cores [m], shape (2, 2, n, P).
        worker_c: worker area centres [m], shape (n, 2).
    """
    n, P = cores.shape[2:]
    k, p = np.divmod(np.arange(max(n - 1, 0) * P), P)
    return core_distances(_gather(cores, worker_c, k, p))[0].reshape(max(n - 1, 0), P)


def closest_approach(
    cores: np.ndarray, worker_c: np.ndarray, k: int
) -> tuple[np.ndarray, np.ndarray]:
    """Every part's swept-core distance over interval k and the offsets between nearest points.

    Returns:
        distances [m], shape (P,), and offsets worker - part [m], shape (P, 2).
    """
    P = cores.shape[3]
    return core_distances(_gather(cores, worker_c, np.full(P, k), np.arange(P)))
