"""A cell as data: what a cell file says, validated (:class:`CellSpec`).

A cell file (TOML, read by :func:`fenceless.cell.cellfile.load.load_cell`) names

* ``[robot]``: ``urdf`` (a path relative to the cell file, or a file shipped in ``urdf/``), its
  ``base_xyz_m`` and ``base_rpy_deg`` in the world, the ``tool_frame`` (a link of the URDF) and
  optionally the ``joints`` to actuate (the URDF's other movable joints are locked at 0);
* ``[program]``: the task, as ``stations`` (fixture frames or explicit positions, each with an
  approach height and a dwell, solved by inverse kinematics on the robot's chain, with an
  optional ``tool_z`` direction the tool's z axis points along) or explicit joint
  ``waypoints``; the program's ``speed`` (share of the URDF's joint speeds), and the ramp times
  ``t_acc_s`` / ``t_jerk_s`` that set the joint accelerations and jerks
  (:class:`fenceless.cell.robot.limits.MotionLimits`);
* ``[fixtures]``: ``urdf``, the fixtures (tables, feeders, sensor mount frames ``mount_*``,
  station frames);
* ``[layouts.<name>]``: the cell's named sensor layouts (``mounts``: the fitted mounts, all if
  absent; ``extra``: sensors at explicit poses).

Everything else a cell needs (kinematics, capsules, stopping, hazard envelope, field sizing, the
planned-path view) is derived from these. SI units; angles in degrees where the key says so.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np

from fenceless.cell.errors import CellError
from fenceless.cell.robot.model import RobotSpec
from fenceless.cell.sensors.layout import Layout

DEFAULT_CELL = "scara"
"""The cell every command uses unless told otherwise."""


class CellFileError(CellError):
    """A cell file that cannot be used: the message names the file and the field."""


class Where:
    """A cell file, for one-line messages: ``cell file '<path>': <field> = <value>, expected
    ...``."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def error(self, key: str, value: object, expected: str) -> CellFileError:
        """A one-line error about field ``key``."""
        return CellFileError(
            f"cell file {str(self.path)!r}: {key} = {value!r}, expected {expected}"
        )

    def problem(self, key: str, text: str) -> CellFileError:
        """A one-line error about field ``key`` in words."""
        return CellFileError(f"cell file {str(self.path)!r}: {key}: {text}")

    def unknown(self, table: str, keys: list[str], valid: list[str]) -> CellFileError:
        """An error about unknown keys of ``table``."""
        return CellFileError(
            f"cell file {str(self.path)!r}: unknown fields {keys} in {table}; valid fields: {valid}"
        )


@dataclass(frozen=True)
class Station:
    """One station of the program: the tool visits a point above it, the point, the point above.

    Attributes:
        name: for messages (the frame name, or ``stations[i]``).
        frame: a frame of the fixtures URDF, or None.
        position_m: an explicit tool position in the world [m], or None (exactly one of the two).
        approach_m: height of the approach point above it [m] (along world z), >= 0.
        dwell_s: the dwell at it (grasp or release) [s], >= 0.
    """

    name: str
    frame: str | None
    position_m: tuple[float, float, float] | None
    approach_m: float
    dwell_s: float


@dataclass(frozen=True)
class Waypoint:
    """An explicit joint waypoint.

    Attributes:
        q: joint positions [rad | m], one per actuated joint.
        dwell_s: dwell there [s] (> 0 marks a grasp/release), >= 0.
    """

    q: tuple[float, ...]
    dwell_s: float = 0.0


@dataclass(frozen=True)
class ProgramSpec:
    """The robot's task.

    Attributes:
        stations: the stations in visiting order (empty with ``waypoints``).
        waypoints: explicit joint waypoints (empty with ``stations``).
        speed: share of the URDF's joint velocity limits the program runs at, in (0, 1].
        t_acc_s: time to reach a joint's program speed from rest [s] (acceleration = v / t).
        t_jerk_s: time to build up full acceleration [s] (jerk = acceleration / t).
        tool_z: the direction the tool frame's z axis points along at every station (unit), or
            None (position only).
        ik_start: joint positions the inverse kinematics starts from [rad | m], or None (the
            middle of the limits).
    """

    stations: tuple[Station, ...] = ()
    waypoints: tuple[Waypoint, ...] = ()
    speed: float = 0.5
    t_acc_s: float = 0.2
    t_jerk_s: float = 0.05
    tool_z: tuple[float, float, float] | None = None
    ik_start: tuple[float, ...] | None = None


