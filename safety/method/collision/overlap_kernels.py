"""Compiled overlap ratios (numba) of two centred planar shapes, the second step of the
horizon kernels (:mod:`fenceless.safety.method.collision.kernels`).

A ratio is ``shapes.overlap_ratios`` (intersection over union, the closed-form areas of
``shapes.intersection_areas``), in the reference's arithmetic and order (bit-identical). Its
``arcsin``/``arccos`` are numpy's own (numpy's SIMD routines are 1-2 ulp from the C library's
that numba would call), so it runs in two steps: a horizon kernel lists the ratio *jobs* (rows
of :data:`JOB_COLUMNS`: the parts to compare and their shapes); :func:`collect` stores the
argument of every trig evaluation they need (the area formulas' control flow does not depend on
those values); the caller evaluates them with ``np.arcsin``/``np.arccos`` and :func:`select`
computes the ratios with these values and picks the part.

Self-contained (numba's cache checks a kernel against its own file only); the shape kinds
:data:`CIRCLE` and :data:`SQUARE` are compiled into the horizon kernels too.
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
_W1 = types.Array(types.float64, 1, "C")
_W2 = types.Array(types.float64, 2, "C")

JOB_COLUMNS = 10
"""A ratio job: part (0 = tool, 1 + j = link j), zero (1: ratio 0 by rule), then shape a
(kind, size, centre x, y) and shape b (kind, size, centre x, y)."""
ASIN_PER_JOB, ACOS_PER_JOB = 8, 2
"""The most ``arcsin``/``arccos`` evaluations one ratio needs (square-circle; circle-circle)."""

CIRCLE, SQUARE = 0.0, 1.0
"""Shape kinds (in :func:`fenceless.safety.method.collision.kernels.params` and the jobs)."""


# ------------------------------------------------------------------------------ areas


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


# ------------------------------------------------------------------------------ ratios


@numba.njit(types.UniTuple(types.int64, 2)(_W2, types.int64, _W1, _W1, _F1), **_OPTS)
def collect(
    jobs: np.ndarray, n_jobs: int, s_io: np.ndarray, c_io: np.ndarray, prm: np.ndarray
) -> tuple[int, int]:
    """Store the arguments of the jobs' ``arcsin``/``arccos`` evaluations in order; their
    numbers. ``prm``: :func:`fenceless.safety.method.collision.kernels.params`."""
    two = prm[13]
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
    ``prm``: :func:`fenceless.safety.method.collision.kernels.params`."""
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
