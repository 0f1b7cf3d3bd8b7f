"""Ground truth, kept apart from what the sensors give: used to score, never to control.

Separation is the minimum distance between the worker body and every robot link
(``getClosestPoints``); contacts are grouped into events (a run of consecutive steps with at least
one contact point) and each event records the speed of the touching robot link at the contact
point and the tool speed at that time. Speeds come from the commanded motion through the
kinematics (PyBullet's post-step link velocities can be disturbed by contact impulses).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from cell.bullet import contact_points
from cell.robot import Robot

MOVING_CONTACT_SPEED = 0.01
"""A contact is *moving* when the touching robot link moves faster than this [m/s]."""


@dataclass
class ContactEvent:
    """One contact event between robot and worker.

    Attributes:
        t_start: first step with contact [s].
        t_end: last step with contact [s].
        links: robot link names that touched.
        max_link_speed: largest speed of a touching robot point during the event [m/s].
        tool_speed_at_start: tool speed when the event began [m/s].
    """

    t_start: float
    t_end: float
    links: set[str] = field(default_factory=set)
    max_link_speed: float = 0.0
    tool_speed_at_start: float = 0.0

    @property
    def moving(self) -> bool:
        """Whether the robot moved faster than ``MOVING_CONTACT_SPEED`` at the contact."""
        return self.max_link_speed > MOVING_CONTACT_SPEED

    def as_dict(self) -> dict[str, object]:
        """JSON-able record."""
        return {
            "t_start": round(self.t_start, 6),
            "t_end": round(self.t_end, 6),
            "links": sorted(self.links),
            "max_link_speed_mps": round(self.max_link_speed, 6),
            "tool_speed_at_start_mps": round(self.tool_speed_at_start, 6),
            "moving": self.moving,
        }


class PointSpeeds(Protocol):
    """Gives the speed of a robot material point from the commanded joints (the kinematics)."""

    def point_speed(
        self, q: np.ndarray, qd: np.ndarray, link: str, point_in_world: tuple[float, ...]
    ) -> float:
        """Speed [m/s] of ``link``'s material point at ``point_in_world`` [m]."""
        ...


class GroundTruth:
    """Scores one episode: separation and contacts between ``robot`` and the worker body.

    Args:
        robot: the robot.
        worker_body: PyBullet body id of the worker.
        kinematics: gives robot point speeds from the commanded joints.
        max_distance: separations beyond this are reported as this value [m].
        near_distance: separations below this are computed exactly every step [m].
        far_every: beyond ``near_distance`` the exact query runs every this many steps.
    """

    def __init__(
        self,
        robot: Robot,
        worker_body: int,
        kinematics: PointSpeeds,
        max_distance: float = 10.0,
        near_distance: float = 0.3,
        far_every: int = 10,
    ) -> None:
        self.robot = robot
        self.kinematics = kinematics
        self.client = robot.client
        self.worker_body = worker_body
        self.max_distance = float(max_distance)
        self.near_distance = float(near_distance)
        self.far_every = int(far_every)
        self._calls = 0
        self._last = self.max_distance
        self._link_name = {i: n for n, i in robot.link_index.items()}
        self.events: list[ContactEvent] = []
        self._current: ContactEvent | None = None
        self.min_separation = float("inf")

    def separation(self) -> float:
        """Minimum distance between worker and robot [m] (0 when touching), called every step.

        Exact at every call when the worker is within ``near_distance`` of the robot (the
        range that decides safety); beyond it the exact distance is recomputed every
        ``far_every`` calls and the last value is returned in between (a query with a large
        threshold costs about 10x one with a small threshold). So ``min_separation`` is exact
        when below ``near_distance`` and sampled at ``1 / far_every`` of the step rate above it.
        """
        self._calls += 1
        pts = contact_points(
            self.client.getClosestPoints(
                self.robot.body, self.worker_body, distance=self.near_distance
            )
        )
        if pts:
            d = max(0.0, float(min(p.distance for p in pts)))
        elif (
            self._calls % self.far_every == 1
            or self.far_every == 1
            or self._last < (self.near_distance)
        ):
            far = contact_points(
                self.client.getClosestPoints(
                    self.robot.body, self.worker_body, distance=self.max_distance
                )
            )
            d = max(0.0, float(min((p.distance for p in far), default=self.max_distance)))
        else:
            d = self._last
        self._last = d
        self.min_separation = min(self.min_separation, d)
        return d

    def update_contacts(self, t: float, q: np.ndarray, qd: np.ndarray, tool_speed: float) -> bool:
        """Record the contact points of the last physics step; return whether any exist.

        Args:
            t: time [s].
            q: commanded joint positions, shape (n,).
            qd: commanded joint velocities, shape (n,).
            tool_speed: commanded tool speed [m/s].
        """
        pts = contact_points(
            self.client.getContactPoints(bodyA=self.robot.body, bodyB=self.worker_body)
        )
        if not pts:
            self._current = None
            return False
        if self._current is None:
            self._current = ContactEvent(t_start=t, t_end=t, tool_speed_at_start=tool_speed)
            self.events.append(self._current)
        ev = self._current
        ev.t_end = t
        for p in pts:
            name = self._link_name.get(p.link_a, str(p.link_a))
            ev.links.add(name)
            speed = self.kinematics.point_speed(q, qd, name, p.position_on_a)
            ev.max_link_speed = max(ev.max_link_speed, speed)
        return True

    @property
    def contacts(self) -> int:
        """Number of contact events."""
        return len(self.events)

    @property
    def contacts_moving(self) -> int:
        """Number of contact events in which the touching robot link moved (> 0.01 m/s)."""
        return sum(1 for e in self.events if e.moving)

    def summary(self) -> dict[str, object]:
        """Ground-truth part of ``summary.json``."""
        return {
            "contacts": self.contacts,
            "contacts_moving": self.contacts_moving,
            "min_separation_m": (
                round(self.min_separation, 6) if np.isfinite(self.min_separation) else None
            ),
            "contact_events": [e.as_dict() for e in self.events[:100]],
        }
