"""The hazard envelope of any chain: how far from its base axis the robot can reach.

The envelope radius is the largest horizontal distance of a link capsule's axis from the base
(J1) axis over every joint state within the limits, plus the largest capsule radius (the
cell's definition, :attr:`fenceless.safety.base.SafeguardContext.envelope_radius_m`; it bounds
every point of every capsule). The distance of a segment's points is largest at an end, so the
reach is the largest over the capsules' ends. It is found by sampling ``SAMPLES`` seeded joint
states uniformly within the limits and refining the best ``REFINE`` of them with a bounded
quasi-Newton search (L-BFGS-B); for the SCARA this gives its closed form L1 + L2 to within
1e-9 m (a test); for the KR 6 R900 sixx it gives the same value to 1e-13 m with 4096 samples
and 8 refined (about 1 s here; :class:`~fenceless.cell.robot.kinematics.Kinematics` caches it
per robot and process).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

SAMPLES = 2048
"""Joint states sampled within the limits."""

REFINE = 3
"""Best samples refined by the bounded search."""


def sampled_reach(
    segments: Callable[[np.ndarray], np.ndarray],
    axis_xy: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    *,
    samples: int = SAMPLES,
    refine: int = REFINE,
) -> float:
    """Largest horizontal distance [m] of a capsule end (``segments(q)`` -> (m, 2, 3)) from
    the vertical line through ``axis_xy`` (2,) over joint states in ``[lower, upper]``."""
    from scipy.optimize import minimize  # imported when used: 0.4-0.7 s at start-up

    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    axis = np.asarray(axis_xy, dtype=float)

    def reach(q: np.ndarray) -> float:
        ends = segments(np.clip(q, lo, hi)).reshape(-1, 3)
        return float(np.max(np.hypot(ends[:, 0] - axis[0], ends[:, 1] - axis[1])))

    rng = np.random.default_rng(0)
    qs = rng.uniform(lo, hi, size=(samples, lo.size))
    values = np.array([reach(q) for q in qs])
    best = float(values.max())
    for i in np.argsort(values)[::-1][:refine]:
        res = minimize(
            lambda q: -reach(q),
            qs[i],
            method="L-BFGS-B",
            bounds=list(zip(lo, hi, strict=True)),
            options={"ftol": 1e-15, "gtol": 1e-12, "maxiter": 200},
        )
        best = max(best, reach(res.x))
    return best
