"""Sensor coverage maps: which of a safeguard's sensors see a worker standing where.

For every cell of a floor grid around the robot (default 5 cm) and every body heading (default
36, 10 degrees apart), the worker's body (standing, arms hanging) is placed there and the
safeguard's sensors are read; a sensor *sees the worker* when the safeguard's own
:class:`~fenceless.safety.perception.foreground.ForegroundFilter` (its sensors, its background
margin, its run length) returns at least one foreground ray or echo of it. The count of a cell
is the MINIMUM over the headings the body can stand in: a cell counts as seen only if it is
seen at every heading at which the body fits (a person facing the worst way, or side-stepping
into a shadow); ``seen_fraction`` is the share of those headings with at least one sensor
seeing.

The region of the areas is the disc around the J1 axis out to the largest field of the
safeguards that can run on the layout (:mod:`fenceless.experiments.coverage.fields`: zones'
protective field, ssm's full-speed separation, ...) plus ``region_margin_m`` (1 m), and at least
the envelope plus that margin; the map itself (the cells computed, for the picture) is that disc
widened by ``map_margin_m``.

Choices, all deterministic:

* **Noise-free sensors, the real background.** Each sensor of the cell is re-made as a
  :class:`fenceless.cell.sensors.sim.AnalyticSensorSim` with the same pose, beam and static
  background (the fixtures and the robot's static parts: pedestal and base) but ``noise_std =
  dropout = 0``; the empty-cell reference is its static reading. So first-echo masking is in
  place: a nearest-echo ranger whose beam holds a fixture at range e sees nobody farther than
  e minus the margin (``echo_masking`` in the summary). Real noise (1 cm) only blurs each edge by
  about one noise deviation (:mod:`fenceless.experiments.coverage.detection` measures with it).
  **Not modelled: the moving arm's links**, which the cell keeps out of every beam by design
  (scanners at 0.2 m, level ultrasonic beams below the lowest gripper point); a layout that
  puts a sensor where the arm passes needs the arm in the beams (a separate issue).
* **The body** is the worker URDF's boxes, read from PyBullet once at the origin; each
  placement's boxes are that reference moved rigidly (exactly what
  :meth:`fenceless.cell.cell.Cell.place_worker` gives; a test checks it). Headings whose body is
  the same set of boxes (the standing body is symmetric under a half turn) are computed once.
* **Standable**: a placement is not standable when the body overlaps a static obstacle (every
  fixture link with collision geometry except the floor; the robot's pedestal and base, not its
  2 cm floor plate, which counts as floor, nor its moving arm): PyBullet ``getClosestPoints``
  distance below ``-STAND_TOL_M``, asked only where a body box's AABB meets the obstacle's. A
  cell is standable when some heading is.
* **Fast, exact verdicts**: :meth:`~fenceless.experiments.coverage.probe.CoverageProbe.seen_many`
  (:mod:`fenceless.experiments.coverage.sight`: a compiled fan kernel for the scanners, the exact
  beam geometry for the rangers) gives the verdicts of the probe's reference
  :meth:`~fenceless.experiments.coverage.probe.CoverageProbe.seen` (the cell's sensor model and
  the safeguard's filter, one placement at a time; a test compares them), and a sensor is
  measured at a cell only if a circle of the body's horizontal radius there can reach one of its
  rays or its beam's wedge nearer than the threshold (exact culling).

The instrument is :class:`fenceless.experiments.coverage.probe.CoverageProbe`, the summary
:mod:`fenceless.experiments.coverage.summary`, the blind regions' outlines
:mod:`fenceless.experiments.coverage.regions`, the PNG :mod:`fenceless.experiments.coverage.plot`,
the command :mod:`fenceless.experiments.cli.coverage`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fenceless.cell.cell import Cell
from fenceless.cell.cellfile import CellSpec, load_cell
from fenceless.cell.config import CellConfig
from fenceless.cell.robot.program import VELOCITY_SCALE
from fenceless.cell.sensors.layout import Layout, default_layout
from fenceless.experiments.coverage.fields import Field, layout_fields
from fenceless.experiments.coverage.probe import CoverageProbe
from fenceless.experiments.errors import ScenarioError
from fenceless.safety.registry import SAFEGUARDS, safeguard_names

MIN_STEP_M = 0.01
MAX_STEP_M = 0.5
MAX_HEADINGS = 360
DEFAULT_HEADINGS = 36


@dataclass(frozen=True)
class CoverageConfig:
    """What to map.

    Attributes:
        safeguard: a registered safeguard name (its default settings select its sensors).
        layout: the sensor layout of the cell.
        step_m: grid step [m], in [0.01, 0.5].
        headings: body headings per cell (evenly spaced from 0 = facing +x), 1..360.
        region_margin_m: the area region is the disc of radius (largest field of the layout's
            safeguards, at least the envelope) + this [m] around J1.
        region_radius_m: the area region's radius instead [m] (None: as above).
        map_margin_m: the map (the cells computed, for the picture) is the region disc widened
            by this [m]; the areas count the region only.
        cycle_time_s: safety-cycle period given to the safeguard [s].
        velocity_scale: the program's speed (only the safeguard's stopping model sees it).
        cell: the cell (default: the built-in ``scara``).
    """

    safeguard: str = "zones"
    layout: Layout = field(default_factory=default_layout)
    step_m: float = 0.05
    headings: int = DEFAULT_HEADINGS
    region_margin_m: float = 1.0
    region_radius_m: float | None = None
    map_margin_m: float = 0.25
    cycle_time_s: float = 0.01
    velocity_scale: float = VELOCITY_SCALE
    cell: CellSpec = field(default_factory=load_cell)

    def __post_init__(self) -> None:
        if self.safeguard not in SAFEGUARDS:
            raise ScenarioError(
                f"--safeguard {self.safeguard!r}: unknown; valid choices: "
                f"{', '.join(safeguard_names())}"
            )
        step = self.step_m
        if isinstance(step, bool) or not (
            isinstance(step, int | float) and MIN_STEP_M <= step <= MAX_STEP_M
        ):
            raise ScenarioError(f"--step {step!r}: expected a grid step in [0.01, 0.5] m")
        h = self.headings
        if isinstance(h, bool) or not isinstance(h, int) or not 1 <= h <= MAX_HEADINGS:
            raise ScenarioError(f"--headings {h!r}: expected an integer in [1, {MAX_HEADINGS}]")
        for name in ("region_margin_m", "map_margin_m", "cycle_time_s"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v >= 0.0) or (name == "cycle_time_s" and v <= 0.0):
                raise ScenarioError(f"{name}={v!r}: expected a finite value >= 0 (cycle > 0)")
        r = self.region_radius_m
        if r is not None and not (math.isfinite(float(r)) and float(r) > 0.0):
            raise ScenarioError(f"region_radius_m={r!r}: expected None or a radius > 0 m")


@dataclass(frozen=True)
class CoverageMap:
    """A computed coverage map (grid arrays are (ny, nx), row = y index, column = x index).

    Attributes:
        config: what was mapped.
        x_m, y_m: cell centres [m], shapes (nx,), (ny,).
        mapped: cells computed (in the map disc); every other array is empty (-1, False, NaN)
            outside it, bool.
        standable: the body fits in some heading, bool.
        count_min: sensors seeing the body, minimum over standable headings (-1: not
            standable), int; count_max: the maximum.
        worst_heading: the index of a heading giving ``count_min`` (-1: not standable), int.
        counts_by_heading: sensors seeing the body per heading (-1: the body does not fit
            there), int16 (headings, ny, nx); layer_counts_by_heading: per layer, int16
            (layers, headings, ny, nx).
        seen_fraction: share of standable headings with >= 1 sensor seeing (NaN: not standable).
        sensor_seen: sensor sees the body at every standable heading, bool (sensors, ny, nx);
            sensor_seen_any: at some standable heading.
        layer_count_min: per layer, its own count_min, int (layers, ny, nx).
        sensor_names, layer_names: the safeguard's sensors and layers; layer_masks: which
            sensors each layer reads, bool (layers, sensors).
        region_center_m, region_radius_m: the area region (disc) [m]; envelope_radius_m: reach.
        fields: the fields of the safeguards that can run on the layout; fields_refused: the
            safeguards that cannot, with their reason.
        echo_masking: per nearest-echo sensor of the safeguard, its fixture echo and what it
            masks (``CoverageProbe.echo_masking``).
        sensor_layout: the cell's description of the safeguard's sensors (plain values).
        obstacles_xy: static obstacle footprints, each [xmin, ymin, xmax, ymax] [m].
        arm_swept: cells the arm's capsules cover in one program cycle (top view), bool.
        background_m: each sensor's empty-cell reference ranges [m]; ray_azimuths_rad: its
            rays' azimuths in the world [rad].
        runtime_s: wall time of the computation [s]; placements: sensed placements;
            distinct_headings: headings computed (the others repeat a computed body).
    """

    config: CoverageConfig
    x_m: np.ndarray
    y_m: np.ndarray
    mapped: np.ndarray
    standable: np.ndarray
    count_min: np.ndarray
    count_max: np.ndarray
    worst_heading: np.ndarray
    counts_by_heading: np.ndarray
    layer_counts_by_heading: np.ndarray
    seen_fraction: np.ndarray
    sensor_seen: np.ndarray
    sensor_seen_any: np.ndarray
    layer_count_min: np.ndarray
    sensor_names: tuple[str, ...]
    layer_names: tuple[str, ...]
    layer_masks: np.ndarray
    region_center_m: tuple[float, float]
    region_radius_m: float
    envelope_radius_m: float
    fields: tuple[Field, ...]
    fields_refused: Mapping[str, str]
    echo_masking: Mapping[str, Mapping[str, Any]]
    sensor_layout: tuple[Mapping[str, Any], ...]
    obstacles_xy: tuple[np.ndarray, ...]
    arm_swept: np.ndarray
    background_m: Mapping[str, np.ndarray]
    ray_azimuths_rad: Mapping[str, np.ndarray]
    runtime_s: float
    placements: int
    distinct_headings: int

    @property
    def in_region(self) -> np.ndarray:
        """Cells whose centre lies in the region disc, bool (ny, nx)."""
        return self.within(self.region_radius_m)

    def within(self, radius_m: float) -> np.ndarray:
        """Cells whose centre lies within ``radius_m`` of the region's centre, bool (ny, nx)."""
        X, Y = np.meshgrid(self.x_m, self.y_m)
        cx, cy = self.region_center_m
        return np.hypot(X - cx, Y - cy) <= radius_m + 1e-9


