"""How to build a cell: :class:`CellConfig` (the people in it are
:class:`fenceless.cell.people.worker.Worker`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from fenceless.cell.cellfile import CellSpec, load_cell
from fenceless.cell.errors import CellError
from fenceless.cell.robot.program import VELOCITY_SCALE
from fenceless.cell.sensors.layout import Layout, default_layout

SENSOR_MODELS = ("analytic", "rays")


@dataclass(frozen=True)
class CellConfig:
    """How to build a cell.

    Attributes:
        time_step_s: physics time step [s], in (0, 0.1].
        gui: open PyBullet's GUI (needs a display).
        oracle: ablation: sensors see only the workers, with no noise or dropout.
        layout: the sensor layout (:data:`fenceless.cell.sensors.layout.LAYOUTS` has the named
        ones).
        velocity_scale: share of the catalogue joint speeds the program runs at, in (0, 1]
            (a scenario's ``program_speed``, by default its cell's ``[program] speed``).
        sensor_model: ``"analytic"`` (workers from their geometry, fixtures from a static ray
            background: :class:`fenceless.cell.sensors.sim.AnalyticSensorSim`) or ``"rays"`` (every
            update casts the spec's PyBullet rays: the sparse model, kept for comparison).
        exhaustive_truth: the reference ground truth: every step asks the simulator for the
            contacts and the closest points within ``max_distance`` (no broad phase, no
            exact static distances, no caches); about 200 µs a step. Tests and
            ``tools/check_truth.py`` compare the fast path with it.
        cell: the cell file's contents (robot, program, fixtures, layouts); default the
            built-in ``scara`` cell.
    """

    time_step_s: float = 1e-3
    gui: bool = False
    oracle: bool = False
    layout: Layout = field(default_factory=default_layout)
    velocity_scale: float = VELOCITY_SCALE
    sensor_model: str = "analytic"
    exhaustive_truth: bool = False
    cell: CellSpec = field(default_factory=load_cell)

    def __post_init__(self) -> None:
        if not isinstance(self.cell, CellSpec):
            raise CellError(f"cell={self.cell!r}, expected a CellSpec (fenceless.cell.cellfile)")
        if not (math.isfinite(self.time_step_s) and 0.0 < self.time_step_s <= 0.1):
            raise CellError(f"time_step_s={self.time_step_s} s, expected in (0, 0.1]")
        if not (math.isfinite(self.velocity_scale) and 0.0 < self.velocity_scale <= 1.0):
            raise CellError(f"velocity_scale={self.velocity_scale}, expected in (0, 1]")
        if self.sensor_model not in SENSOR_MODELS:
            raise CellError(f"sensor_model={self.sensor_model!r}, expected one of {SENSOR_MODELS}")
