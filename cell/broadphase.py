"""A cheap lower bound on the robot-worker distance, so most steps need no simulator query.

The robot is bounded by capsules: its moving link groups (:attr:`cell.kinematics.Kinematics.
link_radii`, which contain every collision primitive of the group) at the current path time,
from the tabulated path (:class:`cell.planned.PathGeometry`; linear interpolation between
entries 5 ms of path time apart, covered by :data:`INTERPOLATION_MARGIN_M`), and one vertical
capsule around the J1 axis holding its static links (pedestal, base). A worker is bounded by a
vertical capsule around its body axis, from the floor to its height, with the radius of its
body with the arms hanging, or reaching (:class:`cell.worker_geometry.WorkerGeometry`). The
distance between the capsules is a lower bound on the distance between the real geometry.

Between two evaluations the bound shrinks at most by the relative speed: every robot point
moves at most ``τ̇ V`` (``StoppingBehaviour.max_point_speed``) and the body axis at the body's
speed; a worker's arms stay inside its capsule. :class:`Slack` accumulates that, so the bound
is re-evaluated only when it could have fallen below the threshold that needs an exact query.
"""

from __future__ import annotations

import math

import numpy as np

from cell.kinematics import Kinematics
from cell.planned import PathGeometry

INTERPOLATION_MARGIN_M = 1e-3
"""Margin [m] added to the robot capsules for the linear interpolation of the path table
(measured error below 1e-4 m over the path; see the tests)."""


def segment_segment_distance(
    p0: np.ndarray, p1: np.ndarray, q0: np.ndarray, q1: np.ndarray
) -> float:
    """Distance [m] between segments ``p0-p1`` and ``q0-q1`` (3-D, each endpoint shape (3,))."""
    d1 = p1 - p0
    d2 = q1 - q0
    r = p0 - q0
    a = float(d1 @ d1)
    e = float(d2 @ d2)
    f = float(d2 @ r)
    if a <= 1e-18 and e <= 1e-18:
        return float(np.linalg.norm(r))
    if a <= 1e-18:
        s, t = 0.0, min(1.0, max(0.0, f / e))
    else:
        c = float(d1 @ r)
        if e <= 1e-18:
            s, t = min(1.0, max(0.0, -c / a)), 0.0
        else:
            b = float(d1 @ d2)
            den = a * e - b * b
            s = min(1.0, max(0.0, (b * f - c * e) / den)) if den > 1e-18 else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                t, s = 0.0, min(1.0, max(0.0, -c / a))
            elif t > 1.0:
                t, s = 1.0, min(1.0, max(0.0, (b - c) / a))
    return float(np.linalg.norm(r + s * d1 - t * d2))


class RobotBounds:
    """The robot's bounding capsules.

    Args:
        geometry: the tabulated path (link capsule axes along path time).
        kinematics: the robot's kinematics (capsule radii; the static links' geometry).
    """

    def __init__(self, geometry: PathGeometry, kinematics: Kinematics) -> None:
        self.geometry = geometry
        self.radii = kinematics.link_radii + INTERPOLATION_MARGIN_M
        a, b, r = kinematics.static_capsule()
        self.static_axis = (a, b)
        self.static_radius = r

    def distance(
        self, tau: float, worker_xy: np.ndarray, worker_radius: float, worker_height: float
    ) -> tuple[float, float]:
        """Lower bounds [m] on the distance from a worker (vertical capsule at ``worker_xy``)
        to the whole robot and to its moving links, at path time ``tau`` [s]."""
        segs = self.geometry.links_at(np.array([tau]))[0]
        w0 = np.array([worker_xy[0], worker_xy[1], 0.0])
        w1 = np.array([worker_xy[0], worker_xy[1], worker_height])
        moving = min(
            segment_segment_distance(segs[j, 0], segs[j, 1], w0, w1) - self.radii[j]
            for j in range(segs.shape[0])
        )
        static = segment_segment_distance(*self.static_axis, w0, w1) - self.static_radius
        return min(moving, static) - worker_radius, moving - worker_radius


class Slack:
    """How much a lower bound may have shrunk since it was evaluated."""

    def __init__(self) -> None:
        self.remaining = -math.inf
        self.spent = 0.0

    def reset(self, bound: float, threshold: float) -> None:
        """A fresh bound: it stays above ``threshold`` until the motion eats the slack."""
        self.remaining = bound - threshold
        self.spent = 0.0

    def spend(self, distance_m: float) -> bool:
        """Subtract the distance the parts may have closed [m]; True while slack remains
        (the bound is then at least its evaluated value minus :attr:`spent`)."""
        self.remaining -= distance_m
        self.spent += distance_m
        return self.remaining > 0.0

    def invalidate(self) -> None:
        """Force a re-evaluation (a worker's bounding radius changed, a body jumped)."""
        self.remaining = -math.inf
