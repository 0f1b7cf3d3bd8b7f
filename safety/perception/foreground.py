"""From range readings to foreground points in the world, with per-sensor validity checks.

A range sensor does not know what it hit. Like a real safety system, a safeguard compares each
ray with an *empty-cell reference* recorded before the episode (``SafeguardContext.background``,
one range per ray): the reference contains the fixtures, the floor and, for sensors that see it,
the robot in its reference pose. A ray is **foreground** when its range is shorter than the
reference by more than a margin (a setting; it should exceed a few noise standard deviations);
its point is ``origin + range * direction`` in the world frame. A ray with no echo (``inf``) is
never foreground.

A nearest-echo sensor (``SensorSpec.nearest_echo``: an ultrasonic ranger) reports one range per
update, the nearest echo over its beam, without a direction: its foreground is the whole arc of
positions that could have sent the echo, ``origin + range * d`` for every ray direction ``d`` of
the beam (conservative: the nearest of them counts). Its reading and reference have shape (1,);
every other sensor has one range per ray.
A reference range that is NaN (it never returned a valid reading while it was recorded) means
the ray has no reference: any echo on it is foreground (fail safe).

Every reading is checked before use. A sensor whose reading is missing, stale
(``t - reading.t > stale_after_s``), of the wrong shape, inconsistent (wrong sensor name, a time
in the future or not finite, a range outside ``[min_range, max_range]`` or ``-inf``), with too
many consecutive NaN rays (dropout), or beyond its reference contour (a range farther than a
finite empty-cell reference by more than ``contour_margin_m``, or no echo where the reference
has one: stuck, blinded or masked) is reported as a :class:`SensorFault`; so is a reading that a
safety-rated sensor marked as in lock-out (``SensorReading.lockout``: its own self-test found a
frozen or stuck measurement; ``fault:sensor_self_test``). Safeguards react to any fault by
stopping the robot (fail safe). Isolated NaN rays are tolerated only when a setting says
so (``max_nan_run``): a body wider than the run of missing rays still shows up in the rays next to
it, which is how a scanner's detection capability is specified.

**The human as a vertical column.** A safety laser scanner sweeps a horizontal plane at leg
height H (typically 0.1-0.3 m) while the SCARA's arms move at about 1 m: the scanner sees the
worker's legs, never the body part closest to the arm. The safeguards therefore treat the
worker as a vertical column standing on the detected points and measure separation in the
horizontal (xy) plane (:mod:`fenceless.safety.geometry`). The reach of the upper body beyond the
legs is the intrusion distance C of ISO 13855 / ISO/TS 15066, added by the safeguard, not measured
here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType, ModuleType

import numpy as np

from fenceless.safety import jit
from fenceless.safety.decision import fault_reason
from fenceless.safety.errors import SafetyError
from fenceless.safety.sensing import SensorReading, SensorSpec, object_runs
from fenceless.safety.validation import check_count

FAULT_KINDS = (
    "missing",
    "stale",
    "nan",
    "wrong_shape",
    "inconsistent",
    "contour",
    "sensor_self_test",
)


DEFAULT_CONTOUR_MARGIN_M = 0.25
"""Reference-contour margin [m]: a reading farther than its finite empty-cell reference by more
than this is a fault (``contour``). In a static cell nothing can make a beam reach farther than
the fixture it hit when the reference was taken, so such a reading means the sensor is stuck,
blinded or masked (safety laser scanners monitor a reference contour in the same way). 25 cm is
25 noise standard deviations of the cell's sensors."""


@dataclass(frozen=True)
class SensorFault:
    """One sensor's reading could not be trusted this cycle.

    Attributes:
        sensor: the sensor's name.
        kind: one of ``FAULT_KINDS``.
        detail: a human-readable explanation with the received and expected values.
    """

    sensor: str
    kind: str
    detail: str

    def __post_init__(self) -> None:
        if self.kind not in FAULT_KINDS:
            raise SafetyError(f"fault kind {self.kind!r} is not one of {FAULT_KINDS}")

    @property
    def reason(self) -> str:
        """The decision reason of this fault, e.g. ``fault:stale``."""
        return fault_reason(self.kind)


