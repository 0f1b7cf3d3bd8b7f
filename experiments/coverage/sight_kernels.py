"""Compiled kernel (numba) of :mod:`fenceless.experiments.coverage.sight`: whether a fan of rays
(a scanner) sees a body, for many placements of it.

The arithmetic of :func:`fenceless.experiments.coverage.sight.fan_seen_reference` as scalar
loops: per placement, per box that can reach the fan plane and the range, the rays inside the
box's angular window (its bounding sphere seen from the origin, in the fan plane) get the slab
test of :func:`fenceless.cell.sensors.beam_geometry.ray_box_ranges` (``start_inside="ignore"``:
entry at ``t >= 0``; NaN from ``0 * inf`` drops the pair); the other rays cannot meet the box
and keep their static range, which the caller has checked is never foreground
(``Fan.windowed``). Then per ray ``min(static, body)``, the range limits, the threshold, and the
runs of ``min_object_beams`` adjacent foreground rays. ``tests/experiments/test_coverage.py``
compares it with the reference.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import types

from fenceless.safety import jit
from fenceless.safety.jit import NJIT_OPTIONS

jit.use_user_cache()  # kept where a reinstall keeps them (jit.use_user_cache)

_F1 = types.Array(types.float64, 1, "A", readonly=True)
_F2 = types.Array(types.float64, 2, "A", readonly=True)
_F3 = types.Array(types.float64, 3, "A", readonly=True)
_B1 = types.Array(types.boolean, 1, "C")

_SPHERE_SLACK = 1e-9
"""Relative inflation of a bounding sphere's radius (tangent rays stay in the window)."""


@numba.njit(
    _B1(
        _F1, _F2, _F1, _F1, _F1, _F1, _F1, _F1,
        types.float64, types.float64, types.int64, _F2, _F2, _F3, _F2,
    ),
    **NJIT_OPTIONS,
)  # fmt: skip
def fan_seen(
    origin: np.ndarray,
    directions: np.ndarray,
    azimuths: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    normal: np.ndarray,
    static: np.ndarray,
    thresholds: np.ndarray,
    min_range: float,
    max_range: float,
    min_beams: int,
    feet: np.ndarray,
    offsets: np.ndarray,
    rotations: np.ndarray,
    half: np.ndarray,
) -> np.ndarray:
    """Seen per placement, bool (p,); the arguments are ``Fan``'s fields and
    :func:`fenceless.experiments.coverage.sight.fan_seen`'s (validated by the caller)."""
    n_rays = directions.shape[0]
    n_boxes = offsets.shape[0]
    out = np.zeros(feet.shape[0], dtype=np.bool_)
    body = np.full(n_rays, math.inf)
    radii = np.empty(n_boxes)
    for b in range(n_boxes):
        radii[b] = math.sqrt(half[b, 0] ** 2 + half[b, 1] ** 2 + half[b, 2] ** 2)
    lo = np.empty(3)
    hi = np.empty(3)
    for i in range(feet.shape[0]):
        first = n_rays
        last = -1
        for b in range(n_boxes):
            dx = feet[i, 0] + offsets[b, 0] - origin[0]
            dy = feet[i, 1] + offsets[b, 1] - origin[1]
            dz = offsets[b, 2] - origin[2]
            r = radii[b] * (1.0 + _SPHERE_SLACK) + 1e-12
            if abs(dx * normal[0] + dy * normal[1] + dz * normal[2]) > r:
                continue  # the sphere misses the fan plane
            if dx * dx + dy * dy + dz * dz > (max_range + r) ** 2:
                continue
            pu = dx * u[0] + dy * u[1] + dz * u[2]
            pv = dx * v[0] + dy * v[1] + dz * v[2]
            rho = math.sqrt(pu * pu + pv * pv)
            if rho <= r:
                w0, w1 = -10.0, 10.0  # the origin is inside the sphere's shadow: every ray
            else:
                theta = math.atan2(pv, pu)
                spread = math.asin(r / rho) + 1e-9
                w0, w1 = theta - spread, theta + spread
            R = rotations[b]
            for c in range(3):
                q = dx * R[0, c] + dy * R[1, c] + dz * R[2, c]
                lo[c] = q - half[b, c]
                hi[c] = q + half[b, c]
            for shift in (-2.0 * math.pi, 0.0, 2.0 * math.pi):
                j0 = np.searchsorted(azimuths, w0 + shift, side="left")
                j1 = np.searchsorted(azimuths, w1 + shift, side="right")
                for ray in range(j0, j1):
                    D0, D1, D2 = directions[ray, 0], directions[ray, 1], directions[ray, 2]
                    t_near = -math.inf
                    t_far = math.inf
                    nan = False
                    for c in range(3):
                        inv = 1.0 / (R[0, c] * D0 + R[1, c] * D1 + R[2, c] * D2)
                        t0 = lo[c] * inv
                        t1 = hi[c] * inv
                        if t0 != t0 or t1 != t1:
                            nan = True
                            break
                        t_near = max(t_near, min(t0, t1))
                        t_far = min(t_far, max(t0, t1))
                    if nan or not t_near <= t_far:
                        continue
                    if t_near >= 0.0 and t_near <= max_range and t_near < body[ray]:
                        body[ray] = t_near
                        first = min(first, ray)
                        last = max(last, ray)
        run = 0
        for ray in range(first, last + 1):
            x = min(static[ray], body[ray])
            x = min_range if x < min_range else (math.inf if x > max_range else x)
            if x < thresholds[ray]:
                run += 1
                if run >= min_beams:
                    out[i] = True
            else:
                run = 0
            body[ray] = math.inf
    return out
