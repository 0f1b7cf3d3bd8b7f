"""Compiled point-segment distances (numba) for the horizon kernels
(:mod:`safety.collision.kernels`): a point to a segment (:func:`point_segment`) and the swept
core's distance over one interval (:func:`core_distance`, :func:`fill_row`), in the
reference's arithmetic (``safety.geometry.segment_distances``, :mod:`safety.collision.swept`;
bit-identical).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from safety import jit

_OPTS = jit.NJIT_OPTIONS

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


@numba.njit(**_OPTS)
def point_segment(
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
def core_distance(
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
def fill_row(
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
