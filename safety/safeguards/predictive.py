"""The paper's predictive safeguard running live: range sensors -> fix -> prediction -> cost -> s.

Each safety cycle (:meth:`PredictiveSafeguard.update`):

1. **Sensing and faults.** The configured range sensors (default: every sensor of kind
   ``"ultrasonic"`` or ``"laser"``; each gives ONE range per update) are checked by
   :class:`fenceless.safety.perception.foreground.ForegroundFilter`. A sensor *sees the worker* when
   its range is shorter than its empty-cell reference by more than ``background_margin_m``. Any
   fault of a configured sensor (missing, stale -- older than ``stale_after_s`` --, NaN, wrong
   shape, inconsistent) gives ``s = 0`` in the same cycle, reason ``"fault:<kind>"``. This is the
   shared update path of every safeguard (:meth:`fenceless.safety.base.Safeguard.update`).
2. **Localization** (paper eqs 1-5, :class:`fenceless.safety.method.localization.RangeLocalizer`),
   in the floor
   plane: sensor
   positions are projected on xy and each range is corrected from the body surface to the body
   centre, ``r + body_radius_m``. The worker is a vertical column spanning the sensors' height,
   so the nearest echo is horizontal and no height correction is applied. With two sensors
   seeing the worker, :func:`~fenceless.safety.method.localization.locate_two` gives two mirror
   roots; the one in front of the sensors (inside both fields of view, see below) is taken, and when
   both roots are inside both fields of view (a layout that cannot tell them apart) the one nearer
   to the robot is taken (conservative). With three or more,
   :func:`~fenceless.safety.method.localization. locate_least_squares` is started from the chosen
   root of the two sensors farthest apart. The fix is **inconsistent** -- ``s <=
   inconsistent_fix_override`` (0.5; 0 = stop, reason ``"fault:inconsistent_fix"``), reason
   ``"inconsistent_fix"`` -- when two circles do not meet by more than ``max_residual_m``, the RMS
   range residual exceeds ``max_residual_m``, or no part of the body could have sent a seeing
   sensor's echo: the angle between the sensor's boresight (the mean of its ray directions, in xy)
   and the direction to the fix exceeds the cone's half-angle + the body's angular radius
   ``asin(body_radius / distance)`` + ``fov_margin_deg``. A fix whose centre is outside a cone
   but whose body is partly inside is **not** used (the nearest echo then comes from the body's
   edge, so the range is too long and the fix biased): it counts as "no fix", not as a fault.
   *One sensor or none sees the worker*: no fix. The worker is outside the covered area or only
   partly seen. If a fix existed within the last ``hold_s``, the last prediction is kept (the
   motion estimate extrapolated to now), so a fix that vanishes mid-approach does not release the
   robot at once; after that the history is dropped. Without a fix (and ``single_sensor_proximity``
   on) a single seeing sensor still bounds the worker's distance: its centre lies on the arc
   ``position + (range + body_radius) * direction`` over the sensor's rays, and the nearest point
   of that arc to the robot is used as ``D_c`` for the proximity term ``x2`` only (reason
   ``"near_partial"``). Nobody seen and no fault: the area is clear, ``s = 1``.
3. **Prediction** (eqs 6-8, :class:`fenceless.safety.method.prediction.MotionTracker`). A new fix is
   stored whenever a used
   reading is new (the fix time is the mean of the used readings' times), so the history runs at
   the sensors' rate, not the safety rate. Velocity and acceleration come from backward
   differences over a baseline ``h = difference_dt_s`` (the samples nearest to ``t0 - h`` and
   ``t0 - 2h``): ``v = (P0 - P1) / (t0 - t1)`` (eq 7) and the correct second difference for
   possibly uneven spacing, ``a = 2 [(P0 - P1)/(t0 - t1) - (P1 - P2)/(t1 - t2)] / (t0 - t2)``,
   which is eq 8 with the sign corrected, ``(P0 - 2 P1 + P2) / h²``, for even spacing.
   *Robustness settings.* Range noise makes the raw eqs 7-8 useless in a cell: 1 cm range noise
   gives fixes with 2-3 cm of noise across the sensors' lines of sight, and over one 20 Hz
   period the second difference has ``|a| ~ 2.4 * 0.025 / 0.05² ~ 25 m/s²``; with a 2 s horizon
   that moves the prediction by metres. Measured on the test geometry (fix noise 2.5 cm,
   20 Hz), the 99.9th percentile of the lateral prediction error over the horizon of a worker
   walking straight is 3.5 m with the paper's eqs 7-8 at h = 0.2 s, and 0.44 m with the
   defaults below (the estimated velocity follows a 90-degree turn at 1 m/s after ~0.3 s
   instead of ~0.15 s):

   * ``difference_dt_s = 0.3``: the baseline h (the paper: one sensor period);
   * ``smoothing_s = 0.2``: each of P0, P1, P2 is the mean (in time and position) of the fixes
     of the preceding 0.2 s; the estimate is brought forward to the newest fix's time;
   * ``acceleration_deadband_mps2 = 1.0``: ``|a|`` is reduced by 1 m/s² (soft threshold: noise
     below it reads as 0, a real acceleration above it keeps its direction);
   * ``max_acceleration_mps2 = 2.5`` (a walking person: 2-3 m/s²), ``max_speed_mps = 2.0``: caps
     on ``|a|``, on ``|v|`` and on the predicted speed ``|v + a τ|`` at every prediction time
     (the velocity is integrated with the cap);
   * ``acceleration_time_s = 0.5``: the acceleration acts for this long in the prediction, then
     the velocity stays constant (a person does not accelerate for 2 s).

   ``smoothing_s = 0``, ``acceleration_deadband_mps2 = 0`` and ``acceleration_time_s >=
   horizon`` give the paper's eqs 6-8 exactly. With two fixes the prediction is constant
   velocity, with one constant position. The worker's predicted positions are taken at
   ``t + dt`` for ``dt = 0, Δt_p, ..., horizon_s`` (the fix's age ``t - t_fix`` is compensated).
4. **Collision model** (eqs 9-11, :class:`fenceless.safety.method.collision.HorizonCheck`). The
   robot at the same future times
   comes from ``path.tool_positions(dt, path_speed=1.0)`` and ``path.link_segments(dt,
   path_speed=1.0)``: **nominal timing**. The question answered is "is it safe to run at full
   speed?". With the current timing, a slowed robot's look-ahead shrinks and a stopped robot's
   look-ahead never moves: its predicted overlap vanishes, the cost falls, ``s`` rises and the
   robot restarts straight into the worker it had stopped for (then stops again: creeping into
   contact). At nominal timing the cost does not depend on the override the safeguard itself
   commanded. The robot's areas (xy projections): the tool area ``Ω_R`` (``robot_shape``,
   ``robot_size_m`` = r_R) around the tool point, as in the paper, and -- an extension of the
   paper needed in a real cell because the arm links hit people too (``include_links``) -- every
   link capsule projected on the floor with its radius. The worker area ``Ω_T`` is
   ``worker_shape`` with ``worker_size_m`` = r_T around the predicted centre. A link overlaps the
   worker when the worker centre is closer to the link's projected axis than link radius +
   worker reach (the radius of a circle, the half-diagonal of a square: conservative); its
   overlap ratio is the intersection over union of the worker area with the link's cross-section
   disc at the nearest axis point. ``t_c`` is the first sample time with any overlap, the time to
   impact ``t_c - t`` and ``S_c`` the largest overlap ratio at ``t_c``. ``D_c`` is the present
   distance from the worker's centre to the tool point (``distance_to="tool"``, the paper's
   ``||P_TR(t_o)||``) or to the nearest robot part's tracked geometry -- tool point or link axis,
   centre to centre, radii not subtracted -- (``distance_to="robot"``, the default), from the
   robot state now.

   *Simplification: the planar check.* The paper's model is planar, and the robot is taken as
   its moving links' capsules projected on the floor (any robot: the SCARA's three capsules, a
   6-axis arm's one per moving body, :mod:`fenceless.cell.robot.chain.capsules`), height
   ignored. The shadow of a 3-D capsule on the floor is exactly its projected stadium and a
   capsule contains its link's collision primitives, so at every instant the projected area
   contains the shadow of the links, and over a horizon interval the swept hull of the
   stadiums (the default ``collision_backend``) contains the shadow of the links' swept volume
   (up to the bend of the link's path within one 20 ms interval). A worker under or beside the
   arm at any height counts as overlapping whenever the floor areas meet: conservative. How
   much larger the projection is than the true shadow of the primitives, measured by
   :func:`fenceless.cell.robot.chain.shadow.shadow_ratio` on a 5 mm raster over the nominal
   cycle (``python tools/shadow_ratio.py``): at an instant 1.21x on the SCARA and 1.35x on the
   KR 6 R900 sixx (mean over the cycle), over the whole cycle's sweep 1.08x and 1.10x, and no
   part of the true shadow outside the projection.
5. **Cost and override** (eqs 12-16, :mod:`fenceless.safety.method.cost`). ``X = [x1, x2, x3, x4]``
   with ``x1 = 1/(t_c - t + δ)`` and ``x3 = S_c`` (0 without a predicted overlap), ``x4 =
   auxiliary`` and ``x2 = 1/(D_c + ε)`` **gated**: the paper's safe condition ``(t_c = ∅, D_c >
   R_e)`` means ``x2 = 0`` when no overlap is predicted and ``D_c > monitored_distance_m`` (R_e);
   otherwise ``x2 = 1/(D_c + ε)``. So a worker outside the monitored distance on a path that does
   not meet the robot's leaves ``s = 1`` exactly. ``C = X W Xᵀ``, ``s = clip(1 - C/A, 0, 1)``. ``A``
   is fixed (the paper's ``1/A = 0.24``, ``attenuator_source="paper"``) or calibrated on a scenario
   with :func:`calibrate_attenuator` (``"calibrated"``) or set by hand (``"manual"``).

**No blind release** (:mod:`fenceless.safety.perception.presence`): a worker who was seen (a fix, a
held prediction or a single sensor's echo arc) within ``monitored_distance_m`` of the robot and is
then seen by
no sensor at all -- once ``hold_s`` has run out -- was not seen leaving: the robot stops
(reason ``fault:lost_track``) until a sensor sees someone again (outside that distance to
release, or inside it to be handled as usual) or a manual reset. Without this rule, a worker
who stepped into a blind region next to the arm released the robot within 0.06 s and was hit.

**PFL floor** (``pfl = true``; off by default, :mod:`fenceless.safety.pfl`): a slow-down of the
cost (reasons ``predicted_collision``, ``near``, ``near_partial``) never goes below the override
at which the fastest robot point stays within the ISO/TS 15066 limit of the most restrictive
body region the links can reach (V = the cell's ``max_point_speed``); reason ``pfl_floor``
where the floor raised it, ``info["pfl_floor"]`` the floor. An inconsistent fix, a lost person
and every fault keep their override.

The robot is **stopped** (``s = 0``, never slowed) on every fault: sensor faults, an
inconsistent fix, a non-finite or malformed robot state or planned path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fenceless.safety import jit
from fenceless.safety.base import Safeguard, SafeguardContext
from fenceless.safety.decision import Decision, fault_reason
from fenceless.safety.errors import SafetyError
from fenceless.safety.geometry import distances_to_robot
from fenceless.safety.method.collision import HorizonCheck, Shape
from fenceless.safety.method.cost import cost, speed_override, state_vector
from fenceless.safety.method.localization import InconsistentFixError, RangeLocalizer, WorkerFix
from fenceless.safety.method.prediction import MotionTracker, TrackerSettings, prediction_times
from fenceless.safety.perception.foreground import ForegroundFilter, Perception
from fenceless.safety.perception.presence import PresenceMonitor
from fenceless.safety.pfl.floor import PflFloor, context_floor
from fenceless.safety.registry import register_safeguard
from fenceless.safety.robot import PlannedPathView, RobotState, robot_geometry
from fenceless.safety.safeguards.predictive_config import (
    ATTENUATOR_SOURCES,
    DISTANCE_TO,
    PAPER_ATTENUATOR_A,
    PFL_REASONS,
    RANGE_SENSOR_KINDS,
    REASONS,
    PredictiveConfig,
    calibrate_attenuator,
)

__all__ = [
    "ATTENUATOR_SOURCES",
    "DISTANCE_TO",
    "PAPER_ATTENUATOR_A",
    "RANGE_SENSOR_KINDS",
    "REASONS",
    "Assessment",
    "PredictiveConfig",
    "PredictiveSafeguard",
    "calibrate_attenuator",
]


@dataclass(frozen=True)
class Assessment:
    """What the collision model found in one cycle (for plots and debugging).

    Attributes:
        held: the prediction comes from a vanished fix (within ``hold_s``).
        worker_predicted: worker centres at ``t + dt`` [m], shape (n, 2).
        dt: prediction times [s], shape (n,).
        impact: an overlap was predicted.
        time_to_impact: ``t_c - t`` [s] or None.
        overlap_ratio: ``S_c`` or None.
        part: robot part hit first: ``"tool"``, ``"link<j>"`` or None.
        present_distance: ``D_c`` [m].
    """

    held: bool
    worker_predicted: np.ndarray
    dt: np.ndarray
    impact: bool
    time_to_impact: float | None
    overlap_ratio: float | None
    part: str | None
    present_distance: float


def _all_finite(a: np.ndarray) -> bool:
    """``np.all(np.isfinite(a))``: compiled for float64 (2-D, 4-D); else a finite sum has no
    NaN or inf term (one reduction), the full test only for a sum that is not finite."""
    if jit.ENABLED and a.dtype == np.float64 and a.ndim in (2, 4):
        from fenceless.safety import robot_kernels as kernels

        return bool(kernels.all_finite(a))
    return math.isfinite(float(a.sum())) or bool(np.all(np.isfinite(a)))


class _FaultError(Exception):
    """Internal: a condition that stops the robot this cycle (reason ``fault:<kind>``)."""

    def __init__(self, kind: str) -> None:
        super().__init__(kind)
        self.kind = kind


def _warm_up_kernels() -> None:
    """Compile (or load from numba's cache) the kernels a cycle uses now, not in the first
    control cycle (the horizon check loads its own)."""
    if jit.enabled():
        from fenceless.safety import geometry_kernels, robot_kernels  # noqa: F401
        from fenceless.safety.method import localization_kernels, prediction_kernels  # noqa: F401


@register_safeguard
class PredictiveSafeguard(Safeguard[PredictiveConfig]):
    """The paper's predictive method from range sensors; see the module docstring.

    Composition: the shared foreground filter (faults), a :class:`RangeLocalizer` (fixes), a
    :class:`MotionTracker` (eqs 6-8), a :class:`HorizonCheck` (eqs 9-11) and the cost
    (eq 12). Attributes after each update: ``protective_stops`` (entries into s = 0 from the
    cost), ``fault_stops`` (entries into s = 0 from a fault), ``last_fix``
    (:class:`WorkerFix` or None), ``last_assessment`` (:class:`Assessment` or None).
    """

    name = "predictive"
    config_class = PredictiveConfig
    filter: ForegroundFilter

    def __init__(self, config: PredictiveConfig, context: SafeguardContext) -> None:
        super().__init__(config, context)
        cycle = context.cycle_time_s
        if cycle is not None and cycle > config.horizon_s:
            raise SafetyError(
                f"predictive: the safety cycle ({cycle:.4g} s) is longer than the prediction "
                f"horizon horizon_s = {config.horizon_s:g} s, so the robot would run unchecked "
                "past what was predicted; expected a faster safety cycle or a longer horizon"
            )
        specs = [context.sensor(n) for n in self.filter.sensor_names]
        self.localizer = RangeLocalizer(
            specs,
            body_radius_m=config.body_radius_m,
            fov_margin_deg=config.fov_margin_deg,
            max_residual_m=config.max_residual_m,
        )
        self.prediction_dt = prediction_times(config.horizon_s, config.prediction_step_s)
        self.prediction_dt.setflags(write=False)
        self.tracker = MotionTracker(
            TrackerSettings(
                difference_dt_s=config.difference_dt_s,
                smoothing_s=config.smoothing_s,
                acceleration_deadband_mps2=config.acceleration_deadband_mps2,
                max_acceleration_mps2=config.max_acceleration_mps2,
                max_speed_mps=config.max_speed_mps,
                acceleration_time_s=config.acceleration_time_s,
            ),
            self.prediction_dt,
        )
        self.horizon = HorizonCheck(
            Shape(config.robot_shape, config.robot_size_m),
            Shape(config.worker_shape, config.worker_size_m),
            backend=config.collision_backend,
        )
        self._cost = config.cost_config()
        _warm_up_kernels()
        self._stopped = False
        self.protective_stops = 0
        self.fault_stops = 0
        self.presence = PresenceMonitor(config.monitored_distance_m)
        self.last_fix: WorkerFix | None = None
        self.last_assessment: Assessment | None = None
        self.pfl: PflFloor | None = (
            context_floor(context, config.pfl_clamping) if config.pfl else None
        )

    def make_filter(self) -> ForegroundFilter:
        """The configured range sensors' filter; each must give one range per update."""
        names = self.config.sensors or tuple(
            s.name for s in self.context.sensors if s.kind in RANGE_SENSOR_KINDS
        )
        for n in names:
            spec = next((s for s in self.context.sensors if s.name == n), None)
            if spec is not None and spec.n_ranges != 1:
                raise SafetyError(
                    f"sensor {n!r} is a {spec.kind!r} giving {spec.n_ranges} ranges per update; "
                    "the predictive safeguard locates from one range per sensor: expected "
                    f"sensors of kind {RANGE_SENSOR_KINDS} with one range (a nearest echo or a "
                    "one-ray laser)"
                )
        return ForegroundFilter(
            self.context.sensors,
            self.context.background,
            names=names,
            margin_m=self.config.background_margin_m,
            stale_after_s=self.config.stale_after_s,
            max_nan_run=0,
        )

    # ------------------------------------------------------------------ reporting

    def settings(self) -> dict[str, object]:
        """Config plus the derived values (sensors, W, A and its source) for ``summary.json``."""
        out = super().settings()
        out["derived"] = {
            "sensors": list(self.filter.sensor_names),
            "weights": [list(r) for r in self.config.weight_matrix()],
            "attenuator_A": self.config.attenuator_A,
            "attenuator_source": self.config.attenuator_source,
            "prediction_samples": int(self.prediction_dt.size),
            "sensor_half_angles_deg": {
                g.name: math.degrees(g.half_angle) for g in self.localizer.geometry
            },
        }
        if self.pfl is not None:
            out["derived"]["pfl_floor"] = self.pfl.summary()  # type: ignore[index]
        return out

    # ------------------------------------------------------------------ cycle

    def decide(
        self, t: float, seen: Perception, robot: RobotState, path: PlannedPathView
    ) -> Decision:
        """The override from this cycle's :class:`Perception` (module docstring, steps 1-5).

        An oracle perception (``seen.is_oracle``, ablation only) gives the fix directly: the mean
        of its points in xy (e.g. :func:`fenceless.safety.perception.foreground.column_points`
        around the worker).
        """
        cfg = self.config
        if seen.faults:
            return self._fault(seen.faults[0].kind)
        geometry = robot_geometry(robot)
        if geometry is None:
            return self._fault("invalid_robot_state")
        tool_now = geometry.tool_in_world[:2]
        segs_now = geometry.segments_in_world[:, :, :2]
        radii = geometry.radii
        try:
            try:
                fix = self._locate(seen, tool_now, segs_now)
            except InconsistentFixError:
                if cfg.inconsistent_fix_override <= 0:
                    raise _FaultError("inconsistent_fix") from None
                return self._inconsistent_fix(seen, tool_now, segs_now)
            if fix is not None:
                self.last_fix = fix
                self.tracker.add(fix.t, fix.position, token=fix)
            elif not self.tracker.empty and t - self.tracker.newest_time > cfg.hold_s:
                self.tracker.clear()
                self.localizer.forget()
            if not self.tracker.empty:
                decision = self._predictive(t, fix is None, tool_now, segs_now, radii, path)
                assessment = self.last_assessment
                if assessment is not None:
                    self.presence.update(t, assessment.present_distance)
                return decision
            self.last_assessment = None
            d = None if seen.is_oracle else self._partial_distance(seen, tool_now, segs_now)
            if self.presence.update(t, d) == "lost":
                return self._lost()
            if cfg.single_sensor_proximity and d is not None and d <= cfg.monitored_distance_m:
                return self._decision(None, d, None, "near_partial")
            return self._decision(None, math.inf, None, "clear")
        except _FaultError as fault:
            return self._fault(fault.kind)

    # ------------------------------------------------------------------ pieces

    def _locate(
        self,
        seen: Perception,
        tool_xy: np.ndarray,
        segs_xy: np.ndarray,
    ) -> WorkerFix | None:
        if seen.is_oracle:
            if seen.points_in_world.shape[0] == 0:
                return None
            p = seen.points_in_world[:, :2].mean(axis=0)
            return WorkerFix(seen.newest_reading_t, p, ("oracle",), 0.0)
        seeing = self.localizer.seeing(seen)
        return self.localizer.locate(
            seeing,
            seen.reading_times,
            lambda pts: self._distance_to_robot(pts, tool_xy, segs_xy),
        )

    def _inconsistent_fix(
        self,
        seen: Perception,
        tool_xy: np.ndarray,
        segs_xy: np.ndarray,
    ) -> Decision:
        """Ranges that give no consistent position: slow to at most
        ``inconsistent_fix_override``, and lower still if an echo arc comes near the robot."""
        d = self._partial_distance(seen, tool_xy, segs_xy)
        near = self._decision(None, math.inf if d is None else d, None, "inconsistent_fix")
        s = min(near.override, self.config.inconsistent_fix_override)
        return Decision(s, "inconsistent_fix", near.info)

    def _lost(self) -> Decision:
        """A person seen within R_e then seen by no sensor: stop until seen again or reset."""
        if not self._stopped:
            self.protective_stops += 1
        self._stopped = True
        return Decision(0.0, fault_reason("lost_track"), {"distance_m": None})

    def reset(self, t: float) -> None:
        """A manual reset: release a hold for a person lost from view."""
        self.presence.reset(t)

    def _fault(self, kind: str) -> Decision:
        if not self._stopped:
            self.fault_stops += 1
        self._stopped = True
        return Decision(0.0, fault_reason(kind))

    def _distance_to_robot(
        self, points: np.ndarray, tool_xy: np.ndarray, segs_xy: np.ndarray
    ) -> np.ndarray:
        """D from worker centres (k, 2) to the tool point or the nearest part, shape (k,)."""
        return distances_to_robot(points, tool_xy, segs_xy, self.config.distance_to == "robot")

    def _partial_distance(
        self,
        seen: Perception,
        tool_xy: np.ndarray,
        segs_xy: np.ndarray,
    ) -> float | None:
        """Smallest D over the echo arcs of the seeing sensors (no fix), or None."""
        best: float | None = None
        for i, rng in self.localizer.seeing(seen):
            centres = self.localizer.echo_arc(i, rng)
            d = float(self._distance_to_robot(centres, tool_xy, segs_xy).min())
            best = d if best is None else min(best, d)
        return best

    def _planned(self, path: PlannedPathView, m: int) -> tuple[np.ndarray, np.ndarray | None]:
        dt = self.prediction_dt
        n = dt.size
        tool = np.asarray(path.tool_positions(dt, path_speed=1.0), dtype=float)
        if tool.shape != (n, 3) or not _all_finite(tool):
            raise _FaultError("invalid_path")
        if not self.config.include_links:
            return tool[:, :2], None
        segs = np.asarray(path.link_segments(dt, path_speed=1.0), dtype=float)
        if segs.shape != (n, m, 2, 3) or not _all_finite(segs):
            raise _FaultError("invalid_path")
        return tool[:, :2], segs[:, :, :, :2]

    def _predictive(
        self,
        t: float,
        held: bool,
        tool_now: np.ndarray,
        segs_now: np.ndarray,
        radii: np.ndarray,
        path: PlannedPathView,
    ) -> Decision:
        worker = self.tracker.predict(t)
        tool, segs = self._planned(path, radii.shape[0])
        hit = self.horizon.first_overlap(tool, segs, radii, worker)
        present = float(self._distance_to_robot(worker[:1], tool_now, segs_now)[0])
        tti = None if hit is None else float(self.prediction_dt[hit.index])
        ratio = None if hit is None else hit.overlap_ratio
        self.last_assessment = Assessment(
            held=held,
            worker_predicted=worker,
            dt=self.prediction_dt,
            impact=hit is not None,
            time_to_impact=tti,
            overlap_ratio=ratio,
            part=None if hit is None else hit.part,
            present_distance=present,
        )
        if tti is not None:
            return self._decision(tti, present, ratio, "predicted_collision")
        reason = "near" if present <= self.config.monitored_distance_m else "clear"
        return self._decision(None, present, None, reason)

    def _decision(
        self, tti: float | None, distance: float, ratio: float | None, reason: str
    ) -> Decision:
        gated = tti is None and not distance <= self.config.monitored_distance_m
        X = state_vector(
            tti,
            distance if math.isfinite(distance) else 0.0,
            ratio,
            self.config.auxiliary,
            self._cost,
        )
        if gated:
            X[1] = 0.0
        C = float(cost(X, self._cost))
        s = float(speed_override(C, self.config.attenuator_A))
        info: dict[str, float | None] = {
            "distance_m": distance if math.isfinite(distance) else None,
            "cost": C,
            "time_to_impact_s": tti,
        }
        if self.pfl is not None:
            floor = self.pfl.override
            info["pfl_floor"] = floor
            if s < floor and reason in PFL_REASONS:
                s, reason = floor, "pfl_floor"
        if s <= 0.0:
            if not self._stopped:
                self.protective_stops += 1
            self._stopped = True
        else:
            self._stopped = False
        return Decision(s, reason, info)
