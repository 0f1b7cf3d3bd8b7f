"""Compiled kernels (numba) of the horizon check: the ``"sampled"`` and ``"swept"`` backends.

:class:`~safety.collision.horizon.HorizonCheck` validates its inputs and calls
:func:`horizon_sampled` or :func:`horizon_swept`, which do in scalar loops what the
numpy references (``HorizonCheck.first_overlap`` with the reference selected in
:mod:`safety.jit`, :mod:`safety.collision.swept`, :mod:`safety.collision.shapes`) do in a few
hundred array operations: the sampled distances, the prefilter's bounds, the exact swept stage,
the part and its overlap ratio (the closed-form areas of :mod:`~safety.collision.shapes`).

Every decision uses the reference's arithmetic in the reference's order (the point-segment
distances, bounds and thresholds are elementwise there too), so the results are bit-identical:
the same sample or interval, the same part, the same overlap ratio. The ratio's ``arcsin`` and
``arccos`` are numpy's own: numpy evaluates them with its SIMD routines, 1-2 ulp from the C
library's that numba would call, so the kernels run in two steps. :func:`horizon_sampled` /
:func:`horizon_swept` find the hit and list the ratio jobs (the parts to compare and their
shapes), collecting the arguments of every ``arcsin``/``arccos`` the ratios need (the area
formulas' control flow does not depend on those values); the caller evaluates them with
``np.arcsin``/``np.arccos`` (one call each, only when there is a hit) and :func:`select`
computes the ratios with these values and picks the part. Tolerances and shape parameters
are passed in (:func:`params`), never copied into this module.

Importing this module compiles the kernels, or loads them from numba's on-disk cache
(``cache=True``). Array arguments are typed read-only with any layout (one compiled version
for every caller, no copies).
"""

from __future__ import annotations

import math
from typing import Literal, TypedDict

import numba
import numpy as np
from numba import types

_F1 = types.Array(types.float64, 1, "A", readonly=True)
_F2 = types.Array(types.float64, 2, "A", readonly=True)
_F4 = types.Array(types.float64, 4, "A", readonly=True)
_W1 = types.Array(types.float64, 1, "C")
_W2 = types.Array(types.float64, 2, "C")
_RESULT = types.UniTuple(types.int64, 5)
_SIG = _RESULT(_F2, _F4, _F1, _F2, _F1, _W2, _W1, _W1)
JOB_COLUMNS = 10
"""A ratio job: part (0 = tool, 1 + j = link j), zero (1: ratio 0 by rule), then shape a
(kind, size, centre x, y) and shape b (kind, size, centre x, y)."""
ASIN_PER_JOB, ACOS_PER_JOB = 8, 2
"""The most ``arcsin``/``arccos`` evaluations one ratio needs (square-circle; circle-circle)."""


class _Options(TypedDict):
    cache: bool
    fastmath: bool
    error_model: Literal["python", "numpy"]
    nogil: bool


_OPTS: _Options = {"cache": True, "fastmath": False, "error_model": "numpy", "nogil": True}

CIRCLE, SQUARE = 0.0, 1.0
"""Shape kinds in :func:`params`."""

NONE, HIT, BAD_TOOL, BAD_WORKER, BAD_VALUES = 0, 1, 2, 3, 4
"""Kernel status: no overlap; an overlap; (sampled) non-finite tool or worker points;
(swept) a non-finite input or a negative radius."""

# The swept core's 16 point-segment pairs over V = [q0, q1, q2, q3, w0, w1] and the four
# triangles, as in safety.collision.swept (_PT, _SA, _SB, _SIGN, _I, _J, _TRI, _TRI_SIGN).
_I = np.array([0, 0, 0, 1, 1, 2], dtype=np.int64)
_J = np.array([1, 2, 3, 2, 3, 3], dtype=np.int64)
_PT = np.array([4] * 6 + [5] * 6 + [0, 1, 2, 3], dtype=np.int64)
_SA = np.concatenate([_I, _I, [4, 4, 4, 4]]).astype(np.int64)
_SB = np.concatenate([_J, _J, [5, 5, 5, 5]]).astype(np.int64)
_SIGN = np.array([1.0] * 12 + [-1.0] * 4)
_TRI = np.array([[0, 3, 1], [0, 4, 2], [1, 5, 2], [3, 5, 4]], dtype=np.int64)
_TRI_SIGN = np.array([1.0, 1.0, -1.0])


