"""Simulated range sensors: rays cast with ``rayTestBatch``, then noise and dropout.

A range sensor does not know what it hit: it gives ranges [m] only, ``inf`` when no echo comes
back within ``max_range`` and ``nan`` when the reading is missing (dropout). :class:`RangeSensorSim`
fires a sensor (a :class:`~fenceless.safety.sensing.SensorSpec`) on its own fixed schedule;
:func:`sense_many` fires all due sensors of a world with a single ``rayTestBatch`` call;
:func:`record_background` takes the empty-cell reference a safeguard compares against (the
static scene: the robot's moving links left out);
:class:`OracleSensorSim` (ablation only) sees the worker alone.

Ray-test caveats (Bullet): a ray that starts inside a body does not see that body (a worker
standing on the sensor gives no echo from it). With pybullet 3.2.7 a base or joint reset is seen
by the next ray test at once, but the project's rule holds: step once (or call
``performCollisionDetection``) after building the scene and before the first sensing, so no ray
test sees stale bounding boxes. Cost is per ray and depends on what is hit: rays that hit URDF
cylinders (loaded as convex hulls) cost several times more than rays hitting boxes or nothing.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from fenceless.cell.errors import CellError
from fenceless.cell.sensors.beam_geometry import nearest_range_in_beam, ray_box_ranges, warm_up
from fenceless.cell.sensors.beam_shapes import Beam, OrientedBoxes
from fenceless.cell.sensors.robot_solids import Solids
from fenceless.cell.sensors.robot_solids import warm_up as warm_up_solids
from fenceless.cell.sensors.static_scene import MovingLinks, cast_past
from fenceless.cell.sim.bullet import RayHit
from fenceless.cell.sim.world import World
from fenceless.safety.sensing import SensorReading, SensorSpec

SCHEDULE_TOL_S = 1e-9
"""Tolerance on due times [s] (so ``k / rate`` rounding never skips an update)."""


@dataclass(frozen=True)
class _Rays:
    """A sensor's rays for ``rayTestBatch`` (world frame, [m]), as lists of [x, y, z].

    Plain lists, not arrays: pybullet parses a list of lists about 1.5x faster than an array.
    """

    ray_from: list[list[float]]
    ray_to: list[list[float]]


class RangeSensorSim:
    """One simulated range sensor in a world, firing on a fixed schedule.

    Updates are due at ``phase_s + k / spec.rate_hz`` (k = 0, 1, ...). :meth:`maybe_update` at
    time ``t`` measures if an update is due at or before ``t`` and then skips to the first due
    time after ``t`` (no catch-up bursts when called coarsely). A measurement casts the
    sensor's rays, turns hit fractions into ranges (no hit → ``inf``; closer than ``min_range`` →
    ``min_range``), reduces a cone to its nearest echo for an ultrasonic sensor, then adds
    Gaussian noise (``noise_std``; finite ranges only, clipped to ``[min_range, max_range]``) and
    dropout (each reported range is NaN with probability ``dropout``). Every update draws the same
    number of random numbers from ``rng`` whatever the scene, so the same seed gives the same
    readings and the noise sequence does not depend on what is hit.

    Args:
        spec: the sensor.
        world: the world whose collision shapes the rays see.
        rng: seeded generator for noise and dropout (owned by this sensor from now on).
        phase_s: time of the first update [s], >= 0 (stagger sensors of equal rate with it).
        moving: the robot's moving links (the rays see them where the cell last put them; an
            empty-cell reference is recorded without them, :meth:`measure`), or None.
    """

    def __init__(
        self,
        spec: SensorSpec,
        world: World,
        rng: np.random.Generator,
        phase_s: float = 0.0,
        moving: MovingLinks | None = None,
    ) -> None:
        if not isinstance(spec, SensorSpec):
            raise CellError(
                f"spec is a {type(spec).__name__}: expected a fenceless.safety.base.SensorSpec"
            )
        if not isinstance(rng, np.random.Generator):
            raise CellError(
                f"sensor {spec.name!r}: rng is a {type(rng).__name__}, expected a seeded "
                "numpy.random.Generator"
            )
        if not (math.isfinite(phase_s) and phase_s >= 0.0):
            raise CellError(f"sensor {spec.name!r}: phase_s={phase_s!r}, expected >= 0")
        if spec.n_rays > int(world.client.MAX_RAY_INTERSECTION_BATCH_SIZE):
            raise CellError(
                f"sensor {spec.name!r}: {spec.n_rays} rays, expected at most "
                f"{world.client.MAX_RAY_INTERSECTION_BATCH_SIZE} (one rayTestBatch)"
            )
        self.spec = spec
        self.world = world
        self.rng = rng
        self.moving = moving
        self.phase_s = float(phase_s)
        self.period_s = 1.0 / spec.rate_hz
        self._next_k = 0
        origin = np.broadcast_to(spec.position_in_world, (spec.n_rays, 3))
        self._rays = _Rays(
            ray_from=origin.tolist(),
            ray_to=(origin + spec.max_range * spec.ray_directions_in_world).tolist(),
        )
        self.last_reading: SensorReading | None = None

    @property
    def name(self) -> str:
        """The sensor's name."""
        return self.spec.name

    @property
    def next_due(self) -> float:
        """Time of the next scheduled update [s]."""
        return self.phase_s + self._next_k * self.period_s

    def is_due(self, t: float) -> bool:
        """Whether an update is due at or before ``t`` [s]."""
        return t + SCHEDULE_TOL_S >= self.next_due

    def _advance(self, t: float) -> None:
        k = math.floor((t + SCHEDULE_TOL_S - self.phase_s) / self.period_s) + 1
        self._next_k = max(self._next_k + 1, k)

    def maybe_update(self, t: float) -> SensorReading | None:
        """Measure now if an update is due at or before ``t`` [s]; else ``None``."""
        if not self.is_due(t):
            return None
        self._advance(t)
        return self.measure(t)

    def measure(self, t: float, robot: bool = True) -> SensorReading:
        """Measure now, off schedule (e.g. for the background), stamped ``t`` [s]; without the
        robot's moving links when ``robot`` is False (an empty-cell reference)."""
        if robot or self.moving is None:
            hits = self.world.client.rayTestBatch(self._rays.ray_from, self._rays.ray_to)
        else:
            hits = cast_past(self.world, self._rays.ray_from, self._rays.ray_to, self.moving)
        return self._reading_from_hits(t, hits)

    def _reading_from_hits(self, t: float, hits: Sequence[tuple]) -> SensorReading:
        spec = self.spec
        n = len(hits)
        body = np.fromiter((h[RayHit.BODY] for h in hits), dtype=np.int64, count=n)
        fraction = np.fromiter((h[RayHit.FRACTION] for h in hits), dtype=float, count=n)
        ray_ranges = np.where((body >= 0) & (fraction < 1.0), fraction * spec.max_range, math.inf)
        ranges = self.process(ray_ranges)
        reading = SensorReading(sensor=spec.name, t=float(t), ranges=ranges)
        self.last_reading = reading
        return reading

    def process(self, ray_ranges: np.ndarray) -> np.ndarray:
        """Turn exact per-ray ranges [m], shape (n_rays,), into a reading, shape (n_ranges,).

        Applies ``min_range``, the nearest-echo reduction, noise and dropout; draws
        from ``rng`` (``n_ranges`` normals if ``noise_std > 0``, ``n_ranges`` uniforms if
        ``dropout > 0``).
        """
        spec = self.spec
        r = np.asarray(ray_ranges, dtype=float)
        if r.shape != (spec.n_rays,):
            raise CellError(
                f"sensor {spec.name!r}: ray ranges have shape {r.shape}, expected ({spec.n_rays},)"
            )
        r = np.where(r < spec.min_range, spec.min_range, r)
        r = np.where(r > spec.max_range, math.inf, r)
        if spec.nearest_echo:
            r = np.array([r.min()])
        return self._noise_and_dropout(r)

    def _noise_and_dropout(self, r: np.ndarray) -> np.ndarray:
        """Gaussian noise on finite ranges (clipped to the range limits), then dropout NaNs;
        draws ``len(r)`` normals and/or uniforms whatever the ranges."""
        spec = self.spec
        n = r.shape[0]
        if n == 1:  # one range (a nearest echo): the same draws, on a float
            x = float(r[0])
            if spec.noise_std > 0.0:
                e = float(self.rng.normal(0.0, spec.noise_std, 1)[0])
                if math.isfinite(x):
                    x = min(max(x + e, spec.min_range), spec.max_range)
            if spec.dropout > 0.0 and float(self.rng.random(1)[0]) < spec.dropout:
                x = math.nan
            return np.array([x])
        if spec.noise_std > 0.0:
            noise = self.rng.normal(0.0, spec.noise_std, n)
            finite = np.isfinite(r)
            r = np.where(finite, np.clip(r + noise, spec.min_range, spec.max_range), r)
        if spec.dropout > 0.0:
            r = np.where(self.rng.random(n) < spec.dropout, math.nan, r)
        return r


