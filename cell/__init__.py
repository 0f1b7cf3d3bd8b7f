"""The simulated cell: PyBullet world, SCARA robot, worker, range sensors, ground truth.

Public API: :class:`Cell` (``step(override) -> StepResult``, ``observe() -> Observation``,
``close()``, a context manager), :class:`CellConfig`, :class:`StepResult`,
:class:`Observation`, :class:`CellError`. The cell itself: :mod:`cell.cell` (the control
cycle), :mod:`cell.assembly` (its parts and set-up), :mod:`cell.config` (how to build it, the
people in it), :mod:`cell.outputs` (what a step gives back). The pieces: :mod:`cell.model` and
:mod:`cell.urdf` (the robot's description), :mod:`cell.kinematics` (Pinocchio),
:mod:`cell.limits`, :mod:`cell.path`, :mod:`cell.timer`, :mod:`cell.timed_program` (the
Ruckig-timed path), :mod:`cell.planned` (the path as geometry), :mod:`cell.motion` (worker motion
models), :mod:`cell.worker_body`, :mod:`cell.people_state` (where the people are),
:mod:`cell.worker_steps` (their steps over a chunk), :mod:`cell.sensor_kinds`,
:mod:`cell.sensor_sim`, :mod:`cell.sensor_setup`, :mod:`cell.layout` (sensors),
:mod:`cell.beam_shapes` and :mod:`cell.beam_geometry` (the analytic sensors' boxes, beams and
ranges), :mod:`cell.exact_distance` and :mod:`cell.exact_distance_kernels` (exact robot-worker
distances), :mod:`cell.ground_truth`, :mod:`cell.separation` (the bounds that let it skip
queries), :mod:`cell.world` (one ``BulletClient`` per world).
"""

from cell.cell import Cell
from cell.config import CellConfig
from cell.errors import CellError
from cell.outputs import Observation, StepResult

__all__ = ["Cell", "CellConfig", "CellError", "Observation", "StepResult"]
