"""What a policy sees: one :class:`~fenceless.safety.base.Observation` as a flat dict of
float32 arrays of fixed shapes (the Gymnasium environment's observation and the ``policy:``
safeguard's input are built here, by the same code).

Only what a safeguard may see is in it (the readings, the robot state from the encoders, the
planned path); never the ground truth. For each sensor ``S`` of the layout (in the layout's
order) and for the robot and its path (``n`` joints, ``K`` look-ahead times):

====================== ======== ===========================================================
key                    shape    value
====================== ======== ===========================================================
``S/range_m``          (r,)     each reported range [m] in ``[0, max_range]``; ``inf`` (no
                                echo) and every invalid ray read ``max_range``
``S/no_echo``          (r,)     1 where the range was ``inf`` (no echo within ``max_range``)
``S/valid``            (r,)     1 where the ray holds a usable range: ``inf`` or a finite
                                value in ``[0, max_range]``; 0 for NaN (dropout, fault),
                                ``-inf``, a value beyond ``max_range`` or below 0, and for
                                every ray of a reading that is missing (the sensor has not
                                fired yet), of the wrong shape, or stamped in the future or
                                with a non-finite time
``S/age_s``            (1,)     age of the newest reading, ``t - reading.t`` [s], in
                                ``[0, max_age_s]`` (``max_age_s`` when missing or invalid)
``robot/q``            (n,)     joint positions [rad, m] (the encoders)
``robot/qd``           (n,)     joint velocities [rad/s, m/s]
``robot/path_speed``   (1,)     τ̇, how fast path time runs (1 = nominal timing)
``robot/tool_m``       (3,)     tool position in the world [m]
``robot/tool_speed``   (1,)     tool speed [m/s]
``robot/valid``        (1,)     1 when the state above (and the path below) is well-formed
                                and finite; else 0 and every robot and path value is 0
``path/tool_m``        (K, 3)   tool positions in the world [m] at the path times
                                ``τ + h_k`` (``path_horizons_s``), at NOMINAL timing
                                (``path_speed=1``: a stopped robot's own-timing look-ahead
                                never moves, so it cannot tell where resuming leads)
====================== ======== ===========================================================

``r`` is the sensor's ``n_ranges`` (a scanner's beams; 1 for a nearest-echo ranger). Flags are
0.0 or 1.0. Ranges that arrived below ``min_range`` are kept as reported (the simulator never
gives them; a real sensor clamps them).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from fenceless.safety.base import Observation
from fenceless.safety.errors import SafetyError
from fenceless.safety.robot import robot_geometry
from fenceless.safety.sensing import SensorReading, SensorSpec

DEFAULT_PATH_HORIZONS_S = (0.25, 0.5, 1.0, 2.0)
"""Look-ahead times of the path view [s]: within the robot's stopping time and a step of the
worker (a person walks 0.4-3.2 m in 0.25-2 s at ISO 13855's 1.6 m/s)."""

DEFAULT_MAX_AGE_S = 1.0
"""Ages of readings are clipped to this [s]; a missing reading reads it."""

SEPARATOR = "/"
"""Between the parts of a key (``scanner_0/range_m``); no dots: PyTorch module names (a
stable-baselines3 ``MultiInputPolicy`` builds one per key) may not hold them."""


@dataclass(frozen=True)
class Field:
    """One entry of the observation: its key, shape and bounds (float32)."""

    key: str
    shape: tuple[int, ...]
    low: float
    high: float


@dataclass(frozen=True)
class ObservationLayout:
    """The observation's fields for one cell (see the module docstring).

    Attributes:
        sensors: the sensor layout (``SafeguardContext.sensors``).
        n_joints: the robot's joint count.
        path_horizons_s: look-ahead times of the path view [s], each >= 0.
        max_age_s: the largest reported reading age [s].
    """

    sensors: tuple[SensorSpec, ...]
    n_joints: int
    path_horizons_s: tuple[float, ...] = DEFAULT_PATH_HORIZONS_S
    max_age_s: float = DEFAULT_MAX_AGE_S
    _dt: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "sensors", tuple(self.sensors))
        names = [s.name for s in self.sensors]
        if len(set(names)) != len(names) or any(SEPARATOR in n or "." in n for n in names):
            raise SafetyError(f"sensor names {names}: expected unique names without '/' or '.'")
        if isinstance(self.n_joints, bool) or not isinstance(self.n_joints, int):
            raise SafetyError(f"n_joints={self.n_joints!r}, expected an integer >= 1")
        if self.n_joints < 1:
            raise SafetyError(f"n_joints={self.n_joints!r}, expected an integer >= 1")
        h = check_horizons(self.path_horizons_s)
        object.__setattr__(self, "path_horizons_s", h)
        if not (math.isfinite(self.max_age_s) and self.max_age_s > 0.0):
            raise SafetyError(f"max_age_s={self.max_age_s!r}, expected a finite value > 0 s")
        dt = np.array(h, dtype=float)
        dt.setflags(write=False)  # the path view caches rows asked for at read-only times
        object.__setattr__(self, "_dt", dt)

    def fields(self) -> tuple[Field, ...]:
        """Every field, in key order of :meth:`build`'s dict."""
        out: list[Field] = []
        for s in self.sensors:
            r, top = (s.n_ranges,), float(s.max_range)
            out += [
                Field(key(s.name, "range_m"), r, 0.0, top),
                Field(key(s.name, "no_echo"), r, 0.0, 1.0),
                Field(key(s.name, "valid"), r, 0.0, 1.0),
                Field(key(s.name, "age_s"), (1,), 0.0, float(self.max_age_s)),
            ]
        n, inf = (self.n_joints,), math.inf
        out += [
            Field("robot/q", n, -inf, inf),
            Field("robot/qd", n, -inf, inf),
            Field("robot/path_speed", (1,), -inf, inf),
            Field("robot/tool_m", (3,), -inf, inf),
            Field("robot/tool_speed", (1,), 0.0, inf),
            Field("robot/valid", (1,), 0.0, 1.0),
            Field("path/tool_m", (len(self.path_horizons_s), 3), -inf, inf),
        ]
        return tuple(out)

    def build(self, observation: Observation) -> dict[str, np.ndarray]:
        """The observation's arrays (float32, the shapes of :meth:`fields`)."""
        out: dict[str, np.ndarray] = {}
        t = float(observation.t)
        for s in self.sensors:
            out.update(self._sensor(s, observation.readings.get(s.name), t))
        out.update(self._robot(observation))
        return out

    def _sensor(
        self, s: SensorSpec, reading: SensorReading | None, t: float
    ) -> dict[str, np.ndarray]:
        n, top = s.n_ranges, float(s.max_range)
        ranges = np.full(n, top, dtype=np.float32)
        no_echo = np.zeros(n, dtype=np.float32)
        valid = np.zeros(n, dtype=np.float32)
        age = self.max_age_s
        raw = _ranges(reading, n, t)
        if raw is not None:
            assert reading is not None
            age = min(self.max_age_s, max(0.0, t - float(reading.t)))
            inf = np.isposinf(raw)
            with np.errstate(invalid="ignore"):
                ok = inf | (np.isfinite(raw) & (raw >= 0.0) & (raw <= top))
            ranges[ok & ~inf] = raw[ok & ~inf]
            no_echo[inf] = 1.0
            valid[ok] = 1.0
        name = s.name
        return {
            key(name, "range_m"): ranges,
            key(name, "no_echo"): no_echo,
            key(name, "valid"): valid,
            key(name, "age_s"): np.array([age], dtype=np.float32),
        }

    def _robot(self, observation: Observation) -> dict[str, np.ndarray]:
        n, k = self.n_joints, len(self.path_horizons_s)
        robot = observation.robot
        values = _robot_values(observation, n, self._dt)
        if values is None:
            q = qd = np.zeros(n)
            tool, path = np.zeros(3), np.zeros((k, 3))
            ps = speed = 0.0
            ok = 0.0
        else:
            q, qd, tool, path = values
            ps, speed, ok = float(robot.path_speed), float(robot.tool_speed), 1.0
        f32 = np.float32
        return {
            "robot/q": np.asarray(q, dtype=f32),
            "robot/qd": np.asarray(qd, dtype=f32),
            "robot/path_speed": np.array([ps], dtype=f32),
            "robot/tool_m": np.asarray(tool, dtype=f32),
            "robot/tool_speed": np.array([max(0.0, speed)], dtype=f32),
            "robot/valid": np.array([ok], dtype=f32),
            "path/tool_m": np.asarray(path, dtype=f32),
        }