def next_due(sensors: Iterable[RangeSensorSim]) -> float:
    """The earliest next scheduled update of ``sensors`` [s] (inf: none); a sensor is due at
    ``t`` when ``t + SCHEDULE_TOL_S >= next_due``."""
    return min((s.next_due for s in sensors), default=math.inf)


def sense_many(
    sensors: Iterable[RangeSensorSim], t: float, num_threads: int = 1
) -> dict[str, SensorReading]:
    """Fire every due sensor at time ``t`` [s] with one ``rayTestBatch`` call per world.

    Gives exactly what each sensor's :meth:`RangeSensorSim.maybe_update` would give (same
    schedules, same random draws in the same order), but with one Python-C round trip for all
    rays (split into chunks of ``MAX_RAY_INTERSECTION_BATCH_SIZE`` if needed).

    Args:
        sensors: the sensors (unique names).
        t: current time [s].
        num_threads: Bullet threads for the batch (1 = deterministic single core).

    Returns:
        name -> reading for the sensors that fired.
    """
    sims = list(sensors)
    names = [s.name for s in sims]
    if len(set(names)) != len(names):
        raise CellError(f"sensor names {names} are not unique")
    due = [s for s in sims if s.is_due(t)]
    out: dict[str, SensorReading] = {}
    by_world: dict[int, list[RangeSensorSim]] = {}
    for s in due:
        if isinstance(s, AnalyticSensorSim):
            s._advance(t)
            out[s.name] = s.measure(t)
            continue
        by_world.setdefault(id(s.world), []).append(s)
    for group in by_world.values():
        c = group[0].world.client
        ray_from = [r for s in group for r in s._rays.ray_from]
        ray_to = [r for s in group for r in s._rays.ray_to]
        chunk = int(c.MAX_RAY_INTERSECTION_BATCH_SIZE)
        hits: list[tuple] = []
        for i in range(0, len(ray_from), chunk):
            hits.extend(
                c.rayTestBatch(
                    ray_from[i : i + chunk], ray_to[i : i + chunk], numThreads=num_threads
                )
            )
        i0 = 0
        for s in group:
            n = s.spec.n_rays
            s._advance(t)
            out[s.name] = s._reading_from_hits(t, hits[i0 : i0 + n])
            i0 += n
    return {name: out[name] for name in names if name in out}


