"""The paper's prediction and cost (eqs 6-15) as a shaping layer under a safe bound.

:class:`PredictionShaping` runs the predictive method for every tracked person: the track's
centroid feeds a :class:`~fenceless.safety.method.prediction.MotionTracker` (eqs 6-8), the
predicted centre is checked against the robot's planned tool and links at nominal timing over
the horizon (:class:`~fenceless.safety.method.collision.HorizonCheck`, eqs 9-11), and the cost
``C = X W Xᵀ`` (eq 12) gives ``s = clip(1 - C/A, 0, 1)``, with the predictive safeguard's gate (no
distance term for a person farther than R_e on a path that does not meet the robot's). The
lowest ``s`` over the people is returned.

It is a *shaping*: a safeguard takes ``min(s_bound, s_shaping)``, so it can only slow the robot
earlier and more smoothly than its safe bound requires, never make it faster. Its settings are
the predictive safeguard's (:class:`~fenceless.safety.safeguards.predictive_config.
PredictiveConfig`, the paper's values), passed in piece by piece.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from fenceless.safety.geometry import distances_to_robot
from fenceless.safety.method.collision import HorizonCheck
from fenceless.safety.method.cost import CostConfig, cost, speed_override, state_vector
from fenceless.safety.method.prediction import MotionTracker, TrackerSettings
from fenceless.safety.robot import PlannedPathView


class PredictionShaping:
    """Eqs 6-15 per tracked person, the lowest override over them (module docstring).

    Args:
        tracker_settings: the motion estimator's settings (eqs 6-8 and their robustness caps).
        prediction_dt: prediction times after now [s], shape (n,) (read-only).
        horizon: the collision check of the predicted centre against the planned path.
        cost_config: ε, δ and W of eq 12.
        attenuator_A: A of ``s = 1 - C/A``.
        monitored_distance_m: R_e: without a predicted overlap, a person farther than this has
            no distance term [m].
        auxiliary: x4 of the state vector.
    """

    def __init__(
        self,
        tracker_settings: TrackerSettings,
        prediction_dt: np.ndarray,
        horizon: HorizonCheck,
        cost_config: CostConfig,
        *,
        attenuator_A: float,
        monitored_distance_m: float,
        auxiliary: float = 0.0,
    ) -> None:
        self.tracker_settings = tracker_settings
        self.prediction_dt = prediction_dt
        self.horizon = horizon
        self.cost_config = cost_config
        self.attenuator_A = float(attenuator_A)
        self.monitored_distance_m = float(monitored_distance_m)
        self.auxiliary = float(auxiliary)
        self.motion: dict[int, MotionTracker] = {}

    def observe(self, t: float, tracks: Iterable[tuple[int, float, np.ndarray]]) -> None:
        """Feed the tracks of an update: ``(id, t_seen, centroid_xy)`` each; a track seen at
        ``t`` adds a fix, a track no longer listed is forgotten."""
        alive: set[int] = set()
        for track_id, t_seen, centroid in tracks:
            alive.add(track_id)
            if t_seen < t:
                continue
            m = self.motion.get(track_id)
            if m is None:
                m = self.motion[track_id] = MotionTracker(self.tracker_settings, self.prediction_dt)
            m.add(float(t_seen), np.asarray(centroid, dtype=float))
        for track_id in [k for k in self.motion if k not in alive]:
            del self.motion[track_id]

    def override(
        self,
        t: float,
        tool_now_xy: np.ndarray,
        segments_now_xy: np.ndarray,
        radii: np.ndarray,
        path: PlannedPathView,
    ) -> tuple[float, float | None]:
        """The lowest override over the people and its cost (None: nobody tracked).

        Args:
            t: time now [s].
            tool_now_xy: the tool point now [m], shape (2,).
            segments_now_xy: the link axes now [m], shape (m, 2, 2).
            radii: link radii [m], shape (m,).
            path: the planned path (asked at nominal timing).
        """
        if not self.motion:
            return 1.0, None
        dt = self.prediction_dt
        tool = np.asarray(path.tool_positions(dt, path_speed=1.0), dtype=float)[:, :2]
        links = np.asarray(path.link_segments(dt, path_speed=1.0), dtype=float)[:, :, :, :2]
        best_s, best_c = 1.0, 0.0
        for m in self.motion.values():
            worker = m.predict(t)
            hit = self.horizon.first_overlap(
                np.ascontiguousarray(tool), np.ascontiguousarray(links), radii, worker
            )
            d = float(distances_to_robot(worker[:1], tool_now_xy, segments_now_xy, True)[0])
            tti = None if hit is None else float(dt[hit.index])
            ratio = None if hit is None else hit.overlap_ratio
            X = state_vector(tti, d if math.isfinite(d) else 0.0, ratio, self.auxiliary,
                             self.cost_config)  # fmt: skip
            if tti is None and not d <= self.monitored_distance_m:
                X[1] = 0.0
            c = float(cost(X, self.cost_config))
            s = float(speed_override(c, self.attenuator_A))
            if s < best_s or (s == best_s and c > best_c):
                best_s, best_c = s, c
        return best_s, best_c
