"""Exact segment-box distances for the broad phase: a tight lower bound on robot-worker distance.

The robot is bounded by capsules (:mod:`fenceless.cell.truth.broadphase`); a worker is its own
collision boxes (the trunk, legs and head rigid in the body frame, each arm's boxes while it hangs)
and, while an arm reaches, a sphere around each shoulder holding every pose of that arm. The
distance from a capsule (segment ``p0-p1``, radius ``r``) to a box is the segment-box distance minus
``r``,
computed exactly: in the box frame the squared distance to the box along the segment is a convex
piecewise quadratic in the segment parameter, with breaks where the segment crosses a face
plane; each piece is minimised in closed form.

The functions are plain scalar Python compiled by numba (``cache=True``: compiled once per
machine) unless :mod:`fenceless.safety.jit` is off (``FENCELESS_NO_JIT=1``, or no numba): then the
same code runs interpreted (slower, same results). The choice is made when this module is imported.
"""

from __future__ import annotations

import math

import numpy as np

from fenceless.safety import jit

_jit = jit.compiled  # numba unless FENCELESS_NO_JIT (then the same code, interpreted)


@_jit
def _segment_box_sq(
    p0x: float,
    p0y: float,
    p0z: float,
    p1x: float,
    p1y: float,
    p1z: float,
    c: np.ndarray,
    R: np.ndarray,
    h: np.ndarray,
    scratch: np.ndarray,
) -> float:
    """Squared distance [m²] from segment p0-p1 (world) to the box (centre ``c`` (3,),
    rotation ``R_world_box`` (3, 3), half extents ``h`` (3,)); ``scratch``: work space of
    at least 14 floats."""
    # Endpoints in the box frame: R^T (p - c).
    ax = p0x - c[0]
    ay = p0y - c[1]
    az = p0z - c[2]
    bx = p1x - c[0]
    by = p1y - c[1]
    bz = p1z - c[2]
    a = scratch[0:3]
    d = scratch[3:6]
    for i in range(3):
        ai = R[0, i] * ax + R[1, i] * ay + R[2, i] * az
        bi = R[0, i] * bx + R[1, i] * by + R[2, i] * bz
        a[i] = ai
        d[i] = bi - ai
    # Breakpoints where a coordinate crosses +-h.
    tt = scratch[6:14]
    n = 0
    tt[n] = 0.0
    n += 1
    for i in range(3):
        if d[i] != 0.0:
            for sgn in (-1.0, 1.0):
                t = (sgn * h[i] - a[i]) / d[i]
                if 0.0 < t < 1.0:
                    # insertion sort: the breakpoints stay ordered
                    j = n
                    while tt[j - 1] > t:
                        tt[j] = tt[j - 1]
                        j -= 1
                    tt[j] = t
                    n += 1
    tt[n] = 1.0
    n += 1
    best = math.inf
    for k in range(n - 1):
        lo = tt[k]
        hi = tt[k + 1]
        mid = 0.5 * (lo + hi)
        # Quadratic A t^2 + B t + C of the axes outside the box on this piece.
        A = 0.0
        B = 0.0
        C = 0.0
        for i in range(3):
            x = a[i] + mid * d[i]
            if x > h[i]:
                e = a[i] - h[i]
            elif x < -h[i]:
                e = a[i] + h[i]
            else:
                continue
            A += d[i] * d[i]
            B += 2.0 * e * d[i]
            C += e * e
        t = lo
        if A > 0.0:
            t = min(hi, max(lo, -B / (2.0 * A)))
        v = (A * t + B) * t + C
        for end in (lo, hi):
            w = (A * end + B) * end + C
            if w < v:
                v = w
        if v < best:
            best = v
    return max(best, 0.0)


@_jit
def _segment_point(p0: np.ndarray, p1: np.ndarray, q: np.ndarray) -> float:
    """Distance [m] from point ``q`` to segment p0-p1 (each (3,))."""
    dx = p1[0] - p0[0]
    dy = p1[1] - p0[1]
    dz = p1[2] - p0[2]
    rx = q[0] - p0[0]
    ry = q[1] - p0[1]
    rz = q[2] - p0[2]
    a = dx * dx + dy * dy + dz * dz
    s = 0.0 if a <= 1e-18 else min(1.0, max(0.0, (dx * rx + dy * ry + dz * rz) / a))
    ex = rx - s * dx
    ey = ry - s * dy
    ez = rz - s * dz
    return math.sqrt(ex * ex + ey * ey + ez * ez)


