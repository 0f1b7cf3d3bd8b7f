"""How a physics step's cost grows with the people and the sensors in the cell (``scaling_us``).

Two families of episodes of the bench's scenario (``default``: a worker walks from the aisle to
the left feeder and back), each under :data:`SCALING_SAFEGUARD` with every sensor simulated,
each timed as the episode's CPU time per physics step (``cost_per_step_cpu_us``: set-up
excluded, the closed loop included: the cell's step, its sensors, the safeguard at its rate,
the recorder):

* **workers** 1, 2, 4 and 8 (:data:`WORKER_COUNTS`): the scenario's first worker and copies of
  it turned about the robot's base by 360°/N each (``approach_retreat`` and every other model
  whose parameters are points: ``start``, ``target``, ``waypoints``), so each walks the same
  distance profile toward the robot from another side; the targets are pushed out where N
  bodies at the same radius would overlap (0.5 m apart at least). The layout is the
  scenario's.
* **sensors** 8, 16 and 32 (:data:`SENSOR_COUNTS`): the cell's ``ultrasonic_only`` layout
  (its eight rangers) and N - 8 more ultrasonic rangers on a ring of radius 2.0 m at 0.9 m
  height facing the robot's base; ``predictive`` uses every range sensor, so its perception
  and localization grow with them too. The people are the scenario's.

A cell without an ``ultrasonic_only`` layout (a user's own) gets its default layout's sensors
and the ring; a key is the number of sensors the episode had (N, unless the base has more).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

from fenceless.cell.sensors.layout import Layout, SensorMount
from fenceless.experiments.episode import EpisodeConfig, run_episode
from fenceless.experiments.scenarios.scenario import Scenario, WorkerSpec

WORKER_COUNTS = (1, 2, 4, 8)
"""People in the cell for ``scaling_us["workers"]``."""

SENSOR_COUNTS = (8, 16, 32)
"""Sensors for ``scaling_us["sensors"]``."""

SCALING_SAFEGUARD = "predictive"
"""The safeguard of the scaling episodes (the one that reads every range sensor)."""

RING_RADIUS_M = 2.0
"""Radius of the added rangers' ring about the robot's base [m]."""

RING_HEIGHT_M = 0.9
"""Height of the added rangers [m] (the cell's own rangers' band)."""

MIN_TARGET_GAP_M = 0.5
"""Least distance between two turned copies' targets [m] (two bodies' widths, about)."""

_POINT_KEYS = ("start", "target")


def _turned(p: Sequence[float], angle: float, radius_at_least: float = 0.0) -> list[float]:
    x, y = float(p[0]), float(p[1])
    r = math.hypot(x, y)
    scale = max(1.0, radius_at_least / r) if r > 0.0 else 1.0
    c, s = math.cos(angle), math.sin(angle)
    return [scale * (c * x - s * y), scale * (s * x + c * y)]


def turned_worker(spec: WorkerSpec, angle_rad: float, n: int) -> WorkerSpec:
    """``spec`` turned by ``angle_rad`` about the base (its points: ``start``, ``target``,
    ``waypoints``); a target is pushed out to where ``n`` copies stay ``MIN_TARGET_GAP_M``
    apart. Reaches are left out (their targets are the cell's, not the walk's)."""
    gap_radius = MIN_TARGET_GAP_M / (2.0 * math.sin(math.pi / n)) if n > 1 else 0.0
    params: dict[str, Any] = dict(spec.params)
    for key in _POINT_KEYS:
        if key in params:
            params[key] = _turned(params[key], angle_rad, gap_radius if key == "target" else 0.0)
    if "waypoints" in params:
        params["waypoints"] = [_turned(p, angle_rad) for p in params["waypoints"]]
    return WorkerSpec(model=spec.model, params=params)


def with_workers(scenario: Scenario, n: int) -> Scenario:
    """``scenario`` with ``n`` people: its first worker and ``n - 1`` turned copies."""
    first = scenario.workers[0]
    if n == 1:
        return dataclasses.replace(scenario, workers=(first,))
    copies = tuple(turned_worker(first, 2.0 * math.pi * k / n, n) for k in range(n))
    return dataclasses.replace(scenario, workers=copies)


def with_sensors(scenario: Scenario, n: int) -> Scenario:
    """``scenario`` with the cell's ``ultrasonic_only`` rangers (else its default layout) and
    rangers on the ring up to ``n`` sensors."""
    layouts = scenario.cell.layouts
    base = layouts.get("ultrasonic_only", layouts.get("default", scenario.layout))
    have = len(base.sensors(scenario.cell.frames))
    extra = list(base.extra)
    ring = max(0, n - have)
    for k in range(ring):
        phi = 2.0 * math.pi * (k + 0.5) / ring
        extra.append(
            SensorMount(
                name=f"ring_us_{k}",
                kind="ultrasonic",
                position_m=(
                    RING_RADIUS_M * math.cos(phi),
                    RING_RADIUS_M * math.sin(phi),
                    RING_HEIGHT_M,
                ),
                yaw_deg=math.degrees(phi) + 180.0,
                pitch_deg=0.0,
            )
        )
    layout = Layout(name=f"bench_{n}_sensors", mounts=base.mounts, extra=tuple(extra))
    return dataclasses.replace(scenario, layout=layout)


def step_cost_us(scenario: Scenario, duration_s: float, seed: int) -> dict[str, float]:
    """One episode of ``scenario`` under :data:`SCALING_SAFEGUARD` with every sensor simulated:
    CPU µs per physics step, and the sensors and people it had."""
    cfg = EpisodeConfig(
        scenario=scenario,
        safeguard=SCALING_SAFEGUARD,
        duration_s=duration_s,
        seed=seed,
        trace=False,
        all_sensors=True,
    )
    summary = run_episode(cfg)
    return {
        "step_us": float(summary["cost_per_step_cpu_us"]),
        "sensors": float(len(summary["sensors"])),
    }


def scaling(scenario: Scenario, duration_s: float, seed: int) -> dict[str, dict[str, float]]:
    """``scaling_us``: ``{"workers": {"1": µs, ...}, "sensors": {"8": µs, ...}}`` (see the
    module docstring)."""
    out: dict[str, dict[str, float]] = {"workers": {}, "sensors": {}}
    for n in WORKER_COUNTS:
        out["workers"][str(n)] = step_cost_us(with_workers(scenario, n), duration_s, seed)[
            "step_us"
        ]
    for n in SENSOR_COUNTS:
        got = step_cost_us(with_sensors(scenario, n), duration_s, seed)
        out["sensors"][str(int(got["sensors"]))] = got["step_us"]  # n unless the base has more
    return out


def growth(per_count: Mapping[str, float]) -> float:
    """How the cost grew per unit added, relative to linear: the largest of
    ``(cost(n) / cost(n0) - 1) / (n / n0 - 1)`` over the counts (1: exactly linear in the whole
    step; below 1: the fixed part dominates)."""
    items = sorted((int(k), v) for k, v in per_count.items())
    n0, c0 = items[0]
    return max(((c / c0 - 1.0) / (n / n0 - 1.0) for n, c in items[1:]), default=0.0)
