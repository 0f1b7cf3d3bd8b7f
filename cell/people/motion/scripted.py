"""Scripted worker models: waypoints, a straight crossing, approach-dwell-retreat, nobody.

* :class:`ScriptedWaypoints` (``waypoints``) -- piecewise linear through waypoints at given
  speeds, with pauses.
* :class:`StraightCrossing` (``crossing``) -- one straight walk from a start to an end.
* :class:`ApproachRetreat` (``approach_retreat``) -- walk to a target, dwell, walk back,
  optionally repeated.
* :class:`Parked` (``absent``) -- nobody in the cell: the body stands far outside it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fenceless.cell.errors import CellError
from fenceless.cell.people.motion.base import (
    BuildContext,
    Param,
    PiecewiseLinear,
    TrackedMotion,
    as_xy,
    check_time,
    frozen_array,
    motion_states,
    nonneg,
    positive,
    register_motion,
    states_one_by_one,
)

PARKED_XY = (50.0, 50.0)
"""Where an absent worker stands [m]: far outside the cell and every sensor's range."""


@register_motion("absent", {})
class Parked:
    """Nobody in the cell: the worker body stands still far outside every sensor's range."""

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Parked position [m] and zero velocity, each (2,)."""
        return np.array(PARKED_XY), np.zeros(2)

    def states(self, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Parked positions [m] and zero velocities, each (m, 2)."""
        m = np.asarray(ts).shape[0]
        return np.tile(np.array(PARKED_XY), (m, 1)), np.zeros((m, 2))

    @classmethod
    def from_params(cls, params: Mapping[str, Any], context: BuildContext) -> Parked:
        """No parameters."""
        return cls()


