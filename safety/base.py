"""The safeguard interface: what a safeguard is told, what it sees each cycle, what it returns.

A safeguard is configured once (a frozen, validated dataclass), told the cell (sensor layout,
stopping behaviour, empty-cell background, the hazard envelope) by a :class:`SafeguardContext`,
and at every safety cycle gets an :class:`Observation`: the sensor readings that arrived, the
robot state and a view of the robot's planned path. It returns a
:class:`~fenceless.safety.decision.Decision`.

Every safeguard shares one update path: :meth:`Safeguard.update` checks the readings of the
sensors it uses with its :class:`~fenceless.safety.perception.foreground.ForegroundFilter` (one
fault vocabulary for all) and hands the resulting
:class:`~fenceless.safety.perception.foreground.Perception` to :meth:`Safeguard.decide`,
which an oracle ablation can also call directly. Nothing here knows about PyBullet: a safeguard
could run on a real controller unchanged.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from types import MappingProxyType
from typing import ClassVar, Generic, TypeVar

import numpy as np

from fenceless.safety.decision import Decision
from fenceless.safety.errors import SafetyError
from fenceless.safety.perception.foreground import ForegroundFilter, Perception
from fenceless.safety.perception.self_filter import SelfFilter
from fenceless.safety.robot import PlannedPathView, RobotState
from fenceless.safety.sensing import SensorReading, SensorSpec
from fenceless.safety.stopping import StoppingBehaviour


@dataclass(frozen=True)
class Observation:
    """What a safeguard may see at one safety cycle (all of it; nothing of the ground truth).

    Attributes:
        t: time [s].
        readings: the newest reading of every sensor that has fired, by name (read-only
            mapping; a reading may be older than one cycle).
        robot: the robot state from the commanded (= encoder) joints.
        path: a view of the robot's planned path from the current path time.
    """

    t: float
    readings: Mapping[str, SensorReading]
    robot: RobotState
    path: PlannedPathView


@dataclass(frozen=True)
class SafeguardConfig:
    """Base of every safeguard config. Subclasses are frozen and validate in ``__post_init__``.

    Attributes:
        stale_after_s: a sensor whose newest reading is older than this is treated as failed [s].
    """

    stale_after_s: float = 0.05

    def __post_init__(self) -> None:
        if not (math.isfinite(self.stale_after_s) and self.stale_after_s > 0.0):
            raise SafetyError(f"stale_after_s={self.stale_after_s}, expected > 0")


@dataclass(frozen=True)
class SafeguardContext:
    """What a safeguard is told once, before the episode.

    Attributes:
        sensors: the sensor layout.
        stopping: the robot's stopping behaviour.
        background: empty-cell reference ranges per sensor name, each shape (n_ranges,) [m]
            (read-only mapping).
        envelope_radius_m: radius of the robot's hazard envelope around its base axis [m]
            (reach + largest link radius), or None when unknown.
        axis_xy_m: the base (J1) axis in the world floor plane [m].
        cycle_time_s: the safety-cycle period [s] (how often ``update`` is called), or None.
        n_joints: the robot's joint count (the length of ``RobotState.q``), or None.
        robot_kinetic_energy_j: the robot's largest kinetic energy on the nominal path at path
            speed 1 [J] (from its inertias), or None when unknown (:mod:`fenceless.safety.pfl`).
        robot_height_band_m: the lowest and highest point of the moving link capsules (radii
            included) over the nominal path [m], or None when unknown.
    """

    sensors: Sequence[SensorSpec]
    stopping: StoppingBehaviour
    background: Mapping[str, np.ndarray] = field(default_factory=dict)
    envelope_radius_m: float | None = None
    axis_xy_m: tuple[float, float] = (0.0, 0.0)
    cycle_time_s: float | None = None
    n_joints: int | None = None
    robot_kinetic_energy_j: float | None = None
    robot_height_band_m: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "sensors", tuple(self.sensors))
        object.__setattr__(self, "background", MappingProxyType(dict(self.background)))
        r = self.envelope_radius_m
        if r is not None and not (math.isfinite(r) and r > 0.0):
            raise SafetyError(f"envelope_radius_m={r}, expected None or a finite value > 0 m")
        axis = tuple(float(v) for v in self.axis_xy_m)
        if len(axis) != 2 or not all(math.isfinite(v) for v in axis):
            raise SafetyError(f"axis_xy_m={self.axis_xy_m!r}, expected two finite numbers [m]")
        object.__setattr__(self, "axis_xy_m", axis)
        c = self.cycle_time_s
        if c is not None and not (math.isfinite(c) and c > 0.0):
            raise SafetyError(f"cycle_time_s={c}, expected None or a finite value > 0 s")
        n = self.n_joints
        if n is not None and (isinstance(n, bool) or not isinstance(n, int) or n < 1):
            raise SafetyError(f"n_joints={n!r}, expected None or an integer >= 1")
        e = self.robot_kinetic_energy_j
        if e is not None and not (math.isfinite(e) and e >= 0.0):
            raise SafetyError(f"robot_kinetic_energy_j={e}, expected None or a finite value >= 0 J")
        band = self.robot_height_band_m
        if band is not None:
            lo, hi = (float(v) for v in band)
            if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
                raise SafetyError(
                    f"robot_height_band_m={band!r}, expected None or (low, high) [m], low <= high"
                )
            object.__setattr__(self, "robot_height_band_m", (lo, hi))

    def sensor(self, name: str) -> SensorSpec:
        """The sensor called ``name`` (SafetyError listing the valid names otherwise)."""
        for s in self.sensors:
            if s.name == name:
                return s
        raise SafetyError(
            f"unknown sensor {name!r}; valid choices: {[s.name for s in self.sensors]}"
        )


ConfigT = TypeVar("ConfigT", bound=SafeguardConfig)


class Safeguard(ABC, Generic[ConfigT]):
    """Base class of all safeguards: configured once, then ``update`` every safety cycle.

    Subclasses set ``name`` and ``config_class``, build the filter of the sensors they use in
    :meth:`make_filter` (None: no sensors) and decide in :meth:`decide`.
    """

    name: ClassVar[str] = "base"
    config_class: ClassVar[type[SafeguardConfig]] = SafeguardConfig

    def __init__(self, config: ConfigT, context: SafeguardContext) -> None:
        if not isinstance(config, self.config_class):
            raise SafetyError(
                f"safeguard {self.name!r} takes a {self.config_class.__name__}, "
                f"got {type(config).__name__}"
            )
        self.config: ConfigT = config
        self.context = context
        self.filter: ForegroundFilter | None = self.make_filter()
        self.self_filter: SelfFilter | None = self.make_self_filter()

    def make_filter(self) -> ForegroundFilter | None:
        """The foreground filter of the sensors this safeguard uses (None: it reads none)."""
        return None

    def make_self_filter(self) -> SelfFilter | None:
        """What removes the robot's own links from the perception
        (:mod:`fenceless.safety.perception.self_filter`), with the config's
        ``self_filter_margin_m`` when it has one (None there, or no sensors read: off)."""
        margin = getattr(self.config, "self_filter_margin_m", None)
        if margin is None or self.filter is None:
            return None
        stop = self.context.stopping
        return SelfFilter(
            [self.context.sensor(n) for n in self.filter.sensor_names],
            float(margin),
            max_point_speed_mps=stop.max_point_speed,
            max_path_acceleration=stop.max_path_acceleration,
        )

    def update(self, observation: Observation) -> Decision:
        """The override for this cycle: check and filter the readings of ``observation``,
        remove the robot's own echoes (the self-filter, by the robot's known pose), then
        :meth:`decide` on the resulting :class:`~fenceless.safety.perception.foreground.Perception`.
        """
        t = observation.t
        f = self.filter
        seen = Perception.nothing(t) if f is None else f(t, observation.readings)
        if self.self_filter is not None and seen.points_in_world.shape[0]:
            seen = self.self_filter(t, seen, observation.robot, observation.path)
        return self.decide(t, seen, observation.robot, observation.path)

    @abstractmethod
    def decide(
        self, t: float, seen: Perception, robot: RobotState, path: PlannedPathView
    ) -> Decision:
        """The override from an already computed :class:`Perception` (e.g. an oracle's)."""

    def sensor_names(self) -> tuple[str, ...]:
        """The sensors this safeguard reads (a simulator need not simulate the others)."""
        return () if self.filter is None else self.filter.sensor_names

    def reset(self, t: float) -> None:
        """A manual reset at time ``t`` [s]: a person outside the hazard zone presses the reset
        button, confirming that nobody is inside. A safeguard that holds the robot for a person
        it lost from view releases it (only then); the default does nothing."""

    def settings(self) -> dict[str, object]:
        """The safeguard's settings as plain JSON-able values (for ``summary.json``)."""
        return {"name": self.name, **asdict(self.config)}
