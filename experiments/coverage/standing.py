"""Where the worker's body fits: exact box-box penetration depths against the static obstacles.

A coverage map skips placements in which the standing body would penetrate a fixture, the
pedestal or the robot's base deeper than a tolerance. The body and the obstacles are boxes (the
worker URDF's and the fixtures' collision geometry), so the depth is exact by the separating
axis theorem: for two boxes the minimum translation that separates them is along one of 15
axes (the 3 face normals of each, the 9 cross products of their edges), and the penetration
depth is the smallest overlap of their projections on those axes (negative: apart).
:class:`fenceless.experiments.coverage.probe.CoverageProbe` uses it for every placement; a test
compares it with PyBullet's ``getClosestPoints`` on the real bodies.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from fenceless.cell.errors import CellError

_PARALLEL = 1e-9
"""Cross products of edges shorter than this are parallel edges: their axis is skipped (the
face normals cover them)."""


def link_boxes(client: object, links: Sequence[tuple[int, int]]) -> tuple[np.ndarray, ...]:
    """The collision boxes of PyBullet links in the world: centres [m] (m, 3), rotations
    (m, 3, 3), half extents [m] (m, 3), and the index into ``links`` of each box's link (m,).

    Raises:
        CellError: a link has a collision shape that is not a box.
    """
    c = client
    centers, rotations, halves, owner = [], [], [], []
    for k, (body, link) in enumerate(links):
        if link < 0:
            pos, orn = c.getBasePositionAndOrientation(body)  # type: ignore[attr-defined]
        else:
            state = c.getLinkState(body, link)  # type: ignore[attr-defined]
            pos, orn = state[0], state[1]  # the inertial frame: shapes are given in it
        for shape in c.getCollisionShapeData(body, link):  # type: ignore[attr-defined]
            if shape[2] != c.GEOM_BOX:  # type: ignore[attr-defined]
                raise CellError(
                    f"body {body} link {link}: collision shape of type {shape[2]}, expected a "
                    "box (the coverage map's standability test handles boxes)"
                )
            p, q = c.multiplyTransforms(pos, orn, shape[5], shape[6])  # type: ignore[attr-defined]
            R = np.array(c.getMatrixFromQuaternion(q)).reshape(3, 3)  # type: ignore[attr-defined]
            centers.append(p)
            rotations.append(R)
            halves.append(np.asarray(shape[3], dtype=float) / 2.0)
            owner.append(k)
    return (
        np.array(centers, dtype=float).reshape(-1, 3),
        np.array(rotations, dtype=float).reshape(-1, 3, 3),
        np.array(halves, dtype=float).reshape(-1, 3),
        np.array(owner, dtype=np.intp),
    )


def penetration_depths(
    ca: np.ndarray,
    Ra: np.ndarray,
    ha: np.ndarray,
    cb: np.ndarray,
    Rb: np.ndarray,
    hb: np.ndarray,
) -> np.ndarray:
    """Penetration depth [m] of box pairs (positive: overlapping by that much; negative: apart
    by at least that much), shape (n,).

    Box ``a`` of pair ``i`` is centre ``ca[i]`` (n, 3), ``R_world_box`` ``Ra[i]`` (n, 3, 3), half
    extents ``ha[i]`` (n, 3); box ``b`` likewise.
    """
    T = cb - ca  # (n, 3)
    cross = np.cross(Ra[:, :, :, None], Rb[:, :, None, :], axisa=1, axisb=1, axisc=1)
    # cross: (n, 3, 3, 3): axis [:, :, i, j] = a_i x b_j
    axes = np.concatenate((Ra, Rb, cross.reshape(-1, 3, 9)), axis=2)  # (n, 3, 15) columns
    norm = np.linalg.norm(axes, axis=1)  # (n, 15)
    valid = norm > _PARALLEL
    L = axes / np.where(valid, norm, 1.0)[:, None, :]
    ra = (np.abs(np.einsum("nci,ncl->nil", Ra, L)) * ha[:, :, None]).sum(axis=1)  # (n, 15)
    rb = (np.abs(np.einsum("nci,ncl->nil", Rb, L)) * hb[:, :, None]).sum(axis=1)
    overlap = ra + rb - np.abs(np.einsum("nc,ncl->nl", T, L))
    out: np.ndarray = np.where(valid, overlap, np.inf).min(axis=1)
    return out
