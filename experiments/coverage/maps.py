"""Sensor coverage maps: which of a safeguard's sensors see a worker standing where.

For every cell of a floor grid around the robot (default 5 cm) and several headings, the
worker's body (standing, arms hanging) is placed there and the safeguard's sensors are read; a
sensor *sees the worker* when the safeguard's own
:class:`~fenceless.safety.perception.foreground.ForegroundFilter` (its sensors, its background
margin) returns at least one foreground ray or echo of it. The
count of a cell is the MINIMUM over the headings the body can stand in (conservative: a person
facing the worst way); ``seen_fraction`` is the share of those headings with at least one
sensor seeing.

Choices, all deterministic:

* **Noise-free sensors.** Each sensor of the cell is re-made as a
  :class:`fenceless.cell.sensors.sim.AnalyticSensorSim` with the same pose, beam and static fixture
  background but ``noise_std = dropout = 0``; the empty-cell reference is its static reading.
  The map is then the sensor geometry itself: a sensor sees the worker exactly when the body's
  nearest point in its ray or beam is nearer than the reference minus the margin. Real noise
  (1 cm) only blurs that edge by about one noise deviation; dropouts are transient faults that
  the safeguards treat as faults, not as "nobody there".
* **The body** is the worker URDF's boxes, read from PyBullet once at the origin; each
  placement's boxes are that reference moved rigidly (exactly what
  :meth:`fenceless.cell.cell.Cell.place_worker` gives; a test checks it). The PyBullet body itself
  is placed only for the standability test.
* **Standable**: a placement is not standable when the body overlaps a static obstacle (every
  fixture link with collision geometry except the floor; the robot's pedestal and base, not its
  2 cm floor plate, which counts as floor, nor its moving arm): PyBullet ``getClosestPoints``
  distance below ``-STAND_TOL_M``. A cell is standable when some heading is.
* **Culling** (exact, for speed): a sensor is measured at a cell only if a circle of the body's
  horizontal radius there can reach one of its rays or its beam's wedge nearer than the
  threshold; any other sensor reads its empty-cell reference, which gives the same verdict.

The region of the areas is the disc of radius ``envelope radius + region_margin_m`` around the
J1 axis; the map itself (the cells computed, for the picture) is that disc widened by
``map_margin_m``. The instrument is :class:`fenceless.experiments.coverage.probe.CoverageProbe`, the
blind regions' outlines come from :mod:`fenceless.experiments.coverage.regions`, the PNG from
:mod:`fenceless.experiments.coverage.plot`, the command from
:mod:`fenceless.experiments.cli.coverage`.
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
from fenceless.cell.sensors.layout import Layout
from fenceless.experiments.coverage.probe import STAND_TOL_M, CoverageProbe
from fenceless.experiments.coverage.regions import blind_regions
from fenceless.experiments.errors import ScenarioError
from fenceless.safety.registry import SAFEGUARDS, safeguard_names

MIN_STEP_M = 0.01
MAX_STEP_M = 0.5
MAX_HEADINGS = 36


@dataclass(frozen=True)
class CoverageConfig:
    """What to map.

    Attributes:
        safeguard: a registered safeguard name (its default settings select its sensors).
        layout: the sensor layout of the cell.
        step_m: grid step [m], in [0.01, 0.5].
        headings: body headings per cell (evenly spaced from 0 = facing +x), 1..36.
        region_margin_m: the area region is the disc of radius reach + this [m] around J1.
        map_margin_m: the map (the cells computed, for the picture) is the region disc widened
            by this [m]; the areas count the region only.
        cycle_time_s: safety-cycle period given to the safeguard [s].
        velocity_scale: the program's speed (only the safeguard's stopping model sees it).
        cell: the cell (default: the built-in ``scara``).
    """

    safeguard: str = "zones"
    layout: Layout = field(default_factory=Layout)
    step_m: float = 0.05
    headings: int = 4
    region_margin_m: float = 1.0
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
        seen_fraction: share of standable headings with >= 1 sensor seeing (NaN: not standable).
        sensor_seen: sensor sees the body at every standable heading, bool (sensors, ny, nx);
            sensor_seen_any: at some standable heading.
        layer_count_min: per layer, its own count_min, int (layers, ny, nx).
        sensor_names, layer_names: the safeguard's sensors and layers; layer_masks: which
            sensors each layer reads, bool (layers, sensors).
        region_center_m, region_radius_m: the area region (disc) [m]; envelope_radius_m: reach.
        sensor_layout: the cell's description of the safeguard's sensors (plain values).
        obstacles_xy: static obstacle footprints, each [xmin, ymin, xmax, ymax] [m].
        arm_swept: cells the arm's capsules cover in one program cycle (top view), bool.
        background_m: each sensor's empty-cell reference ranges [m]; ray_azimuths_rad: its
            rays' azimuths in the world [rad].
        runtime_s: wall time of the computation [s]; placements: sensed placements.
    """

    config: CoverageConfig
    x_m: np.ndarray
    y_m: np.ndarray
    mapped: np.ndarray
    standable: np.ndarray
    count_min: np.ndarray
    count_max: np.ndarray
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
    sensor_layout: tuple[Mapping[str, Any], ...]
    obstacles_xy: tuple[np.ndarray, ...]
    arm_swept: np.ndarray
    background_m: Mapping[str, np.ndarray]
    ray_azimuths_rad: Mapping[str, np.ndarray]
    runtime_s: float
    placements: int

    @property
    def in_region(self) -> np.ndarray:
        """Cells whose centre lies in the region disc, bool (ny, nx)."""
        X, Y = np.meshgrid(self.x_m, self.y_m)
        cx, cy = self.region_center_m
        return np.hypot(X - cx, Y - cy) <= self.region_radius_m + 1e-9