def params(
    tool_kind: str,
    tool_size: float,
    tool_offset: tuple[float, float],
    worker_kind: str,
    worker_size: float,
    worker_offset: tuple[float, float],
    tool_reach: float,
    worker_reach: float,
    overlap_tolerance: float,
    prefilter_slack: float,
    degenerate: float,
) -> np.ndarray:
    """The kernels' scalar parameters as one read-only float64 array, shape (14,).

    Args:
        tool_kind, tool_size, tool_offset: the tool area ``Ω_R`` (``"circle"``/``"square"``,
            radius or side [m], centre offset [m]).
        worker_kind, worker_size, worker_offset: the worker area ``Ω_T``.
        tool_reach, worker_reach: circumscribed radii [m].
        overlap_tolerance: ``OVERLAP_TOLERANCE_M`` [m]; prefilter_slack: ``PREFILTER_SLACK_M``
            [m]; degenerate: the squared length below which a segment is a point [m²].

    The last entry is 2.0, the exponent of a circle's area (see ``_ratio``).
    """
    kinds = {"circle": CIRCLE, "square": SQUARE}
    p = np.array(
        [
            kinds[tool_kind],
            tool_size,
            *tool_offset,
            kinds[worker_kind],
            worker_size,
            *worker_offset,
            tool_reach,
            worker_reach,
            overlap_tolerance,
            prefilter_slack,
            degenerate,
            2.0,  # the exponent of a circle's area, at run time (see _ratio)
        ],
        dtype=float,
    )
    p.setflags(write=False)
    return p


# ------------------------------------------------------------------------------ areas


@numba.njit(**_OPTS)
def _shape_hit(
    ka: float,
    sa: float,
    ax: float,
    ay: float,
    kb: float,
    sb: float,
    bx: float,
    by: float,
    tol: float,
) -> bool:
    """``shapes.overlap_mask`` for one pair of centred shapes (kind, size, centre)."""
    if ka == CIRCLE and kb == SQUARE:  # _ordered: the square first
        ka, sa, ax, ay, kb, sb, bx, by = kb, sb, bx, by, ka, sa, ax, ay
    dx = bx - ax
    dy = by - ay
    if ka == SQUARE and kb == SQUARE:
        h = 0.5 * sa + 0.5 * sb
        return h - abs(dx) > tol and h - abs(dy) > tol
    if ka == CIRCLE:
        return math.hypot(dx, dy) < sa + sb - tol
    half = 0.5 * sa
    return math.hypot(max(abs(dx) - half, 0.0), max(abs(dy) - half, 0.0)) < sb - tol


@numba.njit(inline="always", **_OPTS)
def _trig(x: float, io: np.ndarray, cnt: np.ndarray, which: int, use: bool) -> float:
    """One ``arcsin`` (which = 0) or ``arccos`` (1) evaluation: while collecting (not ``use``),
    store its argument ``x`` in ``io`` and return 0; when using, return the value numpy
    computed there. ``cnt[which]`` counts the evaluations in order."""
    i = cnt[which]
    cnt[which] = i + 1
    if use:
        return io[i]
    io[i] = x
    return 0.0


@numba.njit(**_OPTS)
def _half_disc(
    x1: float, x2: float, r: float, s_io: np.ndarray, cnt: np.ndarray, use: bool
) -> float:
    """``shapes._column_half_disc``: ∫_{x1}^{x2} sqrt(r² - X²) dX."""
    u = min(max(x2, -r), r)
    g2 = 0.5 * (u * math.sqrt(max(r * r - u * u, 0.0)) + r * r * _trig(u / r, s_io, cnt, 0, use))
    u = min(max(x1, -r), r)
    g1 = 0.5 * (u * math.sqrt(max(r * r - u * u, 0.0)) + r * r * _trig(u / r, s_io, cnt, 0, use))
    return max(g2 - g1, 0.0)


@numba.njit(**_OPTS)
def _cap(
    x1: float, x2: float, c: float, r: float, s_io: np.ndarray, cnt: np.ndarray, use: bool
) -> float:
    """``shapes._column_cap``: the disc above Y = c (c >= 0) within x1 <= X <= x2."""
    w = math.sqrt(max(r * r - c * c, 0.0))
    lo = max(x1, -w)
    hi = min(x2, w)
    area = _half_disc(lo, max(hi, lo), r, s_io, cnt, use) - c * max(hi - lo, 0.0)
    return max(area, 0.0) if hi > lo else 0.0


