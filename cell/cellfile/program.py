"""A cell's program solved: its stations' joint waypoints (:func:`cell_program`), once per
process for each cell."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fenceless.cell.cellfile.spec import CellSpec, Where
from fenceless.cell.robot.kinematics import Kinematics
from fenceless.cell.robot.program import (
    StationTarget,
    UnreachableStationError,
    station_waypoints,
)


@dataclass(frozen=True, eq=False)
class CellProgram:
    """The program's joint waypoints.

    Attributes:
        waypoints: joint positions [rad | m] (k, n).
        grasps: where the tool is on a station (k,).
        dwells: the dwell at each waypoint [s] (k,).
    """

    waypoints: np.ndarray
    grasps: np.ndarray
    dwells: np.ndarray

    def __post_init__(self) -> None:
        for name in ("waypoints", "grasps", "dwells"):
            getattr(self, name).setflags(write=False)


_PROGRAMS: dict[tuple[object, ...], CellProgram] = {}


def station_targets(cell: CellSpec) -> list[StationTarget]:
    """The cell's stations in the world (a fixture frame's origin, or the explicit position)."""
    out = []
    for st in cell.program.stations:
        p = cell.frames[st.frame][:3, 3] if st.frame is not None else np.array(st.position_m)
        out.append(StationTarget(st.name, np.array(p, dtype=float), st.approach_m, st.dwell_s))
    return out


def cell_program(cell: CellSpec, kinematics: Kinematics | None = None) -> CellProgram:
    """The joint waypoints of ``cell``'s program (its stations solved by the inverse kinematics
    of :func:`fenceless.cell.robot.program.station_waypoints`, or its explicit waypoints
    checked against the joint limits).

    Raises:
        CellFileError: a station out of reach, or a waypoint beyond a joint limit (naming the
            cell file and the field).
    """
    kin = kinematics or Kinematics(cell.robot, base=cell.base_transform())
    key = (*cell.key, cell.source.stat().st_mtime_ns, kin.key)
    if key in _PROGRAMS:
        return _PROGRAMS[key]
    w = Where(cell.source)
    prog = cell.program
    if prog.stations:
        try:
            q, grasps, dwells = station_waypoints(
                kin, station_targets(cell), prog.tool_z, prog.ik_start
            )
        except UnreachableStationError as exc:
            raise w.problem(f"program.stations[{exc.index}]", str(exc)) from None
    else:
        spec = kin.spec
        for i, wp in enumerate(prog.waypoints):
            if not spec.within_limits(np.array(wp.q)):
                raise w.error(
                    f"program.waypoints[{i}].q",
                    list(wp.q),
                    f"joint positions within lower={spec.lower.tolist()}, "
                    f"upper={spec.upper.tolist()}",
                )
        q = np.array([wp.q for wp in prog.waypoints], dtype=float)
        dwells = np.array([wp.dwell_s for wp in prog.waypoints], dtype=float)
        grasps = dwells > 0.0
    out = CellProgram(np.array(q, dtype=float), np.array(grasps, dtype=bool), dwells)
    _PROGRAMS[key] = out
    return out


def check_cell(cell: CellSpec) -> CellSpec:
    """Read the cell's URDFs and check its stations, layouts and program (a cell's first use
    does this anyway; a batch does it before it runs); returns the cell.

    Raises:
        CellFileError: anything the cell file names that cannot be used.
    """
    _ = cell.robot, cell.frames
    cell_program(cell)
    return cell
