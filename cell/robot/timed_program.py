"""The cell's program, timed: the Ruckig-timed path of its joint waypoints
(:mod:`fenceless.cell.robot.program`) within the motion limits, its geometry, the speed bounds and
stopping behaviour it gives, and the nominal productivity of following it undisturbed."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fenceless.cell.robot.kinematics import Kinematics
from fenceless.cell.robot.limits import DEFAULT_T_ACC, DEFAULT_T_JERK, MotionLimits
from fenceless.cell.robot.model import RobotSpec
from fenceless.cell.robot.path import TimedPath, time_path
from fenceless.cell.robot.path_kinematics import PathKinematics
from fenceless.cell.robot.planned import PathGeometry
from fenceless.cell.robot.timer import PathTimer, PathTimerConfig
from fenceless.safety.stopping import StoppingBehaviour


@dataclass(frozen=True, eq=False)
class TimedProgram:
    """The timed program and what follows from it.

    Attributes:
        limits: the joint limits the program runs within.
        path: the timed path.
        grasp_waypoints: indices of the waypoints where the tool is on a part frame.
        timer_config: the path timer's configuration at the cell's time step.
        geometry: the path as geometry.
        max_tool_speed, max_point_speed: the largest tool speed and speed of any robot point
            [m/s] on the nominal path (:func:`max_speeds`).
        stopping: the path timer's stopping behaviour at those speeds.
        path_kinematics: the path's tool table (shared per process: :func:`path_kinematics`).
        max_kinetic_energy_j: the robot's largest kinetic energy on the nominal path [J]
            (:func:`max_kinetic_energy`).
        height_band_m: the lowest and highest point of the moving link capsules over the
            nominal path [m] (:func:`height_band`).
    """

    limits: MotionLimits
    path: TimedPath
    grasp_waypoints: np.ndarray
    timer_config: PathTimerConfig
    geometry: PathGeometry
    max_tool_speed: float
    max_point_speed: float
    stopping: StoppingBehaviour
    path_kinematics: PathKinematics
    max_kinetic_energy_j: float
    height_band_m: tuple[float, float]


def timed_program(
    spec: RobotSpec,
    kinematics: Kinematics,
    waypoints: np.ndarray,
    grasps: np.ndarray,
    dwells: np.ndarray,
    velocity_scale: float,
    dt: float,
    *,
    t_acc: float = DEFAULT_T_ACC,
    t_jerk: float = DEFAULT_T_JERK,
) -> TimedProgram:
    """Time the program's joint ``waypoints`` (k, n) (``grasps``: where the tool is on a
    station; ``dwells`` [s] at each) for the robot ``spec`` at ``velocity_scale`` of its
    catalogue joint speeds with the ramp times ``t_acc``, ``t_jerk`` [s]
    (:meth:`MotionLimits.from_robot_spec`), for a cell stepping at ``dt`` [s]."""
    limits = MotionLimits.from_robot_spec(
        spec, velocity_scale=velocity_scale, t_acc=t_acc, t_jerk=t_jerk
    )
    path = time_path(waypoints, limits, dwell_s=np.asarray(dwells, dtype=float))
    timer_config = PathTimerConfig.for_limits(limits, dt=dt)
    tool, point = max_speeds(path, kinematics)
    geometry = PathGeometry(path, kinematics)
    return TimedProgram(
        limits=limits,
        path=path,
        grasp_waypoints=np.flatnonzero(grasps),
        timer_config=timer_config,
        geometry=geometry,
        max_tool_speed=tool,
        max_point_speed=point,
        stopping=PathTimer(timer_config).stopping_behaviour(tool, point),
        path_kinematics=path_kinematics(path, kinematics),
        max_kinetic_energy_j=max_kinetic_energy(path, kinematics),
        height_band_m=height_band(geometry, kinematics.link_radii),
    )


def max_speeds(path: TimedPath, kinematics: Kinematics) -> tuple[float, float]:
    """Largest tool speed and largest speed of any robot point [m/s] on the nominal path
    (τ̇ = 1; 4001 samples per cycle; a link's point-speed bound covers its whole capsule)."""
    taus = np.linspace(0.0, path.duration, 4001)
    q, dq, _ = path.sample_many(taus)
    tool = 0.0
    point = 0.0
    for qi, dqi in zip(q, dq, strict=True):
        ks = kinematics.evaluate(qi, dqi)
        tool = max(tool, ks.tool_speed)
        point = max(point, float(ks.link_speeds.max()), ks.tool_speed)
    return tool, point


def max_kinetic_energy(path: TimedPath, kinematics: Kinematics) -> float:
    """The robot's largest kinetic energy [J] on the nominal path (τ̇ = 1; the 4001 samples
    of :func:`max_speeds`): what the PFL floor pairs with the fastest point
    (:mod:`fenceless.safety.pfl`)."""
    q, dq, _ = path.sample_many(np.linspace(0.0, path.duration, 4001))
    return max(kinematics.kinetic_energy(qi, dqi) for qi, dqi in zip(q, dq, strict=True))


def height_band(geometry: PathGeometry, radii: np.ndarray) -> tuple[float, float]:
    """The lowest and highest point [m] of the moving link capsules (axes from the path's
    geometry table, ``radii`` [m] added) over the nominal path."""
    z = geometry.links[..., 2]  # (n+1, m, 2)
    r = np.asarray(radii, dtype=float)[None, :, None]
    return float((z - r).min()), float((z + r).max())


_NOMINAL: dict[tuple[object, ...], float] = {}
_PATH_KINEMATICS: dict[tuple[object, ...], PathKinematics] = {}


def nominal_productivity(
    path_kinematics: PathKinematics, timer_config: PathTimerConfig, dt: float, duration_s: float
) -> float:
    """Eq 16 for the path with nobody in the cell: override 1 throughout [m], from a fresh
    path timer and the same tool-speed computation as a cell's step; computed once per
    process for each path, time step ``dt`` [s] and duration [s]."""
    n = round(duration_s / dt)
    key = (id(path_kinematics), timer_config, n)
    if key not in _NOMINAL:
        timer = PathTimer(timer_config)
        total = 0.0
        for _ in range(n):
            tau, tau_dot, _ = timer.step()
            total += path_kinematics.tool_speed(tau, tau_dot) * dt
        _NOMINAL[key] = 0.5 * total
    return _NOMINAL[key]


def path_kinematics(path: TimedPath, kinematics: Kinematics) -> PathKinematics:
    """The path's tool table, built once per process for each robot and path."""
    key = (kinematics.key, path.duration, path.times.size, path.q_table.tobytes())
    if key not in _PATH_KINEMATICS:
        _PATH_KINEMATICS[key] = PathKinematics(path, kinematics)
    return _PATH_KINEMATICS[key]
