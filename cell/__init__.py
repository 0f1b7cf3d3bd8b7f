"""The simulated cell: PyBullet world, SCARA robot, worker, range sensors, ground truth.

Public API: :class:`Cell` (``step(override) -> StepResult``, ``observe() -> Observation``,
``close()``, a context manager), :class:`CellConfig`, :class:`StepResult`,
:class:`Observation`, :class:`CellError`. The pieces: :mod:`cell.model` and :mod:`cell.urdf`
(the robot's description), :mod:`cell.kinematics` (Pinocchio), :mod:`cell.limits`,
:mod:`cell.path`, :mod:`cell.timer` (the Ruckig-timed path), :mod:`cell.planned` (the path as
geometry), :mod:`cell.motion` (worker motion models), :mod:`cell.worker_body`,
:mod:`cell.sensor_kinds`, :mod:`cell.sensor_sim`, :mod:`cell.layout` (sensors),
:mod:`cell.ground_truth`, :mod:`cell.world` (one ``BulletClient`` per world).
"""

from cell.cell import Cell, CellConfig, Observation, StepResult
from cell.errors import CellError

__all__ = ["Cell", "CellConfig", "CellError", "Observation", "StepResult"]
