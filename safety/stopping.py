"""Exact stopping time and path distance of the path timer from any state, and the worst case.

:class:`fenceless.cell.robot.timer.PathTimer` runs path time τ as the position of a 1-DoF Ruckig in
velocity
control: the target velocity is the override ``s``, ``|τ̈| <= A`` (``max_path_acceleration``,
[1/s]) and ``|τ⃛| <= J`` (``max_path_jerk``, [1/s²]). A stop (``s = 0``) can come while the robot
is speeding up; closed forms that assume τ̈ = 0 when it comes under-estimate both the stopping
time and the path travelled (with A = 5 /s, J = 100 /s²: a stop at τ̇ = 0.875, τ̈ = +5 /s
takes 0.300 s, not 0.225 s, and covers 0.173 s of path time, more than the 0.125 s of a stop
from steady full speed).

This module gives:

* :func:`stop_profile` - the exact time and path distance ``∫ τ̇ dt`` [s of nominal path time]
  of the stop from any state ``(τ̇ = v, τ̈ = a)`` as the timer runs it.
* :func:`reachable_speed_bounds` - the set of states the timer can be in under any override
  sequence with targets in ``[0, max_speed]``.
* :func:`worst_case_stop` - the largest stopping time and path distance over that set, or over
  the part of it with τ̇ below a bound (``speed_bound``).
* :class:`StoppingBehaviour` - what the cell tells a safeguard: the timer's bounds and the
  robot's speed bounds, with these functions as methods.

Pure numpy/scipy (cross-checked against Ruckig and the real timer in ``tests/``).

Notation: ``v = τ̇ >= 0`` (dimensionless), ``a = τ̈`` [1/s], ``A``, ``J`` the bounds above,
``V`` the largest override (``max_speed``, 1 for the timer). Multiply a path distance by a speed
bound along the path [m/s] to get a Cartesian stopping distance [m].
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from fenceless.safety.errors import SafetyError

_ACCELERATION_RTOL = 1e-9
"""Relative slack on ``|a| <= A`` for inputs (rounding in the timer's state)."""

_ARC_GRID = 2001
"""Points on the boundary arc for the worst-case search (refined by a bounded 1-D search)."""

WORST_CASE_GRID = 2001
"""Speed bounds tabulated by :attr:`StoppingBehaviour.worst_case_table` (0.0005 apart)."""


@dataclass(frozen=True)
class StopProfile:
    """How the path timer stops from one state (override set to 0 at time 0).

    Attributes:
        time_s: time until τ̇ reaches 0 and stays there [s]; Ruckig's trajectory duration unless
            ``clamped``.
        path_distance_s: path time travelled while stopping, ``∫ τ̇ dt`` [s of nominal path time].
        phase_durations_s: durations [s] of the three constant-jerk phases, in order: jerk ``-J``,
            constant acceleration, jerk ``+J``.
        rest_time_s: time until τ̈ is back to 0 as well [s]; equals ``time_s`` unless ``clamped``.
        clamped: True when Ruckig's own profile would take τ̇ below 0 (only from states with
            ``a < 0`` and ``v < a²/(2J)``, which the timer cannot reach, see
            :func:`reachable_speed_bounds`): the timer then holds τ̇ at 0 from ``time_s`` on
            while τ̈ keeps rising at ``+J`` up to 0 at ``rest_time_s``.
    """

    time_s: float
    path_distance_s: float
    phase_durations_s: tuple[float, float, float]
    rest_time_s: float
    clamped: bool


@dataclass(frozen=True)
class WorstCaseStop:
    """The longest stop over every state the path timer can reach.

    Attributes:
        time_s: largest stopping time [s].
        path_distance_s: largest stopping path distance [s of nominal path time].
        time_state: the state ``(τ̇ [-], τ̈ [1/s])`` where the largest time is attained.
        distance_state: the state ``(τ̇ [-], τ̈ [1/s])`` where the largest distance is attained.
    """

    time_s: float
    path_distance_s: float
    time_state: tuple[float, float]
    distance_state: tuple[float, float]


def _finite(name: str, value: object, expected: str) -> float:
    """``value`` as a finite float; SafetyError naming ``name``, the value and ``expected``."""
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise SafetyError(f"{name}={value!r}, expected {expected}") from None
    if not math.isfinite(x):
        raise SafetyError(f"{name}={value!r}, expected {expected}")
    return x


def _positive(name: str, value: object, unit: str) -> float:
    """``value`` as a finite float > 0; SafetyError otherwise."""
    x = _finite(name, value, f"a finite value > 0 [{unit}]")
    if not x > 0.0:
        raise SafetyError(f"{name}={value!r}, expected a finite value > 0 [{unit}]")
    return x


def _limits(max_acceleration: object, max_jerk: object) -> tuple[float, float]:
    """Validated ``(A [1/s], J [1/s²])``."""
    return (
        _positive("max_acceleration", max_acceleration, "1/s"),
        _positive("max_jerk", max_jerk, "1/s²"),
    )


def _travel(v: float, a: float, phases: tuple[tuple[float, float], ...]) -> float:
    """Path distance of constant-jerk phases ``(duration [s], jerk [1/s²])`` from ``(v, a)``."""
    d = 0.0
    for t, j in phases:
        d += v * t + a * t * t / 2.0 + j * t**3 / 6.0
        v += a * t + j * t * t / 2.0
        a += j * t
    return d


def stop_profile(
    path_speed: float,
    path_acceleration: float,
    *,
    max_acceleration: float,
    max_jerk: float,
) -> StopProfile:
    """Exact stop of the path timer from ``(τ̇ = v, τ̈ = a)`` with the override set to 0.

    Derivation (Ruckig's time-optimal jerk-limited profile to ``(τ̇, τ̈) = (0, 0)``). A stop that
    has to shed speed is: phase 1, jerk ``-J`` from ``a`` down to an extreme acceleration
    ``-p`` (``0 <= p <= A``), for ``t1 = (a + p)/J``; phase 2, constant ``-p`` for ``t2`` (only
    when ``p = A``); phase 3, jerk ``+J`` from ``-p`` back to 0, for ``t3 = p/J``. The speed shed
    in the three phases is ``(p² - a²)/(2J) + p t2 + p²/(2J)``; setting it to ``v``:

    * triangular (``t2 = 0``): ``p² = J v + a²/2``, valid while ``J v + a²/2 <= A²``; time
      ``T = (a + 2p)/J``;
    * trapezoidal (``p = A``) otherwise: ``t2 = v/A + a²/(2JA) - A/J``, ``t1 = (a + A)/J``, time
      ``T = v/A + ((a + A)² + A²)/(2JA)`` (``a = 0`` gives the old ``v/A + A/J``).

    For ``a >= 0`` this holds for every ``v >= 0`` (τ̇ first rises to ``v + a²/(2J)``, then falls
    monotonically to 0). For ``a < 0`` it needs ``t1 >= 0``, i.e. ``p >= -a``, i.e.
    ``v >= a²/(2J)`` (trapezoidal: always): releasing the deceleration at full jerk already sheds
    ``a²/(2J)`` of speed.

    If ``a < 0`` and ``v < a²/(2J)`` even that release takes τ̇ through 0. Ruckig's own
    time-optimal profile then ramps at ``+J`` to a positive peak ``sqrt(a²/2 - J v)`` and back,
    reaching 0 from below after dipping to ``v - a²/(2J) < 0``. The timer does not follow it:
    ``PathTimer.step`` clamps τ̇ at 0, and (measured) Ruckig re-plans every step from
    ``(0, τ̈ < 0)``, whose first step is again jerk ``+J``; so τ̇ runs on the jerk ``+J`` ramp
    until it reaches 0 at ``t_c = (-a - sqrt(a² - 2 J v))/J``, stays at 0 after that, and τ̈
    goes on rising at ``+J`` to 0 at ``-a/J`` (``rest_time_s``; to within a residual of at most
    ``J dt`` from the last step). That is what is returned here (``clamped = True``). The timer
    cannot reach such states (:func:`reachable_speed_bounds`); the branch is for completeness.

    The path distance is the exact integral of τ̇ over the constant-jerk phases.

    Args:
        path_speed: τ̇ at the stop command, finite, >= 0 (dimensionless).
        path_acceleration: τ̈ at the stop command [1/s], finite, ``|a| <= max_acceleration``
            (up to a relative 1e-9 of rounding; clipped to the bound).
        max_acceleration: the timer's bound ``A`` on ``|τ̈|`` [1/s], > 0.
        max_jerk: the timer's bound ``J`` on ``|τ⃛|`` [1/s²], > 0.

    Raises:
        SafetyError: on a non-finite or out-of-range argument.
    """
    A, J = _limits(max_acceleration, max_jerk)
    v = _finite("path_speed", path_speed, "a finite path speed >= 0")
    if v < 0.0:
        raise SafetyError(f"path_speed={path_speed!r}, expected a finite path speed >= 0")
    a = _finite("path_acceleration", path_acceleration, f"a finite value with |a| <= {A} [1/s]")
    if abs(a) > A * (1.0 + _ACCELERATION_RTOL):
        raise SafetyError(
            f"path_acceleration={path_acceleration!r} 1/s, expected |a| <= max_acceleration={A} 1/s"
        )
    a = min(A, max(-A, a))

    if a < 0.0 and v < a * a / (2.0 * J):
        t_c = max(0.0, (-a - math.sqrt(a * a - 2.0 * J * v)) / J)
        return StopProfile(
            time_s=t_c,
            path_distance_s=_travel(v, a, ((t_c, J),)),
            phase_durations_s=(0.0, 0.0, t_c),
            rest_time_s=-a / J,
            clamped=True,
        )
    p_squared = J * v + a * a / 2.0
    if p_squared <= A * A:
        p = math.sqrt(p_squared)
        t2 = 0.0
    else:
        p = A
        t2 = v / A + a * a / (2.0 * J * A) - A / J
    t1 = max(0.0, (a + p) / J)
    t3 = p / J
    total = t1 + t2 + t3
    return StopProfile(
        time_s=total,
        path_distance_s=_travel(v, a, ((t1, -J), (t2, 0.0), (t3, J))),
        phase_durations_s=(t1, t2, t3),
        rest_time_s=total,
        clamped=False,
    )


def reachable_speed_bounds(
    path_acceleration: float,
    *,
    max_acceleration: float,
    max_jerk: float,
    max_speed: float = 1.0,
) -> tuple[float, float]:
    """Range ``(v_min, v_max)`` of τ̇ the path timer can have with τ̈ = ``path_acceleration``.

    The timer starts with τ̈ = 0 and τ̇ in ``[0, V]`` (``PathTimer.reset``) and then follows
    overrides with targets in ``[0, V]``. Every state it visits satisfies

        ``|a| <= A``  and  ``a²/(2J) <= v <= V - a²/(2J)``,

    so ``|a| <= min(A, sqrt(J V))``: a lens in the ``(v, a)`` plane, symmetric in ``a``. Let
    ``U = v + a|a|/(2J)``, the speed τ̇ settles at if τ̈ is released to 0 at full jerk now.
    Under any jerk ``j`` with ``|j| <= J``, ``dU/dt = a (1 + j/J) >= 0`` while ``a > 0``
    (constant only at ``j = -J``) and ``dU/dt = a (1 - j/J) <= 0`` while ``a < 0`` (constant
    only at ``j = +J``). The four arcs:

    * ``a > 0``: ``v <= V - a²/(2J)`` (``U <= V``). Ruckig never overshoots its target: towards
      a target ``s`` below ``U`` it lowers τ̈ at ``-J`` at once (``U`` constant), towards a
      target above it ``U`` rises to ``s`` exactly on the final ``-J`` ramp. So ``U`` never
      exceeds ``max(U, s) <= V`` at any re-plan.
    * ``a < 0``: ``v >= a²/(2J)`` (``U >= 0``): the mirror argument with targets ``s >= 0``.
    * ``a > 0``: ``v >= a²/(2J)`` (kinematics): ``d/dt (v - a²/(2J)) = a (1 - j/J) >= 0`` while
      ``a > 0``, and every such stretch starts at ``a = 0`` with ``v >= 0``.
    * ``a < 0``: ``v <= V - a²/(2J)`` (kinematics): ``d/dt (v + a²/(2J)) = a (1 + j/J) <= 0``
      while ``a < 0``, and every such stretch starts at ``a = 0`` with ``v <= V``.

    The bounds are tight: a stop from full speed runs along the two upper and lower arcs with
    ``a < 0`` to ``(0, 0)``, a start from rest along the two with ``a > 0`` (the test suite
    drives the real timer and checks both containment and that the arcs are reached).

    Args:
        path_acceleration: τ̈ [1/s], finite.
        max_acceleration: ``A`` [1/s], > 0.
        max_jerk: ``J`` [1/s²], > 0.
        max_speed: ``V``, the largest override target, > 0 (1 for the timer).

    Returns:
        ``(v_min, v_max)``; empty (``v_min > v_max``) when ``|a| > min(A, sqrt(J V))``; no
        state is reachable at all with ``|a| > A``, whatever the returned values.

    Raises:
        SafetyError: on a non-finite or non-positive bound, or a non-finite acceleration.
    """
    _, J = _limits(max_acceleration, max_jerk)
    V = _positive("max_speed", max_speed, "dimensionless path speed")
    a = _finite("path_acceleration", path_acceleration, "a finite path acceleration [1/s]")
    reserve = a * a / (2.0 * J)
    return reserve, V - reserve


def worst_case_stop(
    *,
    max_acceleration: float,
    max_jerk: float,
    max_speed: float = 1.0,
    speed_bound: float | None = None,
) -> WorstCaseStop:
    """Largest stopping time and path distance over every state the path timer can reach.

    The reachable set is the lens of :func:`reachable_speed_bounds`. Both the time ``T`` and the
    distance ``D`` of :func:`stop_profile` grow with ``v`` at fixed ``a`` inside it (no state in
    it is ``clamped``): trapezoidal, a larger ``v`` lengthens the constant phase by ``δv/A`` over
    positive τ̇; triangular, it raises ``p``, so ``t1`` and ``t3`` grow, and τ̇ during phase 1 is
    higher pointwise (by ``δv``) and ends higher (``p²/(2J)``). So for each ``a`` the maximum is
    on the upper arc ``v = V - a²/(2J)``, ``|a| <= a_m = min(A, sqrt(J V))``, and the search is
    1-D along it: a dense grid of ``a`` with its ends, refined by a bounded scalar search around
    the best grid point.

    (Closed form, for the record: on the arc with ``a >= 0`` the stop runs down the ``-J`` ramp
    through ``(V, 0)`` and then exactly as the stop from steady full speed, so ``T = a/J + T(V,
    0)`` and ``D = D(V, 0) + V a/J - a³/(6J²)``, both increasing in ``a``; on the arc with
    ``a < 0`` it is the tail of the stop from full speed. The maximum is therefore the corner
    ``(V - a_m²/(2J), a_m)``: if ``A² <= J V``, ``T* = V/A + 2A/J`` and
    ``D* = V²/(2A) + 3VA/(2J) - A³/(6J²)``; for ``A = 5 /s``, ``J = 100 /s²``, ``V = 1``:
    ``T* = 0.300 s`` and ``D* = 0.1729 s`` at ``(0.875, 5 /s)``, against 0.25 s and 0.125 s for
    a stop from steady full speed.)

    With ``speed_bound = b < V`` the maximum is over the reachable states with ``τ̇ <= b`` (a
    safeguard that knows the robot cannot be faster than ``b`` when the stop comes). ``T`` and
    ``D`` grow with ``v`` at fixed ``a`` and with ``a`` at fixed ``v`` (``a >= 0``), and along
    the upper arc, so the maximum is at the largest acceleration the region admits,
    ``a* = min(A, sqrt(J V), sqrt(2 J b))`` (the last from ``v >= a²/(2J)`` for ``a > 0``), at
    ``v* = min(b, V - a*²/(2J))``: closed form, no search.

    Args:
        max_acceleration: ``A`` [1/s], > 0.
        max_jerk: ``J`` [1/s²], > 0.
        max_speed: ``V``, the largest override target, > 0 (1 for the timer).
        speed_bound: ``b`` in ``[0, V]``, a bound on τ̇ when the stop comes; None = ``V``.

    Raises:
        SafetyError: on a non-finite or non-positive argument.
    """
    A, J = _limits(max_acceleration, max_jerk)
    V = _positive("max_speed", max_speed, "dimensionless path speed")
    a_m = min(A, math.sqrt(J * V))
    if speed_bound is not None:
        b = _finite("speed_bound", speed_bound, f"a path speed in [0, {V}]")
        if not 0.0 <= b <= V * (1.0 + 1e-12):
            raise SafetyError(f"speed_bound={speed_bound!r}, expected a path speed in [0, {V}]")
        if b < V - a_m * a_m / (2.0 * J):
            a_star = min(a_m, math.sqrt(2.0 * J * b))
            v_star = min(b, V - a_star * a_star / (2.0 * J))
            p = stop_profile(v_star, a_star, max_acceleration=A, max_jerk=J)
            state = (v_star, a_star)
            return WorstCaseStop(
                time_s=p.time_s,
                path_distance_s=p.path_distance_s,
                time_state=state,
                distance_state=state,
            )
    return _worst_on_arc(A, J, V, a_m)


def _worst_on_arc(A: float, J: float, V: float, a_m: float) -> WorstCaseStop:
    """:func:`worst_case_stop` without a speed bound: the 1-D search along the upper arc."""

    def on_arc(a: float) -> tuple[float, float]:
        a = min(a_m, max(-a_m, a))
        return max(0.0, V - a * a / (2.0 * J)), a

    def time_at(a: float) -> float:
        return stop_profile(*on_arc(a), max_acceleration=A, max_jerk=J).time_s

    def distance_at(a: float) -> float:
        return stop_profile(*on_arc(a), max_acceleration=A, max_jerk=J).path_distance_s

    grid = np.linspace(-a_m, a_m, _ARC_GRID)
    from scipy.optimize import minimize_scalar  # imported when used: 0.4-0.7 s at start-up

    best: list[tuple[float, tuple[float, float]]] = []
    for f in (time_at, distance_at):
        values = np.array([f(float(a)) for a in grid])
        i = int(np.argmax(values))
        lo, hi = float(grid[max(i - 1, 0)]), float(grid[min(i + 1, _ARC_GRID - 1)])
        res = minimize_scalar(
            lambda a, f=f: -f(a), bounds=(lo, hi), method="bounded", options={"xatol": 1e-12}
        )
        candidates = [(float(values[i]), float(grid[i])), (-float(res.fun), float(res.x))]
        value, a_best = max(candidates)
        best.append((value, on_arc(a_best)))
    (t_max, t_state), (d_max, d_state) = best
    return WorstCaseStop(
        time_s=t_max, path_distance_s=d_max, time_state=t_state, distance_state=d_state
    )


@dataclass(frozen=True)
class StoppingBehaviour:
    """How the robot stops: the path timer's bounds and the robot's speed bounds.

    Attributes:
        max_path_acceleration: ``A``, bound on ``|τ̈|`` [1/s].
        max_path_jerk: ``J``, bound on ``|τ⃛|`` [1/s²].
        max_tool_speed: largest tool speed on the nominal path (τ̇ = 1) [m/s].
        max_point_speed: largest speed of ANY robot point (every link capsule, its radius
            included) on the nominal path (τ̇ = 1) [m/s]: at path speed τ̇ every point moves
            at most ``τ̇ max_point_speed``. Defaults to ``max_tool_speed`` when 0.
        max_path_speed: ``V``, the largest override (1).
    """

    max_path_acceleration: float
    max_path_jerk: float
    max_tool_speed: float
    max_point_speed: float = 0.0
    max_path_speed: float = 1.0

    def __post_init__(self) -> None:
        _limits(self.max_path_acceleration, self.max_path_jerk)
        _positive("max_path_speed", self.max_path_speed, "dimensionless path speed")
        for name in ("max_tool_speed", "max_point_speed"):
            x = _finite(name, getattr(self, name), "a finite speed >= 0 [m/s]")
            if x < 0.0:
                raise SafetyError(f"{name}={x!r}, expected a finite speed >= 0 [m/s]")
        if self.max_point_speed == 0.0:
            object.__setattr__(self, "max_point_speed", float(self.max_tool_speed))

    def stop(self, path_speed: float, path_acceleration: float = 0.0) -> StopProfile:
        """The exact stop from ``(τ̇, τ̈)`` (:func:`stop_profile`)."""
        return stop_profile(
            max(0.0, float(path_speed)),
            path_acceleration,
            max_acceleration=self.max_path_acceleration,
            max_jerk=self.max_path_jerk,
        )

    def stop_time(self, path_speed: float, path_acceleration: float = 0.0) -> float:
        """Time [s] to stop from ``(τ̇, τ̈)``."""
        return self.stop(path_speed, path_acceleration).time_s

    def stop_path_distance(self, path_speed: float, path_acceleration: float = 0.0) -> float:
        """Path time [s of nominal timing] travelled while stopping from ``(τ̇, τ̈)``."""
        return self.stop(path_speed, path_acceleration).path_distance_s

    @property
    def stop_time_full_speed(self) -> float:
        """Time [s] to stop from steady full speed (τ̇ = V, τ̈ = 0)."""
        return self.stop_time(self.max_path_speed, 0.0)

    def worst_case(self, speed_bound: float | None = None) -> WorstCaseStop:
        """The longest stop over every reachable state with τ̇ <= ``speed_bound`` (None: all).

        Closed form (see :func:`worst_case_stop`) for a bound below the corner; the global one
        is cached.
        """
        if speed_bound is None or speed_bound >= self._corner_speed:
            return self._global_worst
        return worst_case_stop(
            max_acceleration=self.max_path_acceleration,
            max_jerk=self.max_path_jerk,
            max_speed=self.max_path_speed,
            speed_bound=max(0.0, float(speed_bound)),
        )

    @functools.cached_property
    def worst_case_table(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(b, time_s, path_distance_s)``: the worst case for speed bounds ``b`` on a uniform
        grid of ``WORST_CASE_GRID`` points over ``[0, V]`` (each array read-only).

        For fast conservative lookups: the worst case at any ``b`` is at most the table's value
        at the next grid point up (both grow with ``b``), see :meth:`worst_case_at`.
        """
        b = np.linspace(0.0, self.max_path_speed, WORST_CASE_GRID)
        rows = [self.worst_case(float(x)) for x in b]
        t = np.array([w.time_s for w in rows])
        d = np.array([w.path_distance_s for w in rows])
        for a in (b, t, d):
            a.setflags(write=False)
        return b, t, d

    def worst_case_at(self, speed_bounds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Upper bounds on the worst-case stop time [s] and path distance [s] for each speed
        bound (vectorised, from :attr:`worst_case_table`: the next grid point up)."""
        b, t, d = self.worst_case_table
        x = np.clip(np.asarray(speed_bounds, dtype=float), 0.0, self.max_path_speed)
        i = np.minimum(np.searchsorted(b, x - 1e-12, side="left"), b.size - 1)
        return t[i], d[i]

    @property
    def _corner_speed(self) -> float:
        A, J, V = self.max_path_acceleration, self.max_path_jerk, self.max_path_speed
        a_m = min(A, math.sqrt(J * V))
        return V - a_m * a_m / (2.0 * J)

    @functools.cached_property
    def _global_worst(self) -> WorstCaseStop:
        return worst_case_stop(
            max_acceleration=self.max_path_acceleration,
            max_jerk=self.max_path_jerk,
            max_speed=self.max_path_speed,
        )

    @property
    def worst_case_stop_time_s(self) -> float:
        """Largest stopping time over every reachable state [s]."""
        return self._global_worst.time_s

    @property
    def worst_case_stop_path_distance_s(self) -> float:
        """Largest stopping path distance over every reachable state [s of path time]."""
        return self._global_worst.path_distance_s

    def speed_bound_after(
        self, path_speed: float, path_acceleration: float, target: float
    ) -> float:
        """A bound on τ̇ from now on while the override is ``target``: the robot settles at most
        at ``max(target, τ̇ + max(τ̈, 0)² / (2J))`` (Ruckig never overshoots a target, and a
        positive acceleration adds at most ``τ̈²/(2J)`` before it is released)."""
        a = max(0.0, float(path_acceleration))
        return min(
            self.max_path_speed,
            max(float(target), float(path_speed) + a * a / (2.0 * self.max_path_jerk)),
        )

    def summary(self) -> dict[str, object]:
        """Plain JSON-able values for ``summary.json``."""
        w = self._global_worst
        return {
            "max_path_acceleration": self.max_path_acceleration,
            "max_path_jerk": self.max_path_jerk,
            "max_tool_speed_mps": round(self.max_tool_speed, 6),
            "max_point_speed_mps": round(self.max_point_speed, 6),
            "stop_time_full_speed_s": round(self.stop_time_full_speed, 6),
            "stop_path_distance_full_speed_s": round(
                self.stop_path_distance(self.max_path_speed, 0.0), 6
            ),
            "worst_case_stop_time_s": round(w.time_s, 6),
            "worst_case_stop_path_distance_s": round(w.path_distance_s, 6),
            "worst_case_state": [round(w.time_state[0], 6), round(w.time_state[1], 6)],
            "worst_case_stop_distance_m": round(w.path_distance_s * self.max_point_speed, 6),
        }
