"""Compiled kernels (numba) of :func:`safety.geometry.segment_distances` and of the range screen
of :class:`safety.perception.ForegroundFilter`.

The reference's arithmetic per (point, segment) pair, as scalar loops: ``ab = b - a``,
``ap = p - a``, ``len2 = ab . ab``, ``dot = ap . ab``, ``u = clip(dot / len2, 0, 1)`` (0 for a
degenerate segment), the nearest point ``a + u ab`` and the distance ``sqrt(d . d)``. For planar
points (k = 2, the only case :func:`safety.geometry.segment_distances` sends here) each dot
product is a sum of two products, the same in any order, so the results are bit-identical
(``tests/safety/test_collision_kernels.py``). :func:`screen_ranges` makes the filter's value
checks of one reading and its foreground mask in one pass (comparisons only: exact;
``tests/safety/test_perception_fast.py``). Importing this module compiles the kernels or loads
them from numba's on-disk cache (``cache=True``).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import types

from safety import jit

_F2 = types.Array(types.float64, 2, "A", readonly=True)
_F4 = types.Array(types.float64, 4, "A", readonly=True)
_F1 = types.Array(types.float64, 1, "A", readonly=True)
_F3 = types.Array(types.float64, 3, "A", readonly=True)
_B1 = types.Array(types.boolean, 1, "C")
_OUT = types.Tuple((types.Array(types.float64, 2, "C"), types.Array(types.float64, 3, "C")))


_OPTS = jit.NJIT_OPTIONS


@numba.njit(_OUT(_F2, _F4, types.float64), **_OPTS)
def segment_distances(
    points: np.ndarray, segments: np.ndarray, degenerate: float
) -> tuple[np.ndarray, np.ndarray]:
    """Distance from each point to each segment and the nearest segment points.

    Args:
        points: shape (n, k).
        segments: endpoints, shape (n, m, 2, k) (per point) or (1, m, 2, k) (the same for every
            point).
        degenerate: squared length [m²] below which a segment is a point.

    Returns:
        distances [m], shape (n, m), and nearest points [m], shape (n, m, k).
    """
    n, k = points.shape
    m = segments.shape[1]
    per_point = segments.shape[0] == n and n != 1
    dist = np.empty((n, m))
    nearest = np.empty((n, m, k))
    for i in range(n):
        s = i if per_point else 0
        for j in range(m):
            len2 = 0.0
            dot = 0.0
            for c in range(k):
                a = segments[s, j, 0, c]
                ab = segments[s, j, 1, c] - a
                len2 += ab * ab
                dot += (points[i, c] - a) * ab
            u = dot / len2 if len2 > degenerate else 0.0
            if u == u:  # np.clip keeps a NaN
                u = min(max(u, 0.0), 1.0)
            d2 = 0.0
            for c in range(k):
                a = segments[s, j, 0, c]
                q = a + u * (segments[s, j, 1, c] - a)
                nearest[i, j, c] = q
                e = points[i, c] - q
                d2 += e * e
            dist[i, j] = math.sqrt(d2)
    return dist, nearest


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
    """The value checks of :meth:`safety.perception.ForegroundFilter._check` and the foreground
    mask ``ranges < threshold``, in one pass over a reading.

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


@numba.njit(types.boolean(_F1, _F3, _F1, _F1), **_OPTS)
def robot_values_ok(
    tool: np.ndarray, segments: np.ndarray, radii: np.ndarray, speeds: np.ndarray
) -> bool:
    """Whether every value is finite and every radius >= 0 (the value checks of
    :func:`safety.robot.robot_geometry`; shapes are checked by the caller)."""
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


@numba.njit(
    types.Tuple((types.boolean, types.float64, types.float64))(
        _F1, _F1, _F1, types.float64, types.float64, types.int64, types.float64
    ),
    **_OPTS,
)
def gauss_newton_fix(
    sx: np.ndarray,
    sy: np.ndarray,
    r: np.ndarray,
    x: float,
    y: float,
    max_iterations: int,
    step_m: float,
) -> tuple[bool, float, float]:
    """:func:`safety.localization.gauss_newton_fix`'s iteration (the arithmetic of its Python
    reference ``_gauss_newton_loop``, operation for operation)."""
    n = r.shape[0]
    for _ in range(max_iterations):
        a11 = 0.0
        a12 = 0.0
        a22 = 0.0
        g1 = 0.0
        g2 = 0.0
        for i in range(n):
            dx = x - sx[i]
            dy = y - sy[i]
            dist = math.sqrt(dx * dx + dy * dy)
            if not dist > 1e-12:
                return False, x, y
            jx = dx / dist
            jy = dy / dist
            e = dist - r[i]
            a11 += jx * jx
            a12 += jx * jy
            a22 += jy * jy
            g1 += jx * e
            g2 += jy * e
        det = a11 * a22 - a12 * a12
        if not det > 1e-12 * (a11 * a22):
            return False, x, y
        step_x = (a12 * g2 - a22 * g1) / det
        step_y = (a12 * g1 - a11 * g2) / det
        if not (math.isfinite(step_x) and math.isfinite(step_y)):
            return False, x, y
        x += step_x
        y += step_y
        if step_x * step_x + step_y * step_y <= step_m * step_m:
            return True, x, y
    return False, x, y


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
    """:meth:`safety.prediction.MotionTracker.predict`'s integration, its numpy arithmetic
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