@dataclass(frozen=True)
class Perception:
    """What the sensors show this cycle.

    Attributes:
        points_in_world: foreground points [m], shape (n, 3); only from sensors without fault.
        sensor_index: index (into ``sensor_names``) of the sensor that saw each point, shape (n,).
        sensor_names: the sensors used, in order.
        faults: one entry per sensor whose reading failed its checks (empty when all are valid).
        newest_reading_t: newest valid reading time [s] (``-inf`` when there is none).
        is_oracle: True when the points are ground truth, not sensing (ablation only).
        reading_times: time [s] of the reading used, per sensor without fault.
    """

    points_in_world: np.ndarray
    sensor_index: np.ndarray
    sensor_names: tuple[str, ...]
    faults: tuple[SensorFault, ...]
    newest_reading_t: float
    is_oracle: bool = False
    reading_times: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "reading_times", MappingProxyType(dict(self.reading_times)))

    @classmethod
    def nothing(cls, t: float) -> Perception:
        """No sensors used, nothing seen, no fault (a safeguard that reads no sensor)."""
        return cls(np.zeros((0, 3)), np.zeros(0, dtype=np.intp), (), (), float(t))

    @property
    def ok(self) -> bool:
        """True when every sensor's reading passed its checks."""
        return not self.faults


def oracle_perception(t: float, points_in_world: np.ndarray) -> Perception:
    """GROUND TRUTH in place of sensing, for the ``oracle`` ablation only (never for scoring).

    Args:
        t: time of the ground truth [s].
        points_in_world: worker points [m], shape (n, 3), e.g. from :func:`column_points`.
    """
    p = np.asarray(points_in_world, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or not np.all(np.isfinite(p)):
        raise SafetyError(f"oracle points have shape {p.shape}, expected finite (n, 3)")
    return Perception(p, np.zeros(p.shape[0], dtype=np.intp), ("oracle",), (), float(t), True)


def column_points(
    centre_xy: Sequence[float] | np.ndarray, radius_m: float, z_m: float, n: int = 32
) -> np.ndarray:
    """``n`` points [m], shape (n, 3), on a vertical column's circle of ``radius_m`` at ``z_m``.

    Turns a ground-truth worker position into what an ideal scanner at height ``z_m`` would see
    all around (for :func:`oracle_perception`).
    """
    c = np.asarray(centre_xy, dtype=float)
    if c.shape != (2,) or not np.all(np.isfinite(c)):
        raise SafetyError(f"centre_xy={centre_xy!r}, expected two finite numbers [m]")
    if not (math.isfinite(radius_m) and radius_m >= 0.0) or n < 1:
        raise SafetyError(f"radius_m={radius_m}, n={n}: expected radius >= 0 and n >= 1")
    a = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    return np.stack(
        [c[0] + radius_m * np.cos(a), c[1] + radius_m * np.sin(a), np.full(n, float(z_m))], axis=1
    )


def longest_nan_run(values: np.ndarray) -> int:
    """Length of the longest run of consecutive NaN entries of a 1-D array (0 when none)."""
    nan = np.isnan(values)
    if not nan.any():
        return 0
    padded = np.concatenate(([0], nan.view(np.int8), [0]))
    edges = np.flatnonzero(np.diff(padded))
    return int(np.max(edges[1::2] - edges[0::2]))


class ForegroundFilter:
    """Checks the readings of a set of sensors and turns them into foreground points.

    Args:
        sensors: the sensor layout (every sensor of the cell; only ``names`` are used).
        background: empty-cell reference ranges [m] per sensor name, shape (n_ranges,)
            (``SensorSpec.n_ranges``); ``inf`` = no echo, NaN = no reference (any echo counts).
        names: the sensors to use.
        margin_m: a ray is foreground when shorter than its reference by more than this [m].
        stale_after_s: a reading older than this is a fault [s].
        max_nan_run: longest run of consecutive NaN rays tolerated in one reading (0: any NaN
            ray is a fault).
        min_object_beams: a multi-ray sensor's foreground counts only in runs of at least this
            many adjacent foreground rays (its resolution: 1 takes every ray; 2, a scanner's,
            drops a lone ray that one noise draw pushed past the margin, see
            :data:`SCANNER_MIN_OBJECT_BEAMS`). One-range sensors are not affected.
    """

    def __init__(
        self,
        sensors: Sequence[SensorSpec],
        background: Mapping[str, np.ndarray],
        *,
        names: Sequence[str],
        margin_m: float,
        stale_after_s: float,
        max_nan_run: int = 0,
        contour_margin_m: float | None = DEFAULT_CONTOUR_MARGIN_M,
        min_object_beams: int = 1,
    ) -> None:
        by_name = {s.name: s for s in sensors}
        _check_names(by_name, names)
        if not (math.isfinite(margin_m) and margin_m >= 0.0):
            raise SafetyError(f"background margin {margin_m} m, expected a finite value >= 0")
        if not (math.isfinite(stale_after_s) and stale_after_s > 0.0):
            raise SafetyError(f"stale_after_s={stale_after_s}, expected a finite value > 0")
        self.max_nan_run = check_count("max_nan_run", max_nan_run)
        self.min_object_beams = check_count("min_object_beams", min_object_beams)
        if self.min_object_beams < 1:
            raise SafetyError(f"min_object_beams={min_object_beams}, expected an integer >= 1")
        if contour_margin_m is not None and not (
            math.isfinite(contour_margin_m) and contour_margin_m > 0.0
        ):
            raise SafetyError(f"contour_margin_m={contour_margin_m}, expected None or > 0 m")
        self.contour_margin_m = contour_margin_m
        self.sensor_names = tuple(names)
        self.margin_m = float(margin_m)
        self.stale_after_s = float(stale_after_s)
        self._specs = [by_name[n] for n in self.sensor_names]
        self._check_specs(stale_after_s)
        self._thresholds: list[np.ndarray] = []
        self._contour: list[np.ndarray] = []
        for spec in self._specs:
            ref = _reference(spec, background)
            self._thresholds.append(np.where(np.isnan(ref), np.inf, ref - self.margin_m))
            # Reference contour: a range past a finite reference by more than the margin (or no
            # echo where the reference has one) is impossible in the cell: a fault.
            limit = (
                np.full(ref.shape, np.inf)
                if contour_margin_m is None
                else np.where(np.isfinite(ref), ref + contour_margin_m, np.inf)
            )
            self._contour.append(limit)
        self._screen_constants()
        self.fast = True
        """Screen valid readings with :meth:`_screen` (False: the full check for every reading,
        the reference the screen is tested against)."""

    def _check_specs(self, stale_after_s: float) -> None:
        """Every used sensor can see an object and fires within ``stale_after_s``."""
        for spec in self._specs:
            if not spec.nearest_echo and spec.n_rays < self.min_object_beams:
                raise SafetyError(
                    f"sensor {spec.name!r} has {spec.n_rays} rays, fewer than "
                    f"min_object_beams={self.min_object_beams}: it could never see an object; "
                    f"expected min_object_beams <= {spec.n_rays}"
                )
            if self.stale_after_s < 1.0 / spec.rate_hz:
                raise SafetyError(
                    f"stale_after_s={stale_after_s} s is shorter than sensor {spec.name!r}'s "
                    f"update period {1.0 / spec.rate_hz:.4g} s: its readings would fault between "
                    "updates; expected stale_after_s >= the period"
                )

    def _screen_constants(self) -> None:
        """The screen's per-sensor constants (see _screen): bounds, and for a one-range sensor
        its threshold and contour as floats; each sensor's owner indices, mask scratch."""
        # Range tolerance for the consistency check: noise can push a range past its limits.
        self._range_tol = [5.0 * s.noise_std + 1e-6 for s in self._specs]
        self._low = [s.min_range - tol for s, tol in zip(self._specs, self._range_tol, strict=True)]
        self._high = [
            s.max_range + tol for s, tol in zip(self._specs, self._range_tol, strict=True)
        ]
        self._shape = [(s.n_ranges,) for s in self._specs]
        # (Scalar screening only for nearest-echo sensors: __call__ reads a one-ray scanner's or
        # laser's foreground as a mask.)
        self._single = [
            float(th[0]) if th.size == 1 and s.nearest_echo else None
            for th, s in zip(self._thresholds, self._specs, strict=True)
        ]
        self._single_contour = [float(c[0]) if c.size == 1 else None for c in self._contour]
        self._owners = []
        for i, spec in enumerate(self._specs):
            owner = np.full(spec.n_ranges if not spec.nearest_echo else spec.n_rays, i, np.intp)
            owner.setflags(write=False)
            self._owners.append(owner)
        self._masks = [np.zeros(s.n_ranges, dtype=bool) for s in self._specs]
        self._runs = [np.zeros(s.n_ranges, dtype=bool) for s in self._specs]

    def check(self, t: float, name: str, reading: SensorReading | None) -> SensorFault | None:
        """The fault of one sensor's reading at time ``t`` [s], or None when it is valid."""
        i = self.sensor_names.index(name)
        return self._check(t, i, reading)[0]

    def _check(
        self, t: float, i: int, reading: SensorReading | None
    ) -> tuple[SensorFault | None, np.ndarray | None]:
        spec = self._specs[i]
        name = spec.name
        if reading is None:
            return SensorFault(name, "missing", f"no reading of sensor {name!r}"), None
        if reading.sensor != name:
            return SensorFault(
                name,
                "inconsistent",
                f"reading filed under {name!r} names sensor {reading.sensor!r}",
            ), None
        if reading.lockout:
            rated = "" if spec.safety_rated else " (a sensor that is not safety-rated)"
            return SensorFault(
                name,
                "sensor_self_test",
                f"sensor {name!r}{rated} reports lock-out at t={reading.t} s: its self-test "
                "found a frozen or stuck measurement",
            ), None
        t_read = float(reading.t)
        if not math.isfinite(t_read) or t_read > t + 1e-9:
            return SensorFault(
                name, "inconsistent", f"reading time {t_read} s, expected finite and <= t={t} s"
            ), None
        if t - t_read > self.stale_after_s:
            return SensorFault(
                name,
                "stale",
                f"reading is {t - t_read:.4f} s old, expected <= {self.stale_after_s} s",
            ), None
        try:
            ranges = np.asarray(reading.ranges, dtype=float)
        except (TypeError, ValueError):
            return SensorFault(name, "wrong_shape", "ranges are not an array of numbers"), None
        if ranges.shape != (spec.n_ranges,):
            return SensorFault(
                name,
                "wrong_shape",
                f"ranges have shape {ranges.shape}, expected ({spec.n_ranges},)",
            ), None
        run = longest_nan_run(ranges)
        if run > self.max_nan_run:
            return SensorFault(
                name,
                "nan",
                f"{int(np.isnan(ranges).sum())} NaN rays, longest run {run}, "
                f"tolerated run {self.max_nan_run}",
            ), None
        finite = np.isfinite(ranges)
        tol = self._range_tol[i]
        bad = (finite & ((ranges < spec.min_range - tol) | (ranges > spec.max_range + tol))) | (
            ranges == -np.inf
        )
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            return SensorFault(
                name,
                "inconsistent",
                f"ray {k} range {ranges[k]} m, expected in [{spec.min_range}, {spec.max_range}] "
                "m, inf or NaN",
            ), None
        beyond = ranges > self._contour[i]  # NaN compares False: dropouts are handled above
        if beyond.any():
            k = int(np.flatnonzero(beyond)[0])
            return SensorFault(
                name,
                "contour",
                f"ray {k} range {ranges[k]} m beyond its empty-cell reference "
                f"{self._contour[i][k] - (self.contour_margin_m or 0.0):.3f} m by more than "
                f"{self.contour_margin_m} m (blinded, stuck or masked)",
            ), None
        return None, ranges

    def _screen(
        self, t: float, i: int, reading: SensorReading | None
    ) -> tuple[float, np.ndarray, np.ndarray | bool] | None:
        """The fast path of :meth:`_check`: ``(t_read, ranges, foreground)`` for a reading that
        passes every check, None for one that may not (then :meth:`_check` decides).

        The same tests as :meth:`_check` on a float64 array of the right shape: scalar ones for
        a one-range sensor (``foreground`` a bool),
        :func:`fenceless.safety.perception.foreground_kernels.screen_ranges` for the others
        (``foreground`` the mask; with the kernels off, None: the full check).
        """
        if reading is None or reading.lockout or reading.sensor != self.sensor_names[i]:
            return None
        t_read = float(reading.t)
        if not (t_read <= t + 1e-9 and t - t_read <= self.stale_after_s and t_read > -math.inf):
            return None
        ranges = reading.ranges
        if (
            type(ranges) is not np.ndarray
            or ranges.dtype != np.float64
            or ranges.shape != self._shape[i]
        ):
            return None
        threshold = self._single[i]
        if threshold is not None:
            r = float(ranges[0])
            contour = self._single_contour[i]
            if (
                r != r
                or r == -math.inf
                or (r != math.inf and (r < self._low[i] or r > self._high[i]))
                or (contour is not None and r > contour)
            ):
                return None
            return t_read, ranges, r < threshold
        if not jit.ENABLED:
            return None
        mask = self._masks[i]
        count = _kernels().screen_ranges(
            ranges,
            self._low[i],
            self._high[i],
            self._contour[i],
            self._thresholds[i],
            self.max_nan_run,
            mask,
        )
        if count < 0:
            return None
        return t_read, ranges, mask if count else False

    def __call__(self, t: float, readings: Mapping[str, SensorReading]) -> Perception:
        """Check every used sensor's newest reading at time ``t`` [s] and extract foreground.

        Points come only from sensors without fault; ``Perception.faults`` lists the others.
        """
        faults: list[SensorFault] = []
        chunks: list[np.ndarray] = []
        owners: list[np.ndarray] = []
        times: dict[str, float] = {}
        newest = -math.inf
        for i, spec in enumerate(self._specs):
            reading = readings.get(spec.name)
            screened = self._screen(t, i, reading) if self.fast else None
            if screened is None:
                fault, checked = self._check(t, i, reading)
                if fault is not None or checked is None or reading is None:
                    if fault is not None:
                        faults.append(fault)
                    continue
                ranges = checked
                t_read = float(reading.t)
                # NaN and inf compare False: neither is foreground.
                mask: np.ndarray | bool = ranges < self._thresholds[i]
            else:
                t_read, ranges, mask = screened
            times[spec.name] = t_read
            newest = max(newest, t_read)
            if spec.nearest_echo:
                if mask if isinstance(mask, bool) else mask[0]:
                    pts = spec.position_in_world + ranges[0] * spec.ray_directions_in_world
                    chunks.append(pts)
                    owners.append(self._owners[i])
            elif isinstance(mask, np.ndarray) and mask.any():
                if self.min_object_beams > 1:
                    if jit.ENABLED:
                        runs = self._runs[i]
                        if not _kernels().object_runs(mask, self.min_object_beams, runs):
                            continue
                        mask = runs
                    else:
                        mask = object_runs(mask, self.min_object_beams)
                        if not mask.any():
                            continue
                r = ranges[mask]
                pts = spec.position_in_world + r[:, None] * spec.ray_directions_in_world[mask]
                chunks.append(pts)
                owners.append(self._owners[i][: r.shape[0]])
        if chunks:
            points = np.concatenate(chunks) if len(chunks) > 1 else chunks[0]
            index = np.concatenate(owners) if len(owners) > 1 else owners[0]
        else:
            points = np.zeros((0, 3))
            index = np.zeros(0, dtype=np.intp)
        return Perception(
            points, index, self.sensor_names, tuple(faults), newest, reading_times=times
        )


def _kernels() -> ModuleType:
    """:mod:`fenceless.safety.perception.foreground_kernels`, imported (compiled or loaded) at the
    first use."""
    global _KERNELS
    if _KERNELS is None:
        from fenceless.safety.perception import foreground_kernels as kernels

        _KERNELS = kernels
    return _KERNELS


_KERNELS: ModuleType | None = None


def _check_names(by_name: Mapping[str, SensorSpec], names: Sequence[str]) -> None:
    """``names`` are some of the sensors, each once."""
    if not names:
        raise SafetyError(
            f"no sensors to use; expected at least one of {sorted(by_name)} "
            "(for zones/ssm: sensors of kind 'scanner' by default)"
        )
    unknown = [n for n in names if n not in by_name]
    if unknown:
        raise SafetyError(f"unknown sensor name(s) {unknown}; valid choices: {sorted(by_name)}")
    if len(set(names)) != len(names):
        raise SafetyError(f"sensor names {list(names)} contain duplicates")


def _reference(spec: SensorSpec, background: Mapping[str, np.ndarray]) -> np.ndarray:
    """Sensor ``spec``'s empty-cell reference from ``background``, checked."""
    if spec.name not in background:
        raise SafetyError(
            f"sensor {spec.name!r} has no empty-cell background reference; "
            f"references given for {sorted(background)}"
        )
    ref = np.asarray(background[spec.name], dtype=float)
    if ref.shape != (spec.n_ranges,):
        raise SafetyError(
            f"background of sensor {spec.name!r} has shape {ref.shape}, expected ({spec.n_ranges},)"
        )
    if (ref < 0.0).any():
        raise SafetyError(
            f"background of sensor {spec.name!r} has negative ranges "
            f"(min {float(np.nanmin(ref))} m), expected >= 0, inf or NaN"
        )
    return ref
