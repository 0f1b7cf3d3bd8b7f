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

from fenceless.cell.robot.body import Robot
from fenceless.cell.sim.bullet import BodyInfo, ContactPoint, JointInfo, contact_points
from fenceless.cell.truth.contact_judge import ContactJudgement, is_clamped, judge_point
from fenceless.cell.truth.exact_distance import ExactDistances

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
        judgement: the event's contact point closest to (or farthest over) its body limit
            (:mod:`fenceless.cell.truth.contact_judge`: body region, relative speed, effective
            mass, clamping, permissible speed); None: not judged (kinematics without masses).
    """

    t_start: float
    t_end: float
    links: set[str] = field(default_factory=set)
    worker_links: set[str] = field(default_factory=set)
    worker: int = 0
    max_link_speed: float = 0.0
    tool_speed_at_start: float = 0.0
    judgement: ContactJudgement | None = None

    @property
    def exceeds_body_limit(self) -> bool:
        """Some contact point of the event exceeded its body region's permissible speed."""
        return self.judgement is not None and self.judgement.exceeds_body_limit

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
            **_judgement_dict(self.judgement),
        }


def _judgement_dict(j: ContactJudgement | None) -> dict[str, object]:
    """The body-model fields of a contact event (None where not judged)."""
    if j is None:
        keys = ("body_region", "relative_speed_mps", "effective_mass_kg", "robot_mass_kg")
        return {
            **dict.fromkeys(keys),
            **dict.fromkeys(("clamping", "permissible_speed_mps", "body_limit_margin_mps")),
            "exceeds_body_limit": False,
        }

    def r(x: float) -> float | None:
        return round(x, 6) if math.isfinite(x) else None

    return {
        "body_region": j.body_region,
        "relative_speed_mps": r(j.relative_speed_mps),
        "effective_mass_kg": r(j.effective_mass_kg),
        "robot_mass_kg": r(j.robot_mass_kg),
        "clamping": j.clamping,
        "permissible_speed_mps": r(j.permissible_speed_mps),
        "body_limit_margin_mps": r(j.margin_mps),
        "exceeds_body_limit": j.exceeds_body_limit,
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
        near_distance: within this a step may ask for its exact separation (a trace row) [m].
        contact_distance: contact points are looked for only when the broad-phase bound is
            below this [m]. PyBullet reports contact points up to a few millimetres apart
            (the largest measured over 4000 random placements of the worker at the robot:
            0.0052 m), so 0.05 m leaves a tenfold margin.
        static_links: the robot links that never move (their distance may be given to
            :meth:`measure` as ``static_separation``).
    """

    def __init__(
        self,
        robot: Robot,
        worker_bodies: Sequence[int] | int,
        kinematics: PointSpeeds,
        max_distance: float = 10.0,
        near_distance: float = 0.3,
        contact_distance: float = 0.05,
        static_links: Sequence[str] = (),
        fixtures: Sequence[int] = (),
    ) -> None:
        self.robot = robot
        self.fixtures = tuple(fixtures)
        self.kinematics = kinematics
        self.client = robot.client
        bodies = [worker_bodies] if isinstance(worker_bodies, int) else list(worker_bodies)
        self.worker_bodies = bodies
        self.max_distance = float(max_distance)
        self.near_distance = float(near_distance)
        self.contact_distance = float(contact_distance)
        self._calls = 0
        self._last = [(self.max_distance, self.max_distance)] * len(bodies)
        self._link_name = {i: n for n, i in robot.link_index.items()}
        self._static_link_ids = frozenset(robot.link_index[n] for n in static_links)
        self._worker_link_name: list[dict[int, str]] = []
        for body in bodies:
            names = {-1: self.client.getBodyInfo(body)[BodyInfo.BASE_NAME].decode()}
            for j in range(self.client.getNumJoints(body)):
                names[j] = self.client.getJointInfo(body, j)[JointInfo.CHILD_LINK_NAME].decode()
            self._worker_link_name.append(names)
        self.events: list[ContactEvent] = []
        self._current: list[ContactEvent | None] = [None] * len(bodies)
        # Running minima [m]; a minimum never measured is the cap, as the exhaustive reference
        # reports it (every query is limited to max_distance).
        self.min_separation = self.max_distance
        self.min_separation_moving = self.max_distance
        self._calls = 0
        self._synced = True
        self._detected = True
        self._sync: Callable[[], None] | None = None
        self._scene_key: object = None
        self._fresh = False
        self._scene_result = (False, self.max_distance, self.max_distance)
        self.queries = {"contacts": 0, "closest": 0}
        """How many simulator queries of each kind were made (for the benchmarks)."""

    def threshold(self, moving_possible: bool) -> float:
        """A bound on the robot-worker distance at or above this [m] means nothing can change:
        no contact, no near value, no running minimum lowered (the moving one only counts
        when ``moving_possible``: some robot point may move faster than
        ``MOVING_CONTACT_SPEED``)."""
        t = max(self.near_distance, self.min_separation)
        if moving_possible:
            t = max(t, self.min_separation_moving)
        return min(t, self.max_distance)

    def skip(self, lower_bound: float, lower_bound_moving: float) -> tuple[bool, float, float]:
        """What :meth:`measure` gives, without its work, for a step whose bound is at or above
        :meth:`threshold` (``lower_bound``: the bound the query would resolve): no contact,
        held separations (which lower no minimum)."""
        self._calls += 1
        self._scene_key = None
        for k in range(len(self._current)):
            self._current[k] = None
        sep = sep_moving = self.max_distance
        for last in self._last:
            sep = min(sep, max(last[0], lower_bound))
            sep_moving = min(sep_moving, max(last[1], lower_bound_moving))
        return False, sep, sep_moving

    def skip_steps(self, m: int) -> None:
        """:meth:`skip` for ``m`` steps whose values nobody reads (the cell's skipped runs)."""
        self._calls += m
        self._scene_key = None
        for k in range(len(self._current)):
            self._current[k] = None

    def last_skip(self, lower_bound: float, lower_bound_moving: float) -> tuple[bool, float, float]:
        """The values :meth:`skip` would have given for the last of the skipped steps (already
        counted by :meth:`skip_steps`)."""
        self._calls -= 1
        return self.skip(lower_bound, lower_bound_moving)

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
        exact: bool = False,
        scene_key: object = None,
        static_separation: float | None = None,
        moving_possible: bool = True,
        exhaustive: bool = False,
        link_distances: ExactDistances | None = None,
    ) -> tuple[bool, float, float]:
        """Contacts and separations now.

        The running minima are exact: the simulator is asked for the closest points whenever
        the bound shows a minimum could fall (and only up to that minimum: a query with a
        small threshold costs a sixth of one with a large one, 30 vs 195 µs measured), and for
        contacts whenever the bound is below ``contact_distance``.

        Args:
            t: time [s].
            q: commanded joint positions, shape (n,).
            qd: commanded joint velocities, shape (n,).
            tool_speed: commanded tool speed [m/s].
            lower_bound: a proven lower bound on the robot-worker distance now [m] (the
                broad phase, :mod:`fenceless.cell.truth.broadphase`).
            lower_bound_moving: the same for the robot's moving links [m].
            sync: brings the simulator's bodies to the current poses; called once before the
                first query of the step (None: they are there already).
            exact: the separations are wanted exactly when within ``near_distance`` even if
                they cannot lower a running minimum (a trace row).
            scene_key: identifies the poses and velocities of every body (None: unknown). A
                step with the same key as the last one that queried the simulator gets that
                step's result again without a query (a stopped robot, a worker standing
                still): the same poses give the same contacts and distances.
            static_separation: the exact distance from the workers to the robot's links that
                never move [m] (``static_links``), computed from the geometry
                (:mod:`fenceless.cell.truth.proximity`), or None. When given, the simulator is asked
                only about the moving links and ``lower_bound`` should hold for the whole robot.
            moving_possible: some robot point may move faster than ``MOVING_CONTACT_SPEED``
                (False: the moving separation cannot fall, so it asks for nothing).
            exhaustive: the reference: contacts and closest points within ``max_distance``
                asked for whatever the bounds (give bounds of -inf).
            link_distances: the exact distances from the workers to every link, the witness
                points and their speeds
                (:class:`fenceless.cell.truth.exact_distance.ExactDistances`): then the simulator is
                asked for contacts only.

        Returns:
            ``(in_contact, separation [m], moving separation [m])``: exact where queried,
            else held values or bounds that never lower a minimum.
        """
        self._calls += 1
        if scene_key is not None and scene_key == self._scene_key:
            for ev in self._current:
                if ev is not None:
                    ev.t_end = t
            return self._scene_result
        self._scene_key = None
        self._synced = sync is None
        self._detected = False
        self._sync = sync
        if link_distances is not None:
            out = self._measure_exact(t, q, qd, tool_speed, link_distances, moving_possible)
            if scene_key is not None:
                self._scene_key = scene_key
                self._scene_result = out
            return out
        # What the simulator must resolve: the whole robot, or only its moving links when the
        # static links' distance is known exactly.
        lb_query = lower_bound if static_separation is None else lower_bound_moving
        need_all = lb_query < self.min_separation
        need_moving = moving_possible and lower_bound_moving < self.min_separation_moving
        need_near = exact and lb_query < self.near_distance
        thr = 0.0
        if need_all:
            thr = max(thr, self.min_separation)
        if need_moving:
            thr = max(thr, self.min_separation_moving)
        if need_near:
            thr = max(thr, self.near_distance)
        thr = self.max_distance if exhaustive else min(thr, self.max_distance)
        contact = False
        for k in range(len(self.worker_bodies)):
            if lower_bound < self.contact_distance:
                contact |= self._contacts(k, t, q, qd, tool_speed)
            else:
                self._current[k] = None
        sep = sep_moving = self.max_distance
        moving_only = static_separation is not None
        queried = thr > 0.0
        for k in range(len(self.worker_bodies)):
            if queried:
                d, dm = self._separation(k, q, qd, thr, lb_query, lower_bound_moving, moving_only)
            else:
                last = self._last[k]
                d, dm = max(last[0], lb_query), max(last[1], lower_bound_moving)
            sep, sep_moving = min(sep, d), min(sep_moving, dm)
        if static_separation is not None:
            sep = min(sep, max(0.0, float(static_separation)))
        if not moving_possible:
            sep_moving = self.max_distance  # no robot point moves
        self.min_separation = min(self.min_separation, sep)
        self.min_separation_moving = min(self.min_separation_moving, sep_moving)
        if queried and scene_key is not None:
            self._scene_key = scene_key
            self._scene_result = (contact, sep, sep_moving)
        return contact, sep, sep_moving

    def _measure_exact(
        self,
        t: float,
        q: np.ndarray,
        qd: np.ndarray,
        tool_speed: float,
        exact: ExactDistances,
        moving_possible: bool,
    ) -> tuple[bool, float, float]:
        """:meth:`measure` from exact link distances: contacts from the simulator (when the
        distance allows one), separations from the geometry, the moving one over the links
        whose witness point moves faster than ``MOVING_CONTACT_SPEED``."""
        sep = min(exact.minimum, self.max_distance)
        contact = False
        for k in range(len(self.worker_bodies)):
            # PyBullet reports contact points up to a few millimetres apart, well inside
            # contact_distance
            if sep < self.contact_distance:
                contact |= self._contacts(k, t, q, qd, tool_speed)
            else:
                self._current[k] = None
        sep_moving = self.max_distance
        if moving_possible:
            sep_moving = min(sep_moving, exact.minimum_moving_faster(MOVING_CONTACT_SPEED))
        for k in range(len(self._last)):
            self._last[k] = (sep, sep_moving)
        self.min_separation = min(self.min_separation, sep)
        self.min_separation_moving = min(self.min_separation_moving, sep_moving)
        return contact, sep, sep_moving

    def _ensure_synced(self, detect: bool = False) -> None:
        """Bring the bodies to the current poses once per step; ``detect``: also run the
        collision detection the contact points come from (closest points need none)."""
        if not self._synced:
            if self._sync is not None:
                self._sync()
            self._synced = True
        if detect and not self._detected:
            self.client.performCollisionDetection()
            self._detected = True

    def _separation(
        self,
        k: int,
        q: np.ndarray,
        qd: np.ndarray,
        thr: float,
        lower_bound: float,
        lower_bound_moving: float,
        moving_only: bool,
    ) -> tuple[float, float]:
        """Worker ``k``'s separations [m] from the closest points within ``thr`` [m]; where
        none is that near, the larger of ``thr`` and the bound (true, and no lower than any
        minimum the query was for). ``moving_only``: the points on ``static_links`` are left
        out (their distance is known otherwise)."""
        self._ensure_synced()
        self.queries["closest"] += 1
        pts = contact_points(
            self.client.getClosestPoints(self.robot.body, self.worker_bodies[k], distance=thr)
        )
        d, dm = self._distances(pts, q, qd, moving_only)
        out = (
            d if d < thr else max(thr, lower_bound),
            dm if dm < thr else max(thr, lower_bound_moving),
        )
        self._last[k] = out
        return out

    def _distances(
        self, pts: list[ContactPoint], q: np.ndarray, qd: np.ndarray, moving_only: bool
    ) -> tuple[float, float]:
        """(separation, moving separation) [m] from closest points (max_distance if none)."""
        d = dm = self.max_distance
        nearest: dict[int, ContactPoint] = {}
        static = self._static_link_ids if moving_only else ()
        for p in pts:
            if p.link_a in static:
                continue
            d = min(d, p.distance)
            if p.link_a not in nearest or p.distance < nearest[p.link_a].distance:
                nearest[p.link_a] = p
        for link, p in nearest.items():
            if p.distance >= dm:
                continue
            name = self._link_name.get(link, str(link))
            if self.kinematics.point_speed(q, qd, name, p.position_on_a) > MOVING_CONTACT_SPEED:
                dm = p.distance
        return max(0.0, float(d)), max(0.0, float(dm))

    def _contacts(self, k: int, t: float, q: np.ndarray, qd: np.ndarray, tool_speed: float) -> bool:
        self._ensure_synced(detect=True)
        self.queries["contacts"] += 1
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
            if hasattr(self.kinematics, "effective_mass"):
                j = self._judge(k, q, qd, name, p)
                if ev.judgement is None or j.margin_mps < ev.judgement.margin_mps:
                    ev.judgement = j
        return True

    def _judge(
        self, k: int, q: np.ndarray, qd: np.ndarray, robot_link: str, p: ContactPoint
    ) -> ContactJudgement:
        """Contact point ``p`` on worker ``k`` judged by the body model (:mod:`contact_judge`)."""
        c, body, link = self.client, self.worker_bodies[k], p.link_b
        push = -np.asarray(p.normal_on_b, dtype=float)
        clamped = is_clamped(c, body, link, push, self.fixtures)
        return judge_point(
            self.kinematics,  # type: ignore[arg-type]
            q,
            qd,
            robot_link,
            self._worker_link_name[k].get(link, str(link)),
            p.position_on_a,
            p.normal_on_b,
            clamped,
        )

    @property
    def contacts(self) -> int:
        """Number of contact events."""
        return len(self.events)

    @property
    def contacts_moving(self) -> int:
        """Number of contact events in which the touching robot point moved (> 0.01 m/s)."""
        return sum(1 for e in self.events if e.moving)

    @property
    def contacts_over_body_limit(self) -> int:
        """Number of contact events over their body region's permissible speed (ISO/TS 15066
        body model: :mod:`fenceless.cell.truth.contact_judge`)."""
        return sum(1 for e in self.events if e.exceeds_body_limit)

    def summary(self) -> dict[str, object]:
        """Ground-truth part of ``summary.json``."""

        def rounded(x: float) -> float | None:
            return round(x, 6) if math.isfinite(x) else None

        return {
            "contacts": self.contacts,
            "contacts_moving": self.contacts_moving,
            "contacts_over_body_limit": self.contacts_over_body_limit,
            "min_separation_m": rounded(self.min_separation),
            "min_separation_moving_m": rounded(self.min_separation_moving),
            "contact_events": [e.as_dict() for e in self.events[:100]],
        }