def record_background(
    sensors: Iterable[RangeSensorSim], n_sweeps: int = 25, t: float = 0.0, robot: bool = False
) -> dict[str, np.ndarray]:
    """Empty-cell reference ranges: the per-range median over ``n_sweeps`` measurements.

    Run it with nobody in the cell. The reference holds the static scene: the robot's moving
    links are left out (``robot=False``, :mod:`fenceless.cell.sensors.static_scene`; a
    safeguard subtracts them by the robot's known pose), its fixed links stay. Each sensor measures
    ``n_sweeps`` times off schedule, with its own noise and dropout (as a real commissioning
    run would; this draws from each sensor's ``rng``). The median ignores dropouts (NaN); a
    range that never returned a valid reading stays NaN, one that mostly saw nothing is ``inf``.

    Returns:
        name -> reference ranges [m], shape (n_ranges,) (what ``SafeguardContext.background``
        holds).
    """
    if isinstance(n_sweeps, bool) or not isinstance(n_sweeps, int) or n_sweeps < 1:
        raise CellError(f"n_sweeps={n_sweeps!r}: expected an integer >= 1")
    out: dict[str, np.ndarray] = {}
    for s in sensors:
        if s.name in out:
            raise CellError(f"sensor name {s.name!r} appears twice")
        sweeps = np.stack([s.measure(t, robot).ranges for _ in range(n_sweeps)])
        valid = ~np.isnan(sweeps)
        med = np.full(sweeps.shape[1], math.nan)
        cols = np.flatnonzero(valid.any(axis=0))
        for j in cols:
            med[j] = float(np.median(sweeps[valid[:, j], j]))
        out[s.name] = med
    return out


class OracleSensorSim(RangeSensorSim):
    """Ablation only: a sensor that sees the workers alone (no fixtures), noise- and
    dropout-free when its spec says so (the cell builds oracle specs with no noise).

    Args:
        spec, world, rng: as :class:`RangeSensorSim`.
        worker_bodies: PyBullet body ids of the workers; hits on any other body read as no
            echo.
    """

    def __init__(
        self,
        spec: SensorSpec,
        world: World,
        rng: np.random.Generator,
        worker_bodies: Sequence[int],
    ) -> None:
        super().__init__(spec, world, rng)
        self._worker_bodies = set(worker_bodies)

    def _reading_from_hits(self, t: float, hits: Sequence[tuple]) -> SensorReading:
        kept = [h if h[RayHit.BODY] in self._worker_bodies else (-1, -1, 1.0, *h[3:]) for h in hits]
        return super()._reading_from_hits(t, kept)