@_jit
def _segment_segment(
    p0: np.ndarray, p1: np.ndarray, q0x: float, q0y: float, q0z: float, q1z: float
) -> float:
    """Distance [m] between segment p0-p1 (each (3,)) and the vertical segment from
    (q0x, q0y, q0z) to (q0x, q0y, q1z) (as
    :func:`fenceless.cell.truth.broadphase.segment_segment_distance`)."""
    d1x = p1[0] - p0[0]
    d1y = p1[1] - p0[1]
    d1z = p1[2] - p0[2]
    d2z = q1z - q0z
    rx = p0[0] - q0x
    ry = p0[1] - q0y
    rz = p0[2] - q0z
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2z * d2z
    f = d2z * rz
    if a <= 1e-18 and e <= 1e-18:
        return math.sqrt(rx * rx + ry * ry + rz * rz)
    if a <= 1e-18:
        s = 0.0
        t = min(1.0, max(0.0, f / e))
    else:
        c = d1x * rx + d1y * ry + d1z * rz
        if e <= 1e-18:
            s = min(1.0, max(0.0, -c / a))
            t = 0.0
        else:
            b = d1z * d2z
            den = a * e - b * b
            s = min(1.0, max(0.0, (b * f - c * e) / den)) if den > 1e-18 else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                t = 0.0
                s = min(1.0, max(0.0, -c / a))
            elif t > 1.0:
                t = 1.0
                s = min(1.0, max(0.0, (b - c) / a))
    vx = rx + s * d1x
    vy = ry + s * d1y
    vz = rz + s * d1z - t * d2z
    return math.sqrt(vx * vx + vy * vy + vz * vz)


