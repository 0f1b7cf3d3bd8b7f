"""Detection rates measured in the real cell: per sensor and distance band, the share of person
placements in its field of view that the safeguard's own filter sees.

The setting is the cell an episode runs in, not an empty room: the fixtures and the robot's
pedestal and base in place (the moving arm is in no beam by the layout's design), each sensor
with its noise (1 cm; a fresh seeded draw per reading), the empty-cell reference recorded as an
episode records it (the per-range median of ``BACKGROUND_SWEEPS`` noisy sweeps with nobody in the
cell), and the safeguard built on that reference: a sensor *detects* a placement when the filter
of the safeguard's layer that reads it returns a foreground ray or echo of that sensor. A reading
the filter rejects as a fault counts apart (``faults``; the safeguards stop on it).

Placements: for each sensor and band ``[k b, (k + 1) b)`` of horizontal distance from the sensor
to the person's feet point (out to the sensor's range), ``positions_per_band`` positions drawn
uniformly over the band's part of the sensor's horizontal field of view (area-uniform), each at
``headings_per_position`` evenly spaced body headings from a random start; a placement where the
body does not fit (a fixture, the pedestal, off the 8 x 8 m floor) is redrawn, up to
``MAX_DRAWS`` times the wanted count. Every draw comes from one seeded generator per sensor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fenceless.cell.cell import Cell
from fenceless.cell.cellfile import CellSpec, load_cell
from fenceless.cell.config import CellConfig
from fenceless.cell.robot.program import VELOCITY_SCALE
from fenceless.cell.sensors.beam_shapes import OrientedBoxes
from fenceless.cell.sensors.layout import Layout, default_layout
from fenceless.cell.sensors.sim import AnalyticSensorSim, record_background
from fenceless.experiments.coverage.probe import CoverageProbe, safeguard_layers
from fenceless.experiments.errors import ScenarioError
from fenceless.safety.perception.foreground import ForegroundFilter
from fenceless.safety.registry import make_safeguard
from fenceless.safety.sensing import SensorReading, SensorSpec

BACKGROUND_SWEEPS = 10
"""Noisy sweeps of the empty-cell reference (what ``Cell.record_background`` takes)."""

MAX_DRAWS = 20
"""Draws per wanted placement before a band is reported with fewer placements."""

FLOOR_HALF_M = 4.0
"""The fixtures URDF's floor is 8 x 8 m around J1: a body's feet stay inside it."""


@dataclass(frozen=True)
class DetectionConfig:
    """What to measure.

    Attributes:
        safeguard: whose sensors and filters (``predictive_zones`` reads every sensor of the
            default layout, each with its own layer's filter).
        layout: the cell's sensor layout.
        band_m: width of the distance bands [m].
        positions_per_band: positions drawn per sensor and band.
        headings_per_position: body headings per position.
        seed: the generator's seed.
        cycle_time_s: the safety cycle given to the safeguard [s].
        velocity_scale: the program's speed (the safeguard's stopping model).
        cell: the cell (default: the built-in ``scara``).
    """

    safeguard: str = "predictive_zones"
    layout: Layout = field(default_factory=default_layout)
    band_m: float = 0.5
    positions_per_band: int = 50
    headings_per_position: int = 4
    seed: int = 0
    cycle_time_s: float = 0.01
    velocity_scale: float = VELOCITY_SCALE
    cell: CellSpec = field(default_factory=load_cell)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.band_m) and 0.05 <= self.band_m <= 2.0):
            raise ScenarioError(f"band_m={self.band_m!r}: expected a band width in [0.05, 2] m")
        for name, hi in (("positions_per_band", 10_000), ("headings_per_position", 36)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= hi:
                raise ScenarioError(f"--{name.replace('_', '-')} {v!r}: expected 1..{hi}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ScenarioError(f"--seed {self.seed!r}: expected an integer >= 0")


class _RealSensors:
    """The cell's sensors with their noise, a noisy empty-cell reference and the safeguard's
    layer filters built on it (an episode's set-up), and the body they look at."""

    def __init__(self, cell: Cell, config: DetectionConfig, names: tuple[str, ...]) -> None:
        self.boxes: OrientedBoxes | None = None
        rng = np.random.default_rng(np.random.SeedSequence(config.seed).spawn(1)[0])
        self.sims: dict[str, AnalyticSensorSim] = {}
        for sim, r in zip(cell.sensors, rng.spawn(len(cell.sensors)), strict=True):
            if not isinstance(sim, AnalyticSensorSim):
                raise ScenarioError("detection rates need the cell's analytic sensor model")
            self.sims[sim.name] = AnalyticSensorSim(
                sim.spec, cell.world, r, sim.static_ranges, lambda: self.boxes
            )
        background = record_background(self.sims.values(), n_sweeps=BACKGROUND_SWEEPS)
        context = cell.safeguard_context(background, config.cycle_time_s)
        layers = safeguard_layers(make_safeguard(config.safeguard, context))
        self.filter: dict[str, ForegroundFilter] = {}
        for name in names:
            self.filter[name] = next(f for _, f in layers if name in f.sensor_names)
        self._empty = {
            n: SensorReading(n, 0.0, np.asarray(background[n])) for n in self.sims
        }  # what the filter's other sensors read: nobody there

    def reference(self, name: str) -> float | None:
        """A nearest-echo sensor's empty-cell reference [m] (its fixture echo; None: none or
        not a nearest-echo sensor)."""
        r = self._empty[name].ranges
        single = self.sims[name].spec.nearest_echo and math.isfinite(float(r[0]))
        return round(float(r[0]), 4) if single else None

    def detects(self, name: str, boxes: OrientedBoxes) -> tuple[bool, bool]:
        """(detected, fault) of sensor ``name`` reading the body ``boxes`` once."""
        self.boxes = boxes
        reading = self.sims[name].measure(0.0)
        self.boxes = None
        filt = self.filter[name]
        readings = {n: self._empty[n] for n in filt.sensor_names}
        readings[name] = reading
        seen = filt(0.0, readings)
        k = filt.sensor_names.index(name)
        fault = any(f.sensor == name for f in seen.faults)
        return bool((seen.sensor_index == k).any()), fault


def _field_half_angle(spec: SensorSpec) -> float:
    """Half the sensor's horizontal field of view [rad] (a beam's azimuth half angle, a fan's
    spread of ray azimuths about its boresight)."""
    if spec.beam_half_angles_rad is not None:
        return float(spec.beam_half_angles_rad[0])
    az = np.arctan2(spec.ray_directions_in_world[:, 1], spec.ray_directions_in_world[:, 0])
    return float(np.abs((az - _boresight(spec) + math.pi) % (2 * math.pi) - math.pi).max())


def _boresight(spec: SensorSpec) -> float:
    """The sensor's boresight azimuth in the world [rad]."""
    R = spec.R_world_sensor
    bore = spec.ray_directions_in_world.mean(axis=0) if R is None else R[:, 0]
    return math.atan2(float(bore[1]), float(bore[0]))


def _band(
    probe: CoverageProbe,
    spec: SensorSpec,
    lo: float,
    hi: float,
    config: DetectionConfig,
    rng: np.random.Generator,
) -> list[tuple[np.ndarray, float]]:
    """Standable placements (feet point [m], heading [rad]) in one band of one sensor."""
    want = config.positions_per_band * config.headings_per_position
    half, bore = _field_half_angle(spec), _boresight(spec)
    limit = FLOOR_HALF_M - probe.body_radius_m
    out: list[tuple[np.ndarray, float]] = []
    for _ in range(MAX_DRAWS * config.positions_per_band):
        if len(out) >= want:
            break
        d = math.sqrt(rng.uniform(lo * lo, hi * hi))
        a = bore + rng.uniform(-half, half)
        xy = spec.position_in_world[:2] + d * np.array([math.cos(a), math.sin(a)])
        h0 = rng.uniform(0.0, 2.0 * math.pi)
        if max(abs(xy[0]), abs(xy[1])) > limit:
            continue
        near = probe.near_obstacles(xy)
        for k in range(config.headings_per_position):
            h = h0 + 2.0 * math.pi * k / config.headings_per_position
            if probe.standable_many(xy, h, near)[0] and len(out) < want:
                out.append((xy, h))
    return out


def detection_rates(config: DetectionConfig) -> dict[str, Any]:
    """Measure (module docstring); plain JSON-able values: the setting, and per sensor its kind,
    range, filter margin, empty-cell reference (a nearest-echo sensor's fixture echo) and per band
    ``from_m``, ``to_m``, ``placements``, ``detected``, ``faults``, ``rate``."""
    cell_config = CellConfig(
        layout=config.layout, velocity_scale=config.velocity_scale, cell=config.cell
    )
    with Cell(cell_config) as cell:
        probe = CoverageProbe(cell, config.safeguard, config.cycle_time_s)
        real = _RealSensors(cell, config, probe.sensor_names)
        seeds = np.random.SeedSequence(config.seed).spawn(1 + len(probe.sensor_names))[1:]
        sensors: dict[str, Any] = {}
        for name, seq in zip(probe.sensor_names, seeds, strict=True):
            spec = real.sims[name].spec
            rng = np.random.default_rng(seq)
            bands = []
            n_bands = math.ceil(spec.max_range / config.band_m - 1e-9)
            for k in range(n_bands):
                lo, hi = k * config.band_m, min((k + 1) * config.band_m, spec.max_range)
                placed = _band(probe, spec, lo, hi, config, rng)
                hits = faults = 0
                for xy, h in placed:
                    seen, fault = real.detects(name, probe.body_boxes(xy, h))
                    hits += seen
                    faults += fault
                n = len(placed)
                bands.append(
                    {
                        "from_m": round(lo, 6),
                        "to_m": round(hi, 6),
                        "placements": n,
                        "detected": hits,
                        "faults": faults,
                        "rate": round(hits / n, 4) if n else None,
                    }
                )
            sensors[name] = {
                "kind": spec.kind,
                "max_range_m": spec.max_range,
                "margin_m": real.filter[name].margin_m,
                "reference_m": real.reference(name),
                "bands": bands,
            }
        probe.park()
    return {
        "safeguard": config.safeguard,
        "layout": config.layout.name,
        "band_m": config.band_m,
        "positions_per_band": config.positions_per_band,
        "headings_per_position": config.headings_per_position,
        "seed": config.seed,
        "setting": (
            "the real cell: fixtures and the robot's pedestal and base in place (the moving arm "
            "is in no beam by design), sensor noise on, the empty-cell reference the median of "
            f"{BACKGROUND_SWEEPS} noisy sweeps, each sensor judged by the filter of the "
            f"{config.safeguard} layer that reads it; distance = sensor to the person's feet "
            "point, horizontally; placements inside the sensor's horizontal field of view"
        ),
        "sensors": sensors,
    }
