"""What a range sensor is and what it reports: the contract between the cell and the safeguards.

A range sensor gives ranges only [m]: ``inf`` when no echo comes back within its maximum range,
``nan`` when the reading is missing (dropout, fault). A sensor either reports one range per ray
(a scanner's beams) or, with ``nearest_echo``, ONE range per update: the nearest echo anywhere in
its beam, without a direction (an ultrasonic ranger hears the first echo). The cell's sensor
kinds (``fenceless.cell.sensors.kinds``) fill these structures; the safety code never imports the
simulator.

**Safety-rated sensors.** A sensor may be *safety-rated* (``SensorSpec.safety_rated``): an
electro-sensitive protective device of type 3 under IEC 61496-1/-3 (a safety laser scanner) tests
itself and, when a single fault would leave it unable to switch off (a frozen or stuck
measurement), goes to *lock-out* within its response time (``SensorSpec.response_time_s``). Such a
sensor marks its readings from then on with ``SensorReading.lockout``; the safeguards' reading
checks (:class:`fenceless.safety.perception.foreground.ForegroundFilter`) turn a lock-out into the
fault ``fault:sensor_self_test`` and stop the robot. An unrated sensor (an ultrasonic ranger, a
laser distance sensor) never sets it: its failures show only where its ranges do.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fenceless.safety.errors import SafetyError
from fenceless.safety.validation import readonly


@dataclass(frozen=True)
class SensorSpec:
    """Where a range sensor is and which rays it casts (all in the world frame).

    Attributes:
        name: unique sensor name.
        kind: the sensor kind's name (``"scanner"``, ``"ultrasonic"``, ``"laser"``, ...;
            safeguards select their sensors by it).
        position_in_world: ray origin [m], shape (3,), read-only.
        ray_directions_in_world: unit ray directions, shape (n_rays, 3), read-only.
        min_range: shortest range reported [m]; closer echoes read as ``min_range``.
        max_range: longest range [m]; beyond it the reading is ``inf`` (no echo).
        rate_hz: update rate [Hz].
        noise_std: Gaussian range noise, one standard deviation [m].
        dropout: probability that a reported range is missing (NaN) in an update.
        nearest_echo: the reading is one range, the nearest echo over all rays (shape (1,));
            otherwise one range per ray (shape (n_rays,)).
        R_world_sensor: the sensor's axes in the world (x = boresight), shape (3, 3), or None.
        beam_half_angles_rad: a nearest-echo sensor's beam as a rectangular pyramid about the
            boresight, half angles (azimuth, elevation) [rad] (``ray_directions_in_world`` are
            then a sample of it), or None.
        safety_rated: the sensor tests itself (type 3 ESPE, IEC 61496-1/-3): a frozen or stuck
            measurement puts it in lock-out within ``response_time_s`` (see the module doc).
        response_time_s: a safety-rated sensor's response time [s] (at least one update
            period); None for an unrated sensor.
    """

    name: str
    kind: str
    position_in_world: np.ndarray
    ray_directions_in_world: np.ndarray
    min_range: float
    max_range: float
    rate_hz: float
    noise_std: float = 0.0
    dropout: float = 0.0
    nearest_echo: bool = False
    R_world_sensor: np.ndarray | None = None
    beam_half_angles_rad: tuple[float, float] | None = None
    safety_rated: bool = False
    response_time_s: float | None = None

    def __post_init__(self) -> None:
        if not (isinstance(self.kind, str) and self.kind):
            raise SafetyError(f"sensor {self.name!r}: kind {self.kind!r}, expected a kind name")
        p = np.array(self.position_in_world, dtype=float)
        d = np.array(self.ray_directions_in_world, dtype=float)
        if p.shape != (3,):
            raise SafetyError(
                f"sensor {self.name!r}: position_in_world has shape {p.shape}, expected (3,)"
            )
        if d.ndim != 2 or d.shape[1] != 3 or d.shape[0] < 1:
            raise SafetyError(
                f"sensor {self.name!r}: ray_directions_in_world has shape {d.shape}, "
                "expected (n_rays, 3) with n_rays >= 1"
            )
        norms = np.linalg.norm(d, axis=1)
        if not np.all(np.isfinite(norms)) or np.any(norms < 1e-9):
            raise SafetyError(f"sensor {self.name!r}: ray directions must be finite and non-zero")
        if not (0.0 <= self.min_range < self.max_range < math.inf):
            raise SafetyError(
                f"sensor {self.name!r}: ranges min={self.min_range}, max={self.max_range}; "
                "expected 0 <= min_range < max_range < inf"
            )
        if not self.rate_hz > 0.0:
            raise SafetyError(f"sensor {self.name!r}: rate_hz={self.rate_hz}, expected > 0")
        if not self.noise_std >= 0.0:
            raise SafetyError(f"sensor {self.name!r}: noise_std={self.noise_std}, expected >= 0")
        if not 0.0 <= self.dropout < 1.0:
            raise SafetyError(f"sensor {self.name!r}: dropout={self.dropout}, expected in [0, 1)")
        unit = d / norms[:, None]
        for a in (p, unit):
            a.setflags(write=False)
        object.__setattr__(self, "position_in_world", p)
        object.__setattr__(self, "ray_directions_in_world", unit)
        object.__setattr__(self, "nearest_echo", bool(self.nearest_echo))
        if self.R_world_sensor is not None:
            R = np.array(self.R_world_sensor, dtype=float)
            if R.shape != (3, 3) or not np.allclose(R.T @ R, np.eye(3), atol=1e-6):
                raise SafetyError(
                    f"sensor {self.name!r}: R_world_sensor is not a 3x3 rotation matrix"
                )
            R.setflags(write=False)
            object.__setattr__(self, "R_world_sensor", R)
        if self.beam_half_angles_rad is not None:
            h = tuple(float(v) for v in self.beam_half_angles_rad)
            if len(h) != 2 or not all(0.0 < v < math.pi / 2 for v in h):
                raise SafetyError(
                    f"sensor {self.name!r}: beam_half_angles_rad={self.beam_half_angles_rad!r}, "
                    "expected two angles in (0, pi/2)"
                )
            object.__setattr__(self, "beam_half_angles_rad", h)
        self._check_rating()

    def _check_rating(self) -> None:
        if not isinstance(self.safety_rated, bool):
            raise SafetyError(
                f"sensor {self.name!r}: safety_rated={self.safety_rated!r}, expected true or false"
            )
        rt = self.response_time_s
        if not self.safety_rated:
            if rt is not None:
                raise SafetyError(
                    f"sensor {self.name!r}: response_time_s={rt!r} on a sensor that is not "
                    "safety-rated; expected None (or safety_rated=True)"
                )
            return
        period = 1.0 / self.rate_hz
        if rt is None or isinstance(rt, bool) or not (math.isfinite(rt) and rt >= period - 1e-12):
            raise SafetyError(
                f"sensor {self.name!r}: response_time_s={rt!r} on a safety-rated sensor, "
                f"expected a finite time >= its update period {period:.4g} s"
            )
        object.__setattr__(self, "response_time_s", float(rt))

    @property
    def n_rays(self) -> int:
        """Number of rays."""
        return int(self.ray_directions_in_world.shape[0])

    @property
    def n_ranges(self) -> int:
        """Length of a reading: 1 for a nearest-echo sensor, else ``n_rays``."""
        return 1 if self.nearest_echo else self.n_rays


@dataclass(frozen=True)
class SensorReading:
    """One update of one range sensor.

    Attributes:
        sensor: the sensor's name.
        t: time of the measurement [s].
        ranges: range per reported ray [m], shape (n_ranges,) (a read-only view when an
            array); ``inf`` = no echo within range, ``nan`` = no valid reading (dropout, fault).
            Not validated here: a safeguard checks every reading it uses.
        lockout: the sensor's own self-test found a fault and the sensor is in lock-out
            (a safety-rated sensor only, see the module doc): the ranges must not be used.
            False by default, so readings made without it mean what they always meant.
    """

    sensor: str
    t: float
    ranges: np.ndarray
    lockout: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "ranges", readonly(self.ranges))


SCANNER_MIN_OBJECT_BEAMS = 2
"""A scanner's foreground object must cover this many adjacent beams (zones' and ssm's default).

