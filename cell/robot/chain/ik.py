"""Inverse kinematics of any serial chain: bounded least squares on the Pinocchio model.

The target is a tool position, optionally with the direction of the tool frame's z axis (a
gripper pointing down: 5 constraints, the turn about the axis left free) or the whole tool
rotation. :func:`solve` minimises the position error and the orientation error
(``z(q) - z*``, or ``log3(R*ᵀ R(q))``) with :func:`scipy.optimize.least_squares` (trust region
reflective) and the joint limits as bounds, so a solution is always within them. The joints the
task leaves free (a redundant chain) are held near the start pose by a small first pass that
also pulls toward it (weight ``REGULARISATION``); a second pass without that pull then makes
the task error vanish. A target is reached when the position error is below ``TOL_M`` and the
orientation error below ``TOL_RAD``; starts that fail are retried from seeded random poses
within the limits, and the solution nearest to the start is kept. None: unreachable within the
limits.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

TOL_M = 1e-7
"""Largest position error of a solution [m]."""

TOL_RAD = 1e-7
"""Largest orientation error of a solution [rad] (or of the z axis, a unit vector)."""

REGULARISATION = 1e-3
"""Weight of the pull toward the start pose in the first pass [1/rad or 1/m]."""

RESTARTS = 12
"""Seeded random starts tried after the given one fails."""

Forward = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]
"""q -> tool position [m] (3,), rotation ``R_world_tool`` (3, 3) and its world-aligned
Jacobian (6, n) [linear; angular]."""


@dataclass(frozen=True)
class IkTarget:
    """Where the tool should be.

    Attributes:
        position: tool frame origin [m], (3,).
        z_axis: the tool's z axis in the world (unit, (3,)), or None.
        rotation: the tool rotation ``R_world_tool`` (3, 3), or None (overrides ``z_axis``).
    """

    position: np.ndarray
    z_axis: np.ndarray | None = None
    rotation: np.ndarray | None = None


def _residual(target: IkTarget, p: np.ndarray, R: np.ndarray, J: np.ndarray):  # -> (r, Jr)
    r = [p - target.position]
    Jr = [J[:3]]
    if target.rotation is not None:
        E = target.rotation.T @ R
        r.append(pin.log3(E))
        Jr.append(pin.Jlog3(E) @ R.T @ J[3:])
    elif target.z_axis is not None:
        z = R[:, 2]
        r.append(z - target.z_axis)
        Jr.append(-pin.skew(z) @ J[3:])
    return np.concatenate(r), np.concatenate(Jr)


def task_error(forward: Forward, target: IkTarget, q: np.ndarray) -> tuple[float, float]:
    """Position error [m] and orientation error [rad, or of the unit z axis] at ``q``."""
    p, R, _ = forward(q)
    e_p = float(np.linalg.norm(p - target.position))
    if target.rotation is not None:
        return e_p, float(np.linalg.norm(pin.log3(target.rotation.T @ R)))
    if target.z_axis is not None:
        return e_p, float(np.linalg.norm(R[:, 2] - target.z_axis))
    return e_p, 0.0


def _from(
    forward: Forward, target: IkTarget, lower: np.ndarray, upper: np.ndarray, q0: np.ndarray
) -> np.ndarray:
    from scipy.optimize import least_squares  # imported when used: 0.4-0.7 s at start-up

    span = upper - lower
    x0 = np.clip(q0, lower + 1e-9 * span, upper - 1e-9 * span)
    anchor = x0.copy()
    n = x0.size

    def f_reg(q: np.ndarray) -> np.ndarray:
        r, _ = _residual(target, *forward(q))
        return np.concatenate([r, REGULARISATION * (q - anchor)])

    def j_reg(q: np.ndarray) -> np.ndarray:
        _, Jr = _residual(target, *forward(q))
        return np.concatenate([Jr, REGULARISATION * np.eye(n)])

    def f(q: np.ndarray) -> np.ndarray:
        return _residual(target, *forward(q))[0]

    def j(q: np.ndarray) -> np.ndarray:
        return _residual(target, *forward(q))[1]

    first = least_squares(f_reg, x0, jac=j_reg, bounds=(lower, upper), method="trf", xtol=1e-12)
    second = least_squares(
        f, first.x, jac=j, bounds=(lower, upper), method="trf", xtol=1e-15, ftol=1e-15, gtol=1e-15
    )
    return np.clip(second.x, lower, upper)


def solve(
    forward: Forward,
    target: IkTarget,
    lower: np.ndarray,
    upper: np.ndarray,
    start: np.ndarray,
    *,
    restarts: int = RESTARTS,
) -> np.ndarray | None:
    """Joint positions within ``[lower, upper]`` that reach ``target`` (module docstring), the
    one nearest to ``start`` of those found, or None."""
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    rng = np.random.default_rng(0)
    starts = [np.asarray(start, dtype=float)]
    starts += [rng.uniform(lo, hi) for _ in range(restarts)]
    found: list[np.ndarray] = []
    for k, q0 in enumerate(starts):
        q = _from(forward, target, lo, hi, q0)
        e_p, e_o = task_error(forward, target, q)
        if e_p <= TOL_M and e_o <= TOL_RAD:
            found.append(q)
            if k == 0:
                break  # the start leads to a solution: the continuous choice
    if not found:
        return None
    return min(found, key=lambda q: float(np.linalg.norm(q - starts[0])))