@_jit
def _point_segment_2d(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    dx = bx - ax
    dy = by - ay
    rx = px - ax
    ry = py - ay
    a = dx * dx + dy * dy
    s = 0.0 if a <= 1e-18 else min(1.0, max(0.0, (dx * rx + dy * ry) / a))
    ex = rx - s * dx
    ey = ry - s * dy
    return math.sqrt(ex * ex + ey * ey)


@_jit
def _rect_corners(
    out: np.ndarray, cx: float, cy: float, co: float, si: float, hx: float, hy: float
) -> None:
    """The corners of a rectangle (centre, yaw cosine and sine, half sides), in order around,
    into ``out`` (4, 2)."""
    for k in range(4):
        a = 1.0 if k == 0 or k == 3 else -1.0
        b = 1.0 if k < 2 else -1.0
        out[k, 0] = cx + a * hx * co - b * hy * si
        out[k, 1] = cy + a * hx * si + b * hy * co


@_jit
def _separated(A: np.ndarray, B: np.ndarray, ux: float, uy: float) -> bool:
    lo_a = math.inf
    hi_a = -math.inf
    lo_b = math.inf
    hi_b = -math.inf
    for k in range(4):
        pa = A[k, 0] * ux + A[k, 1] * uy
        pb = B[k, 0] * ux + B[k, 1] * uy
        lo_a = min(lo_a, pa)
        hi_a = max(hi_a, pa)
        lo_b = min(lo_b, pb)
        hi_b = max(hi_b, pb)
    return hi_a < lo_b or hi_b < lo_a


@_jit
def prism_distance(
    c1: np.ndarray, co1: float, si1: float, h1: np.ndarray,
    c2: np.ndarray, co2: float, si2: float, h2: np.ndarray,
    A: np.ndarray, B: np.ndarray,
) -> float:  # fmt: skip
    """Distance [m] between two boxes whose z axes are vertical: centres (3,), yaw cosine
    and sine, half extents (3,). The squared distance is the squared vertical gap plus the
    squared distance of their footprints (rectangles) in the plane. ``A``, ``B``: work space
    (4, 2) each."""
    dz = max(0.0, abs(c1[2] - c2[2]) - h1[2] - h2[2])
    _rect_corners(A, c1[0], c1[1], co1, si1, h1[0], h1[1])
    _rect_corners(B, c2[0], c2[1], co2, si2, h2[0], h2[1])
    if not (
        _separated(A, B, co1, si1)
        or _separated(A, B, -si1, co1)
        or _separated(A, B, co2, si2)
        or _separated(A, B, -si2, co2)
    ):
        return dz
    dxy = math.inf
    for k in range(4):
        k2 = (k + 1) % 4
        for j in range(4):
            dxy = min(
                dxy, _point_segment_2d(A[j, 0], A[j, 1], B[k, 0], B[k, 1], B[k2, 0], B[k2, 1])
            )
            dxy = min(
                dxy, _point_segment_2d(B[j, 0], B[j, 1], A[k, 0], A[k, 1], A[k2, 0], A[k2, 1])
            )
    return math.sqrt(dz * dz + dxy * dxy)


@_jit
def worker_lower_bounds(
    segs: np.ndarray,
    radii: np.ndarray,
    static_a: np.ndarray,
    static_b: np.ndarray,
    static_r: float,
    centers_body: np.ndarray,
    rots_body: np.ndarray,
    halves: np.ndarray,
    arm_of_box: np.ndarray,
    shoulders_body: np.ndarray,
    arm_radius: float,
    x: float,
    y: float,
    heading: float,
    arms_free: bool,
    yaw_cos_body: np.ndarray,
    yaw_sin_body: np.ndarray,
    static_centers: np.ndarray,
    static_cos: np.ndarray,
    static_sin: np.ndarray,
    static_halves: np.ndarray,
    body_radius: float,
    body_height: float,
    cap: float,
) -> tuple[float, float, bool]:
    """Lower bounds [m] on the distance from one worker to the robot's static links and to its
    moving links (the static one is exact when the static links are boxes, given here, and the
    arms hang).

    Args:
        segs: moving link capsule axes now [m], shape (m, 2, 3).
        radii: their radii [m], shape (m,).
        static_a, static_b: the static capsule's axis [m], each (3,); static_r: its radius [m].
        centers_body, rots_body, halves: the worker's boxes with the arms hanging, body frame:
            centres [m] (k, 3), rotations (k, 3, 3), half extents [m] (k, 3).
        arm_of_box: per box, -1 (rigid with the body) or the arm (0 left, 1 right), (k,).
        shoulders_body: shoulder centres, body frame [m], shape (2, 3).
        arm_radius: a sphere of this radius around a shoulder holds every pose of its arm [m].
        x, y, heading: the body's floor position [m] and heading [rad].
        arms_free: the arms are not hanging (a reach, or a set pose): use the spheres.
        yaw_cos_body, yaw_sin_body: each box's yaw in the body frame (the boxes' z axes are
            vertical), (k,); used with static boxes.
        static_centers, static_cos, static_sin, static_halves: the static links' boxes (z axes
            vertical): centres [m] (s, 3), yaw cosines and sines (s,), half extents [m] (s, 3).
            With s = 0 the static capsule bounds them instead.
        body_radius, body_height: a vertical capsule around the body axis from the floor to
            this height with this radius holds the worker (arms as they are) [m].
        cap: when that coarse capsule is at least this far from every robot capsule, its
            distances are returned (valid bounds, not tight) and nothing more is computed [m].

    Returns:
        ``(static, moving, tight)``, bounds on the distance to the static and to the moving links
        [m]; ``tight``: they come from the boxes (the static one is then exact when the
        static links are boxes and the arms hang).
    """
    m = segs.shape[0]
    coarse_moving = math.inf
    for i in range(m):
        v = _segment_segment(segs[i, 0], segs[i, 1], x, y, 0.0, body_height) - radii[i]
        coarse_moving = min(coarse_moving, v - body_radius)
    coarse_static = (
        _segment_segment(static_a, static_b, x, y, 0.0, body_height) - static_r - body_radius
    )
    if min(coarse_moving, coarse_static) >= cap:
        return coarse_static, coarse_moving, False
    cz = math.cos(heading)
    sz = math.sin(heading)
    k = centers_body.shape[0]
    c = np.empty(3)
    R = np.empty((3, 3))
    scratch = np.empty(14)
    cA = np.empty((4, 2))
    cB = np.empty((4, 2))
    Rq = np.zeros((3, 3))
    best_moving = math.inf
    best_static = math.inf
    sa = static_a
    sb = static_b
    for j in range(k):
        if arms_free and arm_of_box[j] >= 0:
            continue
        cb = centers_body[j]
        c[0] = x + cz * cb[0] - sz * cb[1]
        c[1] = y + sz * cb[0] + cz * cb[1]
        c[2] = cb[2]
        for r in range(3):
            for col in range(3):
                if r == 0:
                    R[r, col] = cz * rots_body[j, 0, col] - sz * rots_body[j, 1, col]
                elif r == 1:
                    R[r, col] = sz * rots_body[j, 0, col] + cz * rots_body[j, 1, col]
                else:
                    R[r, col] = rots_body[j, 2, col]
        h = halves[j]
        hn = math.sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2])
        for i in range(m):
            # Cull: the box lies within hn of its centre.
            if _segment_point(segs[i, 0], segs[i, 1], c) - hn - radii[i] >= best_moving:
                continue
            d2 = _segment_box_sq(
                segs[i, 0, 0], segs[i, 0, 1], segs[i, 0, 2],
                segs[i, 1, 0], segs[i, 1, 1], segs[i, 1, 2],
                c, R, h, scratch,
            )  # fmt: skip
            v = math.sqrt(d2) - radii[i]
            if v < best_moving:
                best_moving = v
        if static_centers.shape[0] == 0:
            d2 = _segment_box_sq(sa[0], sa[1], sa[2], sb[0], sb[1], sb[2], c, R, h, scratch)
            v = math.sqrt(d2) - static_r
        else:
            co = cz * yaw_cos_body[j] - sz * yaw_sin_body[j]
            si = sz * yaw_cos_body[j] + cz * yaw_sin_body[j]
            v = math.inf
            for q in range(static_centers.shape[0]):
                hq = static_halves[q]
                dx = c[0] - static_centers[q, 0]
                dy = c[1] - static_centers[q, 1]
                dz = c[2] - static_centers[q, 2]
                reach = hn + math.sqrt(hq[0] * hq[0] + hq[1] * hq[1] + hq[2] * hq[2])
                if math.sqrt(dx * dx + dy * dy + dz * dz) - reach >= min(v, best_static):
                    continue
                w = prism_distance(
                    c, co, si, h, static_centers[q], static_cos[q], static_sin[q],
                    static_halves[q], cA, cB,
                )  # fmt: skip
                if w < v:
                    v = w
        if v < best_static:
            best_static = v
    if arms_free:
        p = np.empty(3)
        for side in range(2):
            sh = shoulders_body[side]
            p[0] = x + cz * sh[0] - sz * sh[1]
            p[1] = y + sz * sh[0] + cz * sh[1]
            p[2] = sh[2]
            for i in range(m):
                v = _segment_point(segs[i, 0], segs[i, 1], p) - radii[i] - arm_radius
                if v < best_moving:
                    best_moving = v
            if static_centers.shape[0] == 0:
                v = _segment_point(sa, sb, p) - static_r - arm_radius
            else:
                v = math.inf
                for q in range(static_centers.shape[0]):
                    Rq[0, 0] = static_cos[q]
                    Rq[1, 0] = static_sin[q]
                    Rq[0, 1] = -static_sin[q]
                    Rq[1, 1] = static_cos[q]
                    Rq[2, 2] = 1.0
                    d2 = _segment_box_sq(
                        p[0], p[1], p[2], p[0], p[1], p[2], static_centers[q], Rq,
                        static_halves[q], scratch,
                    )  # fmt: skip
                    w = math.sqrt(d2) - arm_radius
                    if w < v:
                        v = w
            if v < best_static:
                best_static = v
    return best_static, best_moving, True


