"""A hand-written distance-based policy, run through the Gymnasium environment and as a safeguard.

The policy (:class:`DistancePolicy`) sees what the environment gives (the observation of
``fenceless.safety.policy.observation``) and, once per episode, the cell's
:class:`~fenceless.safety.base.SafeguardContext` (its ``reset(context)``: the sensors' poses and
the empty-cell background). Each cycle it

1. takes the two safety scanners' rays that are valid, have an echo, and are shorter than the
   empty-cell reference by more than ``margin_m``: the foreground, as points in the floor plane;
2. measures the smallest distance ``d`` from those points to the robot: the segment from the
   base axis to the tool now and the tool's positions on the planned path (nominal timing);
3. returns ``clip((d - stop_m) / (full_m - stop_m), 0, 1)``: stopped within ``stop_m``, full
   speed beyond ``full_m``, a linear ramp between.

It stops the robot (override 0) when a scanner's reading is older than ``stale_s``, when more
than ``max_invalid`` of a scanner's rays are invalid, or when the robot state is invalid: fail
safe. The ultrasonic rangers are not used (they give a range without a direction).

Its defaults (0.6 m, 1.6 m) are a sketch, not a standard's figures: ``stop_m`` is about the
arm's reach beyond the legs a scanner sees (ISO 13855's C = 850 mm for reaching over is the
conservative value), ``full_m`` adds one second of walking at 1.0 m/s.

Run it from the repository's root (the folder ``examples`` on the Python path)::

    PYTHONPATH=examples python examples/distance_policy.py          # through the env
    PYTHONPATH=examples fenceless compare --scenarios default --seeds 1 \
        --safeguards ssm,predictive,policy:distance_policy:DistancePolicy
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

SCANNER_KIND = "scanner"


class DistancePolicy:
    """Override from the distance between the scanners' foreground and the robot."""

    def __init__(
        self,
        stop_m: float = 0.6,
        full_m: float = 1.6,
        margin_m: float = 0.1,
        stale_s: float = 0.1,
        max_invalid: int = 2,
    ) -> None:
        if not 0.0 <= stop_m < full_m:
            raise ValueError(f"stop_m={stop_m}, full_m={full_m}: expected 0 <= stop_m < full_m")
        self.stop_m, self.full_m, self.margin_m = stop_m, full_m, margin_m
        self.stale_s, self.max_invalid = stale_s, max_invalid
        self.scanners: list[tuple[str, np.ndarray, np.ndarray, np.ndarray]] = []
        self.axis_xy = np.zeros(2)

    def reset(self, context: Any) -> None:
        """Take the scanners' origins, ray directions (xy) and empty-cell references."""
        self.scanners = []
        for s in context.sensors:
            if s.kind != SCANNER_KIND or s.nearest_echo:
                continue
            ref = np.asarray(context.background.get(s.name, np.full(s.n_ranges, np.inf)))
            dirs = np.asarray(s.ray_directions_in_world)[:, :2]
            self.scanners.append((s.name, np.asarray(s.position_in_world)[:2], dirs, ref))
        if not self.scanners:
            raise ValueError("DistancePolicy needs at least one scanner in the layout")
        self.axis_xy = np.asarray(context.axis_xy_m, dtype=float)

    def __call__(self, obs: dict[str, np.ndarray]) -> float:
        """The override in [0, 1] for one observation."""
        if obs["robot/valid"][0] < 1.0:
            return 0.0
        points = []
        for name, origin, dirs, ref in self.scanners:
            if obs[f"{name}/age_s"][0] > self.stale_s:
                return 0.0
            valid = obs[f"{name}/valid"] > 0.5
            if np.count_nonzero(~valid) > self.max_invalid:
                return 0.0
            r = obs[f"{name}/range_m"].astype(float)
            echo = valid & (obs[f"{name}/no_echo"] < 0.5)
            with np.errstate(invalid="ignore"):
                fg = echo & ~(r >= ref - self.margin_m)  # NaN reference: any echo counts
            points.append(origin + r[fg, None] * dirs[fg])
        if not points or not any(p.size for p in points):
            return 1.0
        pts = np.vstack(points)
        tool = obs["robot/tool_m"][:2].astype(float)
        ahead = obs["path/tool_m"][:, :2].astype(float)
        d = min(_segment_distance(pts, self.axis_xy, tool), _nearest(pts, ahead))
        return float(np.clip((d - self.stop_m) / (self.full_m - self.stop_m), 0.0, 1.0))


def _segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Smallest distance from ``points`` (n, 2) to the segment ``a``-``b`` [m]."""
    ab = b - a
    denom = float(ab @ ab)
    t = np.zeros(len(points)) if denom == 0.0 else np.clip((points - a) @ ab / denom, 0.0, 1.0)
    return float(np.min(np.linalg.norm(points - (a + t[:, None] * ab), axis=1)))


def _nearest(points: np.ndarray, others: np.ndarray) -> float:
    """Smallest distance between two point sets (n, 2), (m, 2) [m]."""
    if not len(others):
        return math.inf
    return float(np.min(np.linalg.norm(points[:, None, :] - others[None, :, :], axis=2)))


def main() -> None:
    """Run the policy through the environment for one episode and print what it did."""
    import gymnasium

    import fenceless.gym  # noqa: F401  (registers fenceless/Cell-v0)

    env = gymnasium.make("fenceless/Cell-v0", scenario="default", duration_s=30.0)
    policy = DistancePolicy()
    obs, info = env.reset(seed=0)
    policy.reset(env.unwrapped.context)  # type: ignore[attr-defined]
    total, steps, slowed = 0.0, 0, 0
    while True:
        s = policy(obs)
        slowed += s < 1.0
        obs, reward, terminated, truncated, info = env.step(np.array([s], dtype=np.float32))
        total, steps = total + reward, steps + 1
        if terminated or truncated:
            break
    summary = env.unwrapped.episode.summary()  # type: ignore[attr-defined]
    env.close()
    print(
        f"{steps} cycles ({slowed} slowed or stopped): return {total:.2f} s of production, "
        f"productivity ratio {summary['productivity_ratio']:.3f}, moving contacts "
        f"{info['contacts_moving']}, min separation to a moving link "
        f"{info['min_separation_moving_m']:.3f} m"
    )


if __name__ == "__main__":
    main()