A safety laser scanner reports an object only above its resolution (ISO 13855 assumes leg
detection at <= 70 mm, e.g. SICK microScan3 resolutions 30-200 mm): one beam whose range noise
(1 cm std) fell past the 5 cm margin is not a person. Without this rule the cell's two scanners
(541 beams at 25 Hz) produced a one-scan phantom about once per three 30 s empty-cell episodes
(``fenceless compare --scenarios empty --safeguards zones --seeds 3``: seed 0 stopped 12.7 s).
With 0.5 degree beams an object of width >= 2 r tan(0.5 deg) always covers two adjacent beams:
44 mm at 2.5 m (beyond every zones field), 96 mm at the scanners' 5.5 m range; the worker's legs
are 140 x 160 mm boxes (``urdf/worker/worker.urdf``)."""


def object_runs(mask: np.ndarray, k: int) -> np.ndarray:
    """``mask`` (bool, (n,)) with only its runs of at least ``k`` consecutive True kept."""
    n = mask.shape[0]
    if k <= 1 or n == 0:
        return mask
    if k > n:
        return np.zeros(n, dtype=bool)
    # windows[j]: mask[j : j + k] all True; a ray is kept when some window holding it is full
    c = np.concatenate(([0], np.cumsum(mask, dtype=np.int64)))
    windows = (c[k:] - c[:-k]) == k
    keep = np.zeros(n + 1, dtype=np.int64)
    keep[: n - k + 1] += windows
    keep[k : n + 1] -= windows
    out: np.ndarray = np.cumsum(keep[:n]) > 0
    return out
