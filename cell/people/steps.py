"""The people's per-step quantities over one chunk of :meth:`fenceless.cell.cell.Cell.advance`:
where each is, its heading (it turns toward the velocity, or the heading its track gives, at a
bounded yaw rate: :mod:`fenceless.cell.people.heading`), whether its arms may reach, and how far
each step may close the gap to the robot."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from fenceless.cell.people.motion import motion_states
from fenceless.cell.people.motion.base import motion_facing
from fenceless.cell.people.state import PeopleState
from fenceless.cell.truth.broadphase import RobotBounds


class WorkerSteps(NamedTuple):
    """Per-person lists over the chunk's steps, and per-step arrays.

    Attributes:
        positions: per person, each step's floor position [m] ``[x, y]``.
        velocities: per person, each step's velocity [m/s] ``[vx, vy]``.
        headings: per person, each step's heading [rad].
        reaching: per person, each step lies in a reach window.
        reach_change: a step where some person's reach window begins or ends, shape (n,).
        closing: the most the robot and the people may close the gap in each step [m],
            shape (n,).
    """

    positions: list[list[list[float]]]
    velocities: list[list[list[float]]]
    headings: list[list[float]]
    reaching: list[list[bool]]
    reach_change: np.ndarray
    closing: np.ndarray


def worker_steps(
    people: PeopleState, ts: np.ndarray, dt: float, bounds: RobotBounds, robot_closing: np.ndarray
) -> WorkerSteps:
    """The people's states at the step times ``ts`` [s] (time step ``dt`` [s]), from their
    state before the chunk (headings, reach flags); ``robot_closing`` [m] is how far the
    robot's points may move in each step (``V τ̇ dt``).

    Each step may close the gap by the robot's share plus the most any person's parts may
    move: its speed times ``dt``, its turn times the parts' radius (:class:`RobotBounds`)."""
    n = ts.shape[0]
    bodies, heading, reaching = people.bodies, people.heading, people.reaching
    fixed_arms, reach_windows = people.fixed_arms, people.reach_windows
    motion = [motion_states(p.motion, ts) for p in people.workers]
    heads: list[list[float]] = []
    reach: list[list[bool]] = []
    reach_change = np.zeros(n, dtype=bool)
    worst = np.zeros(n)  # the most any person's parts may move in each step [m]
    for k in range(len(people.workers)):
        vel_k = motion[k][1]
        facing = motion_facing(people.workers[k].motion, ts)
        h = float(heading[k])
        hk: list[float] = []
        for (vx, vy), f in zip(vel_k.tolist(), facing, strict=True):
            h = bodies[k].next_heading(h, (vx, vy), f)
            hk.append(h)
        heads.append(hk)
        window = reach_windows[k]
        rk = np.zeros(n, dtype=bool) if window is None else (window[0] <= ts) & (ts <= window[1])
        reach_change |= rk != np.concatenate(([reaching[k]], rk[:-1]))
        reach.append(rk.tolist())
        h_arr = np.array(hk)
        turn = np.abs(
            np.remainder(
                h_arr - np.concatenate(([float(heading[k])], h_arr[:-1])) + math.pi,
                math.tau,
            )
            - math.pi
        )
        free = rk | (fixed_arms[k] is not None)
        radius = np.where(free, bounds.turn_radius(True), bounds.turn_radius(False))
        worst = np.maximum(worst, np.hypot(vel_k[:, 0], vel_k[:, 1]) * dt + turn * radius)
    # robot points at most V τ̇ dt, workers' parts at most `worst`
    closing = robot_closing + worst
    return WorkerSteps(
        positions=[m[0].tolist() for m in motion],
        velocities=[m[1].tolist() for m in motion],
        headings=heads,
        reaching=reach,
        reach_change=reach_change,
        closing=closing,
    )
