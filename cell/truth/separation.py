"""The separation bounds :meth:`fenceless.cell.cell.Cell.advance` steps with: when ground truth may
skip its simulator query.

A lower bound on the robot-worker separation (the exact distances to every link where the
geometry allows it: the upright closed form of :mod:`fenceless.cell.truth.exact_distance` for the
SCARA, else, once the capsule bounds of :mod:`fenceless.cell.truth.broadphase` fall below the
threshold, coal's distances between the URDF primitives and the worker boxes,
:mod:`fenceless.cell.truth.coal_distance`) is evaluated, then kept while the motion since (the
:class:`~fenceless.cell.truth.broadphase.Slack`) cannot have brought it below the threshold ground
truth needs. The people's arrays are read where they are
(:class:`~fenceless.cell.people.state.PeopleState` updates them in place).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from fenceless.cell.people.state import PeopleState
from fenceless.cell.robot.body import Robot
from fenceless.cell.truth.broadphase import RobotBounds, Slack
from fenceless.cell.truth.coal_distance import CoalRobot
from fenceless.cell.truth.exact_distance import ExactDistances, UprightRobot
from fenceless.cell.truth.ground_truth import GroundTruth


class SeparationBounds:
    """Lower bounds on the separation, the state they are kept in, and the simulator sync a
    query needs.

    Args:
        robot: the simulated robot (set to the step's joints when a query needs it).
        bounds: the capsule bounds.
        upright: the exact distances' robot chain (the SCARA's fast path).
        coal: the exact distances of any robot (used when ``upright`` does not qualify; None:
            the simulator's closest points instead).
        people: the people's state (its poses, reach flags and hand-placed arms; its bodies
            synced).
        exhaustive: the reference ground truth (no exact distances).
        gui: the simulator is brought to every step's poses (the view follows).

    Attributes:
        slack: how much the last bound may have shrunk since it was evaluated.
        lb: the last evaluated bounds (all robot points, the moving ones) [m].
        static_separation: the last exact distance to the static links [m] (None: unknown).
        slack_threshold: the threshold the slack was last set against [m].
    """

    def __init__(
        self,
        *,
        robot: Robot,
        bounds: RobotBounds,
        upright: UprightRobot,
        people: PeopleState,
        coal: CoalRobot | None = None,
        exhaustive: bool,
        gui: bool,
    ) -> None:
        self.robot = robot
        self.bounds = bounds
        self._upright = upright
        self._coal = None if upright.upright else coal
        self._people_boxes = people.boxes
        self._hanging_body = people.hanging_body
        self._xy = people.xy
        self._vel = people.vel
        self._heading = people.heading
        self._reaching = people.reaching
        self._fixed_arms = people.fixed_arms
        self._n_people = len(people.reaching)
        self._exhaustive = exhaustive
        self._gui = gui
        self._sync_bodies = people.sync_bodies
        self.slack = Slack()
        self.lb = (math.inf, math.inf)
        self.static_separation: float | None = None
        self.slack_threshold = -math.inf
        self._exact_key: tuple[bytes, ...] | None = None
        self._exact_last: ExactDistances | None = None

    def exact_distances(self, q: np.ndarray, qd: np.ndarray) -> ExactDistances | None:
        """The exact distance from the workers to each robot link, its witness point and the
        point's speed, when the geometry allows it (an upright robot, every worker's arms
        hanging: :mod:`fenceless.cell.truth.exact_distance`), else None."""
        if (
            not self._upright.upright
            or self._exhaustive
            or any(self._reaching)
            or any(a is not None for a in self._fixed_arms)
        ):
            return None
        # The same inputs as the last call (a stopped robot, every worker standing still):
        # the same answer, without the kernel (it reads q, qd, the positions and headings).
        key = self._pose_key(q, qd)
        if key == self._exact_key:
            return self._exact_last
        best: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        for k in range(self._n_people):
            d, w, v = self._upright.worker_distances(
                q, qd, self._hanging_body, self._xy[k, 0], self._xy[k, 1], self._heading[k]
            )
            if best is None:
                best = (d, w, v)
            else:
                nearer = d < best[0]
                best = (
                    np.where(nearer, d, best[0]),
                    np.where(nearer[:, None], w, best[1]),
                    np.where(nearer, v, best[2]),
                )
        assert best is not None
        for a in best:
            a.setflags(write=False)  # kept for the next call: nobody may change it
        self._exact_key = key
        self._exact_last = ExactDistances(self._upright.link_names, self._upright.moving, *best)
        return self._exact_last

    def scene(self, q: np.ndarray, qd: np.ndarray, pose_version: int) -> tuple[object, ...] | None:
        """A key of every body's pose and velocity now (None while an arm reaches: its pose
        changes every step); ``pose_version`` counts the cell's out-of-step placements."""
        if any(self._reaching):
            return None
        return (*self._pose_key(q, qd), self._vel.tobytes(), pose_version)

    def _pose_key(self, q: np.ndarray, qd: np.ndarray) -> tuple[bytes, ...]:
        """The robot's joints and rates and every worker's position and heading, as bytes."""
        return (q.tobytes(), qd.tobytes(), self._xy.tobytes(), self._heading.tobytes())

    def syncer(self, q: np.ndarray, qd: np.ndarray) -> Callable[[], None] | None:
        """What brings the simulator to this step's poses when a query needs it (with the
        GUI: done now, so the view follows)."""
        if self._gui:
            self.sync(q, qd)
            return None

        def sync() -> None:
            self.sync(q, qd)

        return sync

    def lower_bounds(
        self,
        tau: float,
        q: np.ndarray,
        qd: np.ndarray,
        closing: float,
        reach_changed: bool,
        threshold: float,
    ) -> tuple[float, float, ExactDistances | None]:
        """The broad phase (:mod:`fenceless.cell.truth.broadphase`): re-evaluated only when the
        motion since
        the last evaluation (``closing`` [m] in this step: the robot's points at most
        ``V τ̇ dt``, a worker's parts by its speed and turn) could have brought the bound below
        ``threshold`` [m] (:meth:`fenceless.cell.truth.ground_truth.GroundTruth.threshold`; it only
        falls during an episode). Where the exact distances are available they are the bound (and
        returned); else the capsule bounds."""
        if reach_changed:
            self.slack.invalidate()
        if self.slack.spend(closing):
            lb, lbm = self.lb
            self.static_separation = None
            return lb - self.slack.spent, lbm - self.slack.spent, None
        exact = self.exact_distances(q, qd)
        if exact is not None:
            lb, lbm = exact.minimum, exact.minimum_moving
            self.static_separation = exact.minimum_static
        else:
            lb = lbm = math.inf
            static: float | None = math.inf
            for k in range(self._n_people):
                free = self._reaching[k] or self._fixed_arms[k] is not None
                a, m, s = self.bounds.distance(
                    tau, self._xy[k], float(self._heading[k]), free, cap=threshold
                )
                lb, lbm = min(lb, a), min(lbm, m)
                static = None if s is None or static is None else min(static, s)
            self.static_separation = static
            if self._coal is not None and lb < threshold and not self._exhaustive:
                # Near enough to need ground truth: coal's exact distances, measured up to
                # the threshold (beyond it a link's bound is as good as its distance).
                exact = self._coal.worker_distances(q, qd, self._people_boxes(), cap=threshold)
                lb, lbm = exact.minimum, exact.minimum_moving
                self.static_separation = exact.minimum_static
        self.lb = (lb, lbm)
        self.slack.reset(lb, threshold)
        self.slack_threshold = threshold
        return lb, lbm, exact

    def may_skip(self, truth: GroundTruth) -> bool:
        """Whether the slack still covers the threshold ground truth needs now (then steps may
        be skipped: :meth:`skip_run`)."""
        return self.slack.remaining > 0.0 and truth.threshold(True) <= self.slack_threshold

    def skip_run(
        self, truth: GroundTruth, i: int, limit: int, cum: np.ndarray, cum_l: list[float]
    ) -> int:
        """How many steps from ``i`` (before ``limit``) need nothing: those whose closing
        (``cum``: its running sum over the chunk [m], ``cum_l`` the same as a list) the slack
        still covers. The slack is spent and ground truth told of them."""
        base = cum_l[i - 1] if i > 0 else 0.0
        m = int(np.searchsorted(cum[i:limit], self.slack.remaining + base, side="left"))
        if m > 0:
            self.slack.spend(cum_l[i + m - 1] - base)
            truth.skip_steps(m)
        return m

    def skipped_values(self, truth: GroundTruth) -> tuple[bool, float, float]:
        """Contact, separation and separation to the moving points after a skipped run (from
        the last bounds less the slack spent since)."""
        lb0, lbm0 = self.lb
        return truth.last_skip(lb0 - self.slack.spent, lbm0 - self.slack.spent)

    def sync(self, q: np.ndarray, qd: np.ndarray) -> None:
        """Bring the simulator's bodies to the current poses (closest points need nothing
        more; the ground truth runs the collision detection before it asks for contacts)."""
        self.robot.set_joint_state(q, qd)
        self._sync_bodies()
