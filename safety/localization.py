"""Worker localization from range readings (paper eqs 1-5), in the plane.

The paper finds the worker position ``P_To`` from two ranges ``D_T1``, ``D_T2`` measured by sensors
at known positions ``P_1o``, ``P_2o``: two cosine laws (eqs 2-3) in the unknowns ``||P_To||`` and
``θ2`` solved with MATLAB's ``fsolve``, then converted to Cartesian coordinates (eqs 4-5). That
system is the intersection of two circles, so it is solved here in closed form instead:

* :func:`locate_two` — the two-circle intersection, with the root chosen by ``side`` (which side of
  the directed baseline ``S1 -> S2`` the worker is on). Circles that do not meet (inconsistent
  readings), NaN/inf or non-positive ranges and coincident sensors raise :class:`SafetyError`.
* :func:`locate_least_squares` — N >= 2 sensors by nonlinear least squares on the ranges, returning
  the fix and the RMS range residual (how far the readings are from a single consistent point).
* :func:`surface_to_centre_ranges` — ranges measured to the body surface corrected to its centre.

Root choice: two circles meet in two points mirrored across the line through the sensors. A range
pair cannot tell them apart, so the caller states the side: ``side=+1`` is the point to the left
of the directed line ``S1 -> S2`` (positive cross product ``(S2 - S1) x (P - S1)``), ``side=-1``
the point to the right. In the paper's case study (sensors inferred at (3, 0) and (6, 0)) the
worker is in the half plane y > 0, which is ``side=+1`` — the root MATLAB's ``fsolve`` converged to.

:class:`RangeLocalizer` applies this live to range sensors that report one range per update
(nearest echo): which sensors see the worker, the root inside their fields of view, the
consistency checks, and the echo arc of a single seeing sensor.

All positions are world-frame planar coordinates [m], shape (2,); ranges are [m].
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from safety import jit
from safety.errors import SafetyError
from safety.geometry import points_near_capsules
from safety.perception import Perception
from safety.sensing import SensorSpec

SIDES = (+1, -1)

TANGENT_TOLERANCE = 1e-9
"""Relative slack [-] on the circle-meeting test: circles that miss each other by less than this
fraction of the larger range are treated as tangent (rounding in the readings), not inconsistent."""


@dataclass(frozen=True)
class LocalizationFix:
    """A position fix from range readings.

    Attributes:
        position: estimated worker position [m], shape (2,).
        residual: RMS of the range residuals ``||P - S_i|| - r_i`` at the fix [m]; 0 for exactly
            consistent readings, large when the readings do not agree on one point.
        range_residuals: the residual of each sensor [m], shape (n_sensors,).
    """

    position: np.ndarray
    residual: float
    range_residuals: np.ndarray


def _as_point(p: object, name: str) -> np.ndarray:
    a = np.asarray(p, dtype=float)
    if a.shape != (2,):
        raise SafetyError(f"{name} has shape {a.shape}, expected (2,) (planar x, y in metres)")
    if not np.all(np.isfinite(a)):
        raise SafetyError(f"{name}={a.tolist()} is not finite, expected finite x, y [m]")
    return a


def _check_range(r: float, name: str) -> float:
    value = float(r)
    if not math.isfinite(value) or value <= 0.0:
        raise SafetyError(f"{name}={r!r} m, expected a finite range > 0 (inf/NaN = no reading)")
    return value


def _check_side(side: int) -> int:
    if side not in SIDES:
        raise SafetyError(f"side={side!r}, expected one of {SIDES} (+1 = left of S1 -> S2)")
    return int(side)


def locate_two(
    sensor1: np.ndarray,
    range1: float,
    sensor2: np.ndarray,
    range2: float,
    side: int = +1,
) -> np.ndarray:
    """Worker position from two ranges: the closed-form intersection of two circles.

    Args:
        sensor1: position of sensor 1, ``P_1o`` [m], shape (2,).
        range1: distance from sensor 1 to the worker, ``D_T1`` [m].
        sensor2: position of sensor 2, ``P_2o`` [m], shape (2,).
        range2: distance from sensor 2 to the worker, ``D_T2`` [m].
        side: which of the two mirror roots: +1 = left of the directed line ``S1 -> S2``,
            -1 = right (see the module docstring).

    Returns:
        The worker position ``P_To`` [m], shape (2,). Tangent circles give their single point.

    Raises:
        SafetyError: coincident sensors, a non-finite or non-positive range, or circles that do
            not meet (``|r1 - r2| > d`` or ``r1 + r2 < d``: no point has both ranges).
    """
    p1 = _as_point(sensor1, "sensor1")
    p2 = _as_point(sensor2, "sensor2")
    r1 = _check_range(range1, "range1")
    r2 = _check_range(range2, "range2")
    s = _check_side(side)
    baseline = p2 - p1
    d = float(np.hypot(*baseline))
    if d <= 1e-12:
        raise SafetyError(
            f"sensors coincide at {p1.tolist()}: two ranges from one point cannot fix a position"
        )
    # Distance from S1 to the chord's foot along the baseline, and half the chord length.
    a = (r1 * r1 - r2 * r2 + d * d) / (2.0 * d)
    h2 = r1 * r1 - a * a
    slack = TANGENT_TOLERANCE * max(r1, r2, d)
    if h2 < 0.0:
        miss = max(d - (r1 + r2), abs(r1 - r2) - d)
        if miss > slack:
            raise SafetyError(
                f"inconsistent ranges: circles of radius {r1:.6g} m and {r2:.6g} m around sensors "
                f"{d:.6g} m apart do not meet (miss by {miss:.3g} m); expected "
                f"|r1 - r2| <= d <= r1 + r2"
            )
        h2 = 0.0
    u = baseline / d
    normal_left = np.array([-u[1], u[0]])
    return p1 + a * u + s * math.sqrt(h2) * normal_left


def locate_least_squares(
    sensor_positions: np.ndarray,
    ranges: np.ndarray,
    side: int = +1,
    initial_guess: np.ndarray | None = None,
    max_residual: float | None = None,
) -> LocalizationFix:
    """Worker position from N >= 2 ranges by nonlinear least squares on the range residuals.

    Minimises ``sum_i (||P - S_i|| - r_i)^2``. The start is the closed-form two-circle root of the
    two sensors farthest apart (``side`` picks the root, as in :func:`locate_two`), or for N >= 3
    non-collinear sensors the linearised solution; when two circles do not meet the start is the
    point on their baseline that splits the gap. ``initial_guess`` overrides the start.

    Args:
        sensor_positions: sensor positions [m], shape (n, 2), n >= 2.
        ranges: range of each sensor to the worker [m], shape (n,).
        side: mirror-root choice for the start when it is ambiguous (+1 left of S1 -> S2).
        initial_guess: start position [m], shape (2,), optional.
        max_residual: if given [m], raise when the RMS residual exceeds it.

    Returns:
        The fix, its RMS residual and the per-sensor residuals.

    Raises:
        SafetyError: bad shapes, fewer than 2 sensors, non-finite/non-positive ranges, or a
            residual above ``max_residual``.
    """
    S = np.asarray(sensor_positions, dtype=float)
    r = np.asarray(ranges, dtype=float)
    if S.ndim != 2 or S.shape[1] != 2 or S.shape[0] < 2:
        raise SafetyError(
            f"sensor_positions has shape {S.shape}, expected (n, 2) with n >= 2 sensors"
        )
    if r.shape != (S.shape[0],):
        raise SafetyError(f"ranges has shape {r.shape}, expected ({S.shape[0]},), one per sensor")
    if not np.all(np.isfinite(S)):
        raise SafetyError("sensor_positions contain NaN/inf, expected finite positions [m]")
    bad = ~np.isfinite(r) | (r <= 0.0)
    if np.any(bad):
        raise SafetyError(
            f"ranges={r.tolist()}: entries {np.flatnonzero(bad).tolist()} are not finite ranges "
            "> 0 (inf/NaN = no reading)"
        )
    s = _check_side(side)
    if max_residual is not None and not (math.isfinite(max_residual) and max_residual >= 0.0):
        raise SafetyError(f"max_residual={max_residual!r}, expected a finite value >= 0 [m]")

    if initial_guess is not None:
        x0 = _as_point(initial_guess, "initial_guess")
    else:
        x0 = _start_point(S, r, s)

    def residuals(p: np.ndarray) -> np.ndarray:
        return np.hypot(S[:, 0] - p[0], S[:, 1] - p[1]) - r

    def jacobian(p: np.ndarray) -> np.ndarray:
        diff = p[None, :] - S
        dist = np.maximum(np.hypot(diff[:, 0], diff[:, 1]), 1e-12)
        return diff / dist[:, None]

    sol = least_squares(residuals, x0, jac=jacobian, method="lm", xtol=1e-14, ftol=1e-14)
    res = residuals(sol.x)
    rms = float(np.sqrt(np.mean(res * res)))
    if max_residual is not None and rms > max_residual:
        raise SafetyError(
            f"range readings are inconsistent: RMS residual {rms:.4g} m at the best fix "
            f"{sol.x.tolist()}, expected <= max_residual={max_residual} m"
        )
    return LocalizationFix(position=sol.x.copy(), residual=rms, range_residuals=res)


GAUSS_NEWTON_MAX_ITERATIONS = 60
GAUSS_NEWTON_STEP_M = 1e-13
"""The Gauss-Newton fix has converged when a step is shorter than this [m]."""


def gauss_newton_fix(
    sensor_positions: np.ndarray, ranges: np.ndarray, start: np.ndarray
) -> np.ndarray | None:
    """The least-squares fix of :func:`locate_least_squares` by Gauss-Newton steps from
    ``start``, or None when the steps do not converge (then ``least_squares`` answers).

    Each step solves the 2x2 normal equations ``(Jᵀ J) δ = -Jᵀ e`` of the range residuals
    ``e_i = ||P - S_i|| - r_i`` in closed form; the fix is the point where a step becomes
    shorter than ``GAUSS_NEWTON_STEP_M`` (the same minimum as Levenberg-Marquardt's to ~1e-13 m;
    ``tests/safety/test_localization_fast.py``). Gives up (None) on a fix within 1e-12 m of a
    sensor, singular normal equations, a non-finite step or no convergence in
    ``GAUSS_NEWTON_MAX_ITERATIONS`` steps. Compiled (:mod:`safety.kernels`) unless
    :mod:`safety.jit` selects this module's plain Python loop (the same arithmetic, bit for
    bit).

    Args:
        sensor_positions: sensor positions [m], shape (n, 2), finite, n >= 2.
        ranges: ranges to the worker's centre [m], shape (n,), finite and > 0.
        start: the start [m], shape (2,), finite.
    """
    sx = np.ascontiguousarray(sensor_positions[:, 0], dtype=float)
    sy = np.ascontiguousarray(sensor_positions[:, 1], dtype=float)
    r = np.ascontiguousarray(ranges, dtype=float)
    x0, y0 = float(start[0]), float(start[1])
    if jit.ENABLED:
        from safety import kernels

        ok, x, y = kernels.gauss_newton_fix(
            sx, sy, r, x0, y0, GAUSS_NEWTON_MAX_ITERATIONS, GAUSS_NEWTON_STEP_M
        )
    else:
        ok, x, y = _gauss_newton_loop(
            sx.tolist(),
            sy.tolist(),
            r.tolist(),
            x0,
            y0,
            GAUSS_NEWTON_MAX_ITERATIONS,
            GAUSS_NEWTON_STEP_M,
        )
    return np.array([x, y]) if ok else None


def _gauss_newton_loop(
    sx: Sequence[float],
    sy: Sequence[float],
    r: Sequence[float],
    x: float,
    y: float,
    max_iterations: int,
    step_m: float,
) -> tuple[bool, float, float]:
    """:func:`gauss_newton_fix`'s iteration in plain Python (the kernel's reference)."""
    n = len(r)
    for _ in range(max_iterations):
        a11 = a12 = a22 = g1 = g2 = 0.0
        for i in range(n):
            dx = x - sx[i]
            dy = y - sy[i]
            dist = math.sqrt(dx * dx + dy * dy)
            if not dist > 1e-12:
                return False, x, y
            jx = dx / dist
            jy = dy / dist
            e = dist - r[i]
            a11 += jx * jx
            a12 += jx * jy
            a22 += jy * jy
            g1 += jx * e
            g2 += jy * e
        det = a11 * a22 - a12 * a12
        if not det > 1e-12 * (a11 * a22):
            return False, x, y
        step_x = (a12 * g2 - a22 * g1) / det
        step_y = (a12 * g1 - a11 * g2) / det
        if not (math.isfinite(step_x) and math.isfinite(step_y)):
            return False, x, y
        x += step_x
        y += step_y
        if step_x * step_x + step_y * step_y <= step_m * step_m:
            return True, x, y
    return False, x, y


def _start_point(S: np.ndarray, r: np.ndarray, side: int) -> np.ndarray:
    """A start for the least-squares fix (see :func:`locate_least_squares`)."""
    n = S.shape[0]
    if n >= 3:
        # Subtracting the first circle equation linearises the system: 2 (S_i - S_0) . P = b_i.
        A = 2.0 * (S[1:] - S[0])
        b = (r[0] ** 2 - r[1:] ** 2) + np.sum(S[1:] ** 2, axis=1) - np.sum(S[0] ** 2)
        if np.linalg.matrix_rank(A, tol=1e-9 * max(1.0, float(np.abs(A).max()))) == 2:
            return np.linalg.lstsq(A, b, rcond=None)[0]
    dists = np.hypot(S[:, None, 0] - S[None, :, 0], S[:, None, 1] - S[None, :, 1])
    i, j = np.unravel_index(int(np.argmax(dists)), dists.shape)
    try:
        return locate_two(S[i], r[i], S[j], r[j], side=side)
    except SafetyError:
        u = (S[j] - S[i]) / dists[i, j]
        # Circles apart (or nested): the baseline point between the two near circle crossings.
        a = 0.5 * (dists[i, j] + r[i] - r[j]) if r[i] + r[j] < dists[i, j] else r[i]
        return S[i] + a * u


def surface_to_centre_ranges(ranges: np.ndarray, body_radius: float) -> np.ndarray:
    """Correct ranges measured to a round body's surface into ranges to its centre.

    A range sensor reports the nearest echo, i.e. the distance from the sensor to the closest
    point of the body. For a body of circular cross-section (a worker modelled as a vertical
    cylinder of radius ``body_radius``) the closest point lies on the line from the sensor to the
    centre, so the distance to the centre is exactly ``range + body_radius``. The localization
    equations locate the centre, so feed them corrected ranges. NaN/inf readings stay NaN/inf.

    Args:
        ranges: ranges to the body surface [m], any shape.
        body_radius: the body's radius [m], >= 0.

    Returns:
        Ranges to the body centre [m], same shape.
    """
    radius = float(body_radius)
    if not math.isfinite(radius) or radius < 0.0:
        raise SafetyError(f"body_radius={body_radius!r} m, expected a finite value >= 0")
    return np.asarray(ranges, dtype=float) + radius


# --------------------------------------------------------------------------------------------
# Live localization from nearest-echo range sensors
# --------------------------------------------------------------------------------------------


class InconsistentFixError(SafetyError):
    """The seeing sensors' ranges give no consistent position (the caller slows or stops)."""


