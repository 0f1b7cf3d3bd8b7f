"""The standards' formulas, in one place: ISO 13855 minimum distances, ISO/TS 15066 SSM.

* ISO 13855:2010, minimum distance of a horizontally mounted protective device (a scanner's
  field) for a horizontal approach: ``S = K T + C`` with ``K = 1600 mm/s`` (for S > 500 mm),
  ``T`` the overall stopping time (device response + machine stopping time) and the intrusion
  distance ``C = 1200 mm − 0.4 H``, never below 850 mm, for a detection plane at height
  ``H`` in [0, 1000] mm.
* ISO/TS 15066:2016, clause 5.5.4, speed and separation monitoring: the protective separation
  distance ``S_p = S_h + S_r + S_s + C + Z_d + Z_r`` with ``S_h = v_h (T_r + T_s)`` and
  ``S_r = v_r T_r``.

SI units throughout (m, s, m/s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from safety.errors import SafetyError
from safety.stopping import StoppingBehaviour
from safety.validation import check_nonneg

ISO13855_K_MPS = 1.6
"""ISO 13855 approach speed K for a horizontal approach with S > 500 mm [m/s] (1600 mm/s)."""


def iso13855_intrusion_distance(scan_height_m: float) -> float:
    """ISO 13855:2010 intrusion distance C [m] for a horizontal scan plane at height H [m].

    C = 1.2 m - 0.4 H, and never below 0.85 m. H must be in [0, 1] m (the standard's range for
    horizontally mounted devices).
    """
    h = check_nonneg("scan_height_m", scan_height_m)
    if h > 1.0:
        raise SafetyError(
            f"scan_height_m={scan_height_m}, expected <= 1.0 m (ISO 13855 horizontal approach)"
        )
    return max(0.85, 1.2 - 0.4 * h)


def iso13855_protective_distance(
    *,
    response_time_s: float,
    stopping_time_s: float,
    scan_height_m: float,
    k: float = ISO13855_K_MPS,
) -> tuple[float, float]:
    """ISO 13855 minimum distance for a horizontally mounted protective device.

    Args:
        response_time_s: response time of the protective device (scanner) [s].
        stopping_time_s: the machine's stopping time, control response included [s].
        scan_height_m: scan plane height H above the floor [m], in [0, 1].
        k: approach speed K [m/s] (1.6 m/s = 1600 mm/s).

    Returns:
        ``(S, C)`` [m]: S = K (response + stopping time) + C, C = max(0.85, 1.2 - 0.4 H).
    """
    t1 = check_nonneg("response_time_s", response_time_s)
    t2 = check_nonneg("stopping_time_s", stopping_time_s)
    kk = check_nonneg("k", k)
    c = iso13855_intrusion_distance(scan_height_m)
    return kk * (t1 + t2) + c, c


def protective_separation_distance(
    *,
    v_h: float,
    v_r: float,
    t_r: float,
    t_s: float,
    s_s: float,
    c: float,
    z_d: float,
    z_r: float,
) -> float:
    """ISO/TS 15066 protective separation distance S_p [m].

    ``S_p = v_h (t_r + t_s) + v_r t_r + s_s + c + z_d + z_r``.

    Args:
        v_h: human speed [m/s].
        v_r: robot speed during the reaction time [m/s].
        t_r: reaction time of the system [s].
        t_s: robot stopping time [s].
        s_s: robot stopping distance [m].
        c: intrusion distance [m].
        z_d: position uncertainty of the sensing [m].
        z_r: position uncertainty of the robot [m].

    Raises:
        SafetyError: an argument is negative, NaN or infinite.
    """
    args = {"v_h": v_h, "v_r": v_r, "t_r": t_r, "t_s": t_s, "s_s": s_s, "c": c, "z_d": z_d}
    args["z_r"] = z_r
    for name, value in args.items():
        v = float(value)
        if not (math.isfinite(v) and v >= 0.0):
            raise SafetyError(f"protective_separation_distance: {name}={value}, expected >= 0")
    return (
        float(v_h) * (float(t_r) + float(t_s))
        + float(v_r) * float(t_r)
        + float(s_s)
        + float(c)
        + float(z_d)
        + float(z_r)
    )


@dataclass(frozen=True)
class SsmParameters:
    """The terms of ISO/TS 15066's S_p that do not depend on the robot's speed.

    Attributes:
        v_h: human speed [m/s].
        robot_speed_bound: V, bound on the speed of any robot point per unit path speed [m/s]
            (the robot runs at v_r = s V at override s).
        t_r: reaction time T_r [s].
        c: intrusion distance C [m].
        z_d: sensing position uncertainty Z_d [m].
        z_r: robot position uncertainty Z_r [m].
    """

    v_h: float
    robot_speed_bound: float
    t_r: float
    c: float
    z_d: float
    z_r: float

    def __post_init__(self) -> None:
        for name in ("v_h", "robot_speed_bound", "t_r", "c", "z_d", "z_r"):
            check_nonneg(name, getattr(self, name))


def separation_at_override(s: float, params: SsmParameters, stopping: StoppingBehaviour) -> float:
    """S_p [m] when the robot runs at override ``s`` in [0, 1]: v_r = s V, T_s and S_s from
    ``stopping`` (S_s = V times the stopping path distance)."""
    V = params.robot_speed_bound
    return protective_separation_distance(
        v_h=params.v_h,
        v_r=s * V,
        t_r=params.t_r,
        t_s=stopping.stop_time(s),
        s_s=V * stopping.stop_path_distance(s),
        c=params.c,
        z_d=params.z_d,
        z_r=params.z_r,
    )


def max_override_for_separation(
    separation_m: float, params: SsmParameters, stopping: StoppingBehaviour
) -> float:
    """The largest override s in [0, 1] with S_p(s) <= ``separation_m`` (0 when none exists).

    Closed form in the trapezoidal stopping regime (s >= a^2/j: S_p is quadratic in s), a
    bracketing root finder (Brent) in the triangular one; the closed-form root is checked against
    :func:`separation_at_override` and replaced by the root finder if they disagree.
    """
    d = float(separation_m)
    if math.isnan(d):
        return 0.0

    def sp(s: float) -> float:
        return separation_at_override(s, params, stopping)

    if sp(1.0) <= d:
        return 1.0
    if sp(0.0) > d:
        return 0.0
    a, j = stopping.max_path_acceleration, stopping.max_path_jerk
    s_knee = a * a / j
    V, v_h, t_r = params.robot_speed_bound, params.v_h, params.t_r
    k0 = v_h * t_r + v_h * a / j + params.c + params.z_d + params.z_r
    if s_knee < 1.0 and sp(s_knee) <= d:
        # Trapezoidal regime: S_p = A s^2 + B s + k0 with T_s = s/a + a/j, S_s = V s T_s / 2.
        qa = V / (2.0 * a)
        qb = v_h / a + V * t_r + V * a / (2.0 * j)
        rhs = d - k0
        s = 2.0 * rhs / (qb + math.sqrt(qb * qb + 4.0 * qa * rhs)) if qb > 0.0 else 1.0
        s = min(1.0, max(s_knee, s))
        if abs(sp(s) - d) <= 1e-9 * max(1.0, d):
            return s
        lo, hi = s_knee, 1.0
    else:
        lo, hi = 0.0, min(1.0, s_knee)
    root = float(brentq(lambda s: sp(s) - d, lo, hi, xtol=1e-12, rtol=4 * np.finfo(float).eps))
    # Never exceed the feasible set because of the root finder's tolerance.
    for _ in range(64):
        if root <= lo or sp(root) <= d:
            break
        root = max(lo, root - 1e-12)
    return root