@numba.njit(**_OPTS)
def _below(
    x1: float, x2: float, y: float, r: float, s_io: np.ndarray, cnt: np.ndarray, use: bool
) -> float:
    """``shapes._disc_below``: the disc within x1 <= X <= x2 and Y <= y (numpy's ``where``
    evaluates both branches: so does this, for the same trig evaluations)."""
    cap = _cap(x1, x2, abs(y), r, s_io, cnt, use)
    full = 2.0 * _half_disc(x1, x2, r, s_io, cnt, use) - cap
    return full if y >= 0.0 else cap


@numba.njit(**_OPTS)
def _ratio(
    job: np.ndarray, s_io: np.ndarray, c_io: np.ndarray, cnt: np.ndarray, use: bool, two: float
) -> float:
    """``shapes.overlap_ratios`` (intersection over union) of one job's two centred shapes, and
    the ``intersection_areas`` closed forms it uses.

    ``two`` = 2.0, passed at run time: a circle's area is ``math.pi * r**2`` in the reference,
    Python's ``**`` (the C library's ``pow``, which differs from ``r * r`` in the last bit for
    about 0.1 % of values); ``math.pow(r, two)`` calls the same ``pow``, where a literal 2 would
    be folded into ``r * r`` by the compiler.
    """
    ka, sa, ax, ay = job[2], job[3], job[4], job[5]
    kb, sb, bx, by = job[6], job[7], job[8], job[9]
    area_a = sa * sa if ka == SQUARE else math.pi * math.pow(sa, two)
    area_b = sb * sb if kb == SQUARE else math.pi * math.pow(sb, two)
    if ka == CIRCLE and kb == SQUARE:  # _ordered: the square first
        ka, sa, ax, ay, kb, sb, bx, by = kb, sb, bx, by, ka, sa, ax, ay
    if ka == SQUARE and kb == SQUARE:
        ha, hb = 0.5 * sa, 0.5 * sb
        ox = max(min(ax + ha, bx + hb) - max(ax - ha, bx - hb), 0.0)
        oy = max(min(ay + ha, by + hb) - max(ay - ha, by - hb), 0.0)
        inter = ox * oy
    elif ka == CIRCLE:  # the lens of two discs
        d = math.hypot(bx - ax, by - ay)
        r1, r2 = sa, sb
        if d <= abs(r1 - r2):
            inter = math.pi * math.pow(min(r1, r2), two)
        elif d < r1 + r2:
            c1 = min(max((d * d + r1 * r1 - r2 * r2) / (2.0 * d * r1), -1.0), 1.0)
            c2 = min(max((d * d + r2 * r2 - r1 * r1) / (2.0 * d * r2), -1.0), 1.0)
            k = (-d + r1 + r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2)
            a1 = _trig(c1, c_io, cnt, 1, use)
            a2 = _trig(c2, c_io, cnt, 1, use)
            inter = r1 * r1 * a1 + r2 * r2 * a2 - 0.5 * math.sqrt(max(k, 0.0))
        else:
            inter = 0.0
    else:  # square ∩ disc, in the disc's frame
        half = 0.5 * sa
        x1, x2 = ax - half - bx, ax + half - bx
        upper = _below(x1, x2, ay + half - by, sb, s_io, cnt, use)
        lower = _below(x1, x2, ay - half - by, sb, s_io, cnt, use)
        inter = max(upper - lower, 0.0)
    return inter / (area_a + area_b - inter)


@numba.njit(**_OPTS)
def _clip01(x: float) -> float:
    """``min(1.0, max(0.0, x))`` as Python evaluates it."""
    x = x if x > 0.0 else 0.0
    return x if x < 1.0 else 1.0


# ------------------------------------------------------------------------------ distances


@numba.njit(**_OPTS)
def _point_segment(
    wx: float, wy: float, ax: float, ay: float, bx: float, by: float, degenerate: float
) -> tuple[float, float, float]:
    """Distance [m] from w to the segment a-b and its nearest point, in the arithmetic of
    ``safety.geometry.segment_distances`` and ``swept.scan`` (bit-identical)."""
    abx = bx - ax
    aby = by - ay
    apx = wx - ax
    apy = wy - ay
    len2 = abx * abx + aby * aby
    dot = apx * abx + apy * aby
    u = dot / len2 if len2 > degenerate else 0.0
    u = min(max(u, 0.0), 1.0) if u == u else u
    nx = ax + u * abx
    ny = ay + u * aby
    dx = wx - nx
    dy = wy - ny
    return math.sqrt(dx * dx + dy * dy), nx, ny


