"""A cell's sensors: their simulations as the cell's sensor model asks
(:func:`make_sensor_sims`), the ones a cell simulates (:func:`select_sensors`), the static
background the analytic model sees (:func:`static_background`, cached per process: fixtures and
the robot's fixed links, never its moving links) and their
poses as plain values (:func:`sensor_layout`)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from fenceless.cell.errors import CellError
from fenceless.cell.sensors.beam_shapes import OrientedBoxes
from fenceless.cell.sensors.robot_solids import Solids, Sweep
from fenceless.cell.sensors.sim import AnalyticSensorSim, OracleSensorSim, RangeSensorSim
from fenceless.cell.sensors.static_scene import MovingLinks, static_ranges
from fenceless.cell.sim.world import World
from fenceless.safety.sensing import SensorSpec


def select_sensors(
    sensors: Sequence[RangeSensorSim], names: Sequence[str] | None
) -> list[RangeSensorSim]:
    """The sensors named (None: all), in their order.

    Raises:
        CellError: an unknown name.
    """
    if names is None:
        return list(sensors)
    known = {s.name for s in sensors}
    unknown = sorted(set(names) - known)
    if unknown:
        raise CellError(f"unknown sensors {unknown}; valid: {sorted(known)}")
    return [s for s in sensors if s.name in set(names)]


def make_sensor_sims(
    specs: Sequence[SensorSpec],
    world: World,
    rng: np.random.Generator,
    *,
    sensor_model: str,
    oracle: bool,
    worker_boxes: Callable[[], OrientedBoxes | None],
    body_ids: list[int],
    robot_solids: Callable[[], Solids | None] | None = None,
    moving: MovingLinks | None = None,
    sweep: Sweep | None = None,
    scene: object = None,
) -> list[RangeSensorSim]:
    """One simulation per spec, each with its own child of ``rng``: ``"analytic"`` (the
    workers' boxes from ``worker_boxes``, the moving links from ``robot_solids``, the fixtures
    from the static background without the ``moving`` links; no fixtures nor robot in the
    ``oracle`` ablation; an analytic sensor that the links' ``sweep`` never reaches does not
    cast against them), else PyBullet rays (the ``oracle`` sees only ``body_ids``; the
    empty-cell reference is cast past the ``moving`` links). ``scene`` names the static scene
    (the cell: its fixtures and robot) for the background cache."""
    children = rng.spawn(len(specs))
    sims: list[RangeSensorSim] = []
    for spec, r in zip(specs, children, strict=True):
        if sensor_model == "analytic":
            if oracle:
                static = np.full(spec.n_ranges, math.inf)
                sims.append(AnalyticSensorSim(spec, world, r, static, worker_boxes))
            else:
                static = static_background(world, spec, moving, scene)
                links = robot_solids if sweep is None or sweep.may_see(spec) else None
                sims.append(AnalyticSensorSim(spec, world, r, static, worker_boxes, links=links))
        elif oracle:
            sims.append(OracleSensorSim(spec, world, r, body_ids))
        else:
            sims.append(RangeSensorSim(spec, world, r, moving=moving))
    return sims


_STATIC: dict[tuple[object, ...], np.ndarray] = {}


def static_background(
    world: World, spec: SensorSpec, moving: MovingLinks | None = None, scene: object = None
) -> np.ndarray:
    """The sensor's static ranges (fixtures and the robot's fixed links; the ``moving`` links
    ignored wherever the arm stands), cached per process for each ``scene`` (what identifies
    the static scene: the cell's files and base pose; every cell built from the same ones has
    the same static scene)."""
    key = (
        scene,
        spec.name,
        spec.kind,
        spec.position_in_world.tobytes(),
        spec.ray_directions_in_world.tobytes(),
        spec.max_range,
        spec.beam_half_angles_rad,
        None if spec.R_world_sensor is None else spec.R_world_sensor.tobytes(),
        moving is None,
    )
    if key not in _STATIC:
        ranges = static_ranges(world, spec, moving)
        ranges.setflags(write=False)
        _STATIC[key] = ranges
    return _STATIC[key]


def sensor_layout(specs: Sequence[SensorSpec]) -> list[dict[str, object]]:
    """Every sensor's pose and beam as plain JSON-able values (for saved results)."""
    out: list[dict[str, object]] = []
    for spec in specs:
        R = spec.R_world_sensor
        bore = spec.ray_directions_in_world.mean(axis=0) if R is None else R[:, 0]
        spread = np.arctan2(
            spec.ray_directions_in_world[:, 1], spec.ray_directions_in_world[:, 0]
        ) - math.atan2(bore[1], bore[0])
        spread = (spread + math.pi) % (2 * math.pi) - math.pi
        out.append(
            {
                "name": spec.name,
                "kind": spec.kind,
                "position_m": [round(float(v), 6) for v in spec.position_in_world],
                "yaw_deg": round(math.degrees(math.atan2(bore[1], bore[0])), 4),
                "fov_deg": round(math.degrees(float(spread.max() - spread.min())), 4),
                "max_range_m": spec.max_range,
                "rate_hz": spec.rate_hz,
                "nearest_echo": spec.nearest_echo,
            }
        )
    return out
