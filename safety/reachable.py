"""Speed and separation against the planned path: the largest override whose stop stays clear.

ISO/TS 15066's speed and separation monitoring (clause 5.5.4) asks that the robot can always
stop before a person reaches it. :mod:`fenceless.safety.standards` evaluates it as a distance
``S_p``: the robot's travel is bounded by its speed times the reaction and stopping times in
*every* direction. A robot that follows a program knows where it will go; this module evaluates
the same condition against the robot's **planned link geometry** instead.

If the override is set to ``s`` now, and a stop may be commanded at any time within the
reaction time ``T_r`` (sensor response + one safety cycle), then

* the path speed stays below ``b = max(s, floor)`` until the stop (``floor``: what the robot may
  reach whatever the override, :meth:`~fenceless.safety.stopping.StoppingBehaviour.
  speed_bound_after`), and the stop comes from a reachable state with τ̇ <= b; so
* the robot stays on its path within path times ``[τ, τ + Δ(b)]``, ``Δ(b) = b T_r + D(b)``, and
  is at rest after ``T(b) = T_r + T_s(b)``, with ``T_s(b)``, ``D(b)`` the worst-case stopping time
  and path distance over those states
  (:attr:`~fenceless.safety.stopping.StoppingBehaviour.worst_case_table`);
* meanwhile a person seen at a point ``p`` can be anywhere within ``v_h T(b) + C + Z_d + Z_r``
  of it (their *reachable set*: the walking speed over the time to rest, ISO 13855's K, plus the
  reach of the upper body beyond the detected legs, C, and the position uncertainties).

The override is the largest ``s`` for which the planned link capsules over the window
``[τ, τ + Δ(b)]`` stay out of every reachable set: ``min over p and window of
(horizontal distance - link radius - extra(p)) >= v_h T(b) + C + Z_d + Z_r + V h / 2``.
``extra(p)`` is a per-point allowance (a person not seen in the last scan, see
:mod:`fenceless.safety.perception.people`).

The window is sampled every ``h`` of path time (:attr:`ReachableBound.offsets`, asked of the
planned path at nominal timing). Between two samples a robot point moves along a curve no longer
than ``V h`` (V bounds the speed of any robot point per unit path speed), so it is never farther
than ``V h / 2`` from its position at one of them: the term ``V h / 2`` makes the sampled check
conservative. A window ending between samples is checked up to the next sample.

Both sides are monotone in ``s`` (the window grows and the time to rest grows), so the largest
feasible ``s`` on the stopping table's grid (0.0005 apart, at most one step below the exact root)
is found by binary search. Compared with ``S_p``: the robot's own travel ``v_r T_r + S_s`` is
replaced by where its links will actually be, so a robot moving away from a person, or along a
path that never comes near them, is not slowed for them; the person's terms
(``v_h (T_r + T_s) + C``) are the same.
"""

from __future__ import annotations

import bisect
import math

import numpy as np

from fenceless.safety.errors import SafetyError
from fenceless.safety.geometry import segment_distances
from fenceless.safety.stopping import StoppingBehaviour
from fenceless.safety.validation import check_nonneg, check_positive


