"""The self-test of a safety-rated sensor: lock-out within its response time.

A safety laser scanner is an electro-sensitive protective device (ESPE) of type 3 under
IEC 61496-1/-3: it monitors its own optics, scan mechanism and evaluation continuously, and a
single fault that could leave it unable to switch off (a frozen or stuck measurement) puts it in
*lock-out* (its safety outputs OFF) within its response time (the type 3 requirement of
IEC 61496-1:2020 clause 4.2.2; its wording was not read in a copy of the standard, and the
exceptions it allows, "at the latest on the next demand", are not modelled). SICK's manuals
describe such self-tests: the OSSD shut-down test every 120 ms (S300 Operating Instructions
8010948/YY96/2016-02-17, p. 118), reference-contour monitoring (microScan3 Core I/O, p. 30)
and lock-out on manipulation (microScan3 EFI-pro, ``ManipulationStatus``, p. 166). The
simulator does not model the scanner's mirror, encoder or reference target: an injected fault
of a kind in :data:`SELF_TESTED_FAULTS` *is* the internal fault, and :class:`SelfTest` reveals
it after the sensor's ``response_time_s`` at the latest (the worst case the type allows).
Simplifications, each making the sensor look worse, never better:

* detection takes the whole response time (a real scanner often locks out sooner);
* a lock-out latches for the rest of the episode: a real scanner leaves it only on a reset or a
  power cycle, which an episode does not model.

Only ``stuck`` faults (a frozen reading, or one stuck at a value) are self-tested; ``blind`` and
``dies`` already show as a reference-contour fault and a missing reading, and ``noise``,
``dropout``, ``latency`` and ``occluder`` are not internal faults of the measurement. A fault
entry with ``self_test = false`` models a rated sensor whose self-test itself failed (a second,
undetected fault, outside what type 3 covers): its readings stay frozen and unmarked. Unrated
sensors (``SensorSpec.safety_rated`` False) never lock out.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

from fenceless.safety.sensing import SensorSpec

SELF_TESTED_FAULTS = ("stuck",)
"""The fault kinds a safety-rated sensor's self-test reveals (see the module doc)."""

_EPS_S = 1e-9


class TestedFault(Protocol):
    """What the self-test reads of a fault (:class:`fenceless.cell.sensors.faults.FaultSpec`)."""

    @property
    def kind(self) -> str: ...

    @property
    def start_s(self) -> float: ...

    @property
    def self_test(self) -> bool: ...

    def active(self, t: float) -> bool: ...

    def applies_to(self, spec: SensorSpec) -> bool: ...


class SelfTest:
    """When each safety-rated sensor of a layout goes to lock-out under the injected faults.

    Args:
        faults: the injected faults (:class:`fenceless.cell.sensors.faults.FaultSpec`).
        sensors: the sensor layout.
    """

    def __init__(self, faults: Sequence[TestedFault], sensors: Sequence[SensorSpec]) -> None:
        self._watch: dict[str, tuple[float, list[TestedFault]]] = {}
        for spec in sensors:
            if not spec.safety_rated or spec.response_time_s is None:
                continue
            tested = [
                f
                for f in faults
                if f.kind in SELF_TESTED_FAULTS and f.self_test and f.applies_to(spec)
            ]
            if tested:
                self._watch[spec.name] = (spec.response_time_s, tested)
        self._locked: dict[str, float] = {}

    @property
    def empty(self) -> bool:
        """True when no fault can put a sensor in lock-out."""
        return not self._watch

    def lockout(self, t: float, name: str) -> bool:
        """Whether sensor ``name``'s reading measured at ``t`` [s] is marked as in lock-out.

        True from the first reading at ``start_s + response_time_s`` or later of a self-tested
        fault that is active then, and for every reading after it (latched).
        """
        if name in self._locked:
            return True
        watched = self._watch.get(name)
        if watched is None:
            return False
        response_s, faults = watched
        for f in faults:
            if f.active(t) and t + _EPS_S >= f.start_s + response_s:
                self._locked[name] = t
                return True
        return False

    def locked_since(self) -> dict[str, float]:
        """Sensor name -> time [s] of its first reading in lock-out, for those locked out."""
        return dict(self._locked)