def grid_axes(half_width_m: float, step_m: float) -> np.ndarray:
    """Cell centres ``k * step`` [m] covering [-half_width, half_width], shape (2n + 1,)."""
    n = math.ceil(half_width_m / step_m - 1e-9)
    return np.arange(-n, n + 1) * step_m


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
    region_r = cell.envelope_radius + config.region_margin_m
    map_r = region_r + config.map_margin_m
    xs = grid_axes(map_r, config.step_m)
    X, Y = np.meshgrid(xs, xs)
    mapped = np.hypot(X - center[0], Y - center[1]) <= map_r + 1e-9
    pts = np.stack([X[mapped], Y[mapped]], axis=1)
    n_cells, n_s, n_h = pts.shape[0], len(probe.sensor_names), config.headings
    headings = 2.0 * math.pi * np.arange(n_h) / n_h
    cand = probe.candidates(pts)
    near = probe.near_obstacles(pts)
    fits = np.ones((n_cells, n_h), dtype=bool)
    seen = np.zeros((n_cells, n_h, n_s), dtype=bool)
    placements = 0
    for c in range(n_cells):
        test_fit = near[c].any()
        for k, h in enumerate(headings):
            if test_fit:
                fits[c, k] = probe.standable(pts[c], float(h), near[c])
            if fits[c, k] and cand[c].any():
                seen[c, k] = probe.seen(pts[c], float(h), cand[c])
                placements += 1
    probe.park()
    stand: np.ndarray = np.asarray(fits.any(axis=1))
    counts = seen.sum(axis=2)
    big = np.iinfo(np.int64).max
    layer_counts = np.einsum("chs,ls->lch", seen.astype(np.int64), probe.layer_masks.astype(int))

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
        count_min=grid(np.where(stand, np.where(fits, counts, big).min(axis=1), -1), -1, int),
        count_max=grid(np.where(stand, np.where(fits, counts, -1).max(axis=1), -1), -1, int),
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
        sensor_layout=tuple(d for d in cell.sensor_layout() if d["name"] in probe.sensor_names),
        obstacles_xy=tuple(probe.obstacle_boxes_xy()),
        arm_swept=probe.arm_swept(np.stack([X.ravel(), Y.ravel()], 1)).reshape(X.shape),
        background_m={n: probe.background[n] for n in probe.sensor_names},
        ray_azimuths_rad={
            s.name: np.arctan2(*s.spec.ray_directions_in_world[:, 1::-1].T) for s in probe.sims
        },
        runtime_s=time.perf_counter() - t0,
        placements=placements,
    )


# ---------------------------------------------------------------------------- what a map says