class ReachableBound:
    """The planned-path separation condition for one stopping behaviour (module docstring).

    Args:
        stopping: the robot's stopping behaviour (its worst-case table gives T_s and D).
        reaction_time_s: T_r [s], >= 0.
        v_h_mps: the human speed [m/s], >= 0.
        allowance_m: ``C + Z_d + Z_r`` [m], >= 0.
        path_step_s: sampling step h of the window [s of path time], > 0.
    """

    def __init__(
        self,
        stopping: StoppingBehaviour,
        *,
        reaction_time_s: float,
        v_h_mps: float,
        allowance_m: float,
        path_step_s: float,
    ) -> None:
        t_r = check_nonneg("reaction_time_s", reaction_time_s)
        self.v_h_mps = check_nonneg("v_h_mps", v_h_mps)
        self.allowance_m = check_nonneg("allowance_m", allowance_m)
        self.path_step_s = check_positive("path_step_s", path_step_s)
        b, t_s, d_s = stopping.worst_case_table
        self.grid = b
        self._grid = b.tolist()
        self.window_s = b * t_r + d_s
        """Path time Δ(b) the robot may cover before it is at rest [s], per grid speed."""
        self.time_to_rest_s = t_r + t_s
        """T(b) = T_r + T_s(b) [s], per grid speed."""
        n = math.ceil(float(self.window_s[-1]) / self.path_step_s - 1e-9) + 1
        self.offsets = np.arange(n) * self.path_step_s
        """Path-time offsets of the window's samples [s], shape (n,) (read-only)."""
        self.offsets.setflags(write=False)
        last = np.ceil(self.window_s / self.path_step_s - 1e-9).astype(np.int64)
        self._last = np.minimum(last, n - 1).tolist()
        self._required = (self.v_h_mps * self.time_to_rest_s + self.allowance_m).tolist()

    def required_m(self, s: float, floor: float, point_speed_mps: float) -> float:
        """The reachable-set radius plus the sampling term [m] at override ``s`` with speed
        floor ``floor``: ``v_h T(b) + allowance + V h / 2``."""
        i = self._index(max(float(s), float(floor)))
        return self._required[i] + point_speed_mps * self.path_step_s / 2.0

    def window_end(self, s: float, floor: float) -> int:
        """Index of the last window sample the robot may reach at override ``s``."""
        return int(self._last[self._index(max(float(s), float(floor)))])

    def sample_distances(
        self,
        points_xy: np.ndarray,
        extra_m: np.ndarray,
        links_xy: np.ndarray,
        radii: np.ndarray,
    ) -> np.ndarray:
        """Per window sample, the smallest horizontal distance from a point to a link capsule,
        minus the capsule's radius and the point's extra allowance [m].

        Args:
            points_xy: points [m], shape (n, 2), n >= 1.
            extra_m: per-point allowance [m], shape (n,).
            links_xy: link capsule axes at the samples [m], shape (k, m, 2, 2).
            radii: capsule radii [m], shape (m,).

        Returns:
            shape (k,).
        """
        k, m = links_xy.shape[:2]
        d = segment_distances(points_xy, np.ascontiguousarray(links_xy.reshape(k * m, 2, 2)))[0]
        if extra_m.any():
            d = d - extra_m[:, None]
        return np.asarray((d.min(axis=0).reshape(k, m) - radii[None, :]).min(axis=1))

    def max_override(
        self,
        cumulative_m: np.ndarray,
        floor: float,
        point_speed_mps: float,
        headroom_m: float = 0.0,
    ) -> float:
        """The largest grid override whose window stays clear (0: not even the stop from the
        floor is).

        Args:
            cumulative_m: running minimum of :meth:`sample_distances` over the window's
                samples, shape (k,) (non-increasing).
            floor: the speed floor (a grid override below it is evaluated at it).
            point_speed_mps: V, bound on any robot point's speed per unit path speed [m/s].
            headroom_m: taken off every distance [m] (a command below the boundary).
        """
        cum = cumulative_m.tolist()
        sampling = point_speed_mps * self.path_step_s / 2.0
        i_floor = self._index(float(floor))
        last, req = self._last, self._required

        def clear(j: int) -> bool:
            jj = max(j, i_floor)
            return cum[last[jj]] - headroom_m >= req[jj] + sampling

        if not clear(0):
            return 0.0
        lo, hi = 0, len(self._grid) - 1  # clear(lo) holds; find the largest clear index
        while lo < hi:
            mid = (lo + hi + 1) >> 1
            if clear(mid):
                lo = mid
            else:
                hi = mid - 1
        return float(self._grid[lo])

    def margin_m(
        self, cumulative_m: np.ndarray, s: float, floor: float, point_speed_mps: float
    ) -> float:
        """The window's distance at override ``s`` minus the required radius [m] (>= 0 for an
        override :meth:`max_override` returned, < 0 when even the stop is not clear)."""
        i = self._index(max(float(s), float(floor)))
        return float(cumulative_m[self._last[i]]) - self.required_m(s, floor, point_speed_mps)

    def _index(self, b: float) -> int:
        """The grid index at or above ``b`` (conservative: T and Δ grow with b)."""
        if not math.isfinite(b):
            raise SafetyError(f"speed bound {b!r}, expected a finite path speed")
        x = min(max(b, 0.0), self._grid[-1])
        return min(bisect.bisect_left(self._grid, x - 1e-12), len(self._grid) - 1)