def grid_axes(half_width_m: float, step_m: float) -> np.ndarray:
    """Cell centres ``k * step`` [m] covering [-half_width, half_width], shape (2n + 1,)."""
    n = math.ceil(half_width_m / step_m - 1e-9)
    return np.arange(-n, n + 1) * step_m


def region_radius(config: CoverageConfig, envelope_m: float, fields: list[Field]) -> float:
    """The area region's radius [m]: the config's, or (the largest field, at least the
    envelope) + the margin."""
    if config.region_radius_m is not None:
        return float(config.region_radius_m)
    return max([envelope_m, *(f.radius_m for f in fields)]) + config.region_margin_m


def _sense(
    probe: CoverageProbe, pts: np.ndarray, headings: np.ndarray
) -> tuple[np.ndarray, np.ndarray, int, int]:
    """Per cell and heading: the body fits, bool (cells, headings); which sensors see it, bool
    (cells, headings, sensors); the placements sensed; the headings computed."""
    n_cells, n_s, n_h = pts.shape[0], len(probe.sensor_names), headings.size
    cand = probe.candidates(pts)
    near = probe.near_obstacles(pts)
    test_fit = near.any(axis=1)
    fits = np.ones((n_cells, n_h), dtype=bool)
    seen = np.zeros((n_cells, n_h, n_s), dtype=bool)
    done: dict[frozenset[Any], int] = {}
    placements = 0
    for k, h in enumerate(headings):
        key = probe.body_key(float(h))
        if key in done:
            fits[:, k], seen[:, k] = fits[:, done[key]], seen[:, done[key]]
            continue
        done[key] = k
        fits[test_fit, k] = probe.standable_many(pts[test_fit], float(h), near[test_fit])
        todo = fits[:, k] & cand.any(axis=1)
        seen[todo, k] = probe.seen_many(pts[todo], float(h), cand[todo])
        placements += int(todo.sum())
    probe.park()
    return fits, seen, placements, len(done)


