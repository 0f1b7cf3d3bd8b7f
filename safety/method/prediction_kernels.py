"""Compiled kernels (numba) of the motion tracker (:mod:`fenceless.safety.method.prediction`):
the smoothed motion estimate from the fix history (:func:`estimate_motion`, eqs 7-8) and the
constant-acceleration path integration (:func:`predict_path`, eq 6), each the numpy reference's
arithmetic element by element (numpy's pairwise summation included, :func:`_pairwise_sum`);
``tests/safety/test_fast_paths.py`` compares them bit for bit. Importing this module compiles
the kernels or loads them from numba's on-disk cache.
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


@numba.njit(inline="always", **_OPTS)
def _capped_velocity(
    velocity: np.ndarray,
    acceleration: np.ndarray,
    tau: float,
    acceleration_time: float,
    max_speed: float,
) -> tuple[float, float]:
    t_acc = tau if tau < acceleration_time or tau != tau else acceleration_time
    vx = velocity[0] + t_acc * acceleration[0]
    vy = velocity[1] + t_acc * acceleration[1]
    speed = math.hypot(vx, vy)
    floor = speed if speed > 1e-12 or speed != speed else 1e-12
    ratio = max_speed / floor
    factor = ratio if ratio < 1.0 or ratio != ratio else 1.0
    return vx * factor, vy * factor


_F2W = types.Array(types.float64, 2, "C")


@numba.njit(
    types.void(_F1, _F1, _F1, types.float64, _F1, types.float64, types.float64, _F2W),
    **_OPTS,
)
def predict_path(
    position: np.ndarray,
    velocity: np.ndarray,
    acceleration: np.ndarray,
    lag: float,
    dt: np.ndarray,
    acceleration_time: float,
    max_speed: float,
    out: np.ndarray,
) -> None:
    """:meth:`fenceless.safety.method.prediction.MotionTracker.predict`'s integration, its numpy
    arithmetic
    element by element: ``tau = [0, lag + dt]``, the velocity ``v + min(tau, t_a) a`` scaled by
    ``min(1, v_max / max(|v|, 1e-12))``, trapezoids ``0.5 (v_k + v_{k+1}) (tau_{k+1} - tau_k)``
    summed from ``position``. Writes the positions, shape (n, 2), into ``out``."""
    cx = 0.0  # np.cumsum's running sums, then position + sum
    cy = 0.0
    prev_tau = 0.0
    vx0, vy0 = _capped_velocity(velocity, acceleration, 0.0, acceleration_time, max_speed)
    for k in range(dt.shape[0]):
        tau = lag + dt[k]
        vx1, vy1 = _capped_velocity(velocity, acceleration, tau, acceleration_time, max_speed)
        h = tau - prev_tau
        sx = 0.5 * (vx1 + vx0) * h
        sy = 0.5 * (vy1 + vy0) * h
        cx = sx if k == 0 else cx + sx
        cy = sy if k == 0 else cy + sy
        out[k, 0] = position[0] + cx
        out[k, 1] = position[1] + cy
        prev_tau = tau
        vx0 = vx1
        vy0 = vy1


@numba.njit(types.float64(_F1, types.int64, types.int64), **_OPTS)
def _pairwise_sum(a: np.ndarray, lo: int, n: int) -> float:
    """``np.add.reduce(a[lo : lo + n])``: numpy's pairwise summation (``pairwise_sum_DOUBLE``:
    a plain loop below 8 terms, 8 running sums up to 128, halves beyond)."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    if n <= 128:
        r = np.empty(8)
        for j in range(8):
            r[j] = a[lo + j]
        i = 8
        while i < n - (n % 8):
            for j in range(8):
                r[j] += a[lo + i + j]
            i += 8
        res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
        while i < n:
            res += a[lo + i]
            i += 1
        return res
    n2 = n // 2
    n2 -= n2 % 8
    return _pairwise_sum(a, lo, n2) + _pairwise_sum(a, lo + n2, n - n2)