@dataclass(frozen=True)
class RangeSensorGeometry:
    """A single-range sensor as the localization sees it (floor plane).

    Attributes:
        name: sensor name.
        position_xy: sensor position projected on the floor [m], shape (2,).
        boresight_xy: unit boresight in the floor plane (mean ray direction), shape (2,).
        half_angle: largest angle between a ray (in xy) and the boresight [rad].
        arc_xy: unit xy directions of the rays, shape (n_rays, 2).
    """

    name: str
    position_xy: np.ndarray
    boresight_xy: np.ndarray
    half_angle: float
    arc_xy: np.ndarray

    @classmethod
    def of(cls, spec: SensorSpec) -> RangeSensorGeometry:
        """Geometry of a ``SensorSpec``; raises when its rays do not look sideways."""
        d = spec.ray_directions_in_world[:, :2]
        norms = np.hypot(d[:, 0], d[:, 1])
        mean = d.sum(axis=0)
        m = float(np.hypot(*mean))
        if m < 1e-6 * spec.n_rays or np.any(norms < 1e-6):
            raise SafetyError(
                f"sensor {spec.name!r} looks (nearly) vertically: its rays have no horizontal "
                "direction, so its range cannot locate a worker in the floor plane"
            )
        bore = mean / m
        arc = d / norms[:, None]
        cos = np.clip(arc @ bore, -1.0, 1.0)
        return cls(
            name=spec.name,
            position_xy=spec.position_in_world[:2].copy(),
            boresight_xy=bore,
            half_angle=float(np.arccos(cos.min())),
            arc_xy=arc,
        )


