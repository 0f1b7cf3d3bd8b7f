"""``reach_ssm``: speed and separation monitoring of tracked people against the planned path.

What the comparison shows: the scanner-based safeguards (``zones``, ``ssm``) are safe because the
two scanners see legs everywhere near the arm, but they slow or stop for anyone within 1.4-2.5 m
whatever the robot is doing; the paper's predictive method keeps the robot productive by slowing
only when a predicted path meets the robot's planned path, but its ultrasonic pairs have blind
regions. ``reach_ssm`` keeps the scanners and asks the paper's question of the planned path,
with a bound a safety engineer can check instead of a prediction:

1. **Sensing and faults.** The scanners' foreground filter
   (:func:`~fenceless.safety.perception.scanner_filter.scanner_filter`, the same as ``ssm``): any
   fault (missing, stale, NaN, wrong shape, inconsistent, beyond the reference contour) stops
   the robot in the same cycle (``fault:<kind>``); so does a malformed robot state
   (``fault:invalid_robot_state``) or planned path (``fault:invalid_path``).
2. **People.** On every new scan the foreground points are clustered into people and tracked
   (:mod:`fenceless.safety.perception.people`: single linkage at ``cluster_link_m``,
   deterministic nearest-first association). A track not seen coasts for ``coast_s`` with its
   last points growing at ``v_h``; a confirmed track that vanishes within
   ``monitored_distance_m`` of the robot without being seen leaving or merging with another
   person holds the robot (``fault:lost_track``) until a new cluster appears where that person
   could be, or a manual reset.
3. **Reachable sets against the planned path** (:mod:`fenceless.safety.reachable`). The override
   is the largest ``s`` for which, if the robot is stopped at any time within the reaction time
   ``T_r``, every link capsule it passes on its *planned* path before it is at rest stays out of
   every person's reachable set: the disc around each foreground point of radius
   ``v_h (T_r + T_s) + C + Z_d + Z_r`` (T_s, the stopping time and the path covered: the worst
   case over the states the robot can be in, as ``ssm``). A headroom ``v_h * headroom_s`` keeps
   the command below the boundary.
4. **Optional shaping** (``prediction_shaping = true``): the paper's prediction and cost (eqs
   6-15, :class:`~fenceless.safety.method.shaping.PredictionShaping`, with the predictive
   safeguard's settings) per tracked person; the override is ``min(bound, shaping)``, so the
   shaping can only slow the robot earlier, never above the bound (reason ``shaped`` when it
   is the lower).
5. **Optional PFL floor** (``pfl = true``; off by default, :mod:`fenceless.safety.pfl`): the
   bound's (and the shaping's) slow-downs and protective stops never go below the override at
   which the fastest robot point stays within the ISO/TS 15066 limit of the most restrictive
   body region the links can reach (quasi-static with ``pfl_clamping``, the default; 0 when
   the face or skull is reachable), the permissible speed divided by the current V; reason
   ``pfl_floor`` where the floor raised it, ``info["pfl_floor"]`` the floor. Faults and a lost
   person still stop the robot.

Settings and their sources: ``v_h_mps`` = 1.6 m/s (ISO 13855's K for S > 0.5 m, ISO/TS 15066's
default); C = ``reach_m``, by default ISO 13855's intrusion distance for the scan plane's height
and ``iso13855_edition`` (2024: 1.2 m; 2010: 1.2 - 0.4 H = 1.12 m at H = 0.2 m), the same as
``ssm``; T_r = two scan periods (the scanner's response) + one safety cycle; Z_d = 0.05 m and
Z_r = 0.01 m as ``ssm``.

What it assumes (where it must fail): a person is seen by their legs in the scan plane (someone
kneeling on a fixture, sitting on the table or leaning in over it from a stool is not), reaches
no farther than C beyond the detected leg points (a tool or a carried part can), walks no faster
than ``v_h`` for long (a run at 2.0 m/s eats into C), and does not hide in a region neither
scanner sees (the table leg's shadow in ``scanner_1``'s blind wedge, see the README's coverage
section: a track lost there holds the robot only if it was seen near it first). The planned
path is the program: a robot that leaves it (a jog, a re-plan) is not covered.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fenceless.safety import jit
from fenceless.safety.base import Safeguard, SafeguardConfig, SafeguardContext
from fenceless.safety.decision import Decision, fault_reason
from fenceless.safety.errors import SafetyError
from fenceless.safety.geometry import segment_distances
from fenceless.safety.method.collision import HorizonCheck, Shape
from fenceless.safety.method.prediction import TrackerSettings as MotionSettings
from fenceless.safety.method.prediction import prediction_times
from fenceless.safety.method.shaping import PredictionShaping
from fenceless.safety.perception.foreground import ForegroundFilter, Perception
from fenceless.safety.perception.people import PeopleTracker, TrackerSettings
from fenceless.safety.perception.scanner_filter import scanner_filter
from fenceless.safety.perception.self_filter import DEFAULT_SELF_FILTER_MARGIN_M
from fenceless.safety.pfl.floor import PflFloor, context_floor
from fenceless.safety.reachable import ReachableBound
from fenceless.safety.registry import register_safeguard
from fenceless.safety.robot import PlannedPathView, RobotState, robot_geometry
from fenceless.safety.safeguards.predictive_config import PredictiveConfig
from fenceless.safety.sensing import SCANNER_MIN_OBJECT_BEAMS
from fenceless.safety.standards import ISO13855_EDITIONS, iso13855_intrusion_distance
from fenceless.safety.validation import check_count, check_flags

_MIN_PATH_SPEED_FOR_RATIO = 0.05
"""Path speed above which link speed / path speed raises the point-speed bound (as ``ssm``)."""


@dataclass(frozen=True)
class ReachSsmConfig(SafeguardConfig):
    """Settings of ``reach_ssm`` (SI units).

    Attributes:
        scanners: names of the scanners used; empty = every sensor of kind ``"scanner"``.
        v_h_mps: human speed [m/s] (ISO 13855 K / ISO/TS 15066: 1.6).
        reach_m: C, how far a person reaches beyond the detected leg points [m]; None = ISO
            13855's intrusion distance for the lowest scanner's height and ``iso13855_edition``.
        iso13855_edition: the edition behind the default C (``"2024"``: 1.2 m; ``"2010"``:
            ``max(0.85, 1.2 - 0.4 H)``).
        t_r_s: reaction time T_r [s]; None = two scan periods of the slowest scanner + the
            safety cycle.
        headroom_s: the command keeps ``v_h * headroom_s`` below the boundary [s]; None = one
            scan period (the person may come that much closer before the next scan).
        z_d_m: sensing position uncertainty Z_d [m].
        z_r_m: robot position uncertainty Z_r [m].
        path_step_s: sampling step of the planned window [s of path time].
        cluster_link_m, gate_m, association_speed_mps, coast_s, confirm_updates: the people
            tracker's settings (:class:`~fenceless.safety.perception.people.TrackerSettings`).
        monitored_distance_m: a person lost within this distance of the robot holds it [m];
            None = the largest distance that can limit a robot at full speed (the reachable
            radius at s = 1 plus the robot's largest travel before rest, ``V Δ(1)``).
        background_margin_m: foreground threshold against the empty-cell reference [m].
        max_nan_run: longest run of NaN rays tolerated per reading (0: any NaN is a fault).
        min_object_beams: adjacent foreground beams that make an object (scanner resolution).
        prediction_shaping: also slow by the paper's prediction and cost (step 4), never above
            the bound.
        self_filter_margin_m: the self-filter's margin [m]
            (:mod:`fenceless.safety.perception.self_filter`): scanner points within link
            radius + margin of the robot's known pose at the reading's time are its own
            echoes; None = off (as ``ssm``).
        pfl: keep at least the PFL floor on the bound's slow-downs (step 5).
        pfl_clamping: the floor uses the quasi-static limits; False: the transient ones.
    """

    scanners: tuple[str, ...] = ()
    v_h_mps: float = 1.6
    reach_m: float | None = None
    iso13855_edition: str = "2024"
    t_r_s: float | None = None
    headroom_s: float | None = None
    z_d_m: float = 0.05
    z_r_m: float = 0.01
    path_step_s: float = 0.01
    cluster_link_m: float = 0.4
    gate_m: float = 0.3
    association_speed_mps: float = 3.0
    coast_s: float = 0.3
    confirm_updates: int = 2
    monitored_distance_m: float | None = None
    background_margin_m: float = 0.05
    max_nan_run: int = 0
    min_object_beams: int = SCANNER_MIN_OBJECT_BEAMS
    prediction_shaping: bool = False
    self_filter_margin_m: float | None = DEFAULT_SELF_FILTER_MARGIN_M
    pfl: bool = False
    pfl_clamping: bool = True

    def __post_init__(self) -> None:
        super().__post_init__()
        check_flags(self, ("prediction_shaping", "pfl", "pfl_clamping"))
        object.__setattr__(self, "scanners", tuple(self.scanners))
        if not all(isinstance(n, str) for n in self.scanners):
            raise SafetyError(f"scanners={self.scanners!r}, expected sensor names (strings)")
        for name in ("v_h_mps", "z_d_m", "z_r_m", "background_margin_m", "gate_m", "coast_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise SafetyError(f"{name}={v}, expected a finite value >= 0")
        for name in ("path_step_s", "cluster_link_m", "association_speed_mps"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise SafetyError(f"{name}={v}, expected a finite value > 0")
        for name in ("reach_m", "t_r_s", "headroom_s", "self_filter_margin_m"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and v >= 0.0):
                raise SafetyError(f"{name}={v}, expected None or a finite value >= 0")
        m = self.monitored_distance_m
        if m is not None and not (math.isfinite(m) and m > 0.0):
            raise SafetyError(f"monitored_distance_m={m}, expected None or a finite value > 0")
        if self.iso13855_edition not in ISO13855_EDITIONS:
            raise SafetyError(
                f"iso13855_edition={self.iso13855_edition!r}, expected one of {ISO13855_EDITIONS}"
            )
        if self.path_step_s > 0.1:
            raise SafetyError(f"path_step_s={self.path_step_s}, expected <= 0.1 s of path time")
        check_count("max_nan_run", self.max_nan_run)
        if check_count("min_object_beams", self.min_object_beams) < 1:
            raise SafetyError(f"min_object_beams={self.min_object_beams}, expected an integer >= 1")
        if check_count("confirm_updates", self.confirm_updates) < 1:
            raise SafetyError(f"confirm_updates={self.confirm_updates}, expected an integer >= 1")


@register_safeguard
class ReachSsmSafeguard(Safeguard[ReachSsmConfig]):
    """Tracked people's reachable sets against the planned path; see the module docstring.

    Attributes after each update: ``protective_stops``, ``fault_stops`` (entries into s = 0 for
    the separation / for a fault or a lost person), ``robot_speed_bound`` (V [m/s]),
    ``tracker`` (the :class:`PeopleTracker`), ``last_window_m`` (the running minimum of the
    window's distances, or None).
    """

    name = "reach_ssm"
    config_class = ReachSsmConfig
    filter: ForegroundFilter

    def __init__(self, config: ReachSsmConfig, context: SafeguardContext) -> None:
        super().__init__(config, context)
        names = self.filter.sensor_names
        self.sensor_height_m = min(float(context.sensor(n).position_in_world[2]) for n in names)
        self.c_m = self._intrusion_distance()
        rate = min(context.sensor(n).rate_hz for n in names)
        if config.t_r_s is not None:
            self.t_r_s = float(config.t_r_s)
        elif context.cycle_time_s is None:
            raise SafetyError(
                "reach_ssm: t_r_s is not set and the cell gives no safety cycle; expected the "
                "reaction time [s]"
            )
        else:
            self.t_r_s = 2.0 / rate + context.cycle_time_s
        self._headroom_s = config.headroom_s if config.headroom_s is not None else 1.0 / rate
        stop = context.stopping
        self.robot_speed_bound = float(stop.max_point_speed)
        self.bound = ReachableBound(
            stop,
            reaction_time_s=self.t_r_s,
            v_h_mps=config.v_h_mps,
            allowance_m=self.c_m + config.z_d_m + config.z_r_m,
            path_step_s=config.path_step_s,
        )
        self.monitored_distance_m = (
            config.monitored_distance_m
            if config.monitored_distance_m is not None
            else self.bound.required_m(1.0, 0.0, self.robot_speed_bound)
            + self.robot_speed_bound * float(self.bound.window_s[-1])
        )
        self._check_coverage(names)
        self.tracker = PeopleTracker(
            TrackerSettings(
                cluster_link_m=config.cluster_link_m,
                gate_m=config.gate_m,
                association_speed_mps=config.association_speed_mps,
                v_h_mps=config.v_h_mps,
                coast_s=config.coast_s,
                confirm_updates=config.confirm_updates,
                monitored_distance_m=self.monitored_distance_m,
            )
        )
        self.shaping = _paper_shaping() if config.prediction_shaping else None
        self._last_times: dict[str, float] | None = None
        self._stopped = False
        self.protective_stops = 0
        self.fault_stops = 0
        self.last_window_m: np.ndarray | None = None
        self.pfl: PflFloor | None = (
            context_floor(context, config.pfl_clamping) if config.pfl else None
        )

    def _intrusion_distance(self) -> float:
        cfg = self.config
        if cfg.reach_m is not None:
            return float(cfg.reach_m)
        if self.sensor_height_m > 1.0:
            raise SafetyError(
                f"reach_ssm: the lowest scanner is at {self.sensor_height_m} m, above ISO "
                "13855's 1.0 m: set reach_m explicitly"
            )
        return iso13855_intrusion_distance(max(0.0, self.sensor_height_m), cfg.iso13855_edition)

    def _check_coverage(self, names: tuple[str, ...]) -> None:
        """Refuse a sizing the scanners cannot serve: a person who could limit the robot at
        full speed (within ``monitored_distance_m`` of the envelope) must be within every used
        scanner's range.

        Raises:
            SafetyError: the envelope plus that distance lies beyond a scanner's reach.
        """
        ctx = self.context
        axis = np.asarray(ctx.axis_xy_m, dtype=float)
        specs = [ctx.sensor(n) for n in names]
        reach = min(s.max_range - float(np.hypot(*(axis - s.position_in_world[:2]))) for s in specs)
        need = (ctx.envelope_radius_m or 0.0) + self.monitored_distance_m
        if not need <= reach:
            raise SafetyError(
                f"reach_ssm: a person up to {need:.3f} m from the robot's axis can limit it at "
                f"full speed (envelope + monitored distance {self.monitored_distance_m:.3f} m), "
                f"beyond what the scanners see ({reach:.3f} m); expected a smaller reach_m or "
                "v_h_mps, a faster safety cycle or longer-range scanners"
            )

    def make_filter(self) -> ForegroundFilter:
        """The scanners' foreground filter (as ``ssm``)."""
        return scanner_filter(self.context.sensors, self.context.background, self.config)

    def reset(self, t: float) -> None:
        """A manual reset: release a hold for a person lost from view."""
        self.tracker.reset(t)

    def settings(self) -> dict[str, object]:
        """Config plus the derived values for ``summary.json``."""
        out = super().settings()
        out["derived"] = {
            "c_m": self.c_m,
            "t_r_s": self.t_r_s,
            "sensor_height_m": self.sensor_height_m,
            "robot_speed_bound_mps": self.robot_speed_bound,
            "monitored_distance_m": self.monitored_distance_m,
            "window_samples": int(self.bound.offsets.size),
            "required_at_full_speed_m": self.bound.required_m(1.0, 0.0, self.robot_speed_bound),
            "required_at_rest_m": self.bound.required_m(0.0, 0.0, self.robot_speed_bound),
            "sensors": list(self.filter.sensor_names),
        }
        if self.pfl is not None:
            out["derived"]["pfl_floor"] = self.pfl.summary()  # type: ignore[index]
        return out

    # ------------------------------------------------------------------ cycle

    def _stop(self, reason: str, *, fault: bool, **info: float | int | None) -> Decision:
        if not self._stopped:
            if fault:
                self.fault_stops += 1
            else:
                self.protective_stops += 1
        self._stopped = True
        return Decision(0.0, reason, info)

    def decide(
        self, t: float, seen: Perception, robot: RobotState, path: PlannedPathView
    ) -> Decision:
        """The override from this cycle's :class:`Perception` (module docstring, steps 1-3)."""
        if seen.faults:
            return self._stop(seen.faults[0].reason, fault=True)
        geometry = robot_geometry(robot)
        if geometry is None:
            return self._stop(fault_reason("invalid_robot_state"), fault=True)
        segs_xy = np.ascontiguousarray(geometry.segments_in_world[:, :, :2])
        radii, ps = geometry.radii, geometry.path_speed
        if ps >= _MIN_PATH_SPEED_FOR_RATIO:
            ratio = max(float(geometry.speeds.max()), float(robot.tool_speed)) / ps
            if math.isfinite(ratio):
                self.robot_speed_bound = max(self.robot_speed_bound, ratio)
        self._update_people(seen, segs_xy, radii)
        n_tracks = len(self.tracker.tracks)
        if self.tracker.lost:
            return self._stop(
                fault_reason("lost_track"), fault=True, lost=len(self.tracker.lost_tracks)
            )
        points, extra = self.tracker.bound_points(t)
        if points.shape[0] == 0:
            self._stopped = False
            self.last_window_m = None
            return Decision(1.0, "clear", {"distance_m": None, "margin_m": None, "tracks": 0})
        V = self.robot_speed_bound
        headroom = self.config.v_h_mps * self._headroom_s
        points = np.ascontiguousarray(points)
        now = (segment_distances(points, segs_xy)[0] - radii[None, :]).min(axis=1) - extra
        # A robot point at path time τ + o is within V o of where it is now, so a point whose
        # distance now exceeds the largest required radius by V times the window can bind at
        # no sample: leave it out of the window check.
        reach_out = V * float(self.bound.offsets[-1])
        near = now - reach_out <= self.bound.required_m(1.0, 0.0, V) + headroom
        if not near.any():
            self._stopped = False
            self.last_window_m = None
            info0 = {"distance_m": float(now.min()), "margin_m": None, "tracks": n_tracks}
            return Decision(1.0, "separation_ok", info0)
        links = self._window(path, geometry.segments_in_world, radii.shape[0])
        if links is None:
            return self._stop(fault_reason("invalid_path"), fault=True)
        d = self.bound.sample_distances(points[near], extra[near], links, radii)
        cum = np.minimum.accumulate(d)
        self.last_window_m = cum
        pa = float(robot.path_acceleration)
        stop = self.context.stopping
        floor = stop.speed_bound_after(
            ps, pa if math.isfinite(pa) else stop.max_path_acceleration, 0.0
        )
        s = self.bound.max_override(cum, floor, V)
        if s > 0.0:
            s = min(s, self.bound.max_override(cum, 0.0, V, headroom))
        margin = self.bound.margin_m(cum, s, floor, V)
        info: dict[str, float | int | None] = {
            "distance_m": float(now.min()),
            "margin_m": margin,
            "tracks": n_tracks,
        }
        floor = 0.0
        if self.pfl is not None:
            floor = self.pfl.speed_mps / V
            info["pfl_floor"] = floor
        if s <= 0.0 and floor <= 0.0:
            return self._stop("protective_stop", fault=False, **info)
        reason = "separation_ok" if s >= 1.0 else "reduced_speed"
        if self.shaping is not None:
            tool_xy = np.ascontiguousarray(geometry.tool_in_world[:2])
            shaped, c = self.shaping.override(t, tool_xy, segs_xy, radii, path)
            info["cost"] = c
            if shaped < s:
                s, reason = shaped, "shaped"
        if s < floor:
            s, reason = floor, "pfl_floor"
        self._stopped = False
        return Decision(s, reason, info)

    def _update_people(self, seen: Perception, segs_xy: np.ndarray, radii: np.ndarray) -> None:
        """Fold a new scan's foreground into the tracker (once per new reading time)."""
        times = dict(seen.reading_times)
        if times == self._last_times:
            return
        self._last_times = times
        pts = np.ascontiguousarray(seen.points_in_world[:, :2])

        def distance(p: np.ndarray) -> float:
            return float((segment_distances(p, segs_xy)[0] - radii[None, :]).min())

        self.tracker.update(seen.newest_reading_t, pts, distance)
        if self.shaping is not None:
            tracks = [(tr.id, tr.t_seen, tr.centroid_xy) for tr in self.tracker.tracks]
            self.shaping.observe(self.tracker.t_update, tracks)

    def _window(self, path: PlannedPathView, segments_now: np.ndarray, m: int) -> np.ndarray | None:
        """The planned link axes over the window in the floor plane, shape (k, m, 2, 2)
        (sample 0 is the robot's state now), or None when the path view is malformed."""
        offsets = self.bound.offsets
        segs = np.asarray(path.link_segments(offsets, path_speed=1.0), dtype=float)
        if segs.shape != (offsets.size, m, 2, 3) or not _finite(segs):
            return None
        out = segs[:, :, :, :2].copy()
        out[0] = segments_now[:, :, :2]
        return out


def _paper_shaping() -> PredictionShaping:
    """The paper's prediction and cost with the predictive safeguard's default settings."""
    cfg = PredictiveConfig()
    dt = prediction_times(cfg.horizon_s, cfg.prediction_step_s)
    dt.setflags(write=False)
    settings = MotionSettings(
        difference_dt_s=cfg.difference_dt_s,
        smoothing_s=cfg.smoothing_s,
        acceleration_deadband_mps2=cfg.acceleration_deadband_mps2,
        max_acceleration_mps2=cfg.max_acceleration_mps2,
        max_speed_mps=cfg.max_speed_mps,
        acceleration_time_s=cfg.acceleration_time_s,
    )
    horizon = HorizonCheck(
        Shape(cfg.robot_shape, cfg.robot_size_m),
        Shape(cfg.worker_shape, cfg.worker_size_m),
        backend=cfg.collision_backend,
    )
    return PredictionShaping(
        settings,
        dt,
        horizon,
        cfg.cost_config(),
        attenuator_A=cfg.attenuator_A,
        monitored_distance_m=cfg.monitored_distance_m,
        auxiliary=cfg.auxiliary,
    )


def _finite(a: np.ndarray) -> bool:
    """``np.all(np.isfinite(a))`` (compiled for float64 4-D arrays)."""
    if jit.ENABLED and a.dtype == np.float64 and a.ndim == 4:
        from fenceless.safety import robot_kernels as kernels

        return bool(kernels.all_finite(a))
    return bool(np.all(np.isfinite(a)))