@numba.njit(inline="always", **_OPTS)
def _smoothed(
    times: np.ndarray, pts: np.ndarray, j: int, window: float
) -> tuple[float, float, float]:
    """:meth:`fenceless.safety.method.prediction.MotionTracker._smoothed`: fix j averaged (time and
    position)
    with the fixes of the preceding ``window`` (times sorted: searchsorted's count of times <=
    ``times[j] - window``; the positions summed row after row, as numpy's axis-0 sum)."""
    if window <= 0.0:
        return times[j], pts[j, 0], pts[j, 1]
    limit = times[j] - window
    start = 0
    while start <= j and times[start] <= limit:
        start += 1
    k = j + 1 - start
    x = pts[start, 0]
    y = pts[start, 1]
    for i in range(start + 1, j + 1):
        x += pts[i, 0]
        y += pts[i, 1]
    return _pairwise_sum(times, start, k) / k, x / k, y / k


@numba.njit(inline="always", **_OPTS)
def _nearest_before(times: np.ndarray, stop: int, target: float) -> int:
    """``argmin(abs(times[:stop] - target))`` (the first of equal ones)."""
    best = 0
    best_d = abs(times[0] - target)
    for i in range(1, stop):
        d = abs(times[i] - target)
        if d < best_d:
            best = i
            best_d = d
    return best


@numba.njit(
    types.void(
        _F1, _F2, types.float64, types.float64, types.float64, types.float64, types.float64, _F2W
    ),
    **_OPTS,
)
def estimate_motion(
    times: np.ndarray,
    pts: np.ndarray,
    baseline: float,
    window: float,
    deadband: float,
    max_acceleration: float,
    max_speed: float,
    out: np.ndarray,
) -> None:
    """:meth:`fenceless.safety.method.prediction.MotionTracker._estimate_now`'s numpy arithmetic,
    element by
    element: writes the position, velocity and acceleration at the newest fix into the rows of
    ``out`` (3, 2) from the fix times (n,) (sorted, n >= 1) and positions (n, 2)."""
    n = times.shape[0]
    out[:, :] = 0.0
    out[0, 0] = pts[n - 1, 0]
    out[0, 1] = pts[n - 1, 1]
    t0, p0x, p0y = _smoothed(times, pts, n - 1, window)
    if n < 2:
        return
    j1 = _nearest_before(times, n - 1, times[n - 1] - baseline)
    t1, p1x, p1y = _smoothed(times, pts, j1, window)
    if t0 - t1 <= 1e-9:
        return
    vx = (p0x - p1x) / (t0 - t1)
    vy = (p0y - p1y) / (t0 - t1)
    ax = 0.0
    ay = 0.0
    if j1 >= 1:
        j2 = _nearest_before(times, j1, times[j1] - baseline)
        t2, p2x, p2y = _smoothed(times, pts, j2, window)
        if t1 - t2 > 1e-9:
            ax = 2.0 * (vx - (p1x - p2x) / (t1 - t2)) / (t0 - t2)
            ay = 2.0 * (vy - (p1y - p2y) / (t1 - t2)) / (t0 - t2)
    na = math.hypot(ax, ay)
    if na > 0.0:
        shrunk = na - deadband if na - deadband > 0.0 else 0.0  # max(0.0, na - deadband)
        capped = max_acceleration if max_acceleration < shrunk else shrunk
        ratio = capped / na
        ax = ax * ratio
        ay = ay * ratio
    nv = math.hypot(vx, vy)
    if nv > max_speed:
        ratio = max_speed / nv
        vx = vx * ratio
        vy = vy * ratio
    lead = times[n - 1] - t0
    out[0, 0] = p0x + vx * lead + 0.5 * ax * lead * lead
    out[0, 1] = p0y + vy * lead + 0.5 * ay * lead * lead
    out[1, 0] = vx + ax * lead
    out[1, 1] = vy + ay * lead
    out[2, 0] = ax
    out[2, 1] = ay
