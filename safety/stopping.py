"""How the robot stops: what the cell tells a safeguard about its stopping behaviour.

The path timer (``cell.timer``) slews the path speed τ̇ with bounded acceleration and jerk; these
bounds give the time and the path distance a stop takes. Path distance is in seconds of nominal
path time: multiply by a bound on the robot's point speed per unit path speed to get metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class StoppingBehaviour:
    """How the robot stops when the override drops to 0 (from the path timer's bounds).

    Attributes:
        stop_time_full_speed: time to stop from override 1 [s].
        max_path_acceleration: bound on the path-time acceleration [1/s].
        max_path_jerk: bound on the path-time jerk [1/s^2].
        max_tool_speed: largest tool speed on the nominal path [m/s].
    """

    stop_time_full_speed: float
    max_path_acceleration: float
    max_path_jerk: float
    max_tool_speed: float

    def stop_time(self, path_speed: float) -> float:
        """Time [s] to bring path speed ``path_speed`` (τ̇, dimensionless) to 0.

        Jerk-limited deceleration from constant speed (zero initial acceleration): a
        triangular acceleration profile when τ̇ < a²/j, a trapezoidal one otherwise.
        """
        v = max(0.0, float(path_speed))
        a, j = self.max_path_acceleration, self.max_path_jerk
        if v <= 0.0:
            return 0.0
        if v < a * a / j:
            return 2.0 * math.sqrt(v / j)
        return v / a + a / j

    def stop_path_distance(self, path_speed: float) -> float:
        """Path time [s of nominal timing] travelled while stopping from ``path_speed``.

        Multiply by the tool speed on the path to get a stopping distance; the profile is
        symmetric, so the distance is ``v * T / 2``.
        """
        v = max(0.0, float(path_speed))
        return 0.5 * v * self.stop_time(v)
