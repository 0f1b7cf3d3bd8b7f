"""The sensor layout of a cell: which sensors stand where.

Every frame of the fixtures URDF called ``mount_<prefix><id>`` carries a sensor of the kind
registered with that prefix (:mod:`fenceless.cell.sensors.kinds`), named ``<prefix><id>``, at the
frame's pose (origin = optical centre, x axis = boresight), with the kind's cell defaults. A
:class:`Layout` picks which of those mounts are fitted and may add sensors at explicit poses;
the named layouts shipped with the cell are in :data:`LAYOUTS`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from fenceless.cell.errors import CellError
from fenceless.cell.sensors.kinds import SENSOR_KINDS, sensor_pose
from fenceless.safety.sensing import SensorSpec

MOUNT_PREFIX = "mount_"


@dataclass(frozen=True)
class SensorMount:
    """A sensor at an explicit pose (world frame).

    Attributes:
        name: unique sensor name.
        kind: a registered sensor kind (``fenceless.cell.sensors.kinds.SENSOR_KINDS``).
        position_m: optical centre [m], (x, y, z).
        yaw_deg: boresight azimuth about world z [deg] (0 = +x).
        pitch_deg: boresight tilt [deg], positive = down.
        settings: overrides of the kind's cell defaults (factory keyword arguments).
    """

    name: str
    kind: str
    position_m: tuple[float, float, float]
    yaw_deg: float = 0.0
    pitch_deg: float = 0.0
    settings: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not (isinstance(self.name, str) and self.name):
            raise CellError(f"sensor mount name {self.name!r}, expected a non-empty name")
        if self.kind not in SENSOR_KINDS:
            raise CellError(
                f"sensor {self.name!r}: kind {self.kind!r}, expected one of {sorted(SENSOR_KINDS)}"
            )
        p = tuple(float(v) for v in self.position_m)
        if len(p) != 3 or not all(math.isfinite(v) for v in p):
            raise CellError(
                f"sensor {self.name!r}: position_m={self.position_m!r}, expected 3 numbers [m]"
            )
        for name in ("yaw_deg", "pitch_deg"):
            if not math.isfinite(float(getattr(self, name))):
                raise CellError(
                    f"sensor {self.name!r}: {name}={getattr(self, name)!r}, expected degrees"
                )
        object.__setattr__(self, "position_m", p)
        object.__setattr__(self, "settings", MappingProxyType(dict(self.settings)))

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickle by the constructor's arguments (a read-only ``settings`` mapping has no pickle
        of its own; batch workers receive layouts)."""
        args = (self.name, self.kind, self.position_m, self.yaw_deg, self.pitch_deg)
        return (SensorMount, (*args, dict(self.settings)))

    def pose(self) -> np.ndarray:
        """``T_world_sensor``, shape (4, 4)."""
        return sensor_pose(
            self.position_m, yaw=math.radians(self.yaw_deg), pitch=math.radians(self.pitch_deg)
        )


@dataclass(frozen=True)
class Layout:
    """Which sensors a cell has.

    Attributes:
        name: the layout's name (for summaries).
        mounts: the fixture-mounted sensors fitted, by sensor name (``scanner_0``, ``us_3``,
            ...); None = every mount of the fixtures.
        extra: sensors at explicit poses.
    """

    name: str = "default"
    mounts: tuple[str, ...] | None = None
    extra: tuple[SensorMount, ...] = ()

    def __post_init__(self) -> None:
        if self.mounts is not None:
            object.__setattr__(self, "mounts", tuple(self.mounts))
        object.__setattr__(self, "extra", tuple(self.extra))

    def sensors(
        self, frames: Mapping[str, np.ndarray], noise_free: bool = False
    ) -> list[SensorSpec]:
        """The sensors: the fitted mounts in name order, then the extra ones.

        Args:
            frames: fixture frame name -> pose in the world, shape (4, 4).
            noise_free: build every sensor without noise (the oracle ablation).

        Raises:
            CellError: a named mount does not exist, or two sensors share a name.
        """
        available = mounted_sensor_names(frames)
        wanted = available if self.mounts is None else list(self.mounts)
        unknown = [n for n in wanted if n not in available]
        if unknown:
            raise CellError(
                f"layout {self.name!r}: mounts {unknown} not in the fixtures; valid: {available}"
            )
        specs: list[SensorSpec] = []
        for sensor in sorted(wanted):
            kind = _kind_of(sensor)
            settings = dict(kind.defaults)
            if noise_free:
                settings["noise_std"] = 0.0
            specs.append(kind.make(sensor, frames[MOUNT_PREFIX + sensor], **settings))
        for m in self.extra:
            kind = SENSOR_KINDS[m.kind]
            settings = {**kind.defaults, **m.settings}
            if noise_free:
                settings["noise_std"] = 0.0
            try:
                specs.append(kind.make(m.name, m.pose(), **settings))
            except TypeError as exc:
                raise CellError(
                    f"sensor {m.name!r}: bad settings {dict(m.settings)}: {exc}"
                ) from None
        names = [s.name for s in specs]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise CellError(f"layout {self.name!r}: sensor names {dup} appear twice")
        return specs


