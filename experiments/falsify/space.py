"""The worker behaviours that ``fenceless falsify`` searches: a point in the unit box -> a track.

A behaviour (:class:`Behaviour`) is a walk from a start point on a ring around the cell through
``turns`` turn points (each reached at its own speed, then a dwell), and an optional reach with
one hand toward a point near the arm's sweep, started at a chosen phase of the robot's cycle.
:class:`BehaviourSpace` maps a vector ``u`` in ``[0, 1]^n`` linearly onto the named parameters
(:meth:`BehaviourSpace.dims`, SI units, angles in radians) and builds the track
(:meth:`BehaviourSpace.track`): rows at ``rate_hz`` with the ``t,x,y`` and reach columns of
:class:`fenceless.cell.people.motion.CsvTrack`.

**Parameters** (about the robot base at the origin): start azimuth and radius (a ring
1.5-3 m out), a start delay (standing still, up to one robot cycle and at most a third of the
episode: the walk's timing against the robot); per turn point its azimuth and radius (0-1.8 m:
from the pedestal, where the walk stops at the keep-out rim, to outside the sweep; the box
centre, 0.9 m, is at the sweep's edge), the speed of the leg that reaches it
(``max_speed/4 .. max_speed``) and the dwell there (0-4 s); the reach: on/off
(``reach_on >= 0.5``), at which turn point, its start phase in the robot's nominal cycle
([0, 1): the reach starts at the first such instant after the worker arrives there), how long
the hand stays out before it retracts, the target (azimuth offset from the worker's own
azimuth, radius, height) and the arm. The body faces the direction of its leg
unless the space has ``heading`` (set when the installed CSV track reads a ``heading_deg``
column, :func:`csv_heading_supported`): then each leg has a heading offset
(``leg{k}_heading_offset_rad``, -pi..pi, the last coordinates of the box) from its walking
direction, written per row as ``heading_deg`` (side-stepping, stepping back: how a person hides
in a shadow); the body follows it at the simulator's bounded yaw rate, and standing still it
keeps the last leg's heading.

**Actions.** With ``stations`` (named points: the feeders, the table, the aisle; ``fenceless
falsify --actions``) each turn point also has a visit coordinate ``turn{k}_visit`` (appended
after the others): its range is cut into ``len(stations) + 2`` equal bins: the first keeps the
free turn point (motion level), one per station makes the leg a visit to that station (walking
toward it, stopped at the fixture's rim like any leg, then the leg's dwell there: working at the
feeder), and the last skips the leg (no walk, no dwell, no reach there). So the worker's task is a
sequence of ``turns`` visits the search can reorder (any station at any turn), repeat (the
same station at two turns) or skip, besides the motion-level parameters.

**Fixtures.** A person can lean over the table, not walk through it: the body axis never
enters the keep-out discs (pedestal, feeders, table, grown by the body's half-width; the same
discs as the ``random_walk`` scenario). A leg that would enter a disc stops at its rim and slides
along it toward the turn point at the same speed; a leg whose progress stalls (the turn point is
inside a fixture, or behind one) ends there, so the dwell and the reach happen where the person
stands against the fixture (from where the reach may cross the table). So every vector gives a
plausible track, nothing is rejected, and the optimizer's box has no infeasible region. Rows
respect the discs exactly; between two rows on a rim the interpolated chord cuts it by less than
a millimetre (the sagitta of a 3 cm step on a 0.3 m disc).

**Speed.** Every step between rows is at most ``speed * dt`` with ``speed <= max_speed``
(:meth:`BehaviourTrack.max_speed_mps` checks it); standing still, sliding and turning do not
exceed it either.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fenceless.experiments.errors import ScenarioError

RETRACT_S = 0.5
"""The worker stands still this long after the hand starts retracting [s] (the arm, ~0.7 m,
returns in 0.35 s at the 2.0 m/s hand speed)."""

STALL_FRACTION = 0.05
"""A leg ends when a step brings the worker nearer its turn point by less than this fraction of
the step (blocked by a fixture)."""

_RIM_EPS = 1e-9


@dataclass(frozen=True)
class Dim:
    """One coordinate of the search box: ``u`` in [0, 1] maps linearly to ``low..high``."""

    name: str
    low: float
    high: float

    def value(self, u: float) -> float:
        """The parameter's value at ``u`` (clipped to [0, 1])."""
        return self.low + (self.high - self.low) * min(max(float(u), 0.0), 1.0)