def _areas(counts: np.ndarray, where: np.ndarray, cell_area: float) -> dict[str, float]:
    """Area [m^2] of the cells in ``where`` seen by 0, 1 and >= 2 sensors."""
    return {
        "0": round(float((where & (counts == 0)).sum()) * cell_area, 6),
        "1": round(float((where & (counts == 1)).sum()) * cell_area, 6),
        "2+": round(float((where & (counts >= 2)).sum()) * cell_area, 6),
    }


def coverage_summary(m: CoverageMap) -> dict[str, Any]:
    """The map as plain JSON-able values: ``safeguard``, ``layout``, ``sensors``, ``layers``
    (per layer its sensors and areas), ``sensor_layout``, ``grid_step_m``, ``headings``,
    ``region`` (centre, radius, areas), ``area_m2`` {``0``, ``1``, ``2+``} over the region's
    standable cells, ``sensor_area_m2``, ``seen_fraction``, ``blind_cells`` ([x, y] [m] of the
    standable region cells no sensor sees at some heading), ``blind_regions``
    (:func:`fenceless.experiments.coverage.regions.blind_regions`), ``method``, ``note``,
    ``runtime_s``, ``placements``. Areas in m^2, lengths in m."""
    step = m.config.step_m
    cell_area = step * step
    region = m.in_region
    ok = region & m.standable
    X, Y = np.meshgrid(m.x_m, m.y_m)
    blind = ok & (m.count_min == 0)
    note = ""
    if not m.sensor_names:
        note = f"safeguard {m.config.safeguard!r} reads no sensors: nobody is ever seen"
    return {
        "safeguard": m.config.safeguard,
        "layout": m.config.layout.name,
        "sensors": list(m.sensor_names),
        "layers": {
            name: {
                "sensors": [s for s, used in zip(m.sensor_names, mask, strict=True) if used],
                "area_m2": _areas(m.layer_count_min[i], ok, cell_area),
            }
            for i, (name, mask) in enumerate(zip(m.layer_names, m.layer_masks, strict=True))
        },
        "sensor_layout": [dict(d) for d in m.sensor_layout],
        "grid_step_m": step,
        "headings": m.config.headings,
        "headings_deg": [round(360.0 * k / m.config.headings, 6) for k in range(m.config.headings)],
        "region": {
            "center_m": list(m.region_center_m),
            "radius_m": round(m.region_radius_m, 6),
            "envelope_radius_m": round(m.envelope_radius_m, 6),
            "margin_m": m.config.region_margin_m,
            "area_m2": round(float(region.sum()) * cell_area, 6),
            "standable_area_m2": round(float(ok.sum()) * cell_area, 6),
            "not_standable_area_m2": round(float((region & ~m.standable).sum()) * cell_area, 6),
        },
        "area_m2": _areas(m.count_min, ok, cell_area),
        "sensor_area_m2": {
            name: {
                "every_heading": round(float((ok & m.sensor_seen[i]).sum()) * cell_area, 6),
                "some_heading": round(float((ok & m.sensor_seen_any[i]).sum()) * cell_area, 6),
            }
            for i, name in enumerate(m.sensor_names)
        },
        "seen_fraction": {
            "mean": round(float(np.nanmean(np.where(ok, m.seen_fraction, np.nan))), 6)
            if ok.any()
            else None,
            "area_m2_seen_at_every_heading": round(
                float((ok & (m.seen_fraction == 1.0)).sum()) * cell_area, 6
            ),
            "area_m2_seen_at_some_heading_only": round(
                float((ok & (m.seen_fraction > 0.0) & (m.seen_fraction < 1.0)).sum()) * cell_area,
                6,
            ),
        },
        "blind_cells": [
            [round(float(x), 6), round(float(y), 6)]
            for x, y in zip(X[blind], Y[blind], strict=True)
        ],
        "blind_regions": blind_regions(blind, m.x_m, m.y_m, m.seen_fraction),
        "method": {
            "seen": "a sensor sees the worker when the safeguard's own foreground filter returns "
            "at least one foreground ray or echo of it (noise-free sensors; reference = the "
            "empty cell)",
            "count": "minimum over the standable headings (conservative)",
            "standable": "no static obstacle (fixtures but the floor; pedestal and robot base) "
            f"penetrated deeper than {STAND_TOL_M} m in PyBullet getClosestPoints, in some heading",
            "body": "the worker URDF standing, arms hanging",
        },
        "note": note,
        "runtime_s": round(m.runtime_s, 3),
        "placements": m.placements,
    }