@_jit
def links_at(table: np.ndarray, tau: float, duration: float, step: float, n: int) -> np.ndarray:
    """Link capsule axes at path time ``tau`` [s] from the table (n+1, m, 2, 3) of
    :class:`fenceless.cell.robot.planned.PathGeometry` (its linear interpolation), shape (m, 2,
    3)."""
    x = (tau % duration) / step
    i = min(int(x), n - 1)
    f = x - i
    return table[i] + f * (table[i + 1] - table[i])


def segment_box_distance(
    p0: np.ndarray, p1: np.ndarray, center: np.ndarray, R_world_box: np.ndarray, half: np.ndarray
) -> float:
    """Distance [m] from segment ``p0-p1`` [m] (each (3,)) to a box (centre [m] (3,),
    rotation (3, 3), half extents [m] (3,)); 0 when they intersect."""
    p0 = np.asarray(p0, dtype=float)
    p1 = np.asarray(p1, dtype=float)
    return math.sqrt(
        _segment_box_sq(
            float(p0[0]), float(p0[1]), float(p0[2]),
            float(p1[0]), float(p1[1]), float(p1[2]),
            np.ascontiguousarray(center, dtype=float),
            np.ascontiguousarray(R_world_box, dtype=float),
            np.ascontiguousarray(half, dtype=float),
            np.empty(14),
        )
    )  # fmt: skip
