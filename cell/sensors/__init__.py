"""The cell's range sensors: kinds, layouts, faults, and their simulations.

Public API:

* :data:`~fenceless.cell.sensors.kinds.SENSOR_KINDS` (scanner, ultrasonic, laser: what each
  looks like as a :class:`~fenceless.safety.sensing.SensorSpec`);
* :class:`~fenceless.cell.sensors.layout.Layout` and :data:`~fenceless.cell.sensors.layout.LAYOUTS`
  (which sensors stand where, from the fixtures' mount frames);
* :class:`~fenceless.cell.sensors.faults.FaultSpec` and
  :class:`~fenceless.cell.sensors.faults.FaultInjector` (what real sensors do when they fail);
* the simulations (:mod:`~fenceless.cell.sensors.sim`: PyBullet rays, and the analytic model
  of :mod:`~fenceless.cell.sensors.beam_geometry` with its kernels
  :mod:`~fenceless.cell.sensors.beam_kernels` and shapes
  :mod:`~fenceless.cell.sensors.beam_shapes`; the moving robot's links as
  :mod:`~fenceless.cell.sensors.robot_solids`, their cylinders and balls by
  :mod:`~fenceless.cell.sensors.round_geometry` and :mod:`~fenceless.cell.sensors.round_kernels`;
  the static scene without them, :mod:`~fenceless.cell.sensors.static_scene`), built by
  :mod:`~fenceless.cell.sensors.setup`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from fenceless._lazy import lazy_exports

if TYPE_CHECKING:
    from fenceless.cell.sensors.faults import FAULT_KINDS, FaultInjector, FaultSpec
    from fenceless.cell.sensors.kinds import SENSOR_KINDS
    from fenceless.cell.sensors.layout import LAYOUTS, Layout, SensorMount

__all__ = [
    "FAULT_KINDS",
    "LAYOUTS",
    "SENSOR_KINDS",
    "FaultInjector",
    "FaultSpec",
    "Layout",
    "SensorMount",
]
__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "FAULT_KINDS": "fenceless.cell.sensors.faults",
        "FaultInjector": "fenceless.cell.sensors.faults",
        "FaultSpec": "fenceless.cell.sensors.faults",
        "LAYOUTS": "fenceless.cell.sensors.layout",
        "Layout": "fenceless.cell.sensors.layout",
        "SENSOR_KINDS": "fenceless.cell.sensors.kinds",
        "SensorMount": "fenceless.cell.sensors.layout",
    },
)
