"""Ground truth, kept apart from what the sensors give: used to score, never to control.

Separation is the minimum distance between the worker body and every robot link
(``getClosestPoints``); contacts are grouped into events (a run of consecutive steps with at least
one contact point) and each event records the speed of the touching robot link at the contact
point and the tool speed at that time. Speeds come from the commanded motion through the
kinematics (PyBullet's post-step link velocities can be disturbed by contact impulses).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from cell.bullet import BodyInfo, ContactPoint, JointInfo, contact_points
from cell.robot import Robot

MOVING_CONTACT_SPEED = 0.01
"""A contact is *moving* when the touching robot point moves faster than this [m/s]; the moving
separation counts only robot points that move faster than this."""


@dataclass
class ContactEvent:
    """One contact event between robot and worker.

    Attributes:
        t_start: first step with contact [s].
        t_end: last step with contact [s].
        links: robot link names that touched.
        worker_links: the worker's link names that were touched (``legs``, ``torso``,
            ``hand_left``, ...).
        worker: index of the worker.
        max_link_speed: largest speed of a touching robot point during the event [m/s].
        tool_speed_at_start: tool speed when the event began [m/s].
    """

    t_start: float
    t_end: float
    links: set[str] = field(default_factory=set)
    worker_links: set[str] = field(default_factory=set)
    worker: int = 0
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
            "worker_links": sorted(self.worker_links),
            "worker": self.worker,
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
    """Scores one episode: separation and contacts between ``robot`` and the worker bodies.

    Every step (:meth:`measure`): the contact points of the last collision detection, grouped
    into events per worker; the separation (minimum distance robot - nearest worker) and the
    *moving* separation (minimum distance to the robot points that move faster than
    ``MOVING_CONTACT_SPEED``: per robot link, the speed of its closest point, from the
    commanded motion -- the same test as a moving contact, so a worker leaning on the still
    pedestal or on an arm creeping below 0.01 m/s is not "moving").

    Args:
        robot: the robot.
        worker_bodies: PyBullet body ids of the workers (one int is accepted).
        kinematics: gives robot point speeds from the commanded joints.
        max_distance: separations beyond this are reported as this value [m].
        near_distance: separations below this are computed exactly every step [m].
        far_every: beyond ``near_distance`` the exact query runs every this many steps.
    """

    def __init__(
        self,
        robot: Robot,
        worker_bodies: Sequence[int] | int,
        kinematics: PointSpeeds,
        max_distance: float = 10.0,
        near_distance: float = 0.3,
        far_every: int = 10,
    ) -> None:
        self.robot = robot
        self.kinematics = kinematics
        self.client = robot.client
        bodies = [worker_bodies] if isinstance(worker_bodies, int) else list(worker_bodies)
        self.worker_bodies = bodies
        self.max_distance = float(max_distance)
        self.near_distance = float(near_distance)
        self.far_every = int(far_every)
        self._calls = 0
        self._last = [(self.max_distance, self.max_distance)] * len(bodies)
        self._link_name = {i: n for n, i in robot.link_index.items()}
        self._worker_link_name: list[dict[int, str]] = []
        for body in bodies:
            names = {-1: self.client.getBodyInfo(body)[BodyInfo.BASE_NAME].decode()}
            for j in range(self.client.getNumJoints(body)):
                names[j] = self.client.getJointInfo(body, j)[JointInfo.CHILD_LINK_NAME].decode()
            self._worker_link_name.append(names)
        self.events: list[ContactEvent] = []
        self._current: list[ContactEvent | None] = [None] * len(bodies)
        self.min_separation = math.inf
        self.min_separation_moving = math.inf
        self._calls = 0
        self._synced = True
        self._sync: Callable[[], None] | None = None
        self._far_useful = True

    def measure(
        self,
        t: float,
        q: np.ndarray,
        qd: np.ndarray,
        tool_speed: float,
        *,
        lower_bound: float = 0.0,
        lower_bound_moving: float = 0.0,
        sync: Callable[[], None] | None = None,
    ) -> tuple[bool, float, float]:
        """Contacts and separations now.

        Args:
            t: time [s].
            q: commanded joint positions, shape (n,).
            qd: commanded joint velocities, shape (n,).
            tool_speed: commanded tool speed [m/s].
            lower_bound: a proven lower bound on the robot-worker distance now [m] (the
                broad phase, :mod:`cell.broadphase`); at or above ``near_distance`` no
                contact or near query can find anything, so none is made.
            lower_bound_moving: the same for the robot's moving links [m].
            sync: brings the simulator's bodies to the current poses; called once before the
                first query of the step (None: they are there already).

        Returns:
            ``(in_contact, separation [m], moving separation [m])``. Beyond ``near_distance``
            the separations are recomputed on the schedule of :meth:`_separation` only when
            the result could lower a running minimum (else the last value, or the lower bound
            if larger, is returned).
        """
        self._calls += 1
        self._synced = sync is None
        self._sync = sync
        near_possible = lower_bound < self.near_distance
        self._far_useful = (
            lower_bound < self.min_separation or lower_bound_moving < self.min_separation_moving
        )
        contact = False
        for k in range(len(self.worker_bodies)):
            if near_possible:
                contact |= self._contacts(k, t, q, qd, tool_speed)
            else:
                self._current[k] = None
        sep = sep_moving = self.max_distance
        for k in range(len(self.worker_bodies)):
            d, dm = self._separation(k, q, qd, near_possible, lower_bound, lower_bound_moving)
            sep, sep_moving = min(sep, d), min(sep_moving, dm)
        self.min_separation = min(self.min_separation, sep)
        self.min_separation_moving = min(self.min_separation_moving, sep_moving)
        return contact, sep, sep_moving

    def _ensure_synced(self) -> None:
        if not self._synced:
            if self._sync is not None:
                self._sync()
            self._synced = True

    def _separation(
        self,
        k: int,
        q: np.ndarray,
        qd: np.ndarray,
        near_possible: bool,
        lower_bound: float,
        lower_bound_moving: float,
    ) -> tuple[float, float]:
        """Exact when within ``near_distance`` (every call); beyond it recomputed every
        ``far_every`` calls (or right after a near call) and held in between (a query with a
        large threshold costs about 10x one with a small threshold), and skipped when the
        lower bound shows it could not lower a running minimum. So the minima are exact when
        below ``near_distance`` and sampled at ``1 / far_every`` of the step rate above it."""
        body = self.worker_bodies[k]
        pts: list[ContactPoint] = []
        if near_possible:
            self._ensure_synced()
            pts = contact_points(
                self.client.getClosestPoints(self.robot.body, body, distance=self.near_distance)
            )
        last = self._last[k]
        if not pts and not (
            self._calls % self.far_every == 1 or self.far_every == 1 or last[0] < self.near_distance
        ):
            return last
        if not pts:
            if not near_possible and not self._far_useful:
                held = (max(last[0], lower_bound), max(last[1], lower_bound_moving))
                self._last[k] = held
                return held
            self._ensure_synced()
            pts = contact_points(
                self.client.getClosestPoints(self.robot.body, body, distance=self.max_distance)
            )
        d = dm = self.max_distance
        nearest: dict[int, ContactPoint] = {}
        for p in pts:
            d = min(d, p.distance)
            if p.link_a not in nearest or p.distance < nearest[p.link_a].distance:
                nearest[p.link_a] = p
        for link, p in nearest.items():
            if p.distance >= dm:
                continue
            name = self._link_name.get(link, str(link))
            if self.kinematics.point_speed(q, qd, name, p.position_on_a) > MOVING_CONTACT_SPEED:
                dm = p.distance
        out = (max(0.0, float(d)), max(0.0, float(dm)))
        self._last[k] = out
        return out

    def _contacts(self, k: int, t: float, q: np.ndarray, qd: np.ndarray, tool_speed: float) -> bool:
        self._ensure_synced()
        pts = contact_points(
            self.client.getContactPoints(bodyA=self.robot.body, bodyB=self.worker_bodies[k])
        )
        if not pts:
            self._current[k] = None
            return False
        ev = self._current[k]
        if ev is None:
            ev = ContactEvent(t_start=t, t_end=t, tool_speed_at_start=tool_speed, worker=k)
            self._current[k] = ev
            self.events.append(ev)
        ev.t_end = t
        for p in pts:
            name = self._link_name.get(p.link_a, str(p.link_a))
            ev.links.add(name)
            ev.worker_links.add(self._worker_link_name[k].get(p.link_b, str(p.link_b)))
            speed = self.kinematics.point_speed(q, qd, name, p.position_on_a)
            ev.max_link_speed = max(ev.max_link_speed, speed)
        return True

    @property
    def contacts(self) -> int:
        """Number of contact events."""
        return len(self.events)

    @property
    def contacts_moving(self) -> int:
        """Number of contact events in which the touching robot point moved (> 0.01 m/s)."""
        return sum(1 for e in self.events if e.moving)

    def summary(self) -> dict[str, object]:
        """Ground-truth part of ``summary.json``."""

        def rounded(x: float) -> float | None:
            return round(x, 6) if math.isfinite(x) else None

        return {
            "contacts": self.contacts,
            "contacts_moving": self.contacts_moving,
            "min_separation_m": rounded(self.min_separation),
            "min_separation_moving_m": rounded(self.min_separation_moving),
            "contact_events": [e.as_dict() for e in self.events[:100]],
        }