@numba.njit(**_OPTS)
def _core_distance(
    v: np.ndarray, cross: np.ndarray, meet_test: bool, degenerate: float
) -> tuple[float, float, float]:
    """``swept.core_distances`` for one row ``v`` = [q0, q1, q2, q3, w0, w1], (6, 2): the
    distance [m] and the offset (x, y) [m] from the hull's nearest point to the segment's.

    Without ``meet_test``, the smallest of the 16 point-segment distances alone (what
    ``swept.swept_hits`` uses with ``exact_min``; the offset is then not set). ``cross``: scratch,
    (16,).
    """
    best_d = math.inf
    best_t = 0
    bdx = 0.0
    bdy = 0.0
    for t in range(16):
        p, a, b = _PT[t], _SA[t], _SB[t]
        ax, ay = v[a, 0], v[a, 1]
        abx = v[b, 0] - ax
        aby = v[b, 1] - ay
        apx = v[p, 0] - ax
        apy = v[p, 1] - ay
        len2 = abx * abx + aby * aby
        dot = apx * abx + apy * aby
        u = dot / len2 if len2 > degenerate else 0.0
        u = min(max(u, 0.0), 1.0) if u == u else u
        dx = apx - u * abx
        dy = apy - u * aby
        d = math.sqrt(dx * dx + dy * dy)
        if t == 0 or d < best_d:  # np.argmin: the first smallest
            best_d, best_t, bdx, bdy = d, t, dx, dy
        cross[t] = abx * apy - aby * apx
    if not meet_test:
        return best_d, 0.0, 0.0
    meet = False
    for s in range(6):  # the worker's segment crosses one of the six
        if cross[s] * cross[6 + s] < 0.0 and cross[12 + _I[s]] * cross[12 + _J[s]] < 0.0:
            meet = True
    for tri in range(4):  # w0 strictly inside one of the four triangles
        pos = True
        neg = True
        for e in range(3):
            x = cross[_TRI[tri, e]] * _TRI_SIGN[e]
            pos = pos and x > 0.0
            neg = neg and x < 0.0
        meet = meet or pos or neg
    if meet:
        return 0.0, 0.0, 0.0
    return best_d, _SIGN[best_t] * bdx, _SIGN[best_t] * bdy


@numba.njit(**_OPTS)
def _fill_row(
    v: np.ndarray, tool_c: np.ndarray, links: np.ndarray, worker_c: np.ndarray, k: int, p: int
) -> None:
    """``swept._gather``: v = [a_k, b_k, a_{k+1}, b_{k+1}, w_k, w_{k+1}] of part p."""
    for i in range(2):
        for c in range(2):
            if p == 0:
                v[2 * i, c] = tool_c[k + i, c]
                v[2 * i + 1, c] = tool_c[k + i, c]
            else:
                v[2 * i, c] = links[k + i, p - 1, 0, c]
                v[2 * i + 1, c] = links[k + i, p - 1, 1, c]
            v[4 + i, c] = worker_c[k + i, c]


# ------------------------------------------------------------------------------ ratio jobs


@numba.njit(inline="always", **_OPTS)
def _job(
    jobs: np.ndarray,
    n: int,
    part: int,
    zero: bool,
    ka: float,
    sa: float,
    ax: float,
    ay: float,
    kb: float,
    sb: float,
    bx: float,
    by: float,
) -> int:
    """Append a ratio job (see :data:`JOB_COLUMNS`) as row n; the number of jobs after it."""
    jobs[n, 0] = part
    jobs[n, 1] = 1.0 if zero else 0.0
    jobs[n, 2], jobs[n, 3], jobs[n, 4], jobs[n, 5] = ka, sa, ax, ay
    jobs[n, 6], jobs[n, 7], jobs[n, 8], jobs[n, 9] = kb, sb, bx, by
    return n + 1