class AnalyticSensorSim(RangeSensorSim):
    """A sensor that sees the workers and the robot's moving links from their geometry and
    the fixtures from a static ray background (the default of the cell).

    The workers are a handful of oriented boxes (:meth:`fenceless.cell.people.body.WorkerBody.
    collision_boxes`); the moving links are their collision primitives at the robot's joints of
    the firing (:class:`~fenceless.cell.sensors.robot_solids.Solids`: boxes, cylinders, balls,
    exactly). A nearest-echo sensor's reading is the smallest of its static background (the
    nearest fixture echo anywhere in the beam, from a dense PyBullet ray grid cast once, the
    moving links ignored: :func:`~fenceless.cell.sensors.static_scene.static_ranges`), the exact
    nearest point of the workers inside its beam
    (:func:`fenceless.cell.sensors.beam_geometry.nearest_range_in_beam`: a worker inside the
    beam is never missed between rays) and that of the moving links; a scanner's is, per beam,
    the smallest of the static ray range and the beam's exact hits on the workers and the links
    (:func:`fenceless.cell.sensors.beam_geometry.ray_box_ranges`, :meth:`Solids.ray_ranges`):
    the first echo. Then ``min_range``, noise and dropout as for :class:`RangeSensorSim` (the
    same random draws).

    Args:
        spec, world, rng, phase_s: as :class:`RangeSensorSim`.
        static_ranges: the background without workers and moving links [m]: shape (1,) for a
            nearest-echo sensor (the nearest fixture echo in the beam), (n_rays,) otherwise;
            ``inf`` = none.
        boxes: gives the workers' boxes now (cached per step by the cell), or None for none.
        links: gives the moving links' primitives now (cached per step by the cell), or None
            for none; None (the default): a sensor that never sees the robot.
    """

    def __init__(
        self,
        spec: SensorSpec,
        world: World,
        rng: np.random.Generator,
        static_ranges: np.ndarray,
        boxes: Callable[[], OrientedBoxes | None],
        phase_s: float = 0.0,
        links: Callable[[], Solids | None] | None = None,
    ) -> None:
        super().__init__(spec, world, rng, phase_s)
        static = np.asarray(static_ranges, dtype=float)
        if static.shape != (spec.n_ranges,):
            raise CellError(
                f"sensor {spec.name!r}: static ranges shape {static.shape}, "
                f"expected ({spec.n_ranges},)"
            )
        static.setflags(write=False)
        warm_up()  # the geometry kernels compiled or loaded now, not in the first step
        if links is not None:
            warm_up_solids()
        self.static_ranges = static
        self._static_echo = float(static[0]) if spec.nearest_echo else math.inf
        self._boxes = boxes
        self._links = links
        self.sees_robot = links is not None
        """Whether the moving links are cast at every firing."""
        self.beam: Beam | None = None
        if spec.nearest_echo:
            if spec.R_world_sensor is None or spec.beam_half_angles_rad is None:
                raise CellError(
                    f"sensor {spec.name!r}: a nearest-echo sensor needs R_world_sensor and "
                    "beam_half_angles_rad for the analytic model"
                )
            az, el = spec.beam_half_angles_rad
            self.beam = Beam(spec.position_in_world, spec.R_world_sensor, az, el, spec.max_range)

    def measure(self, t: float, robot: bool = True) -> SensorReading:
        """Measure now, stamped ``t`` [s]; without the moving links when ``robot`` is False."""
        spec = self.spec
        boxes = self._boxes()
        links = self._links() if robot and self._links is not None else None
        if self.beam is not None:
            w = math.inf if boxes is None else nearest_range_in_beam(self.beam, boxes)
            if links is not None:
                w = min(w, links.nearest_range(self.beam))
            x = min(self._static_echo, w)
            # min_range / max_range as below, on one float
            x = spec.min_range if x < spec.min_range else (math.inf if x > spec.max_range else x)
            reading = SensorReading(
                sensor=spec.name, t=float(t), ranges=self._noise_and_dropout(np.array([x]))
            )
            self.last_reading = reading
            return reading
        origin, dirs = spec.position_in_world, spec.ray_directions_in_world
        if boxes is None:
            r = self.static_ranges.copy()
        else:
            w_rays = ray_box_ranges(origin, dirs, boxes, spec.max_range)
            r = np.minimum(self.static_ranges, w_rays)
        if links is not None:
            r = np.minimum(r, links.ray_ranges(origin, dirs, spec.max_range))
        r = np.where(r < spec.min_range, spec.min_range, r)
        r = np.where(r > spec.max_range, math.inf, r)
        reading = SensorReading(sensor=spec.name, t=float(t), ranges=self._noise_and_dropout(r))
        self.last_reading = reading
        return reading