@dataclass(frozen=True)
class WorkerFix:
    """One localization fix.

    Attributes:
        t: fix time: mean time of the readings used [s].
        position: worker centre in the floor plane [m], shape (2,).
        sensors: names of the sensors used.
        residual: RMS range residual at the fix [m].
    """

    t: float
    position: np.ndarray
    sensors: tuple[str, ...]
    residual: float


class RangeLocalizer:
    """Locates a worker from the nearest-echo sensors that see it (see the module docstring).

    Args:
        specs: the sensors, in the order of the perception's ``sensor_names``.
        body_radius_m: added to every range (measured to the body surface) to reach the centre.
        fov_margin_deg: slack on the field-of-view test of a fix [deg].
        max_residual_m: largest RMS range residual (or circle gap) of a consistent fix [m].
        self_filter_margin_m: a sensor whose echo points come within link radius + this of a
            robot capsule may be seeing the robot and does not count as seeing the worker [m];
            None = off.
    """

    def __init__(
        self,
        specs: Sequence[SensorSpec],
        *,
        body_radius_m: float,
        fov_margin_deg: float,
        max_residual_m: float,
        self_filter_margin_m: float | None,
    ) -> None:
        self.specs = tuple(specs)
        self.geometry = [RangeSensorGeometry.of(s) for s in self.specs]
        self.body_radius_m = float(body_radius_m)
        self.fov_margin_rad = math.radians(fov_margin_deg)
        self.max_residual_m = float(max_residual_m)
        self.self_filter_margin_m = self_filter_margin_m
        self._key: tuple[tuple[str, float], ...] | None = None
        self._fix: WorkerFix | None = None
        self._names = tuple(s.name for s in self.specs)
        self._pairs: dict[tuple[int, int], tuple[np.ndarray, float, np.ndarray, np.ndarray]] = {}

    def forget(self) -> None:
        """Drop the cached fix (the next call recomputes even from the same readings)."""
        self._key = None

    def seeing(
        self, seen: Perception, robot_capsules: tuple[np.ndarray, np.ndarray] | None
    ) -> list[tuple[int, float]]:
        """(sensor index, range to the body surface [m]) of every sensor that sees the worker.

        Args:
            seen: this cycle's perception (points of nearest-echo sensors are echo arcs).
            robot_capsules: link capsule axes (m, 2, 3) [m] and radii (m,) now, for the
                self-filter.
        """
        out: list[tuple[int, float]] = []
        points = seen.points_in_world
        if points.shape[0] == 0:
            return out
        idx = seen.sensor_index
        if robot_capsules is None or self.self_filter_margin_m is None:
            # Only each sensor's first point counts: find it once for all sensors.
            first = {i: k for k, i in reversed(list(enumerate(idx.tolist())))}
            for i, spec in enumerate(self.specs):
                k = first.get(i)
                if k is not None:
                    v = points[k] - spec.position_in_world
                    out.append((i, math.sqrt(v.dot(v))))  # np.linalg.norm's arithmetic
            return out
        for i, spec in enumerate(self.specs):
            mask = idx == i
            if not mask.any():
                continue
            pts = points[mask]
            segs, radii = robot_capsules
            if points_near_capsules(pts, segs, radii, self.self_filter_margin_m).any():
                continue
            out.append((i, float(np.linalg.norm(pts[0] - spec.position_in_world))))
        return out

    def fov_excess(self, i: int, p: np.ndarray) -> tuple[float, float]:
        """How far [rad] fix ``p`` lies outside sensor i's field of view.

        Returns ``(centre, body)``: the excess of the direction to the centre over the cone's
        half-angle, and the excess over the half-angle + the body's angular radius
        ``asin(body_radius / distance)`` + ``fov_margin_deg`` (slack for noise). ``centre <= 0``:
        the centre is in view (the nearest echo is along the centre direction, the range is
        exact); ``body <= 0 < centre``: the body is only partly in view (the range is too
        long); ``body > 0``: the body cannot have sent the echo.
        """
        g = self.geometry[i]
        v = p - g.position_xy
        dist = float(np.hypot(*v))
        if dist < 1e-9:
            return math.inf, math.inf
        ang = math.acos(max(-1.0, min(1.0, float(v @ g.boresight_xy) / dist)))
        centre = ang - g.half_angle
        return centre, centre - math.asin(min(1.0, self.body_radius_m / dist)) - self.fov_margin_rad

    def locate(
        self,
        seeing: list[tuple[int, float]],
        times: Mapping[str, float],
        distance_to_robot: Callable[[np.ndarray], np.ndarray],
    ) -> WorkerFix | None:
        """The fix from the seeing sensors, or None (fewer than two, or a body only partly in a
        cone). The same readings give the same (cached) fix.

        Args:
            seeing: from :meth:`seeing`.
            times: reading time [s] per sensor name.
            distance_to_robot: distance [m] from candidate centres (k, 2) to the robot, (k,);
                when both mirror roots are in view the one nearer to the robot is taken.

        Raises:
            InconsistentFixError: circles that do not meet, a residual above
                ``max_residual_m``, or a fix outside a seeing sensor's field of view.
        """
        if len(seeing) < 2:
            return None
        names = self._names
        key = tuple((names[i], times[names[i]]) for i, _ in seeing)
        if key == self._key and self._fix is not None:
            return self._fix
        idx = [i for i, _ in seeing]
        r = np.array([rng for _, rng in seeing]) + self.body_radius_m
        if len(idx) == 2:
            # The argmax of the 2x2 distance matrix below: (0, 1) unless the sensors coincide.
            a, b = (0, 1) if self._pair(idx[0], idx[1])[1] > 0.0 else (0, 0)
            S = None
        else:
            S = np.array([self.geometry[i].position_xy for i in idx])
            # The pair farthest apart gives the two mirror roots; keep the one in view.
            dists = np.hypot(S[:, None, 0] - S[None, :, 0], S[:, None, 1] - S[None, :, 1])
            ia, ib = np.unravel_index(int(np.argmax(dists)), dists.shape)
            a, b = int(ia), int(ib)
        start: np.ndarray | None = None
        roots = self._roots(idx[a], float(r[a]), idx[b], float(r[b]))
        if roots:
            excess = [max(self.fov_excess(i, p)[1] for i in idx) for p in roots]
            inside = [p for p, e in zip(roots, excess, strict=True) if e <= 0.0]
            if len(inside) == 2:
                d = distance_to_robot(np.array(inside))
                start = inside[int(np.argmin(d))]
            else:
                start = roots[int(np.argmin(excess))]
        if len(seeing) == 2 and start is not None:
            position, residual = start, 0.0
        else:
            if S is None:
                S = np.array([self.geometry[i].position_xy for i in idx])
            position, residual = self._least_squares(S, r, start)
        if residual > self.max_residual_m:
            raise InconsistentFixError(
                f"range residual {residual:.3g} m > max_residual_m={self.max_residual_m}"
            )
        views = [self.fov_excess(i, position) for i in idx]
        if max(e[1] for e in views) > 0.0:
            raise InconsistentFixError("fix outside a seeing sensor's field of view")
        if max(e[0] for e in views) > 0.0:
            return None  # the body is only partly in a cone: its range is biased, no fix
        used = tuple(names[i] for i in idx)
        t_fix = float(np.mean([times[n] for n in used]))
        self._key = key
        self._fix = WorkerFix(t_fix, np.asarray(position, dtype=float), used, float(residual))
        return self._fix

    def _pair(self, i: int, j: int) -> tuple[np.ndarray, float, np.ndarray, np.ndarray]:
        """Sensors i, j's baseline ``S_j - S_i``, its length, unit vector and left normal (the
        constants of :func:`locate_two`, computed as it does)."""
        pair = self._pairs.get((i, j))
        if pair is None:
            baseline = self.geometry[j].position_xy - self.geometry[i].position_xy
            d = float(np.hypot(*baseline))
            u = baseline / d if d > 1e-12 else baseline
            pair = (baseline, d, u, np.array([-u[1], u[0]]))
            self._pairs[(i, j)] = pair
        return pair

    def _roots(self, i: int, r1: float, j: int, r2: float) -> list[np.ndarray]:
        """``[locate_two(S_i, r1, S_j, r2, side) for side in (+1, -1)]``, or [] where
        :func:`locate_two` raises (the same arithmetic, the sensor constants cached)."""
        if not (math.isfinite(r1) and r1 > 0.0 and math.isfinite(r2) and r2 > 0.0):
            return []
        _, d, u, normal_left = self._pair(i, j)
        if d <= 1e-12:
            return []
        a = (r1 * r1 - r2 * r2 + d * d) / (2.0 * d)
        h2 = r1 * r1 - a * a
        if h2 < 0.0:
            if max(d - (r1 + r2), abs(r1 - r2) - d) > TANGENT_TOLERANCE * max(r1, r2, d):
                return []
            h2 = 0.0
        foot = self.geometry[i].position_xy + a * u
        h = math.sqrt(h2)
        return [foot + h * normal_left, foot + -h * normal_left]

    def _least_squares(
        self, S: np.ndarray, r: np.ndarray, start: np.ndarray | None
    ) -> tuple[np.ndarray, float]:
        """The fix and RMS residual of :func:`locate_least_squares` from ``start``: by
        :func:`gauss_newton_fix` where it converges (valid ranges and a start), else by
        ``locate_least_squares`` itself."""
        if start is None or not (np.all(np.isfinite(r)) and np.all(r > 0.0)):
            fix = locate_least_squares(S, r, initial_guess=start)
            return fix.position, fix.residual
        x = gauss_newton_fix(S, r, start)
        if x is None:
            fix = locate_least_squares(S, r, initial_guess=start)
            return fix.position, fix.residual
        res = np.hypot(S[:, 0] - x[0], S[:, 1] - x[1]) - r
        return x, float(np.sqrt(np.mean(res * res)))

    def echo_arc(self, i: int, range_m: float) -> np.ndarray:
        """Body centres [m], shape (n_rays, 2), that could have sent sensor i's echo at
        ``range_m`` (to the surface): ``position + (range + body radius) * direction``."""
        g = self.geometry[i]
        return g.position_xy[None, :] + (range_m + self.body_radius_m) * g.arc_xy