def key(sensor: str, part: str) -> str:
    """The key of ``part`` of sensor ``sensor``'s entries: ``scanner_0/range_m``."""
    return f"{sensor}{SEPARATOR}{part}"


def check_horizons(horizons: Sequence[float]) -> tuple[float, ...]:
    """``horizons`` as a tuple of finite floats >= 0, at least one (SafetyError otherwise)."""
    try:
        h = tuple(float(v) for v in horizons)
    except (TypeError, ValueError):
        raise SafetyError(
            f"path_horizons_s={horizons!r}, expected a list of times >= 0 s"
        ) from None
    if not h or not all(math.isfinite(v) and v >= 0.0 for v in h):
        raise SafetyError(f"path_horizons_s={horizons!r}, expected at least one time >= 0 s")
    return h


def _ranges(reading: SensorReading | None, n: int, t: float) -> np.ndarray | None:
    """The reading's ranges as a float array of shape (n,), or None when the whole reading is
    unusable (missing, wrong shape or type, a time in the future or not finite)."""
    if reading is None:
        return None
    try:
        rt = float(reading.t)
        raw = np.asarray(reading.ranges, dtype=float)
    except (TypeError, ValueError):
        return None
    if raw.shape != (n,) or not math.isfinite(rt) or rt > t + 1e-9:
        return None
    return raw


def _robot_values(
    observation: Observation, n: int, dt: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """Joints, joint speeds, tool and path look-ahead if all are well-formed and finite."""
    robot = observation.robot
    if robot_geometry(robot) is None:
        return None
    try:
        q = np.asarray(robot.q, dtype=float)
        qd = np.asarray(robot.qd, dtype=float)
        path = np.asarray(observation.path.tool_positions(dt, path_speed=1.0), dtype=float)
    except (TypeError, ValueError):
        return None
    tool = np.asarray(robot.tool_position_in_world, dtype=float)
    if q.shape != (n,) or qd.shape != (n,) or path.shape != (dt.shape[0], 3):
        return None
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd)) and np.all(np.isfinite(path))):
        return None
    return q, qd, tool, path