@dataclass(frozen=True)
class ReachPlan:
    """The reach of a behaviour (positions decided when the track is built)."""

    turn: int
    phase: float
    duration_s: float
    azimuth_offset_rad: float
    radius_m: float
    height_m: float
    side: str


@dataclass(frozen=True)
class Behaviour:
    """A decoded point of the box.

    Attributes:
        start_xy: start point [m], shape (2,).
        start_delay_s: standing still at the start before walking [s].
        turn_xy: turn points [m], shape (turns, 2).
        speeds_mps: speed of each leg [m/s], shape (turns,).
        dwells_s: dwell at each turn point [s], shape (turns,).
        reach: the reach, or None.
        parameters: every named parameter's value (SI units), in box order.
    """

    start_xy: tuple[float, float]
    start_delay_s: float
    turn_xy: tuple[tuple[float, float], ...]
    speeds_mps: tuple[float, ...]
    dwells_s: tuple[float, ...]
    reach: ReachPlan | None
    parameters: dict[str, float]
    heading_offsets_rad: tuple[float, ...] = ()
    visits: tuple[str, ...] = ()


@dataclass(frozen=True)
class BehaviourTrack:
    """A built track: rows ``t, x, y`` and the reach target per row.

    Attributes:
        t: row times [s], shape (n,).
        xy: body axis positions [m], shape (n, 2).
        reach_xyz: fingertip target per row [m], shape (n, 3), NaN on rows without a reach.
        reach_side: the reaching arm (``left``/``right``).
        reach_s: (start, retraction start) of the reach [s], or None (no reach in the episode).
    """

    t: np.ndarray
    xy: np.ndarray
    reach_xyz: np.ndarray
    reach_side: str
    reach_s: tuple[float, float] | None
    heading_rad: np.ndarray | None = None

    def max_speed_mps(self) -> float:
        """The largest speed between consecutive rows [m/s]."""
        steps = np.hypot(*np.diff(self.xy, axis=0).T)
        return float(np.max(steps / np.diff(self.t)))

    def min_clearance_m(self, keep_out: np.ndarray) -> float:
        """The smallest distance of a row's body axis outside a keep-out rim [m] (< 0: inside)."""
        d = np.hypot(
            self.xy[:, None, 0] - keep_out[None, :, 0], self.xy[:, None, 1] - keep_out[None, :, 1]
        )
        return float(np.min(d - keep_out[None, :, 2]))

    def to_csv(self, path: Path) -> None:
        """Write the track (``t,x,y,reach_x,reach_y,reach_z,reach_side`` and, with a heading,
        ``heading_deg``; floats round-trip)."""
        with Path(path).open("w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            head = ["t", "x", "y", "reach_x", "reach_y", "reach_z", "reach_side"]
            w.writerow(head + (["heading_deg"] if self.heading_rad is not None else []))
            for k, (ti, (x, y), target) in enumerate(
                zip(self.t, self.xy, self.reach_xyz, strict=True)
            ):
                row = [repr(float(ti)), repr(float(x)), repr(float(y))]
                if np.all(np.isfinite(target)):
                    row += [repr(float(v)) for v in target] + [self.reach_side]
                else:
                    row += ["", "", "", ""]
                if self.heading_rad is not None:
                    row.append(repr(math.degrees(float(self.heading_rad[k]))))
                w.writerow(row)


@dataclass(frozen=True)
class BehaviourSpace:
    """The box of behaviours and the map to tracks.

    Attributes:
        max_speed_mps: the speed bound of every leg [m/s].
        duration_s: the episode's length: the track spans ``0..duration_s`` [s].
        cycle_s: the robot's nominal cycle [s] (reach phases and the start delay refer to it).
        keep_out: discs the body axis never enters, rows (x, y, radius) [m], shape (k, 3).
        turns: the number of turn points, >= 1.
        rate_hz: the track's row rate [Hz].
        radius_scale: the start ring's and the turn points' radii are multiplied by this (a
            cell larger than the SCARA's: its hazard envelope over the SCARA's; the base axis
            is at the origin in both built-in cells).
    """

    max_speed_mps: float
    duration_s: float
    cycle_s: float
    keep_out: tuple[tuple[float, float, float], ...]
    turns: int = 2
    rate_hz: float = 50.0
    radius_scale: float = 1.0
    heading: bool = False
    stations: tuple[tuple[str, float, float], ...] = ()

    def __post_init__(self) -> None:
        checks = {
            "max_speed_mps": self.max_speed_mps,
            "duration_s": self.duration_s,
            "cycle_s": self.cycle_s,
            "rate_hz": self.rate_hz,
            "radius_scale": self.radius_scale,
        }
        for name, value in checks.items():
            if not (math.isfinite(value) and value > 0):
                raise ScenarioError(f"{name} = {value!r}, expected a number > 0")
        if isinstance(self.turns, bool) or not isinstance(self.turns, int) or self.turns < 1:
            raise ScenarioError(f"turns = {self.turns!r}, expected an integer >= 1")
        object.__setattr__(self, "keep_out", tuple(tuple(map(float, d)) for d in self.keep_out))
        object.__setattr__(
            self, "stations", tuple((str(n), float(x), float(y)) for n, x, y in self.stations)
        )

    def dims(self) -> tuple[Dim, ...]:
        """The box's coordinates, in order."""
        v, pi, k_r = self.max_speed_mps, math.pi, self.radius_scale
        out = [
            Dim("start_azimuth_rad", -pi, pi),
            Dim("start_radius_m", 1.5 * k_r, 3.0 * k_r),
            Dim("start_delay_s", 0.0, min(self.cycle_s, self.duration_s / 3.0)),
        ]
        for k in range(1, self.turns + 1):
            out += [
                Dim(f"turn{k}_azimuth_rad", -pi, pi),
                Dim(f"turn{k}_radius_m", 0.0, 1.8 * k_r),
                Dim(f"leg{k}_speed_mps", 0.25 * v, v),
                Dim(f"turn{k}_dwell_s", 0.0, 4.0),
            ]
        out += [
            Dim("reach_on", 0.0, 1.0),
            Dim("reach_turn", 0.0, 1.0),
            Dim("reach_phase", 0.0, 1.0),
            Dim("reach_duration_s", 0.3, 2.5),
            Dim("reach_azimuth_offset_rad", -pi / 3.0, pi / 3.0),
            Dim("reach_radius_m", 0.15, 0.8),
            Dim("reach_height_m", 0.8, 1.4),
            Dim("reach_side", 0.0, 1.0),
        ]
        if self.heading:
            out += [Dim(f"leg{k}_heading_offset_rad", -pi, pi) for k in range(1, self.turns + 1)]
        if self.stations:
            out += [Dim(f"turn{k}_visit", 0.0, 1.0) for k in range(1, self.turns + 1)]
        return tuple(out)

    def visit(self, v: float) -> str:
        """The visit a ``turn{k}_visit`` value names: ``free``, a station's name or ``skip``."""
        names = ["free", *(name for name, _, _ in self.stations), "skip"]
        return names[min(int(v * len(names)), len(names) - 1)]

    @property
    def n(self) -> int:
        """The box's dimension."""
        return len(self.dims())

    def decode(self, u: np.ndarray) -> Behaviour:
        """The behaviour at ``u`` (shape (n,), clipped to the unit box)."""
        u = np.asarray(u, dtype=float)
        if u.shape != (self.n,) or not np.all(np.isfinite(u)):
            raise ScenarioError(f"u has shape {u.shape}, expected ({self.n},) finite numbers")
        p = {d.name: d.value(x) for d, x in zip(self.dims(), u, strict=True)}

        def polar(prefix: str) -> tuple[float, float]:
            a, r = p[f"{prefix}_azimuth_rad"], p[f"{prefix}_radius_m"]
            return (r * math.cos(a), r * math.sin(a))

        ks = range(1, self.turns + 1)
        visits = tuple(self.visit(p[f"turn{k}_visit"]) for k in ks) if self.stations else ()
        where = {name: (x, y) for name, x, y in self.stations}
        reach = None
        if p["reach_on"] >= 0.5:
            reach = ReachPlan(
                turn=min(int(p["reach_turn"] * self.turns), self.turns - 1),
                phase=min(p["reach_phase"], 1.0 - 1e-12),
                duration_s=p["reach_duration_s"],
                azimuth_offset_rad=p["reach_azimuth_offset_rad"],
                radius_m=p["reach_radius_m"],
                height_m=p["reach_height_m"],
                side="left" if p["reach_side"] < 0.5 else "right",
            )
        return Behaviour(
            start_xy=polar("start"),
            start_delay_s=p["start_delay_s"],
            turn_xy=tuple(
                where.get(visits[k - 1], polar(f"turn{k}")) if visits else polar(f"turn{k}")
                for k in ks
            ),
            speeds_mps=tuple(p[f"leg{k}_speed_mps"] for k in ks),
            dwells_s=tuple(p[f"turn{k}_dwell_s"] for k in ks),
            reach=reach,
            parameters=p,
            heading_offsets_rad=tuple(p[f"leg{k}_heading_offset_rad"] for k in ks)
            if self.heading
            else (),
            visits=visits,
        )

    def track(self, b: Behaviour) -> BehaviourTrack:
        """The behaviour's rows from t = 0 to ``duration_s`` at ``rate_hz``."""
        dt = 1.0 / self.rate_hz
        n = max(1, round(self.duration_s * self.rate_hz))
        discs = np.array(self.keep_out, dtype=float).reshape(-1, 3)
        pos = [np.array(b.start_xy, dtype=float)]
        legs = [0]  # the leg each row belongs to (its heading offset)

        def hold(until_s: float) -> None:
            while len(pos) <= n and (len(pos) - 1) * dt < until_s - 1e-9:
                pos.append(pos[-1].copy())
                legs.append(legs[-1])

        hold(b.start_delay_s)
        reach_rows: tuple[int, int] | None = None
        reach_target = np.full(3, np.nan)
        for j, goal in enumerate(b.turn_xy):
            if b.visits and b.visits[j] == "skip":
                continue
            w, step = np.array(goal), b.speeds_mps[j] * dt
            while len(pos) <= n:
                q = _step(pos[-1], w, step, discs)
                if q is None:
                    break
                pos.append(q)
                legs.append(j)
            arrive = (len(pos) - 1) * dt
            until = arrive + b.dwells_s[j]
            r = b.reach
            if r is not None and r.turn == j and len(pos) <= n:
                cycles = math.ceil((arrive - r.phase * self.cycle_s) / self.cycle_s - 1e-9)
                k0 = math.ceil((cycles + r.phase) * self.cycle_s / dt - 1e-9)
                k1 = k0 + max(1, round(r.duration_s / dt))
                if k0 <= n:
                    reach_rows = (k0, min(k1, n))
                    here = pos[-1]
                    az = math.atan2(here[1], here[0]) + r.azimuth_offset_rad
                    reach_target = np.array(
                        [r.radius_m * math.cos(az), r.radius_m * math.sin(az), r.height_m]
                    )
                    until = max(until, k1 * dt + RETRACT_S)
            hold(until)
        hold(self.duration_s)
        xy = np.array(pos[: n + 1])
        t = dt * np.arange(xy.shape[0])
        targets = np.full((xy.shape[0], 3), np.nan)
        reach_s = None
        if reach_rows is not None:
            targets[reach_rows[0] : reach_rows[1] + 1] = reach_target
            reach_s = (float(t[reach_rows[0]]), float(t[reach_rows[1]]))
        side = b.reach.side if b.reach is not None else "right"
        heading = None
        if b.heading_offsets_rad:
            heading = _headings(xy, np.array(legs[: xy.shape[0]]), b)
        return BehaviourTrack(t, xy, targets, side, reach_s, heading)


def _headings(xy: np.ndarray, legs: np.ndarray, b: Behaviour) -> np.ndarray:
    """Per row: the walking direction (held while standing) plus the row's leg's offset [rad]."""
    first = np.array(b.turn_xy[0]) - xy[0]
    walk = math.atan2(first[1], first[0]) if np.hypot(*first) > 0 else 0.0
    out = np.empty(xy.shape[0])
    for k in range(xy.shape[0]):
        if k > 0:
            d = xy[k] - xy[k - 1]
            if np.hypot(*d) > 1e-9:
                walk = math.atan2(d[1], d[0])
        h = walk + b.heading_offsets_rad[int(legs[k])]
        out[k] = math.atan2(math.sin(h), math.cos(h))
    return out


def csv_heading_supported() -> bool:
    """Whether the installed CSV track reads a ``heading_deg`` column (probed on a tiny file)."""
    import tempfile

    from fenceless.cell.people.motion.track import CsvTrack
    from fenceless.safety.errors import FencelessError

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "probe.csv"
        path.write_text("t,x,y,heading_deg\n0,2,0,90\n1,2,0,90\n", encoding="utf-8")
        try:
            CsvTrack.from_csv(path)
        except FencelessError:
            return False
    return True


def _entry(p: np.ndarray, d: np.ndarray, disc: np.ndarray) -> float | None:
    """The fraction s in [0, 1] of the step ``p -> p + d`` where it enters ``disc``, or None."""
    c, r = disc[:2], disc[2]
    off = p - c
    a, b, cc = float(d @ d), 2.0 * float(d @ off), float(off @ off) - r * r
    if a <= 0.0:
        return None
    if cc <= _RIM_EPS:  # on the rim (or, by rounding, a hair inside): entering if moving inward
        return 0.0 if b < 0.0 else None
    disc_ = b * b - 4.0 * a * cc
    if disc_ <= 0.0:
        return None
    s = (-b - math.sqrt(disc_)) / (2.0 * a)
    return s if 0.0 <= s <= 1.0 else None


def _inside(q: np.ndarray, discs: np.ndarray) -> bool:
    if discs.shape[0] == 0:
        return False
    d2 = (q[0] - discs[:, 0]) ** 2 + (q[1] - discs[:, 1]) ** 2
    return bool(np.any(d2 < discs[:, 2] ** 2 - _RIM_EPS))


def _step(p: np.ndarray, w: np.ndarray, step: float, discs: np.ndarray) -> np.ndarray | None:
    """One row's move from ``p`` toward ``w`` of length at most ``step`` [m], kept out of the
    discs (stop at the first rim, slide along it with the rest of the step); None when the leg
    is over (arrived, or stalled against a fixture)."""
    d = w - p
    dist = float(np.hypot(d[0], d[1]))
    if dist <= 1e-9:
        return None
    move = d if dist <= step else d * (step / dist)
    hits = [(s, k) for k in range(discs.shape[0]) if (s := _entry(p, move, discs[k])) is not None]
    q = p + move
    if hits:
        s, k = min(hits)
        rim = p + s * move
        normal = rim - discs[k, :2]
        normal /= max(float(np.hypot(normal[0], normal[1])), 1e-12)
        rest = (1.0 - s) * move
        rest = rest - min(0.0, float(rest @ normal)) * normal
        slid = rim + rest
        q = rim if _inside(slid, discs) else slid
    if dist - float(np.hypot(*(w - q))) < STALL_FRACTION * min(step, dist):
        return None
    return q
