"""Compiled kernels (numba) of the foreground filter
(:class:`fenceless.safety.perception.foreground.ForegroundFilter`): the range screen of one
reading (:func:`screen_ranges`) and the sensor resolution rule's object runs
(:func:`object_runs`).

:func:`screen_ranges` makes the filter's value checks of one reading and its foreground mask in
one pass (comparisons only: exact against the numpy checks, ``tests/safety/test_fast_paths.py``).
Importing this module compiles the kernels or loads them from numba's on-disk cache.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import types

from fenceless.safety import jit

jit.use_user_cache()  # kept where a reinstall keeps them (jit.use_user_cache)

_F2 = types.Array(types.float64, 2, "A", readonly=True)
_F4 = types.Array(types.float64, 4, "A", readonly=True)
_F1 = types.Array(types.float64, 1, "A", readonly=True)
_F3 = types.Array(types.float64, 3, "A", readonly=True)
_B1 = types.Array(types.boolean, 1, "C")
_OUT = types.Tuple((types.Array(types.float64, 2, "C"), types.Array(types.float64, 3, "C")))

_OPTS = jit.NJIT_OPTIONS


SCREEN_SUSPECT = -1
""":func:`screen_ranges`' answer for a reading that may be faulty (the full check decides)."""


@numba.njit(
    types.int64(_F1, types.float64, types.float64, _F1, _F1, types.int64, _B1),
    **_OPTS,
)
def screen_ranges(
    ranges: np.ndarray,
    low: float,
    high: float,
    contour: np.ndarray,
    threshold: np.ndarray,
    max_nan_run: int,
    mask: np.ndarray,
) -> int:
    """The value checks of :meth:`fenceless.safety.perception.foreground.ForegroundFilter._check`
    and the foreground mask ``ranges < threshold``, in one pass over a reading.

    Args:
        ranges: the reading [m], shape (n,).
        low, high: a finite range outside ``[low, high]`` is inconsistent [m].
        contour: a range above this is a contour fault [m], shape (n,).
        threshold: a range below this is foreground [m], shape (n,).
        max_nan_run: longest tolerated run of consecutive NaN rays.
        mask: output, the foreground mask, shape (n,).

    Returns:
        the number of foreground rays, or ``SCREEN_SUSPECT`` when any check fails (a NaN run
        too long, a finite range out of bounds, ``-inf``, a range beyond the contour).
    """
    run = 0
    count = 0
    for k in range(ranges.shape[0]):
        r = ranges[k]
        if r != r:
            run += 1
            if run > max_nan_run:
                return SCREEN_SUSPECT
            mask[k] = False
            continue
        run = 0
        if r == -math.inf or (r != math.inf and (r < low or r > high)) or r > contour[k]:
            return SCREEN_SUSPECT
        hit = r < threshold[k]
        mask[k] = hit
        count += hit
    return count


@numba.njit(types.int64(_B1, types.int64, _B1), **_OPTS)
def object_runs(mask: np.ndarray, k: int, out: np.ndarray) -> int:
    """:func:`fenceless.safety.sensing.object_runs` into ``out`` (bool, (n,)): the runs of at least
    ``k`` consecutive True of ``mask`` kept; returns how many rays were kept."""
    n = mask.shape[0]
    kept = 0
    i = 0
    while i < n:
        if not mask[i]:
            out[i] = False
            i += 1
            continue
        j = i
        while j < n and mask[j]:
            j += 1
        keep = j - i >= k
        for m in range(i, j):
            out[m] = keep
        if keep:
            kept += j - i
        i = j
    return kept
