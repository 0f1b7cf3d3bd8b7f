"""Safeguards for fenceless human-robot cells (pure numpy/scipy; python-fcl in ``collision``).

Public API:

* the interface: :class:`Safeguard`, :class:`SafeguardConfig`, :class:`SafeguardContext`,
  :class:`Decision` (override, reason, ``info``), :class:`Perception`;
* what the cell hands over: :class:`SensorSpec`, :class:`SensorReading`, :class:`RobotState`,
  :class:`PlannedPathView`, :class:`StoppingBehaviour`;
* the registry: :data:`SAFEGUARDS`, :func:`register_safeguard`, :func:`make_safeguard`
  (built-in safeguards: :mod:`safety.safeguards`);
* the paper's method piece by piece: :mod:`safety.localization`, :mod:`safety.prediction`,
  :mod:`safety.collision`, :mod:`safety.cost`, :mod:`safety.fits`; the standards' formulas:
  :mod:`safety.standards`;
* errors: :class:`FencelessError` (the project's base) and :class:`SafetyError`.

``safety`` never imports pybullet or ``cell``: a safeguard could run on a real controller.
"""

from safety.base import Safeguard, SafeguardConfig, SafeguardContext
from safety.decision import FAULT_PREFIX, Decision, fault_reason
from safety.errors import FencelessError, SafetyError
from safety.perception import Perception
from safety.registry import SAFEGUARDS, make_safeguard, register_safeguard
from safety.robot import PlannedPathView, RobotState
from safety.sensing import SensorReading, SensorSpec
from safety.stopping import StoppingBehaviour

__all__ = [
    "FAULT_PREFIX",
    "SAFEGUARDS",
    "Decision",
    "FencelessError",
    "Perception",
    "PlannedPathView",
    "RobotState",
    "Safeguard",
    "SafeguardConfig",
    "SafeguardContext",
    "SafetyError",
    "SensorReading",
    "SensorSpec",
    "StoppingBehaviour",
    "fault_reason",
    "make_safeguard",
    "register_safeguard",
]