@register_motion(
    "waypoints",
    {
        "points": Param("xy_list"),
        "speeds": Param("float_list"),
        "start_time": Param("float", 0.0),
        "pauses": Param("float_list", None),
    },
)
@dataclass(frozen=True, eq=False)
class ScriptedWaypoints(TrackedMotion):
    """Walk through waypoints in order, each leg at its own constant speed.

    Attributes:
        points: waypoints on the floor, world frame [m], shape (k, 2), k >= 2.
        speeds: walking speed on each leg [m/s], shape (k-1,), each > 0.
        start_time: when the worker leaves ``points[0]`` (after ``pauses[0]``) [s].
        pauses: dwell at each waypoint [s], shape (k,) (``pauses[0]``: a wait at the start;
            ``pauses[-1]`` only delays the end time); ``None`` means no pauses.

    The worker stands at ``points[0]`` before ``start_time`` and at ``points[-1]`` after the
    last leg, with zero velocity.
    """

    points: np.ndarray
    speeds: np.ndarray
    start_time: float = 0.0
    pauses: np.ndarray | None = None
    _track: PiecewiseLinear = field(init=False, repr=False)

    def __post_init__(self) -> None:
        pts = np.asarray(self.points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2:
            raise CellError(
                f"points has shape {pts.shape}: expected (k, 2) waypoints in metres with k >= 2"
            )
        if not np.all(np.isfinite(pts)):
            raise CellError(f"points={pts.tolist()}: expected finite coordinates in metres")
        k = pts.shape[0]
        spd = np.atleast_1d(np.asarray(self.speeds, dtype=float))
        if spd.shape == (1,) and k > 2:
            spd = np.full(k - 1, spd[0])
        if spd.shape != (k - 1,):
            raise CellError(
                f"speeds has shape {spd.shape}: expected ({k - 1},), one speed per leg "
                "(or a single speed for all legs)"
            )
        if not np.all(np.isfinite(spd)) or np.any(spd <= 0.0):
            raise CellError(f"speeds={spd.tolist()} m/s: expected finite speeds > 0")
        check_time(self.start_time, "start_time")
        pau = np.zeros(k) if self.pauses is None else np.asarray(self.pauses, dtype=float)
        if pau.shape != (k,):
            raise CellError(f"pauses has shape {pau.shape}: expected ({k},), one per waypoint")
        if not np.all(np.isfinite(pau)) or np.any(pau < 0.0):
            raise CellError(f"pauses={pau.tolist()} s: expected finite pauses >= 0")
        object.__setattr__(self, "points", frozen_array(pts))
        object.__setattr__(self, "speeds", frozen_array(spd))
        object.__setattr__(self, "pauses", frozen_array(pau))
        object.__setattr__(self, "start_time", float(self.start_time))

        times = [self.start_time]
        positions = [pts[0]]
        t = self.start_time
        for i in range(k):
            if pau[i] > 0.0:
                t += float(pau[i])
                times.append(t)
                positions.append(pts[i])
            if i < k - 1:
                t += float(np.linalg.norm(pts[i + 1] - pts[i])) / float(spd[i])
                times.append(t)
                positions.append(pts[i + 1])
        object.__setattr__(self, "_track", PiecewiseLinear(np.array(times), np.array(positions)))

    @classmethod
    def from_params(cls, p: Mapping[str, Any], context: BuildContext) -> ScriptedWaypoints:
        """From a scenario's validated parameters."""
        return cls(
            points=np.array(p["points"]),
            speeds=np.array(p["speeds"]),
            start_time=p["start_time"],
            pauses=None if p["pauses"] is None else np.array(p["pauses"]),
        )


@register_motion(
    "crossing",
    {
        "start": Param("xy"),
        "end": Param("xy"),
        "speed": Param("float"),
        "start_time": Param("float", 0.0),
    },
)
@dataclass(frozen=True, eq=False)
class StraightCrossing(TrackedMotion):
    """Walk in a straight line from ``start`` to ``end`` at constant speed.

    Attributes:
        start: start point on the floor, world frame [m], shape (2,).
        end: end point [m], shape (2,).
        speed: walking speed [m/s], > 0.
        start_time: when the walk starts [s].
    """

    start: np.ndarray
    end: np.ndarray
    speed: float
    start_time: float = 0.0
    _track: ScriptedWaypoints = field(init=False, repr=False)

    def __post_init__(self) -> None:
        start = as_xy(self.start, "start")
        end = as_xy(self.end, "end")
        positive(self.speed, "speed")
        check_time(self.start_time, "start_time")
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "end", end)
        object.__setattr__(
            self,
            "_track",
            ScriptedWaypoints(np.stack([start, end]), np.array([self.speed]), self.start_time),
        )

    @classmethod
    def from_params(cls, p: Mapping[str, Any], context: BuildContext) -> StraightCrossing:
        """From a scenario's validated parameters."""
        return cls(
            start=np.array(p["start"]),
            end=np.array(p["end"]),
            speed=p["speed"],
            start_time=p["start_time"],
        )


EXACT_CYCLES = 64
"""Cycles of an ``approach_retreat`` laid out as knots of one waypoint track (so a scenario
with a few cycles moves exactly as a ``waypoints`` worker through the same points); any later
cycle repeats one cycle's track periodically, evaluated when asked for (so ``repeat`` may be
huge at no cost)."""


