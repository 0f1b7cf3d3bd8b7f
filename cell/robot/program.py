"""The robot's pick-and-place program: joint waypoints from its stations.

Each station (:class:`StationTarget`) is visited as: its approach point ``approach_m`` above it
(along world z), the station itself (grasp or release, where the tool dwells ``dwell_s``), the
approach point again; consecutive equal waypoints are merged. The joint positions come from the
inverse kinematics, once: the SCARA's analytic solution (elbow +1, tool yaw 0) when the robot is
a SCARA and no tool direction is asked for (:attr:`fenceless.cell.robot.kinematics.Kinematics.
scara`), else the generic bounded least squares
(:meth:`~fenceless.cell.robot.kinematics.Kinematics.solve_ik`), each point started from the one
before so the arm moves the short way; :func:`fenceless.cell.robot.path.time_path` times them.
The cell's stations are its cell file's (:mod:`fenceless.cell.cellfile`); the built-in SCARA
cell visits ``pick_left -> place_table -> pick_right -> place_table`` (0.12 m approach, 0.25 s
dwell, 0.5 of the catalogue speeds).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fenceless.cell.errors import CellError
from fenceless.cell.robot.kinematics import Kinematics

VELOCITY_SCALE = 0.5
"""Share of the catalogue joint speeds a program runs at unless its cell says otherwise
(common practice near people)."""


class UnreachableStationError(CellError):
    """A station (or its approach point) the robot cannot reach within its joint limits."""

    def __init__(self, index: int, message: str) -> None:
        super().__init__(message)
        self.index = index


@dataclass(frozen=True)
class StationTarget:
    """A station in the world.

    Attributes:
        name: for messages.
        position: where the tool frame goes [m], (3,).
        approach_m: height of the approach point above it [m].
        dwell_s: dwell at it [s] (> 0: a grasp or release).
    """

    name: str
    position: np.ndarray
    approach_m: float
    dwell_s: float


def station_waypoints(
    kinematics: Kinematics,
    stations: Sequence[StationTarget],
    tool_z: Sequence[float] | None = None,
    ik_start: Sequence[float] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joint waypoints of the cycle through ``stations`` (module docstring).

    Args:
        kinematics: the robot.
        stations: in visiting order.
        tool_z: the direction of the tool's z axis at every point (None: position only).
        ik_start: where the first inverse kinematics starts (None: the middle of the limits).

    Returns:
        waypoints [rad | m] (k, n); grasp flags (k,) (True where the tool is on a station);
        dwells [s] (k,).

    Raises:
        UnreachableStationError: a point the robot cannot reach within its limits.
    """
    analytic = kinematics.scara is not None and tool_z is None
    q_prev = None if ik_start is None else np.asarray(ik_start, dtype=float)
    rows: list[tuple[np.ndarray, bool, float]] = []
    for i, st in enumerate(stations):
        p = np.asarray(st.position, dtype=float)
        above = p + np.array([0.0, 0.0, st.approach_m])
        if analytic:
            try:
                q_above = kinematics.inverse_kinematics(above)
                q_at = kinematics.inverse_kinematics(p)
            except CellError as exc:
                raise UnreachableStationError(i, f"station {st.name!r}: {exc}") from None
        else:
            q_above = _solve(kinematics, i, st.name, "approach point", above, tool_z, q_prev)
            q_at = _solve(kinematics, i, st.name, "point", p, tool_z, q_above)
        q_prev = q_above
        rows += [(q_above, False, 0.0), (q_at, True, st.dwell_s), (q_above, False, 0.0)]
    out = [rows[0]]
    for q, grasp, dwell in rows[1:]:
        if np.allclose(q, out[-1][0]):
            last = out[-1]
            out[-1] = (q, last[1] or grasp, max(last[2], dwell))
        else:
            out.append((q, grasp, dwell))
    if len(out) > 1 and np.allclose(out[0][0], out[-1][0]):
        q, grasp, dwell = out.pop()
        out[0] = (out[0][0], out[0][1] or grasp, max(out[0][2], dwell))
    return (
        np.array([q for q, _, _ in out]),
        np.array([g for _, g, _ in out]),
        np.array([d for _, _, d in out]),
    )


def _solve(
    kinematics: Kinematics,
    i: int,
    name: str,
    what: str,
    p: np.ndarray,
    tool_z: Sequence[float] | None,
    start: np.ndarray | None,
) -> np.ndarray:
    q = kinematics.solve_ik(p, z_axis=tool_z, start=start)
    if q is None:
        z = "" if tool_z is None else f" with the tool's z axis along {list(tool_z)}"
        lo = np.round(kinematics.spec.lower, 4).tolist()
        hi = np.round(kinematics.spec.upper, 4).tolist()
        raise UnreachableStationError(
            i,
            f"station {name!r}: its {what} {np.round(p, 4).tolist()} [m]{z} is out of the "
            f"robot's reach within its joint limits lower={lo}, upper={hi}",
        )
    return q
