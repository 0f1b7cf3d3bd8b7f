"""Compiled kernels (numba) of the robot's value checks (:mod:`fenceless.safety.robot`): every
value of a robot state finite and every radius >= 0 (:func:`robot_values_ok`), and an array
finite (:func:`all_finite`, the planned path's check in the predictive safeguard).

Sums and comparisons only; the references are numpy's ``np.isfinite(...).all()`` and
``(radii >= 0).all()`` (``tests/safety/test_fast_paths.py`` compares them). Importing this
module compiles the kernels or loads them from numba's on-disk cache.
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


@numba.njit(types.boolean(_F1, _F3, _F1, _F1), **_OPTS)
def robot_values_ok(
    tool: np.ndarray, segments: np.ndarray, radii: np.ndarray, speeds: np.ndarray
) -> bool:
    """Whether every value is finite and every radius >= 0 (the value checks of
    :func:`fenceless.safety.robot.robot_geometry`; shapes are checked by the caller)."""
    total = 0.0
    for i in range(tool.shape[0]):
        total += tool[i]
    for i in range(segments.shape[0]):
        for j in range(segments.shape[1]):
            for k in range(segments.shape[2]):
                total += segments[i, j, k]
    for i in range(radii.shape[0]):
        if not radii[i] >= 0.0:
            return False
        total += radii[i]
    for i in range(speeds.shape[0]):
        total += speeds[i]
    # A sum that is finite has no NaN or inf term; an overflow reads as not finite (the
    # caller's full check then decides).
    return math.isfinite(total)


@numba.njit([types.boolean(_F2), types.boolean(_F4)], **_OPTS)
def all_finite(a: np.ndarray) -> bool:
    """``np.all(np.isfinite(a))`` (2-D or 4-D)."""
    for v in a.flat:  # noqa: SIM110 (a generator in all() is not compiled)
        if not math.isfinite(v):
            return False
    return True
