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

The helpers are compiled functions of their own modules: the shape tests, ratio jobs and
ratios (:mod:`~safety.collision.overlap_kernels`, which also holds :func:`select` and the job
sizes, part of this module's interface) and the point-segment distances
(:mod:`~safety.collision.distance_kernels`).

Importing this module compiles the kernels, or loads them from numba's on-disk cache
(``cache=True``). Array arguments are typed read-only with any layout (one compiled version
for every caller, no copies). numba checks a cached kernel against its own source file only:
after editing a helper module, delete the ``__pycache__`` ``*.nbi``/``*.nbc`` files of this
one (or touch it), or the kernels keep the helpers' old code.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import types

from safety import jit
from safety.collision.distance_kernels import core_distance, fill_row, point_segment
from safety.collision.overlap_kernels import (
    ACOS_PER_JOB,
    ASIN_PER_JOB,
    CIRCLE,
    JOB_COLUMNS,
    SQUARE,
    collect,
    job,
    select,
    shape_hit,
)

__all__ = [
    "ACOS_PER_JOB",
    "ASIN_PER_JOB",
    "BAD_TOOL",
    "BAD_VALUES",
    "BAD_WORKER",
    "CIRCLE",
    "HIT",
    "JOB_COLUMNS",
    "NONE",
    "SQUARE",
    "horizon_sampled",
    "horizon_swept",
    "params",
    "select",
]

_OPTS = jit.NJIT_OPTIONS
_F1 = types.Array(types.float64, 1, "A", readonly=True)
_F2 = types.Array(types.float64, 2, "A", readonly=True)
_F4 = types.Array(types.float64, 4, "A", readonly=True)
_W1 = types.Array(types.float64, 1, "C")
_W2 = types.Array(types.float64, 2, "C")
_RESULT = types.UniTuple(types.int64, 5)
_SIG = _RESULT(_F2, _F4, _F1, _F2, _F1, _W2, _W1, _W1)

NONE, HIT, BAD_TOOL, BAD_WORKER, BAD_VALUES = 0, 1, 2, 3, 4
"""Kernel status: no overlap; an overlap; (sampled) non-finite tool or worker points;
(swept) a non-finite input or a negative radius."""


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
        tool_hit = shape_hit(tk, ts, tx, ty, wk, ws, wx + wox, wy + woy, tol)
        any_hit = tool_hit
        for j in range(m):
            d, nx, ny = point_segment(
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
            n_jobs = job(jobs, n_jobs, 0, False, tk, ts, tx, ty, wk, ws, wx + wox, wy + woy)
        for j in range(m):
            if near[j, 0] < radii[j] + reach - tol:
                n_jobs = job(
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
        n_asin, n_acos = collect(jobs, n_jobs, asin_io, acos_io, prm[13])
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
        d[i, 0], near_x[i, 0], near_y[i, 0] = point_segment(wx, wy, cx, cy, cx, cy, degenerate)
        total += d[i, 0]
        for j in range(m):
            d[i, 1 + j], near_x[i, 1 + j], near_y[i, 1 + j] = point_segment(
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
        tool_hit[i] = shape_hit(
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
                        fill_row(v, tool_c, links, worker_c, i, p)
                        dist = core_distance(v, cross, not exact_min, degenerate)[0]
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
                n_jobs = job(jobs, n_jobs, 0, False, tk, ts, tx, ty, wk, ws, wx, wy)
            for q in range(m):
                if d[j, 1 + q] < threshold[1 + q]:
                    n_jobs = job(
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
            n_asin, n_acos = collect(jobs, n_jobs, asin_io, acos_io, prm[13])
            return HIT, k, n_jobs, n_asin, n_acos
    # between the samples: the closest approach of the swept sets over interval k
    dist_p = np.empty(P)
    off = np.empty((P, 2))
    any_part = False
    for p in range(P):
        fill_row(v, tool_c, links, worker_c, k, p)
        dist_p[p], off[p, 0], off[p, 1] = core_distance(v, cross, True, degenerate)
        any_part = any_part or dist_p[p] < threshold[p]
    nearest = 0  # (the nearest part if none overlaps: fcl's tolerance band)
    for p in range(P):
        if dist_p[p] - threshold[p] < dist_p[nearest] - threshold[nearest]:
            nearest = p
    for p in range(P):
        if dist_p[p] < threshold[p] or (not any_part and p == nearest):
            ka, sa = (tk, ts) if p == 0 else (CIRCLE, radii[p - 1])
            zero = p > 0 and not radii[p - 1] > 0.0
            n_jobs = job(
                jobs, n_jobs, p, zero, ka, sa, 0.0, 0.0, wk, ws, off[p, 0] + 0.0, off[p, 1] + 0.0
            )
    n_asin, n_acos = collect(jobs, n_jobs, asin_io, acos_io, prm[13])
    return HIT, k, n_jobs, n_asin, n_acos