def mounted_sensor_names(frames: Mapping[str, np.ndarray]) -> list[str]:
    """The sensors the fixtures' mount frames carry, sorted."""
    out = []
    for name in sorted(frames):
        if name.startswith(MOUNT_PREFIX):
            sensor = name.removeprefix(MOUNT_PREFIX)
            if any(sensor.startswith(k.mount_prefix) for k in SENSOR_KINDS.values()):
                out.append(sensor)
    return out


def _kind_of(sensor: str):  # -> SensorKind
    for kind in SENSOR_KINDS.values():
        if sensor.startswith(kind.mount_prefix):
            return kind
    raise CellError(f"sensor {sensor!r} matches no sensor kind's mount prefix")


TABLE_CORNER_SCANNER = SensorMount(
    "scanner_2", "scanner", (1.05, 0.55, 0.2), yaw_deg=45.0, pitch_deg=0.0
)
"""The default layout's third safety laser scanner: on a bracket at the outer corner of the work
table's front-left leg (the leg spans x 0.95-1.0, y 0.45-0.5 m in the fixtures URDF; the optical
centre 5 cm out from each face), scan plane 0.2 m like the pedestal scanners, looking outward
along +45 deg so that its 90 deg blind wedge falls on the table. It sees the quadrant x > 0,
y > 0 from a second side: there the pedestal scanner ``scanner_1`` is blind (its wedge faces the
pedestal) and the table legs at (0.375, 0.475) and (0.975, 0.475) shadow ``scanner_0``'s bearings
of about 52-64 and 16-22 deg, two wedges in which a person stood unseen inside the protective
field (``default_v1``; ``fenceless coverage`` at 36 headings). Not a URDF mount: its frame is
given here so that the layout ``default_v1`` (the fixtures' mounts alone) stays exactly the cell
before it, and the other sensors keep their order (and their random streams)."""

LAYOUTS: dict[str, Layout] = {
    "default": Layout("default", extra=(TABLE_CORNER_SCANNER,)),
    # The default layout until issue 17: the fixtures' mounts alone (two pedestal scanners and
    # eight rangers); `fenceless coverage` finds the table-leg wedges blind at 36 headings.
    "default_v1": Layout("default_v1"),
    "scanners_only": Layout(
        "scanners_only", mounts=("scanner_0", "scanner_1"), extra=(TABLE_CORNER_SCANNER,)
    ),
    "ultrasonic_only": Layout("ultrasonic_only", mounts=tuple(f"us_{i}" for i in range(8))),
    # The paper's layout for the predictive method: ONE pair of range sensors (the left pair,
    # facing the left feeder); the scanners stay for zones and ssm.
    "paper_pair": Layout(
        "paper_pair",
        mounts=("scanner_0", "scanner_1", "us_4", "us_5"),
        extra=(TABLE_CORNER_SCANNER,),
    ),
}
"""The named layouts shipped with the cell."""


def default_layout() -> Layout:
    """The shipped default layout, ``LAYOUTS["default"]`` (the default of every config)."""
    return LAYOUTS["default"]


def sensors_from_frames(
    frames: Mapping[str, np.ndarray], noise_free: bool = False
) -> list[SensorSpec]:
    """Every sensor the fixture frames mount (no extra sensor), in name order."""
    return Layout("mounts").sensors(frames, noise_free)
