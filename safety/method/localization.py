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
from types import ModuleType

import numpy as np

from fenceless.safety import jit
from fenceless.safety.errors import SafetyError
from fenceless.safety.method.trilateration import (
    GAUSS_NEWTON_MAX_ITERATIONS,
    GAUSS_NEWTON_STEP_M,
    SIDES,
    TANGENT_TOLERANCE,
    LocalizationFix,
    gauss_newton_fix,
    locate_least_squares,
    locate_two,
    surface_to_centre_ranges,
)
from fenceless.safety.method.trilateration import warm_up as _warm_up_solver
from fenceless.safety.perception.foreground import Perception
from fenceless.safety.sensing import SensorSpec

__all__ = [
    "GAUSS_NEWTON_MAX_ITERATIONS",
    "GAUSS_NEWTON_STEP_M",
    "SIDES",
    "TANGENT_TOLERANCE",
    "InconsistentFixError",
    "LocalizationFix",
    "RangeLocalizer",
    "RangeSensorGeometry",
    "WorkerFix",
    "gauss_newton_fix",
    "locate_least_squares",
    "locate_two",
    "surface_to_centre_ranges",
]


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

    The echoes of the robot itself are removed before (the safeguard's
    :class:`~fenceless.safety.perception.self_filter.SelfFilter`): every echo left is a worker's.
    """

    def __init__(
        self,
        specs: Sequence[SensorSpec],
        *,
        body_radius_m: float,
        fov_margin_deg: float,
        max_residual_m: float,
    ) -> None:
        self.specs = tuple(specs)
        self.geometry = [RangeSensorGeometry.of(s) for s in self.specs]
        self.body_radius_m = float(body_radius_m)
        self.fov_margin_rad = math.radians(fov_margin_deg)
        self.max_residual_m = float(max_residual_m)
        self._key: tuple[tuple[str, float], ...] | None = None
        self._fix: WorkerFix | None = None
        self._names = tuple(s.name for s in self.specs)
        self._pairs: dict[tuple[int, int], tuple[np.ndarray, float, np.ndarray, np.ndarray]] = {}
        _warm_up_solver()  # the least-squares fallback's import, paid here, not in a cycle
        # Per set of seeing sensors: their positions, boresights and half-angles stacked (for
        # _fov_many).
        self._views: dict[tuple[int, ...], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        # Every sensor's position, boresight and half-angle stacked (for locate's kernel).
        self._positions = np.array([g.position_xy for g in self.geometry]).reshape(-1, 2)
        self._bores = np.array([g.boresight_xy for g in self.geometry]).reshape(-1, 2)
        self._half_angles = np.array([g.half_angle for g in self.geometry], dtype=float)
        self._out = np.empty(3)
        self._origins = np.array([s.position_in_world for s in self.specs], dtype=float)
        self._seeing_index = np.empty(len(self.specs), dtype=np.int64)
        self._seeing_range = np.empty(len(self.specs))
        self.fast = True
        """Compiled fixes (:meth:`_locate_compiled`) and field-of-view tests
        (:meth:`_fov_many`); False: the Python code, the reference they are tested against."""

    def forget(self) -> None:
        """Drop the cached fix (the next call recomputes even from the same readings)."""
        self._key = None

    def seeing(self, seen: Perception) -> list[tuple[int, float]]:
        """(sensor index, range to the body surface [m]) of every sensor that sees the worker.

        Args:
            seen: this cycle's perception (points of nearest-echo sensors are echo arcs).
        """
        out: list[tuple[int, float]] = []
        points = seen.points_in_world
        if points.shape[0] == 0:
            return out
        idx = seen.sensor_index
        if (
            self.fast
            and jit.ENABLED
            and points.ndim == 2
            and points.shape[1] == 3
            and points.dtype == np.float64
            and idx.dtype == np.int64
        ):
            count = _kernels().seeing_ranges(
                points, idx, self._origins, self._seeing_index, self._seeing_range
            )
            return list(
                zip(
                    self._seeing_index[:count].tolist(),
                    self._seeing_range[:count].tolist(),
                    strict=True,
                )
            )
        # Only each sensor's first point counts: find it once for all sensors.
        first = {i: k for k, i in reversed(list(enumerate(idx.tolist())))}
        for i, spec in enumerate(self.specs):
            k = first.get(i)
            if k is not None:
                v = points[k] - spec.position_in_world
                out.append((i, math.sqrt(v.dot(v))))  # np.linalg.norm's arithmetic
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

    def _fov_many(self, idx: list[int], points: np.ndarray) -> list[list[tuple[float, float]]]:
        """``[[self.fov_excess(i, p) for i in idx] for p in points]`` (points (k, 2)) in one
        call of the compiled :func:`fenceless.safety.method.localization_kernels.fov_excess_many`
        (the same arithmetic), unless
        :mod:`fenceless.safety.jit` or ``fast`` selects the reference."""
        if not (self.fast and jit.ENABLED):
            return [[self.fov_excess(i, p) for i in idx] for p in points]
        key = tuple(idx)
        stacked = self._views.get(key)
        if stacked is None:
            g = [self.geometry[i] for i in idx]
            stacked = (
                np.array([x.position_xy for x in g]),
                np.array([x.boresight_xy for x in g]),
                np.array([x.half_angle for x in g]),
            )
            self._views[key] = stacked
        positions, bores, half = stacked
        out = np.empty((points.shape[0], len(idx), 2))
        _kernels().fov_excess_many(
            points, positions, bores, half, self.body_radius_m, self.fov_margin_rad, out
        )
        return [[(float(e[0]), float(e[1])) for e in row] for row in out.tolist()]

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
        if self.fast and jit.ENABLED:
            compiled = self._locate_compiled(seeing)
            if compiled is not None:
                if not isinstance(compiled, np.ndarray):
                    return None  # _PARTLY: the body is only partly in a cone
                return self._keep(key, seeing, times, compiled, float(self._out[2]))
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
        views: list[tuple[float, float]] | None = None
        if roots:
            root_views = self._fov_many(idx, np.array(roots))
            excess = [max(e[1] for e in v) for v in root_views]
            inside = [p for p, e in zip(roots, excess, strict=True) if e <= 0.0]
            if len(inside) == 2:
                d = distance_to_robot(np.array(inside))
                start = inside[int(np.argmin(d))]
            else:
                start = roots[int(np.argmin(excess))]
            views = root_views[next(k for k, p in enumerate(roots) if p is start)]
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
        if views is None or position is not start:
            views = self._fov_many(idx, np.asarray(position, dtype=float)[None, :])[0]
        if max(e[1] for e in views) > 0.0:
            raise InconsistentFixError("fix outside a seeing sensor's field of view")
        if max(e[0] for e in views) > 0.0:
            return None  # the body is only partly in a cone: its range is biased, no fix
        return self._keep(key, seeing, times, np.asarray(position, dtype=float), float(residual))

    def _keep(
        self,
        key: tuple[tuple[str, float], ...],
        seeing: list[tuple[int, float]],
        times: Mapping[str, float],
        position: np.ndarray,
        residual: float,
    ) -> WorkerFix:
        """The fix at ``position``, its time the mean of the used readings' (cached)."""
        used = tuple(self._names[i] for i, _ in seeing)
        t_fix = float(np.add.reduce(np.array([times[n] for n in used])) / len(used))  # np.mean
        self._key = key
        self._fix = WorkerFix(t_fix, position, used, residual)
        return self._fix

    def _locate_compiled(self, seeing: list[tuple[int, float]]) -> np.ndarray | object | None:
        """:meth:`locate`'s fix by :func:`fenceless.safety.method.localization_kernels.locate_fix`
        (the same
        arithmetic): the position, ``_PARTLY`` (no fix) or None where the kernel leaves the
        case to the Python code (both roots in view, no root, no Gauss-Newton convergence).

        Raises:
            InconsistentFixError: as :meth:`locate`.
        """
        k = _kernels()
        out = self._out
        status = k.locate_fix(
            np.array([i for i, _ in seeing], dtype=np.int64),
            np.array([rng for _, rng in seeing], dtype=float),
            self._positions,
            self._bores,
            self._half_angles,
            self.body_radius_m,
            self.fov_margin_rad,
            TANGENT_TOLERANCE,
            self.max_residual_m,
            GAUSS_NEWTON_MAX_ITERATIONS,
            GAUSS_NEWTON_STEP_M,
            out,
        )
        if status == k.FIX:
            return np.array([out[0], out[1]])
        if status == k.PARTLY_IN_VIEW:
            return _PARTLY
        if status == k.RESIDUAL:
            raise InconsistentFixError(
                f"range residual {out[2]:.3g} m > max_residual_m={self.max_residual_m}"
            )
        if status == k.OUT_OF_VIEW:
            raise InconsistentFixError("fix outside a seeing sensor's field of view")
        return None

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
        # np.mean's arithmetic (the sum, one division) without its wrapper; sqrt is exact
        return x, math.sqrt(float(np.add.reduce(res * res)) / res.shape[0])

    def echo_arc(self, i: int, range_m: float) -> np.ndarray:
        """Body centres [m], shape (n_rays, 2), that could have sent sensor i's echo at
        ``range_m`` (to the surface): ``position + (range + body radius) * direction``."""
        g = self.geometry[i]
        return g.position_xy[None, :] + (range_m + self.body_radius_m) * g.arc_xy


_PARTLY = object()
"""``_locate_compiled``'s answer for a body only partly in a cone (no fix)."""


def _kernels() -> ModuleType:
    """:mod:`fenceless.safety.method.localization_kernels`, imported (compiled or loaded) at the
    first use."""
    global _KERNELS
    if _KERNELS is None:
        from fenceless.safety.method import localization_kernels

        _KERNELS = localization_kernels
    return _KERNELS


_KERNELS: ModuleType | None = None
