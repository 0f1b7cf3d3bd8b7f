"""Sensor faults injected into a cell: what real range sensors do when they fail.

A fault applies to one or more sensors (by name, ``kind:<kind>`` or ``*``) during ``[start_s,
end_s)`` and transforms what they report:

* ``noise`` -- extra Gaussian noise, ``value`` = its standard deviation [m];
* ``dropout`` -- each reported range is missing (NaN) with probability ``value``;
* ``stuck`` -- the sensor keeps reporting ``value`` [m] on every ray, or, without a value, the
  last reading it gave before the fault (its first reading when it gave none before): a frozen
  sensor that still looks alive (fresh time stamps);
* ``blind`` -- no echo at all (every range ``inf``), a silent failure: the sensor looks alive
  and reports an empty field;
* ``latency`` -- readings arrive ``value`` [s] late, with their true time stamps (a safeguard
  can see their age); ``hidden = true`` stamps them on arrival instead (it cannot);
* ``dies`` -- no reading at all from ``start_s`` on (the sensor goes silent);
* ``occluder`` -- an object (``position`` [m], ``size`` [m], a box) stands in the scene from
  ``start_s``: every sensor sees it; it is not a person (the ground truth ignores it).

A safety-rated sensor (``SensorSpec.safety_rated``, the scanners) tests itself: a ``stuck`` fault
puts it in lock-out within its response time, and its readings are then marked
(``SensorReading.lockout``; :mod:`fenceless.cell.sensors.self_test`). ``self_test = false`` on
the fault models a rated sensor whose self-test itself failed: its readings stay unmarked.

Random draws come from the injector's own seeded generator, so the other streams of an episode
(workers, sensor noise) are the same with and without faults.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from fenceless.cell.errors import CellError
from fenceless.cell.sensors.beam_shapes import OrientedBoxes
from fenceless.cell.sensors.self_test import SELF_TESTED_FAULTS, SelfTest
from fenceless.safety.sensing import SensorReading, SensorSpec

FAULT_KINDS = ("noise", "dropout", "stuck", "blind", "latency", "dies", "occluder")


@dataclass(frozen=True)
class FaultSpec:
    """One injected fault (see the module docstring).

    Attributes:
        kind: one of ``FAULT_KINDS``.
        sensors: sensor names, ``kind:<kind>`` selectors or ``*`` (ignored for ``occluder``).
        start_s: when it starts [s].
        end_s: when it ends [s] (inf: never).
        value: the kind's number (noise std [m], dropout probability, stuck range [m],
            latency [s]); None where the kind needs none.
        hidden: for ``latency``: stamp readings on arrival.
        position: for ``occluder``: the box's centre in the world [m], (x, y, z).
        size: for ``occluder``: its edge lengths [m], (x, y, z).
        self_test: for a self-tested kind (``stuck``): a safety-rated sensor's self-test
            reveals it (False: the self-test itself failed; see
            :mod:`fenceless.cell.sensors.self_test`).
    """

    kind: str
    sensors: tuple[str, ...] = ("*",)
    start_s: float = 0.0
    end_s: float = math.inf
    value: float | None = None
    hidden: bool = False
    position: tuple[float, float, float] | None = None
    size: tuple[float, float, float] | None = None
    self_test: bool = True

    def __post_init__(self) -> None:
        if self.kind not in FAULT_KINDS:
            raise CellError(f"fault kind {self.kind!r}, expected one of {FAULT_KINDS}")
        if not isinstance(self.self_test, bool):
            raise CellError(f"fault {self.kind!r}: self_test={self.self_test!r}, expected a bool")
        if not self.self_test and self.kind not in SELF_TESTED_FAULTS:
            raise CellError(
                f"fault {self.kind!r}: self_test=false, but a sensor's self-test reveals only "
                f"{list(SELF_TESTED_FAULTS)} faults; expected self_test only on those"
            )
        object.__setattr__(self, "sensors", tuple(self.sensors))
        if not (math.isfinite(self.start_s) and self.start_s >= 0.0 and self.end_s > self.start_s):
            raise CellError(
                f"fault {self.kind!r}: start_s={self.start_s}, end_s={self.end_s}, expected "
                "0 <= start_s < end_s"
            )
        v = self.value
        needs = {"noise": "a noise std > 0 [m]", "dropout": "a probability in (0, 1]",
                 "latency": "a delay > 0 [s]"}  # fmt: skip
        if self.kind in needs and v is None:
            raise CellError(f"fault {self.kind!r}: value missing, expected {needs[self.kind]}")
        if v is not None and not (math.isfinite(v) and v > 0.0):
            raise CellError(f"fault {self.kind!r}: value={v!r}, expected a finite number > 0")
        if self.kind == "dropout" and v is not None and v > 1.0:
            raise CellError(f"fault 'dropout': value={v!r}, expected a probability in (0, 1]")
        if self.kind == "occluder":
            for name in ("position", "size"):
                a = getattr(self, name)
                if a is None or len(a) != 3 or not all(math.isfinite(x) for x in a):
                    raise CellError(f"fault 'occluder': {name}={a!r}, expected 3 numbers [m]")
            if any(x <= 0.0 for x in self.size or ()):
                raise CellError(f"fault 'occluder': size={self.size!r}, expected all > 0 [m]")

    def active(self, t: float) -> bool:
        """Whether the fault acts at time ``t`` [s]."""
        return self.start_s <= t < self.end_s

    def applies_to(self, spec: SensorSpec) -> bool:
        """Whether the fault acts on this sensor."""
        for sel in self.sensors:
            if sel == "*" or sel == spec.name or sel == f"kind:{spec.kind}":
                return True
        return False


@dataclass
class _Pending:
    release_t: float
    reading: SensorReading


@dataclass
class FaultInjector:
    """Applies faults to the readings of a cell's sensors.

    Args:
        faults: the faults.
        sensors: the sensor layout (to check the selectors and resolve ``kind:``).
        rng: the injector's seeded generator.
    """

    faults: Sequence[FaultSpec]
    sensors: Sequence[SensorSpec]
    rng: np.random.Generator
    _queues: dict[str, deque[_Pending]] = field(default_factory=dict, init=False)
    _last: dict[str, SensorReading] = field(default_factory=dict, init=False)

    def __post_init__(self) -> None:
        names = {s.name for s in self.sensors}
        kinds = {s.kind for s in self.sensors}
        for f in self.faults:
            if f.kind == "occluder":
                continue
            for sel in f.sensors:
                ok = sel == "*" or sel in names or (sel.startswith("kind:") and sel[5:] in kinds)
                if not ok:
                    raise CellError(
                        f"fault {f.kind!r}: sensor {sel!r} is not in the layout; valid: "
                        f"{sorted(names)}, kind:<kind> for {sorted(kinds)}, or *"
                    )
        self._by_sensor = {
            s.name: [f for f in self.faults if f.kind != "occluder" and f.applies_to(s)]
            for s in self.sensors
        }
        self._specs = {s.name: s for s in self.sensors}
        self.self_test = SelfTest(self.faults, self.sensors)
        occluders = [f for f in self.faults if f.kind == "occluder"]
        self._occluders = occluders
        self._occluder_boxes = (
            OrientedBoxes.axis_aligned(
                np.array([f.position for f in occluders]),
                0.5 * np.array([f.size for f in occluders]),
            )
            if occluders
            else None
        )

    @property
    def empty(self) -> bool:
        """True when there is nothing to inject."""
        return not self.faults

    def occluders(self, t: float) -> OrientedBoxes | None:
        """The occluding boxes present at ``t`` [s] (None: none)."""
        if self._occluder_boxes is None:
            return None
        on = [f.active(t) for f in self._occluders]
        if not any(on):
            return None
        b = self._occluder_boxes
        idx = np.flatnonzero(on)
        return OrientedBoxes(b.centers[idx], b.rotations[idx], b.half_extents[idx])

    def apply(self, t: float, fired: Mapping[str, SensorReading]) -> dict[str, SensorReading]:
        """The readings the safeguard receives at ``t`` [s] from those the sensors gave."""
        out: dict[str, SensorReading] = {}
        for name, reading in fired.items():
            r = self._transform(t, name, reading)
            if r is not None:
                out[name] = r
        for name, queue in self._queues.items():
            while queue and queue[0].release_t <= t + 1e-12:
                out[name] = queue.popleft().reading
        return out

    def _transform(self, t: float, name: str, reading: SensorReading) -> SensorReading | None:
        faults = [f for f in self._by_sensor.get(name, ()) if f.active(t)]
        lockout = self.self_test.lockout(reading.t, name)
        if not faults:
            self._last[name] = reading
            return SensorReading(name, reading.t, reading.ranges, lockout) if lockout else reading
        spec = self._specs[name]
        ranges = np.array(reading.ranges, dtype=float)
        stamp = reading.t
        delay = 0.0
        hidden = False
        for f in faults:
            if f.kind == "dies":
                return None
            if f.kind == "noise":
                noise = self.rng.normal(0.0, float(f.value or 0.0), ranges.shape)
                ranges = np.where(
                    np.isfinite(ranges),
                    np.clip(ranges + noise, spec.min_range, spec.max_range),
                    ranges,
                )
            elif f.kind == "dropout":
                ranges = np.where(
                    self.rng.random(ranges.shape) < float(f.value or 0.0), np.nan, ranges
                )
            elif f.kind == "stuck":
                if f.value is not None:
                    ranges = np.full(ranges.shape, float(f.value))
                else:  # frozen at the last reading before the fault (or at this first one)
                    frozen = self._last.setdefault(name, reading)
                    ranges = np.array(frozen.ranges, dtype=float)
            elif f.kind == "blind":
                ranges = np.full(ranges.shape, math.inf)
            elif f.kind == "latency":
                delay = max(delay, float(f.value or 0.0))
                hidden = hidden or f.hidden
        if not any(f.kind == "stuck" and f.value is None for f in faults):
            self._last[name] = reading
        if delay > 0.0:
            release = reading.t + delay
            stamped = SensorReading(name, release if hidden else stamp, ranges, lockout)
            self._queues.setdefault(name, deque()).append(_Pending(release, stamped))
            return None
        return SensorReading(name, stamp, ranges, lockout)
