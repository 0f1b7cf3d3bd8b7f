"""Perception: from range readings to foreground points in the world, with one fault vocabulary.

Public API: :class:`~fenceless.safety.perception.foreground.ForegroundFilter` (per-sensor checks:
missing, stale, NaN, wrong shape, the reference contour; the background subtraction),
:class:`~fenceless.safety.perception.foreground.Perception` (what a safeguard decides on),
:func:`~fenceless.safety.perception.foreground.oracle_perception` (the ground-truth ablation),
:func:`~fenceless.safety.perception.scanner_filter.scanner_filter` (the scanner-based safeguards'
filter), :class:`~fenceless.safety.perception.self_filter.SelfFilter` (the robot's own echoes
removed by its known pose) and :class:`~fenceless.safety.perception.presence.PresenceMonitor` (no
blind release: a person seen near the robot who vanishes keeps it stopped). The range screen is
compiled in :mod:`~fenceless.safety.perception.foreground_kernels`.
"""

from fenceless.safety.perception.foreground import (
    FAULT_KINDS,
    ForegroundFilter,
    Perception,
    SensorFault,
    oracle_perception,
)
from fenceless.safety.perception.presence import PresenceMonitor
from fenceless.safety.perception.scanner_filter import scanner_filter
from fenceless.safety.perception.self_filter import SelfFilter

__all__ = [
    "FAULT_KINDS",
    "ForegroundFilter",
    "Perception",
    "PresenceMonitor",
    "SelfFilter",
    "SensorFault",
    "oracle_perception",
    "scanner_filter",
]
