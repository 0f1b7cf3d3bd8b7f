"""The live horizon check: the robot's tool and link areas against the worker's predicted area.

Over a prediction horizon, sampled at the same times for both: the tool area ``Ω_R`` around the
planned tool point (the paper's check) and -- an extension a real cell needs, because the arm's
links hit people too -- every link capsule projected on the floor with its radius, against the
worker area ``Ω_T`` around the predicted centre. A link overlaps the worker when the worker centre
is closer to the link's projected axis than link radius + worker reach (the radius of a circle,
the half-diagonal of a square: conservative); its overlap ratio is the intersection over union of
the worker area with the link's cross-section disc at the nearest axis point. The first sample
with any overlap gives the index and the part hit; ``S_c`` is the largest overlap ratio there.
Positions [m], world floor plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from safety.collision.shapes import Shape, overlap_mask, overlap_ratios
from safety.geometry import segment_distances

OVERLAP_TOLERANCE_M = 1e-12
"""Penetration depth [m] below which two areas count as touching, not overlapping."""


@dataclass(frozen=True)
class HorizonHit:
    """The first predicted overlap.

    Attributes:
        index: index of the first sample with an overlap.
        part: the robot part with the largest overlap there: ``"tool"`` or ``"link<j>"``.
        overlap_ratio: ``S_c``, intersection over union there, in [0, 1].
    """

    index: int
    part: str | None
    overlap_ratio: float


class HorizonCheck:
    """First overlap of the robot's areas with the worker's over a sampled horizon.

    Args:
        robot_shape: the tool area ``Ω_R``.
        worker_shape: the worker area ``Ω_T``.
    """

    def __init__(self, robot_shape: Shape, worker_shape: Shape) -> None:
        self.robot_shape = robot_shape
        self.worker_shape = worker_shape
        self.worker_reach_m = (
            worker_shape.size
            if worker_shape.kind == "circle"
            else 0.5 * worker_shape.size * math.sqrt(2.0)
        )

    def first_overlap(
        self,
        tool_xy: np.ndarray,
        links_xy: np.ndarray | None,
        radii: np.ndarray,
        worker_xy: np.ndarray,
    ) -> HorizonHit | None:
        """The first sample at which the worker's area overlaps a robot part, or None.

        Args:
            tool_xy: planned tool points [m], shape (n, 2).
            links_xy: planned link axes projected on the floor [m], shape (n, m, 2, 2), or None
                (tool only).
            radii: link capsule radii [m], shape (m,).
            worker_xy: predicted worker centres [m], shape (n, 2).
        """
        hit = overlap_mask(
            self.robot_shape, tool_xy, self.worker_shape, worker_xy, OVERLAP_TOLERANCE_M
        )
        link_hit: np.ndarray | None = None
        nearest: np.ndarray | None = None
        if links_xy is not None and radii.size:
            dl, nearest = segment_distances(worker_xy, links_xy)
            link_hit = dl < radii[None, :] + self.worker_reach_m - OVERLAP_TOLERANCE_M
            any_hit = hit | link_hit.any(axis=1)
        else:
            any_hit = hit
        hits = np.flatnonzero(any_hit)
        if not hits.size:
            return None
        k = int(hits[0])
        best = -1.0
        part: str | None = None
        if hit[k]:
            best = float(
                overlap_ratios(self.robot_shape, tool_xy[k], self.worker_shape, worker_xy[k])[0]
            )
            part = "tool"
        if link_hit is not None and nearest is not None:
            for j in np.flatnonzero(link_hit[k]):
                r = 0.0
                if radii[j] > 0.0:
                    disc = Shape.circle(float(radii[j]))
                    r = float(
                        overlap_ratios(disc, nearest[k, j], self.worker_shape, worker_xy[k])[0]
                    )
                if r > best:
                    best, part = r, f"link{int(j)}"
        return HorizonHit(k, part, min(1.0, max(0.0, best)))