def compute_coverage(config: CoverageConfig, probe: CoverageProbe | None = None) -> CoverageMap:
    """Map the safeguard's sensor coverage (module docstring); builds its own cell unless a
    ``probe`` (for the same layout and safeguard) is given."""
    if probe is None:
        cell_config = CellConfig(
            layout=config.layout, velocity_scale=config.velocity_scale, cell=config.cell
        )
        with Cell(cell_config) as cell:
            probe = CoverageProbe(cell, config.safeguard, config.cycle_time_s)
            return compute_coverage(config, probe)
    t0 = time.perf_counter()
    cell = probe.cell
    center = probe.safeguard.context.axis_xy_m
    fields, refused = layout_fields(probe.safeguard.context)
    region_r = region_radius(config, float(cell.envelope_radius), fields)
    map_r = region_r + config.map_margin_m
    xs = grid_axes(map_r, config.step_m)
    X, Y = np.meshgrid(xs, xs)
    mapped = np.hypot(X - center[0], Y - center[1]) <= map_r + 1e-9
    pts = np.stack([X[mapped], Y[mapped]], axis=1)
    headings = 2.0 * math.pi * np.arange(config.headings) / config.headings
    fits, seen, placements, distinct = _sense(probe, pts, headings)
    stand: np.ndarray = np.asarray(fits.any(axis=1))
    counts = seen.sum(axis=2)
    big = np.iinfo(np.int64).max
    layer_counts = np.einsum("chs,ls->lch", seen.astype(np.int64), probe.layer_masks.astype(int))
    masked = np.where(fits, counts, big)

    def grid(values: np.ndarray, fill: float | bool, dtype: Any) -> np.ndarray:
        """Mapped-cell values (N, ...) onto the grid, (..., ny, nx)."""
        values = np.moveaxis(values, 0, -1)
        out = np.full((*values.shape[:-1], *X.shape), fill, dtype=dtype)
        out[..., mapped] = values
        return out

    return CoverageMap(
        config=config,
        x_m=xs,
        y_m=xs.copy(),
        mapped=mapped,
        standable=grid(stand, False, bool),
        count_min=grid(np.where(stand, masked.min(axis=1), -1), -1, int),
        count_max=grid(np.where(stand, np.where(fits, counts, -1).max(axis=1), -1), -1, int),
        worst_heading=grid(np.where(stand, masked.argmin(axis=1), -1), -1, int),
        counts_by_heading=grid(np.where(fits, counts, -1), -1, np.int16),
        layer_counts_by_heading=grid(
            np.where(fits[None], layer_counts, -1).transpose(1, 0, 2), -1, np.int16
        ),
        seen_fraction=grid(
            np.where(stand, ((counts >= 1) & fits).sum(1) / np.maximum(fits.sum(1), 1), np.nan),
            np.nan,
            float,
        ),
        sensor_seen=grid(
            np.asarray(np.where(fits[..., None], seen, True).all(1)) & stand[:, None], False, bool
        ),
        sensor_seen_any=grid(np.asarray((seen & fits[..., None]).any(axis=1)), False, bool),
        layer_count_min=grid(
            np.where(stand[:, None], np.where(fits[None], layer_counts, big).min(2).T, -1), -1, int
        ),
        sensor_names=probe.sensor_names,
        layer_names=tuple(n for n, _ in probe.layers),
        layer_masks=probe.layer_masks,
        region_center_m=(float(center[0]), float(center[1])),
        region_radius_m=float(region_r),
        envelope_radius_m=float(cell.envelope_radius),
        fields=tuple(fields),
        fields_refused=dict(refused),
        echo_masking=probe.echo_masking(),
        sensor_layout=tuple(d for d in cell.sensor_layout() if d["name"] in probe.sensor_names),
        obstacles_xy=tuple(probe.obstacle_boxes_xy()),
        arm_swept=probe.arm_swept(np.stack([X.ravel(), Y.ravel()], 1)).reshape(X.shape),
        background_m={n: probe.background[n] for n in probe.sensor_names},
        ray_azimuths_rad={
            s.name: np.arctan2(*s.spec.ray_directions_in_world[:, 1::-1].T) for s in probe.sims
        },
        runtime_s=time.perf_counter() - t0,
        placements=placements,
        distinct_headings=distinct,
    )