@numba.njit(**_OPTS)
def _collect(
    jobs: np.ndarray, n_jobs: int, s_io: np.ndarray, c_io: np.ndarray, two: float
) -> tuple[int, int]:
    """Store the arguments of the jobs' ``arcsin``/``arccos`` evaluations in order; their
    numbers."""
    cnt = np.zeros(2, dtype=np.int64)
    for i in range(n_jobs):
        if jobs[i, 1] == 0.0:
            _ratio(jobs[i], s_io, c_io, cnt, False, two)
    return cnt[0], cnt[1]


@numba.njit(
    types.Tuple((types.int64, types.float64))(_W2, types.int64, _W1, _W1, _F1),
    **_OPTS,
)
def select(
    jobs: np.ndarray, n_jobs: int, asin_values: np.ndarray, acos_values: np.ndarray, prm: np.ndarray
) -> tuple[int, float]:
    """The part with the largest ratio among the jobs (the first on a tie) and its ratio
    clipped to [0, 1], from numpy's ``arcsin``/``arccos`` of the collected arguments (the
    rule of ``HorizonCheck._sampled_at`` and ``_between``: ``r > best`` from ``best = -1``);
    ``prm``: :func:`params`."""
    two = prm[13]
    cnt = np.zeros(2, dtype=np.int64)
    best = -1.0
    part = -1
    for i in range(n_jobs):
        r = 0.0
        if jobs[i, 1] == 0.0:
            r = _ratio(jobs[i], asin_values, acos_values, cnt, True, two)
        if r > best:
            best, part = r, int(jobs[i, 0])
    return part, _clip01(best)


# ------------------------------------------------------------------------------ kernels


@numba.njit(_SIG, **_OPTS)
def horizon_sampled(
    tool: np.ndarray,
    links: np.ndarray,
    radii: np.ndarray,
    worker: np.ndarray,
    prm: np.ndarray,
    jobs: np.ndarray,
    asin_io: np.ndarray,
    acos_io: np.ndarray,
) -> tuple[int, int, int, int, int]:
    """``HorizonCheck.first_overlap`` with ``backend="sampled"``, up to the ratios: the first
    sample with an overlap and the ratio jobs of the parts overlapping there.

    Args:
        tool, worker: tracked points [m], (n, 2); links: link axes [m], (n, m, 2, 2) (unused
            when ``radii`` is empty); radii: link radii [m], (m,); prm: :func:`params`.
        jobs: out, ratio jobs, (>= 1 + m, :data:`JOB_COLUMNS`); asin_io, acos_io: out, the
            arguments of their trig evaluations, (>= :data:`ASIN_PER_JOB` (1 + m),) and
            (>= :data:`ACOS_PER_JOB` (1 + m),).

    Returns:
        (status, index, jobs, arcsin evaluations, arccos evaluations): status :data:`NONE`,
        :data:`HIT`, :data:`BAD_TOOL` or :data:`BAD_WORKER`.
    """
    n, m = tool.shape[0], radii.shape[0]
    tk, ts, tox, toy = prm[0], prm[1], prm[2], prm[3]
    wk, ws, wox, woy = prm[4], prm[5], prm[6], prm[7]
    reach, tol, degenerate = prm[9], prm[10], prm[12]
    for i in range(n):  # overlap_mask's as_planar_points: finite points
        if not (math.isfinite(tool[i, 0]) and math.isfinite(tool[i, 1])):
            return BAD_TOOL, -1, 0, 0, 0
    for i in range(n):
        if not (math.isfinite(worker[i, 0]) and math.isfinite(worker[i, 1])):
            return BAD_WORKER, -1, 0, 0, 0
    near = np.empty((m, 3))  # distance, nearest x, y per link at the sample
    for i in range(n):
        wx, wy = worker[i, 0], worker[i, 1]
        tx, ty = tool[i, 0] + tox, tool[i, 1] + toy
        tool_hit = _shape_hit(tk, ts, tx, ty, wk, ws, wx + wox, wy + woy, tol)
        any_hit = tool_hit
        for j in range(m):
            d, nx, ny = _point_segment(
                wx,
                wy,
                links[i, j, 0, 0],
                links[i, j, 0, 1],
                links[i, j, 1, 0],
                links[i, j, 1, 1],
                degenerate,
            )
            near[j, 0], near[j, 1], near[j, 2] = d, nx, ny
            any_hit = any_hit or d < radii[j] + reach - tol
        if not any_hit:
            continue
        n_jobs = 0
        if tool_hit:
            n_jobs = _job(jobs, n_jobs, 0, False, tk, ts, tx, ty, wk, ws, wx + wox, wy + woy)
        for j in range(m):
            if near[j, 0] < radii[j] + reach - tol:
                n_jobs = _job(
                    jobs,
                    n_jobs,
                    1 + j,
                    not radii[j] > 0.0,
                    CIRCLE,
                    radii[j],
                    near[j, 1] + 0.0,
                    near[j, 2] + 0.0,
                    wk,
                    ws,
                    wx + wox,
                    wy + woy,
                )
        n_asin, n_acos = _collect(jobs, n_jobs, asin_io, acos_io, prm[13])
        return HIT, i, n_jobs, n_asin, n_acos
    return NONE, -1, 0, 0, 0