class _RepeatedCycle:
    """A track of ``prefix`` (the first cycles, as knots) followed by ``remaining`` copies of
    one ``cycle`` track (starting at its time 0), each ``period`` long, from ``prefix``'s end.

    ``state(t)`` finds the cycle index of ``t`` and evaluates ``cycle`` within it: O(1) memory
    and time whatever the number of cycles. ``cycle`` holds still at its last point after its
    end (the rest between cycles, and after the last one).
    """

    def __init__(
        self, prefix: ScriptedWaypoints, cycle: ScriptedWaypoints, period: float, remaining: int
    ) -> None:
        self.prefix = prefix
        self.cycle = cycle
        self.period = float(period)
        self.remaining = int(remaining)
        self.tail_start = prefix.end_time

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        t = float(t)
        if self.remaining <= 0 or not t >= self.tail_start:  # NaN: the prefix refuses it
            return self.prefix.state(t)
        u = t - self.tail_start
        last = self.remaining - 1
        q = u / self.period if self.period > 0.0 else math.inf
        n = last if not q < last else math.floor(q)
        return self.cycle.state(u - n * self.period)

    def states(self, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Vectorised :meth:`state` at the times ``ts`` [s], shape (m,): the prefix's own
        vectorised look-up while every time lies in it (the same bits:
        ``tests/cell/people/test_piecewise_kernels.py``), else :meth:`state` at each time."""
        t = np.asarray(ts, dtype=float)
        if self.remaining <= 0 or (t.size and float(t.max()) < self.tail_start):
            return motion_states(self.prefix, t)
        return states_one_by_one(self, t)

    @property
    def end_time(self) -> float:
        if self.remaining <= 0:
            return self.prefix.end_time
        return self.tail_start + (self.remaining - 1) * self.period + self.cycle.end_time


@register_motion(
    "approach_retreat",
    {
        "start": Param("xy"),
        "target": Param("xy"),
        "speed": Param("float"),
        "dwell_s": Param("float", 2.0),
        "start_time": Param("float", 0.0),
        "repeat": Param("int", 1),
        "rest_s": Param("float", 0.0),
    },
)
@dataclass(frozen=True, eq=False)
class ApproachRetreat(TrackedMotion):
    """Walk to a target, dwell there, walk back to the start; optionally repeat.

    The first ``EXACT_CYCLES`` cycles are one waypoint track; later ones repeat a cycle
    periodically and are evaluated lazily (any ``repeat`` costs the same).

    Attributes:
        start: where the worker starts and returns to, world frame [m], shape (2,).
        target: where the worker walks to (e.g. the work table) [m], shape (2,).
        speed: walking speed both ways [m/s], > 0.
        dwell_s: time spent standing at the target [s], >= 0.
        start_time: when the first approach starts [s].
        repeat: number of approach-dwell-retreat cycles, >= 1.
        rest_s: time spent standing at ``start`` between cycles [s], >= 0.
    """

    start: np.ndarray
    target: np.ndarray
    speed: float
    dwell_s: float = 2.0
    start_time: float = 0.0
    repeat: int = 1
    rest_s: float = 0.0
    _track: _RepeatedCycle = field(init=False, repr=False)

    def __post_init__(self) -> None:
        start = as_xy(self.start, "start")
        target = as_xy(self.target, "target")
        positive(self.speed, "speed")
        nonneg(self.dwell_s, "dwell_s")
        nonneg(self.rest_s, "rest_s")
        check_time(self.start_time, "start_time")
        if isinstance(self.repeat, bool) or not isinstance(self.repeat, int) or self.repeat < 1:
            raise CellError(f"repeat={self.repeat!r}: expected an integer >= 1")
        if float(np.linalg.norm(target - start)) <= 0.0:
            raise CellError(f"target={target.tolist()} equals start: expected a distinct target")
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "target", target)
        n_exact = min(self.repeat, EXACT_CYCLES)
        pts = [start]
        pauses = [0.0]
        for r in range(n_exact):
            pts += [target, start]
            pauses += [self.dwell_s, self.rest_s if r < self.repeat - 1 else 0.0]
        speed = np.array([self.speed])
        prefix = ScriptedWaypoints(np.stack(pts), speed, self.start_time, np.array(pauses))
        cycle = ScriptedWaypoints(
            np.stack([start, target, start]), speed, 0.0, np.array([0.0, self.dwell_s, 0.0])
        )
        period = cycle.end_time + float(self.rest_s)
        track = _RepeatedCycle(prefix, cycle, period, self.repeat - n_exact)
        object.__setattr__(self, "_track", track)

    @classmethod
    def from_params(cls, p: Mapping[str, Any], context: BuildContext) -> ApproachRetreat:
        """From a scenario's validated parameters."""
        return cls(
            start=np.array(p["start"]),
            target=np.array(p["target"]),
            speed=p["speed"],
            dwell_s=p["dwell_s"],
            start_time=p["start_time"],
            repeat=p["repeat"],
            rest_s=p["rest_s"],
        )
