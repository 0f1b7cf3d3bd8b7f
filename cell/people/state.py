"""Where the people in the cell are now: each one's body, floor position, velocity, heading and
arms, and what follows from them (collision boxes, fingertips, the simulator's bodies)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from fenceless.cell.assets import WORKER_URDF, asset_path
from fenceless.cell.people.body import WorkerBody
from fenceless.cell.people.geometry import WorkerGeometry
from fenceless.cell.people.heading import MIN_HEADING_SPEED_MPS
from fenceless.cell.people.motion import PARKED_XY, WorkerMotion, motion_states
from fenceless.cell.people.motion.base import motion_facing
from fenceless.cell.people.reach import ReachSchedule
from fenceless.cell.people.worker import Worker
from fenceless.cell.sensors.beam_shapes import OrientedBoxes
from fenceless.cell.sim.world import World

Boxes = tuple[np.ndarray, np.ndarray, np.ndarray]
"""Box centres (m, 3), rotations (m, 3, 3) and half extents (m, 3)."""


def parked_xy(k: int) -> np.ndarray:
    """Parking spot of worker ``k`` [m]: far outside the cell and every sensor's range, 5 m
    apart so parked bodies never touch."""
    return np.array(PARKED_XY) + np.array([5.0 * k, 0.0])


class PeopleState:
    """The people's state now; one body per person is built in ``world``, parked.

    The arrays and lists are updated in place, never replaced: the cell's step loop and its
    :class:`~fenceless.cell.truth.separation.SeparationBounds` hold them.

    Attributes:
        workers: the people (motion and reaches).
        bodies: their simulator bodies.
        xy, vel, heading: floor positions [m] (k, 2), velocities [m/s] (k, 2), headings
            [rad] (k,).
        reaching: a person's arms may be reaching now (within its reach window).
        fixed_arms: arm angles placed by hand [rad] (6,) (None: none).
        reach_windows: each person's span of reaches (:func:`reach_window`).
        hanging_body: a body's boxes with the arms hanging in the body frame (centres (m, 3),
            yaws (m,), half extents (m, 3)).
        pose_version: counts the placements outside the step sequence (a key of the poses).
        steps: the physics step the state is at (steps since t = 0: the cell's clock).
    """

    def __init__(self, world: World, workers: Sequence[Worker], geometry: WorkerGeometry) -> None:
        self.workers = tuple(workers)
        self.geometry = geometry
        self._dt = world.time_step
        self.bodies = [WorkerBody(world, asset_path(WORKER_URDF)) for _ in self.workers]
        n = len(self.workers)
        self._n = n
        self.xy = np.array([parked_xy(k) for k in range(n)])
        self.vel = np.zeros((n, 2))
        self.heading = np.array([initial_heading(w.motion) for w in self.workers])
        self._arms: list[np.ndarray | None] = [None] * n
        self._arm_rates: list[np.ndarray | None] = [None] * n
        self._arms_at = -1
        self.pose_version = 0
        self.steps = 0
        self.fixed_arms: list[np.ndarray | None] = [None] * n
        for k, b in enumerate(self.bodies):
            b.set_state(parked_xy(k), np.zeros(2))
        self.reach_windows = [reach_window(w.reaches) for w in self.workers]
        self.reaching = [False] * n
        centers, rots = geometry.body_boxes(None)
        self.hanging_body = (
            np.ascontiguousarray(centers),
            np.arctan2(rots[:, 1, 0], rots[:, 0, 0]),
            np.ascontiguousarray(geometry.half_extents),
        )

    def set_step(
        self,
        steps: int,
        positions: list[list[list[float]]],
        velocities: list[list[list[float]]],
        headings: list[list[float]],
        reaching: list[list[bool]],
        i: int,
    ) -> None:
        """Put every person's state at step ``i`` of a chunk
        (:class:`fenceless.cell.people.steps.WorkerSteps`' lists), ``steps`` since t = 0."""
        self.steps = steps
        xy, vel, heading, now = self.xy, self.vel, self.heading, self.reaching
        for k in range(self._n):
            xy[k, 0], xy[k, 1] = positions[k][i]
            vel[k, 0], vel[k, 1] = velocities[k][i]
            heading[k] = headings[k][i]
            now[k] = reaching[k][i]

    def arm_angles(self, k: int) -> np.ndarray | None:
        """Person ``k``'s six arm angles now [rad] (None: hanging); reach poses are computed
        once per step, when something needs them."""
        steps = self.steps
        if self.fixed_arms[k] is not None:
            return self.fixed_arms[k]
        if not self.reaching[k]:
            return None
        if self._arms_at != steps:
            self._arms = [None] * self._n
            self._arm_rates = [None] * self._n
            self._arms_at = steps
        if self._arms[k] is None:
            pose = self.workers[k].reaches.pose(
                steps * self._dt,
                self.xy[k],
                float(self.heading[k]),
                self.vel[k],
            )
            if pose is None:
                self._arms[k] = np.zeros(6)
                self._arm_rates[k] = np.zeros(6)
            else:
                self._arms[k], self._arm_rates[k] = pose
        return self._arms[k]

    def boxes(self) -> list[Boxes]:
        """Every person's collision boxes now (no simulator query)."""
        g = self.geometry
        return [
            g.boxes(self.xy[k], float(self.heading[k]), self.arm_angles(k)) for k in range(self._n)
        ]

    def hands(self) -> np.ndarray:
        """Every person's fingertips (left, right) in the world [m], shape (k, 2, 3)."""
        g = self.geometry
        return np.array(
            [
                g.hands(self.xy[k], float(self.heading[k]), self.arm_angles(k))
                for k in range(self._n)
            ]
        )

    def sync_bodies(self) -> None:
        """Bring the simulator's bodies to the poses and arms now."""
        for k, body in enumerate(self.bodies):
            body.set_pose(self.xy[k], self.vel[k], float(self.heading[k]))
            if self.reaching[k] or self.fixed_arms[k] is not None:
                angles = self.arm_angles(k)
                rates = None if self.fixed_arms[k] is not None else self._arm_rates[k]
                body.set_arms(angles, rates)
            else:
                body.set_arms(None)

    def place(
        self,
        k: int,
        position_xy: np.ndarray,
        heading_rad: float | None,
        arm_angles: np.ndarray | None,
    ) -> None:
        """Put person ``k``'s body at ``position_xy`` [m], standing still, facing
        ``heading_rad`` [rad] if given, arms at ``arm_angles`` [rad] (None: hanging)."""
        body = self.bodies[k]
        if heading_rad is not None:
            self.heading[k] = float(heading_rad)
        self.xy[k] = np.asarray(position_xy, dtype=float)
        self.vel[k] = 0.0
        self.fixed_arms[k] = None if arm_angles is None else np.asarray(arm_angles, float)
        body.set_pose(self.xy[k], self.vel[k], float(self.heading[k]))
        body.set_arms(self.fixed_arms[k])
        self.pose_version += 1

    def park(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Move every body to its parking spot (arms unchanged); returns the state to
        :meth:`restore`."""
        saved = self.xy.copy(), self.vel.copy(), self.heading.copy()
        for k, b in enumerate(self.bodies):
            self.xy[k], self.vel[k] = parked_xy(k), 0.0
            b.set_pose(self.xy[k], self.vel[k], float(self.heading[k]))
        self.pose_version += 1
        return saved

    def restore(self, saved: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
        """Back to the state :meth:`park` saved (the bodies too)."""
        self.xy[...], self.vel[...], self.heading[...] = saved
        self.sync_bodies()
        self.pose_version += 1


def initial_heading(motion: WorkerMotion, horizon_s: float = 60.0, dt: float = 0.01) -> float:
    """Where a person faces at t = 0 [rad]: the facing its motion gives then, else the
    direction of its first motion faster than ``MIN_HEADING_SPEED_MPS`` within ``horizon_s``
    (sampled every ``dt``), else 0 (+x). A person enters the episode already facing the way
    they set off, rather than turning from +x at the bounded yaw rate in the first second."""
    f = motion_facing(motion, np.zeros(1))[0]
    if f is not None:
        return f
    ts = np.arange(0.0, horizon_s, dt)
    vel = motion_states(motion, ts)[1]
    moving = np.flatnonzero(np.hypot(vel[:, 0], vel[:, 1]) > MIN_HEADING_SPEED_MPS)
    if moving.size == 0:
        return 0.0
    vx, vy = vel[moving[0]]
    return math.atan2(float(vy), float(vx))


def joined_boxes(parts: Sequence[Boxes]) -> OrientedBoxes:
    """The boxes of every part as one set (a single part's fresh arrays are handed over)."""
    if len(parts) == 1:
        c, r, h = parts[0]
        return OrientedBoxes.trusted(c, r, h, copy=False)
    return OrientedBoxes.trusted(
        np.concatenate([p[0] for p in parts]),
        np.concatenate([p[1] for p in parts]),
        np.concatenate([p[2] for p in parts]),
        copy=False,
    )


def reach_window(schedule: ReachSchedule) -> tuple[float, float] | None:
    """A time span [s] that holds every reach of the schedule, hand out and back (None: no
    reach): from the first start to the last end plus the time the hand takes to come back
    from its farthest reach at its speed, plus a margin."""
    if not schedule.reaches:
        return None
    start = min(r.start_s for r in schedule.reaches)
    back = max(r.end_s + 2.0 / r.hand_speed_mps for r in schedule.reaches)
    return start, back + 0.1
