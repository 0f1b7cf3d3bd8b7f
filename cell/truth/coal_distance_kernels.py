"""The compiled kernel of :mod:`fenceless.cell.truth.coal_distance`: the robot primitives' world
poses and the bounds that decide which (primitive, worker box) pairs coal must measure (numba
unless :mod:`fenceless.safety.jit` is off; :func:`placements_and_bounds_reference` is the numpy
formulation a test holds it to).
"""

from __future__ import annotations

import math

import numpy as np

from fenceless.safety import jit

_jit = jit.compiled  # numba unless FENCELESS_NO_JIT (then the same code, interpreted)


@_jit
def placements_and_bounds(
    H: np.ndarray,
    joint_of: np.ndarray,
    local_R: np.ndarray,
    local_t: np.ndarray,
    radii: np.ndarray,
    box_c: np.ndarray,
    box_R: np.ndarray,
    box_h: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World rotations (s, 3, 3) and centres [m] (s, 3) of the primitives, and a lower bound
    [m] (s, b) on each primitive's distance to each box: the distance from its bounding sphere
    (centre, ``radii``) to the box (negative inside).

    Args:
        H: world placement of each joint frame the primitives ride on, (J, 4, 4).
        joint_of: each primitive's row of ``H``, (s,).
        local_R, local_t: each primitive's pose in its joint's frame, (s, 3, 3) and (s, 3).
        radii: each primitive's bounding-sphere radius [m], (s,).
        box_c, box_R, box_h: the boxes' centres [m] (b, 3), rotations ``R_world_box``
            (b, 3, 3), half extents [m] (b, 3).
    """
    s_n = joint_of.shape[0]
    b_n = box_c.shape[0]
    rots = np.empty((s_n, 3, 3))
    centres = np.empty((s_n, 3))
    gaps = np.empty((s_n, b_n))
    for s in range(s_n):
        j = joint_of[s]
        for r in range(3):
            acc = H[j, r, 3]
            for k in range(3):
                acc += H[j, r, k] * local_t[s, k]
                v = 0.0
                for m in range(3):
                    v += H[j, r, m] * local_R[s, m, k]
                rots[s, r, k] = v
            centres[s, r] = acc
        for b in range(b_n):
            sq = 0.0
            for k in range(3):  # the centre in the box frame, outside the box
                d = 0.0
                for m in range(3):
                    d += (centres[s, m] - box_c[b, m]) * box_R[b, m, k]
                e = abs(d) - box_h[b, k]
                if e > 0.0:
                    sq += e * e
            gaps[s, b] = math.sqrt(sq) - radii[s]
    return rots, centres, gaps


def placements_and_bounds_reference(
    H: np.ndarray,
    joint_of: np.ndarray,
    local_R: np.ndarray,
    local_t: np.ndarray,
    radii: np.ndarray,
    box_c: np.ndarray,
    box_R: np.ndarray,
    box_h: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`placements_and_bounds` in vectorised numpy (the reference the tests use)."""
    Hs = H[joint_of]
    rots = Hs[:, :3, :3] @ local_R
    centres = np.einsum("sij,sj->si", Hs[:, :3, :3], local_t) + Hs[:, :3, 3]
    local = np.einsum("sbi,bij->sbj", centres[:, None, :] - box_c[None, :, :], box_R)
    excess = np.maximum(np.abs(local) - box_h[None, :, :], 0.0)
    gaps = np.sqrt((excess * excess).sum(axis=2)) - radii[:, None]
    return rots, centres, gaps
