"""Compiled kernels (numba) of the horizon check: the ``"sampled"`` and ``"swept"`` backends.

:class:`~fenceless.safety.method.collision.horizon.HorizonCheck` validates its inputs and calls
:func:`horizon_sampled` or :func:`horizon_swept`, which do in scalar loops what the
numpy references (``HorizonCheck.first_overlap`` with the reference selected in
:mod:`fenceless.safety.jit`, :mod:`fenceless.safety.method.collision.swept`,
:mod:`fenceless.safety.method.collision.shapes`) do in a few
hundred array operations: the sampled distances, the prefilter's bounds, the exact swept stage,
the part and its overlap ratio (the closed-form areas of
:mod:`~fenceless.safety.method.collision.shapes`).

Every decision uses the reference's arithmetic in the reference's order (the point-segment
distances, bounds and thresholds are elementwise there too), so the results are bit-identical:
the same sample or interval, the same part, the same overlap ratio. The ratio's ``arcsin`` and
``arccos`` are numpy's own: numpy evaluates them with its SIMD routines, 1-2 ulp from the C
library's that numba would call, so the ratios are a second step: :func:`horizon_sampled` /
:func:`horizon_swept` find the hit and list the ratio jobs (the parts to compare and their
shapes); the caller, only when there is a hit, has
:func:`~fenceless.safety.method.collision.overlap_kernels.collect` gather the arguments of every
``arcsin``/``arccos`` the ratios need, evaluates them with ``np.arcsin``/``np.arccos`` (one call
each) and has :func:`~fenceless.safety.method.collision.overlap_kernels.select` compute the ratios
with these values and pick the part (:mod:`fenceless.safety.method.collision.overlap_kernels`).
Tolerances and shape parameters are passed in (:func:`params`), never copied into this module.

Importing this module compiles the kernels, or loads them from numba's on-disk cache
(``cache=True``). Array arguments are typed read-only with any layout (one compiled version
for every caller, no copies). The kernels and their helpers are in this module (numba's cache
checks a kernel against its own file only); only the shape-kind codes come from
:mod:`~fenceless.safety.method.collision.overlap_kernels`.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import types

from fenceless.safety import jit
from fenceless.safety.method.collision.overlap_kernels import CIRCLE, SQUARE

jit.use_user_cache()  # kept where a reinstall keeps them (jit.use_user_cache)

_F1 = types.Array(types.float64, 1, "A", readonly=True)
_F2 = types.Array(types.float64, 2, "A", readonly=True)
_F4 = types.Array(types.float64, 4, "A", readonly=True)
_W2 = types.Array(types.float64, 2, "C")
_RESULT = types.UniTuple(types.int64, 3)
_SIG = _RESULT(_F2, _F4, _F1, _F2, _F1, _W2)
_OPTS = jit.NJIT_OPTIONS

NONE, HIT, BAD_TOOL, BAD_WORKER, BAD_VALUES = 0, 1, 2, 3, 4
"""Kernel status: no overlap; an overlap; (sampled) non-finite tool or worker points;
(swept) a non-finite input or a negative radius."""

# The swept core's 16 point-segment pairs over V = [q0, q1, q2, q3, w0, w1] and the four
# triangles, as in fenceless.safety.method.collision.swept (_PT, _SA, _SB, _SIGN, _I, _J, _TRI,
# _TRI_SIGN).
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

    The last entry is 2.0, the exponent of a circle's area (see ``overlap_kernels._ratio``).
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
            2.0,  # the exponent of a circle's area, at run time (see overlap_kernels._ratio)
        ],
        dtype=float,
    )
    p.setflags(write=False)
    return p


# ------------------------------------------------------------------------------ helpers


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
    """Append a ratio job (``overlap_kernels.JOB_COLUMNS``) as row n; the number of jobs
    after it."""
    jobs[n, 0] = part
    jobs[n, 1] = 1.0 if zero else 0.0
    jobs[n, 2], jobs[n, 3], jobs[n, 4], jobs[n, 5] = ka, sa, ax, ay
    jobs[n, 6], jobs[n, 7], jobs[n, 8], jobs[n, 9] = kb, sb, bx, by
    return n + 1


@numba.njit(**_OPTS)
def _point_segment(
    wx: float, wy: float, ax: float, ay: float, bx: float, by: float, degenerate: float
) -> tuple[float, float, float]:
    """Distance [m] from w to the segment a-b and its nearest point, in the arithmetic of
    ``fenceless.safety.geometry.segment_distances`` and ``swept.scan`` (bit-identical)."""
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


# ------------------------------------------------------------------------------ kernels


@numba.njit(_SIG, **_OPTS)
def horizon_sampled(
    tool: np.ndarray,
    links: np.ndarray,
    radii: np.ndarray,
    worker: np.ndarray,
    prm: np.ndarray,
    jobs: np.ndarray,
) -> tuple[int, int, int]:
    """``HorizonCheck.first_overlap`` with ``backend="sampled"``, up to the ratios: the first
    sample with an overlap and the ratio jobs of the parts overlapping there.

    Args:
        tool, worker: tracked points [m], (n, 2); links: link axes [m], (n, m, 2, 2) (unused
            when ``radii`` is empty); radii: link radii [m], (m,); prm: :func:`params`.
        jobs: out, ratio jobs, (>= 1 + m, ``overlap_kernels.JOB_COLUMNS``).

    Returns:
        (status, index, jobs): status :data:`NONE`, :data:`HIT`, :data:`BAD_TOOL` or
        :data:`BAD_WORKER`.
    """
    n, m = tool.shape[0], radii.shape[0]
    tk, ts, tox, toy = prm[0], prm[1], prm[2], prm[3]
    wk, ws, wox, woy = prm[4], prm[5], prm[6], prm[7]
    reach, tol, degenerate = prm[9], prm[10], prm[12]
    for i in range(n):  # overlap_mask's as_planar_points: finite points
        if not (math.isfinite(tool[i, 0]) and math.isfinite(tool[i, 1])):
            return BAD_TOOL, -1, 0
    for i in range(n):
        if not (math.isfinite(worker[i, 0]) and math.isfinite(worker[i, 1])):
            return BAD_WORKER, -1, 0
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
        return HIT, i, n_jobs
    return NONE, -1, 0


@numba.njit(_SIG, **_OPTS)
def horizon_swept(
    tool: np.ndarray,
    links: np.ndarray,
    radii: np.ndarray,
    worker: np.ndarray,
    prm: np.ndarray,
    jobs: np.ndarray,
) -> tuple[int, int, int]:
    """``HorizonCheck.first_overlap`` with ``backend="swept"``, up to the ratios: the first
    interval whose swept areas overlap (one sample: the sampled rule) and the ratio jobs.

    The steps of ``HorizonCheck._swept`` in order: the sampled distances and the bounds of
    :func:`~fenceless.safety.method.collision.swept.scan`, the input check, the sampled rule's tool
    and link overlaps, :func:`~fenceless.safety.method.collision.swept.first_swept_interval` (the
    same candidates, the same ``exact_min`` shortcut decided over all of them, the first hit in
    row-major order), then the jobs of the sampled rule at k or k + 1, else of the closest approach
    over interval k.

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
        return BAD_VALUES, -1, 0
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
        return NONE, -1, 0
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
            return HIT, k, n_jobs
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
    return HIT, k, n_jobs