@numba.njit(_SIG, **_OPTS)
def horizon_swept(
    tool: np.ndarray,
    links: np.ndarray,
    radii: np.ndarray,
    worker: np.ndarray,
    prm: np.ndarray,
    jobs: np.ndarray,
    asin_io: np.ndarray,
    acos_io: np.ndarray,
) -> tuple[int, int, int, int, int]:
    """``HorizonCheck.first_overlap`` with ``backend="swept"``, up to the ratios: the first
    interval whose swept areas overlap (one sample: the sampled rule) and the ratio jobs.

    The steps of ``HorizonCheck._swept`` in order: the sampled distances and the bounds of
    :func:`~safety.collision.swept.scan`, the input check, the sampled rule's tool and link
    overlaps, :func:`~safety.collision.swept.first_swept_interval` (the same candidates, the
    same ``exact_min`` shortcut decided over all of them, the first hit in row-major order), then
    the jobs of the sampled rule at k or k + 1, else of the closest approach over interval k.

    Args and returns: as :func:`horizon_sampled`; status :data:`BAD_VALUES` for a non-finite
    input or a negative radius.
    """
    n, m = tool.shape[0], radii.shape[0]
    P = 1 + m
    tk, ts, tox, toy = prm[0], prm[1], prm[2], prm[3]
    wk, ws, wox, woy = prm[4], prm[5], prm[6], prm[7]
    treach, reach, tol, slack, degenerate = prm[8], prm[9], prm[10], prm[11], prm[12]
    tool_c = np.empty((n, 2))
    worker_c = np.empty((n, 2))
    for i in range(n):
        tool_c[i, 0] = tool[i, 0] + tox
        tool_c[i, 1] = tool[i, 1] + toy
        worker_c[i, 0] = worker[i, 0] + wox
        worker_c[i, 1] = worker[i, 1] + woy
    threshold = np.empty(P)
    threshold[0] = treach + reach - tol
    for j in range(m):
        threshold[1 + j] = radii[j] + reach - tol
    # scan: the sampled distances (the tool core is the point [c, c]) and nearest points
    d = np.empty((n, P))
    near_x = np.empty((n, P))
    near_y = np.empty((n, P))
    total = 0.0
    for i in range(n):
        wx, wy = worker_c[i, 0], worker_c[i, 1]
        cx, cy = tool_c[i, 0], tool_c[i, 1]
        d[i, 0], near_x[i, 0], near_y[i, 0] = _point_segment(wx, wy, cx, cy, cx, cy, degenerate)
        total += d[i, 0]
        for j in range(m):
            d[i, 1 + j], near_x[i, 1 + j], near_y[i, 1 + j] = _point_segment(
                wx,
                wy,
                links[i, j, 0, 0],
                links[i, j, 0, 1],
                links[i, j, 1, 0],
                links[i, j, 1, 1],
                degenerate,
            )
            total += d[i, 1 + j]
    step2 = 0.0  # the largest squared step of any part endpoint, and of the worker
    wstep2 = 0.0
    for i in range(n - 1):
        sx = tool_c[i + 1, 0] - tool_c[i, 0]
        sy = tool_c[i + 1, 1] - tool_c[i, 1]
        step2 = max(step2, sx * sx + sy * sy)
        for j in range(m):
            for e in range(2):
                sx = links[i + 1, j, e, 0] - links[i, j, e, 0]
                sy = links[i + 1, j, e, 1] - links[i, j, e, 1]
                step2 = max(step2, sx * sx + sy * sy)
        sx = worker_c[i + 1, 0] - worker_c[i, 0]
        sy = worker_c[i + 1, 1] - worker_c[i, 1]
        wstep2 = max(wstep2, sx * sx + sy * sy)
    move = math.sqrt(step2)
    wmove = math.sqrt(wstep2)
    for p in range(P):
        total += threshold[p]
    bad_radius = False
    for j in range(m):
        bad_radius = bad_radius or not radii[j] >= 0.0
    if not math.isfinite(total) or bad_radius:  # one sum sees any NaN/inf, as the reference
        return BAD_VALUES, -1, 0, 0, 0
    # the sampled rule
    tool_hit = np.empty(n, dtype=np.bool_)
    sampled_hit = np.empty(n, dtype=np.bool_)
    for i in range(n):
        tool_hit[i] = _shape_hit(
            tk, ts, tool_c[i, 0], tool_c[i, 1], wk, ws, worker_c[i, 0], worker_c[i, 1], tol
        )
        hit = tool_hit[i]
        for j in range(m):
            hit = hit or d[i, 1 + j] < threshold[1 + j]
        sampled_hit[i] = hit
    v = np.empty((6, 2))
    cross = np.empty(16)
    k = -1
    if n == 1:
        k = 0 if sampled_hit[0] else -1
    else:
        limit = n - 1
        sure = False
        for i in range(n - 1):
            if sampled_hit[i] or sampled_hit[i + 1]:
                limit = i
                sure = True
                break
        shrink = move + wmove
        tmin = math.inf
        for i in range(limit):
            for p in range(P):
                if max(d[i, p], d[i + 1, p]) - shrink < threshold[p] + slack:
                    tmin = min(tmin, threshold[p])
        if tmin < math.inf:
            exact_min = move < tmin and wmove < 2.0 * tmin
            for i in range(limit):
                for p in range(P):
                    if max(d[i, p], d[i + 1, p]) - shrink < threshold[p] + slack:
                        _fill_row(v, tool_c, links, worker_c, i, p)
                        dist = _core_distance(v, cross, not exact_min, degenerate)[0]
                        if dist < threshold[p]:
                            k = i
                            break
                if k >= 0:
                    break
        if k < 0 and sure:
            k = limit
    if k < 0:
        return NONE, -1, 0, 0, 0
    n_jobs = 0
    for j in (k, k + 1):  # the sampled rule at the interval's start, else its end
        if j < n and sampled_hit[j]:
            wx, wy = worker[j, 0] + wox, worker[j, 1] + woy
            if tool_hit[j]:
                tx, ty = tool[j, 0] + tox, tool[j, 1] + toy
                n_jobs = _job(jobs, n_jobs, 0, False, tk, ts, tx, ty, wk, ws, wx, wy)
            for q in range(m):
                if d[j, 1 + q] < threshold[1 + q]:
                    n_jobs = _job(
                        jobs,
                        n_jobs,
                        1 + q,
                        not radii[q] > 0.0,
                        CIRCLE,
                        radii[q],
                        near_x[j, 1 + q] + 0.0,
                        near_y[j, 1 + q] + 0.0,
                        wk,
                        ws,
                        wx,
                        wy,
                    )
            n_asin, n_acos = _collect(jobs, n_jobs, asin_io, acos_io, prm[13])
            return HIT, k, n_jobs, n_asin, n_acos
    # between the samples: the closest approach of the swept sets over interval k
    dist_p = np.empty(P)
    off = np.empty((P, 2))
    any_part = False
    for p in range(P):
        _fill_row(v, tool_c, links, worker_c, k, p)
        dist_p[p], off[p, 0], off[p, 1] = _core_distance(v, cross, True, degenerate)
        any_part = any_part or dist_p[p] < threshold[p]
    nearest = 0  # (the nearest part if none overlaps: fcl's tolerance band)
    for p in range(P):
        if dist_p[p] - threshold[p] < dist_p[nearest] - threshold[nearest]:
            nearest = p
    for p in range(P):
        if dist_p[p] < threshold[p] or (not any_part and p == nearest):
            ka, sa = (tk, ts) if p == 0 else (CIRCLE, radii[p - 1])
            zero = p > 0 and not radii[p - 1] > 0.0
            n_jobs = _job(
                jobs, n_jobs, p, zero, ka, sa, 0.0, 0.0, wk, ws, off[p, 0] + 0.0, off[p, 1] + 0.0
            )
    n_asin, n_acos = _collect(jobs, n_jobs, asin_io, acos_io, prm[13])
    return HIT, k, n_jobs, n_asin, n_acos
