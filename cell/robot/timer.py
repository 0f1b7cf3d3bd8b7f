"""The path timer: path time τ as the position of a 1-DoF Ruckig in velocity control.

The target velocity is the speed override ``s`` in [0, 1]; Ruckig brings τ̇ to it
time-optimally with ``|τ̈| <= max_path_acceleration`` and ``|τ⃛| <= max_path_jerk``. Whatever the
override does, the robot stays on its path and τ never runs backwards.

Path-time bounds (:meth:`PathTimerConfig.for_limits`, ``share = 1``):
``max τ̈ = share · min_i(a_i / v_i) = share / t_acc`` and
``max τ⃛ = share · min_i(j_i / v_i) = share / (t_acc · t_jerk)``, so an override change adds at
most ``share · a_i`` to the joint accelerations. With the defaults
(:mod:`fenceless.cell.robot.limits`) a stop from full speed (τ̇ 1 → 0) takes ``1/a + a/j = 0.2 +
0.05 = 0.25 s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import ruckig

from fenceless.cell.errors import CellError
from fenceless.cell.robot.limits import DEFAULT_T_ACC, DEFAULT_T_JERK, MotionLimits
from fenceless.safety.stopping import StoppingBehaviour


@dataclass(frozen=True)
class PathTimerConfig:
    """Bounds of the path-time Ruckig.

    Attributes:
        dt: control period [s], > 0.
        max_path_acceleration: bound on ``|τ̈|`` [1/s], > 0.
        max_path_jerk: bound on the path jerk ``|τ⃛|`` [1/s²], > 0.
    """

    dt: float = 1e-3
    max_path_acceleration: float = 1.0 / DEFAULT_T_ACC
    max_path_jerk: float = 1.0 / (DEFAULT_T_ACC * DEFAULT_T_JERK)

    def __post_init__(self) -> None:
        for label, value in (
            ("dt", self.dt),
            ("max_path_acceleration", self.max_path_acceleration),
            ("max_path_jerk", self.max_path_jerk),
        ):
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0.0):
                raise CellError(f"PathTimerConfig.{label}={value!r}, expected a finite value > 0")

    @classmethod
    def for_limits(
        cls, limits: MotionLimits, dt: float = 1e-3, share: float = 1.0
    ) -> PathTimerConfig:
        """Path bounds scaled to the joint limits: ``max τ̈ = share · min_i(a_i / v_i)`` and
        ``max τ⃛ = share · min_i(j_i / v_i)``, so an override change adds at most ``share · a_i``
        to the joint accelerations (total ``<= (1 + share) a_i``). ``share`` in (0, 1] typical.
        """
        if not (math.isfinite(share) and share > 0.0):
            raise CellError(f"share={share}, expected a finite value > 0")
        a = share * float(np.min(limits.max_acceleration / limits.max_velocity))
        j = share * float(np.min(limits.max_jerk / limits.max_velocity))
        return cls(dt=float(dt), max_path_acceleration=a, max_path_jerk=j)


_STEADY_TOL = 1e-12
"""τ̇ within this of the override and τ̈ = 0: the timer is at its target (Ruckig ends a
velocity change within a few 1e-16 of the target)."""


def clean_override(s: object) -> float:
    """Fail-safe speed override: a non-finite or non-numeric value gives 0, the rest is clipped
    to [0, 1]."""
    try:
        v = float(s)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return 0.0
    if not math.isfinite(v):
        return 0.0
    return min(1.0, max(0.0, v))


class PathTimer:
    """Path time τ as the position of a 1-DoF Ruckig in velocity control, stepped every ``dt``.

    The target velocity is the override ``s`` in [0, 1]; Ruckig brings τ̇ to it time-optimally
    with ``|τ̈| <= max_path_acceleration`` and ``|τ⃛| <= max_path_jerk``. τ̇ stays in [0, 1] and τ
    never decreases.

    Args:
        config: the bounds and control period.
        tau: initial path time [s].
        path_speed: initial τ̇ in [0, 1] (0: the robot starts at rest).
        override: initial override s (cleaned like :meth:`set_override`).
    """

    def __init__(
        self,
        config: PathTimerConfig,
        tau: float = 0.0,
        path_speed: float = 0.0,
        override: float = 1.0,
    ) -> None:
        self.config = config
        self._otg = ruckig.Ruckig(1, config.dt)
        self._inp = ruckig.InputParameter(1)
        self._out = ruckig.OutputParameter(1)
        self._inp.control_interface = ruckig.ControlInterface.Velocity
        self._inp.max_velocity = [1.0]
        self._inp.max_acceleration = [config.max_path_acceleration]
        self._inp.max_jerk = [config.max_path_jerk]
        self._inp.target_acceleration = [0.0]
        self._override = 0.0
        self.t = 0.0
        self.reset(tau, path_speed)
        self.set_override(override)

    def reset(self, tau: float = 0.0, path_speed: float = 0.0) -> None:
        """Put the timer at path time ``tau`` [s] with speed ``path_speed`` in [0, 1], τ̈ = 0."""
        if not math.isfinite(tau):
            raise CellError(f"tau={tau}, expected a finite path time [s]")
        if not (math.isfinite(path_speed) and 0.0 <= path_speed <= 1.0):
            raise CellError(f"path_speed={path_speed}, expected a value in [0, 1]")
        self._inp.current_position = [float(tau)]
        self._inp.current_velocity = [float(path_speed)]
        self._inp.current_acceleration = [0.0]
        self._otg.reset()
        self._tau, self._tau_dot, self._tau_ddot = float(tau), float(path_speed), 0.0

    @property
    def dt(self) -> float:
        """Control period [s]."""
        return self.config.dt

    @property
    def override(self) -> float:
        """The override in force (after cleaning)."""
        return self._override

    @property
    def state(self) -> tuple[float, float, float]:
        """(τ [s], τ̇ [-], τ̈ [1/s]) now."""
        return self._tau, self._tau_dot, self._tau_ddot

    def set_override(self, s: object) -> float:
        """Set the target path speed. NaN/inf/non-numeric -> 0 (stop), else clipped to [0, 1].

        Returns the override in force.
        """
        v = clean_override(s)
        self._override = v
        self._inp.target_velocity = [v]
        return v

    def step(self) -> tuple[float, float, float]:
        """Advance one control period; return the new (τ [s], τ̇ [-], τ̈ [1/s])."""
        result = self._otg.update(self._inp, self._out)
        if result not in (ruckig.Result.Working, ruckig.Result.Finished):
            raise CellError(f"path timer: Ruckig update failed with {result}")
        self._out.pass_to_input(self._inp)
        tau = self._out.new_position[0]
        tau_dot = self._out.new_velocity[0]
        tau_ddot = self._out.new_acceleration[0]
        if tau_dot < 0.0 or tau < self._tau:
            # Rounding (about 1e-16) at the end of a stop: never let the path run backwards.
            tau_dot = max(tau_dot, 0.0)
            tau = max(tau, self._tau)
            self._inp.current_position = [tau]
            self._inp.current_velocity = [tau_dot]
        self._tau, self._tau_dot, self._tau_ddot = tau, tau_dot, tau_ddot
        self.t += self.config.dt
        return tau, tau_dot, tau_ddot

    def step_many(self, n: int) -> np.ndarray:
        """Advance ``n`` control periods at the override in force; the states after each,
        shape (n, 3): columns τ [s], τ̇ [-], τ̈ [1/s] (exactly :meth:`step` ``n`` times, but a
        timer already at its target speed advances in closed form: ``τ += τ̇ dt``)."""
        out = np.empty((n, 3))
        dt = self.config.dt
        i = 0
        while i < n:
            tau, tau_dot, tau_ddot = self._tau, self._tau_dot, self._tau_ddot
            if tau_ddot == 0.0 and abs(tau_dot - self._override) <= _STEADY_TOL:
                k = np.arange(1, n - i + 1, dtype=float)
                out[i:, 0] = tau + k * (dt * tau_dot)
                out[i:, 1] = tau_dot
                out[i:, 2] = 0.0
                self._tau = float(out[-1, 0])
                self._inp.current_position = [self._tau]
                self._inp.current_velocity = [tau_dot]
                self._inp.current_acceleration = [0.0]
                self.t += (n - i) * dt
                break
            out[i] = self.step()
            i += 1
        return out

    def stopping_behaviour(
        self, max_tool_speed: float, max_point_speed: float = 0.0
    ) -> StoppingBehaviour:
        """The robot's stopping behaviour for the safety code (the timer's bounds).

        Args:
            max_tool_speed: largest tool speed on the nominal path [m/s] (needs kinematics, so
                the caller gives it), finite and >= 0.
            max_point_speed: largest speed of any robot point on the nominal path [m/s]
                (0: the tool's).
        """
        for name, v in (("max_tool_speed", max_tool_speed), ("max_point_speed", max_point_speed)):
            if not (math.isfinite(v) and v >= 0.0):
                raise CellError(f"{name}={v} m/s, expected a finite value >= 0")
        return StoppingBehaviour(
            max_path_acceleration=self.config.max_path_acceleration,
            max_path_jerk=self.config.max_path_jerk,
            max_tool_speed=float(max_tool_speed),
            max_point_speed=float(max_point_speed),
        )