@dataclass(frozen=True, eq=False)
class CellSpec:
    """A cell file read (compare cells by :attr:`key`).

    The file's tables are checked when it is read; the URDFs it names are read, and the
    stations and layout mounts checked against them, on first use (:attr:`robot`,
    :attr:`frames`; :func:`fenceless.cell.cellfile.program.check_cell` does all of it): a
    command refuses a bad option before any of that work.

    Attributes:
        name: the cell's name (results and episode folders use it).
        source: the cell file (absolute).
        builtin: a cell shipped in ``urdf/`` (named by its name).
        description: what the cell is.
        robot_urdf: the robot URDF (absolute).
        tool_frame: the tool frame (a link of the robot URDF).
        joints: the actuated joints (None: every movable joint of the chain to the tool).
        base_xyz_m: the robot base position in the world [m].
        base_rpy_deg: the robot base roll, pitch, yaw [deg] (fixed axes x, y, z).
        program: the task.
        fixtures_urdf: the fixtures URDF (absolute).
        layouts: the named sensor layouts (``default`` always present).
    """

    name: str
    source: Path
    builtin: bool
    description: str
    robot_urdf: Path
    tool_frame: str
    joints: tuple[str, ...] | None
    base_xyz_m: tuple[float, float, float]
    base_rpy_deg: tuple[float, float, float]
    program: ProgramSpec
    fixtures_urdf: Path
    layouts: Mapping[str, Layout] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "layouts", MappingProxyType(dict(self.layouts)))

    @functools.cached_property
    def robot(self) -> RobotSpec:
        """The robot read from its URDF (tool frame and joints as the file selects).

        Raises:
            CellFileError: the URDF cannot be used (naming the cell file and the field).
        """
        from fenceless.cell.robot.urdf import read_robot_spec

        w = Where(self.source)
        try:
            return read_robot_spec(self.robot_urdf, tool_frame=self.tool_frame, joints=self.joints)
        except CellError as exc:
            text = str(exc)
            key = "robot.tool_frame" if f"no link {self.tool_frame!r}" in text else "robot.urdf"
            if self.joints is not None and "joints [" in text:
                key = "robot.joints"
            raise w.problem(key, text) from None

    @functools.cached_property
    def frames(self) -> Mapping[str, np.ndarray]:
        """Every fixture frame's pose in the world (4, 4), read-only (the fixtures load at the
        world origin).

        Raises:
            CellFileError: the fixtures URDF cannot be read, a station frame or a layout mount
                is not in it.
        """
        from fenceless.cell.robot.urdf import read_frames

        w = Where(self.source)
        try:
            raw = read_frames(self.fixtures_urdf)
        except CellError as exc:
            raise w.problem("fixtures.urdf", str(exc)) from None
        frames = {}
        for k, T in raw.items():
            a = np.array(T, dtype=float)
            a.setflags(write=False)
            frames[k] = a
        for i, st in enumerate(self.program.stations):
            if st.frame is not None and st.frame not in frames:
                raise w.error(
                    f"program.stations[{i}].frame",
                    st.frame,
                    f"a frame of the fixtures URDF {str(self.fixtures_urdf)!r} (one of "
                    f"{sorted(frames)})",
                )
        for name, layout in self.layouts.items():
            try:
                layout.sensors(frames)
            except CellError as exc:
                raise w.problem(f"layouts.{name}", str(exc)) from None
        return MappingProxyType(frames)

    @property
    def key(self) -> tuple[str, str]:
        """What identifies the cell: its name and its file."""
        return (self.name, str(self.source))

    @property
    def is_default(self) -> bool:
        """The built-in default cell (:data:`DEFAULT_CELL`): episode ids and identities leave
        it out, so batches made before cells existed resume."""
        return self.builtin and self.name == DEFAULT_CELL

    def base_transform(self) -> np.ndarray:
        """``T_world_base`` (4, 4) from :attr:`base_xyz_m` and :attr:`base_rpy_deg`
        (``R = Rz(yaw) Ry(pitch) Rx(roll)``, as URDF's ``rpy``)."""
        r, p, y = (math.radians(v) for v in self.base_rpy_deg)
        cr, sr, cp, sp, cy, sy = (
            math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
        )  # fmt: skip
        T = np.eye(4)
        T[:3, :3] = np.array(
            [
                [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                [-sp, cp * sr, cp * cr],
            ]
        )
        T[:3, 3] = self.base_xyz_m
        return T

    def layout(self, name: str) -> Layout:
        """The named layout.

        Raises:
            CellError: no such layout in this cell (the valid names listed).
        """
        if name not in self.layouts:
            raise CellError(
                f"cell {self.name!r} ({self.source}): no layout {name!r}; valid: "
                f"{sorted(self.layouts)}"
            )
        return self.layouts[name]

    def describe(self) -> dict[str, object]:
        """Plain JSON-able values naming the cell (for ``summary.json`` and ``grid.json``)."""
        return {"name": self.name, "source": "built-in" if self.builtin else str(self.source)}
