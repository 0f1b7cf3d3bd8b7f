"""The preprogrammed path: a closed cycle of joint waypoints timed offline by Ruckig.

:func:`time_path` times the cycle segment by segment with Ruckig, rest to rest (the free Ruckig
package plans intermediate waypoints only through a cloud service, so each segment is planned
state to state), with an optional dwell at each waypoint (gripper). The result is a
:class:`TimedPath`: a dense, periodic table ``q(τ)`` with its derivatives ``q'(τ) = dq/dτ`` and
``q''(τ)``, made of exact constant-jerk pieces (nodes at every jerk switch), so a lookup is cheap
and equals Ruckig's trajectory to rounding.

Path time τ is measured in seconds of nominal timing (τ̇ = 1 at full speed), so ``q'(τ)`` is in
rad/s (m/s for the prismatic joint), ``q''(τ)`` in rad/s². The robot follows the table through
the path timer (:mod:`fenceless.cell.robot.timer`): ``q(τ)``, ``q̇ = q'(τ) τ̇``, ``q̈ = q''(τ) τ̇² +
q'(τ) τ̈``. Since ``|τ̇| ≤ 1`` and ``|q'_i| ≤ v_i``, ``|q''_i| ≤ a_i`` on the nominal path, the
commanded joint acceleration under any override sequence obeys
``|q̈_i| ≤ max_τ (|q''_i(τ)| + max τ̈ · |q'_i(τ)|)`` (:meth:`TimedPath.joint_acceleration_bound`)
and the joint jerk ``|q⃛_i| ≤ j_i + 3 a_i max τ̈ + v_i max τ⃛``
(:meth:`TimedPath.joint_jerk_bound`).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import ruckig

from fenceless.cell.errors import CellError
from fenceless.cell.robot.limits import MotionLimits
from fenceless.cell.robot.path_kernels import path_samples

DEFAULT_TABLE_STEP = 1e-3
"""Largest spacing of the path table [s of path time]."""

_LIMIT_RTOL = 1e-9


@dataclass(frozen=True)
class PathSegment:
    """One motion of the cycle and the dwell after it.

    Attributes:
        index: segment number in the cycle.
        from_waypoint: index of the start waypoint.
        to_waypoint: index of the target waypoint.
        start: path time the motion starts [s].
        arrival: path time the robot comes to rest at the target [s].
        end: path time the dwell ends and the next segment starts [s].
    """

    index: int
    from_waypoint: int
    to_waypoint: int
    start: float
    arrival: float
    end: float

    @property
    def motion_duration(self) -> float:
        """Duration of the motion [s of path time]."""
        return self.arrival - self.start

    @property
    def dwell(self) -> float:
        """Dwell at the target waypoint [s of path time]."""
        return self.end - self.arrival


_MIN_NODE_GAP = 1e-9
"""Table nodes closer than this [s] are merged (switch times that coincide up to rounding)."""


class TimedPath:
    """The nominal path as a dense periodic table of exact piecewise-cubic pieces.

    ``q(τ)`` repeats with period ``duration`` (one cycle). The table nodes are a uniform grid (at
    most ``table_step`` apart) plus every jerk switch time of the Ruckig profiles, so between two
    nodes each joint moves with constant jerk and the cubic from the node state
    ``(q, q', q'')`` and the interval's jerk reproduces Ruckig's trajectory to rounding error:
    positions, velocities, accelerations and jerks of the table are Ruckig's own.

    Args:
        times: node path times [s], shape (N + 1,), strictly increasing, from 0 to ``duration``.
        q, dq, ddq: positions [rad | m], ``dq/dτ`` [rad/s], ``d²q/dτ²`` [rad/s²] at the nodes,
            each shape (N + 1, n); the last row (τ = duration) equals the first.
        segments: the cycle's motions.
        waypoints: the waypoints, shape (k, n).
        joint_names: joint names, length n.
    """

    def __init__(
        self,
        times: np.ndarray,
        q: np.ndarray,
        dq: np.ndarray,
        ddq: np.ndarray,
        segments: Sequence[PathSegment],
        waypoints: np.ndarray,
        joint_names: Sequence[str],
    ) -> None:
        t = np.array(times, dtype=float)
        q = np.array(q, dtype=float)
        dq = np.array(dq, dtype=float)
        ddq = np.array(ddq, dtype=float)
        if t.ndim != 1 or t.shape[0] < 2:
            raise CellError(f"path times have shape {t.shape}, expected (N + 1,) with N >= 1")
        if q.ndim != 2 or q.shape[0] != t.shape[0] or dq.shape != q.shape or ddq.shape != q.shape:
            raise CellError(
                f"path table shapes q{q.shape}, dq{dq.shape}, ddq{ddq.shape}; expected three "
                f"equal shapes ({t.shape[0]}, n)"
            )
        if not all(np.all(np.isfinite(a)) for a in (t, q, dq, ddq)):
            raise CellError("path table holds non-finite values")
        gaps = np.diff(t)
        if t[0] != 0.0 or np.any(gaps <= 0.0):
            raise CellError("path times must start at 0 and increase strictly")
        self.duration = float(t[-1])
        self.n_intervals = t.shape[0] - 1
        self.step = float(np.max(gaps))
        self.n = q.shape[1]
        self.joint_names = tuple(joint_names)
        if len(self.joint_names) != self.n:
            raise CellError(f"joint_names {self.joint_names} has not {self.n} names")
        self.segments = tuple(segments)
        self.waypoints = np.array(waypoints, dtype=float)
        self.times = t
        jerk = (ddq[1:] - ddq[:-1]) / gaps[:, None]
        # Per interval: node state and the interval's jerk, shape (N, 4, n).
        self._coef = np.ascontiguousarray(np.stack([q[:-1], dq[:-1], ddq[:-1], jerk], axis=1))
        self._t_list = t.tolist()
        self._basis = np.zeros((3, 4))
        self._basis[0, 0] = self._basis[1, 1] = self._basis[2, 2] = 1.0
        for arr in (q, dq, ddq, t, self.waypoints, self._coef, jerk):
            arr.setflags(write=False)
        self.q_table, self.dq_table, self.ddq_table, self.jerk_table = q, dq, ddq, jerk

    # ----------------------------------------------------------------------------- lookup
    def phase(self, tau: float) -> float:
        """Path time within the cycle, ``τ mod duration``, in [0, duration) [s]."""
        p = float(tau) % self.duration
        return 0.0 if p >= self.duration else p

    def cycle_index(self, tau: float) -> int:
        """Number of whole cycles completed at path time ``tau`` [s]."""
        return math.floor(float(tau) / self.duration)

    @property
    def segment_boundaries(self) -> np.ndarray:
        """Path times [s] where the segments start, plus ``duration``, shape (k + 1,)."""
        return np.array([s.start for s in self.segments] + [self.duration])

    def segment_index(self, tau: float) -> int:
        """Index of the segment (motion + dwell) containing path time ``tau`` [s]."""
        p = self.phase(tau)
        i = bisect.bisect_right([s.start for s in self.segments], p) - 1
        return max(0, min(i, len(self.segments) - 1))

    def sample(self, tau: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``q(τ)`` [rad | m], ``dq/dτ`` [rad/s], ``d²q/dτ²`` [rad/s²] at ``tau`` [s], each (n,)."""
        p = float(tau) % self.duration
        i = bisect.bisect_right(self._t_list, p) - 1
        if i >= self.n_intervals:
            i = self.n_intervals - 1
        s = p - self._t_list[i]
        s2 = 0.5 * s * s
        b = self._basis
        b[0, 1], b[0, 2], b[0, 3] = s, s2, s2 * s / 3.0
        b[1, 2], b[1, 3] = s, s2
        b[2, 3] = s
        r = b @ self._coef[i]
        return r[0], r[1], r[2]

    def sample_many(self, taus: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Vectorised :meth:`sample`: ``taus`` [s] shape (m,) -> three arrays of shape (m, n)."""
        t = np.asarray(taus, dtype=float)
        if t.ndim != 1:
            raise CellError(f"taus has shape {t.shape}, expected (m,)")
        if not np.all(np.isfinite(t)):
            raise CellError("taus holds non-finite path times")
        return path_samples(self.times, self._coef, self.duration, np.ascontiguousarray(t))

    def command(
        self, tau: float, tau_dot: float, tau_ddot: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Commanded joints at path state (τ [s], τ̇ [-], τ̈ [1/s]), each shape (n,).

        Returns ``q(τ)`` [rad | m], ``q̇ = q'(τ) τ̇`` [rad/s] and
        ``q̈ = q''(τ) τ̇² + q'(τ) τ̈`` [rad/s²].
        """
        q, d1, d2 = self.sample(tau)
        return q, d1 * tau_dot, d2 * (tau_dot * tau_dot) + d1 * tau_ddot

    # ----------------------------------------------------------------------------- bounds
    def _interval_max_abs_velocity(self) -> np.ndarray:
        """Largest ``|dq/dτ|`` within each interval, shape (N, n) (ends or where q'' = 0)."""
        c = self._coef
        v0, a0, j = c[:, 1], c[:, 2], c[:, 3]
        h = np.diff(self.times)[:, None]
        v1 = v0 + h * (a0 + 0.5 * j * h)
        with np.errstate(divide="ignore", invalid="ignore"):
            s_star = np.where(j != 0.0, -a0 / j, -1.0)
        inside = (s_star > 0.0) & (s_star < h)
        s_star = np.where(inside, s_star, 0.0)
        v_star = np.where(inside, v0 + s_star * (a0 + 0.5 * j * s_star), 0.0)
        return np.maximum(np.maximum(np.abs(v0), np.abs(v1)), np.abs(v_star))

    @property
    def max_abs_velocity(self) -> np.ndarray:
        """Largest ``|dq/dτ|`` per joint on the path [rad/s | m/s], shape (n,)."""
        return np.max(self._interval_max_abs_velocity(), axis=0)

    @property
    def max_abs_acceleration(self) -> np.ndarray:
        """Largest ``|d²q/dτ²|`` per joint on the path [rad/s² | m/s²], shape (n,)."""
        return np.max(np.abs(self.ddq_table), axis=0)

    @property
    def max_abs_jerk(self) -> np.ndarray:
        """Largest ``|d³q/dτ³|`` per joint on the path [rad/s³ | m/s³], shape (n,)."""
        return np.max(np.abs(self.jerk_table), axis=0)

    def joint_acceleration_bound(self, max_path_acceleration: float) -> np.ndarray:
        """Bound on ``|q̈_i|`` under any override (τ̇ in [0, 1], ``|τ̈| <= max_path_acceleration``).

        ``max over intervals of (max |q''_i| + max_path_acceleration · max |q'_i|)`` on the
        interval [rad/s² | m/s²], shape (n,); at most ``a_i + max_path_acceleration · v_i``.
        """
        a = float(max_path_acceleration)
        acc = np.maximum(np.abs(self.ddq_table[:-1]), np.abs(self.ddq_table[1:]))
        return np.max(acc + a * self._interval_max_abs_velocity(), axis=0)

    def joint_jerk_bound(self, max_path_acceleration: float, max_path_jerk: float) -> np.ndarray:
        """Bound on ``|q⃛_i|`` under any override, from ``q⃛ = q''' τ̇³ + 3 q'' τ̇ τ̈ + q' τ⃛``:
        ``max|q'''_i| + 3 max|q''_i| max τ̈ + max|q'_i| max τ⃛`` [rad/s³ | m/s³], shape (n,)."""
        return (
            self.max_abs_jerk
            + 3.0 * self.max_abs_acceleration * float(max_path_acceleration)
            + self.max_abs_velocity * float(max_path_jerk)
        )


def _validate_waypoints(waypoints: object, limits: MotionLimits) -> np.ndarray:
    w = np.array(waypoints, dtype=float)
    if w.ndim != 2 or w.shape[0] < 2 or w.shape[1] != limits.n:
        raise CellError(
            f"waypoints have shape {w.shape}, expected (k, {limits.n}) with k >= 2 "
            f"(one column per joint {limits.names})"
        )
    if not np.all(np.isfinite(w)):
        r, c = np.argwhere(~np.isfinite(w))[0]
        raise CellError(
            f"waypoint {r}: joint {limits.names[c]!r} is {w[r, c]}, expected a finite value"
        )
    if limits.lower is not None and limits.upper is not None:
        bad = (w < limits.lower) | (w > limits.upper)
        if np.any(bad):
            r, c = np.argwhere(bad)[0]
            raise CellError(
                f"waypoint {r}: joint {limits.names[c]!r} = {w[r, c]} is outside its limits "
                f"[{limits.lower[c]}, {limits.upper[c]}]"
            )
    return w


def time_path(
    waypoints: np.ndarray | Sequence[Sequence[float]],
    limits: MotionLimits,
    dwell_s: float | Sequence[float] | np.ndarray = 0.0,
    table_step: float = DEFAULT_TABLE_STEP,
) -> TimedPath:
    """Time a closed cycle of joint waypoints with Ruckig, segment by segment, rest to rest.

    The cycle starts at rest at waypoint 0 (τ = 0), moves to waypoint 1, dwells there, ..., moves
    from the last waypoint back to waypoint 0 and dwells there; then it repeats. Each motion is a
    time-optimal jerk-limited Ruckig trajectory (``Synchronization.Time``: all joints arrive
    together) within ``limits``.

    Args:
        waypoints: joint positions [rad | m], shape (k, n), k >= 2, within the position limits.
        limits: the joint limits.
        dwell_s: dwell at each waypoint on arrival [s], a scalar or shape (k,), >= 0
            (``dwell_s[i]`` is spent at waypoint i, e.g. the gripper closing).
        table_step: largest spacing of the path table [s], > 0.

    Raises:
        CellError: bad shapes, a waypoint outside the limits (names the joint), a negative dwell,
            a cycle of zero duration, or a Ruckig failure.
    """
    w = _validate_waypoints(waypoints, limits)
    k, n = w.shape
    dwell = np.asarray(dwell_s, dtype=float)
    if dwell.ndim == 0:
        dwell = np.full(k, float(dwell))
    if dwell.shape != (k,) or not np.all(np.isfinite(dwell)) or np.any(dwell < 0.0):
        raise CellError(
            f"dwell_s={dwell_s!r}, expected a finite value >= 0 or one per waypoint, shape ({k},)"
        )
    if not (math.isfinite(table_step) and table_step > 0.0):
        raise CellError(f"table_step={table_step} s, expected a finite value > 0")

    otg = ruckig.Ruckig(n)
    trajectories: list[ruckig.Trajectory | None] = []
    segments: list[PathSegment] = []
    t = 0.0
    for s in range(k):
        a, b = s, (s + 1) % k
        traj = None if np.array_equal(w[a], w[b]) else _segment(otg, (s, a, b), w[a], w[b], limits)
        motion = 0.0 if traj is None else float(traj.duration)
        segments.append(PathSegment(s, a, b, t, t + motion, t + motion + float(dwell[b])))
        trajectories.append(traj)
        t += motion + float(dwell[b])
    duration = t
    if duration <= 0.0:
        raise CellError("the cycle has zero duration: all waypoints are equal and dwell_s is 0")
    grid = _nodes(segments, trajectories, duration, table_step)
    m_nodes = grid.shape[0]
    q = np.empty((m_nodes, n))
    dq = np.zeros((m_nodes, n))
    ddq = np.zeros((m_nodes, n))
    starts = [seg.start for seg in segments]
    for m, tau in enumerate(grid):
        seg = segments[max(0, min(bisect.bisect_right(starts, tau) - 1, k - 1))]
        traj = trajectories[seg.index]
        t_local = tau - seg.start
        if traj is None or t_local >= seg.motion_duration:
            q[m] = w[seg.to_waypoint]
        else:
            p, v, acc = traj.at_time(max(t_local, 0.0))
            q[m], dq[m], ddq[m] = p, v, acc
    q[-1] = w[0]  # exactly closed
    return TimedPath(grid, q, dq, ddq, segments, w, limits.names)


def _segment(
    otg: ruckig.Ruckig,
    index: tuple[int, int, int],
    qa: np.ndarray,
    qb: np.ndarray,
    limits: MotionLimits,
) -> ruckig.Trajectory:
    """Ruckig's time-optimal rest-to-rest trajectory of segment ``index`` = (segment, from
    waypoint, to waypoint) from ``qa`` to ``qb``, checked against the position limits."""
    n = qa.shape[0]
    inp = ruckig.InputParameter(n)
    inp.current_position = qa.tolist()
    inp.current_velocity = [0.0] * n
    inp.current_acceleration = [0.0] * n
    inp.target_position = qb.tolist()
    inp.target_velocity = [0.0] * n
    inp.target_acceleration = [0.0] * n
    inp.max_velocity = limits.max_velocity.tolist()
    inp.max_acceleration = limits.max_acceleration.tolist()
    inp.max_jerk = limits.max_jerk.tolist()
    inp.synchronization = ruckig.Synchronization.Time
    traj = ruckig.Trajectory(n)
    result = otg.calculate(inp, traj)
    s, a, b = index
    if result != ruckig.Result.Working:
        raise CellError(f"Ruckig could not time segment {s} (waypoint {a} -> {b}): {result}")
    if limits.lower is not None and limits.upper is not None:
        for c, ext in enumerate(traj.position_extrema):
            span = limits.upper[c] - limits.lower[c]
            tol = _LIMIT_RTOL * (1.0 + abs(span) if math.isfinite(span) else 1.0)
            if ext.min < limits.lower[c] - tol or ext.max > limits.upper[c] + tol:
                raise CellError(
                    f"segment {s} (waypoint {a} -> {b}): joint {limits.names[c]!r} "
                    f"moves over [{ext.min}, {ext.max}], outside its limits "
                    f"[{limits.lower[c]}, {limits.upper[c]}]"
                )
    return traj


def _nodes(
    segments: list[PathSegment],
    trajectories: list[ruckig.Trajectory | None],
    duration: float,
    table_step: float,
) -> np.ndarray:
    """The path table's nodes: a uniform grid plus every jerk switch of every joint, so each
    interval is one cubic."""
    n_uniform = max(1, math.ceil(duration / table_step - 1e-9))
    nodes = [np.linspace(0.0, duration, n_uniform + 1)]
    for seg, traj in zip(segments, trajectories, strict=True):
        nodes.append(np.array([seg.start, seg.arrival]))
        if traj is None:
            continue
        for profile in traj.profiles[0]:
            local = np.concatenate(
                [np.cumsum(profile.brake.t), profile.brake.duration + np.cumsum(profile.t)]
            )
            local = local[(local > 0.0) & (local < seg.motion_duration)]
            nodes.append(seg.start + local)
    grid = np.sort(np.concatenate(nodes))
    grid = grid[(grid >= 0.0) & (grid <= duration)]
    keep = np.concatenate([[True], np.diff(grid) > _MIN_NODE_GAP])
    grid = grid[keep]
    if duration - grid[-1] <= _MIN_NODE_GAP and grid.shape[0] > 1:
        grid[-1] = duration
    else:
        grid = np.append(grid, duration)
    return grid
