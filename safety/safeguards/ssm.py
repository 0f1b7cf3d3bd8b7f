"""Speed and separation monitoring (ISO/TS 15066): the largest override that keeps S >= S_p.

The protective separation distance is

    S_p = S_h + S_r + S_s + C + Z_d + Z_r,  S_h = v_h (T_r + T_s),  S_r = v_r T_r,

with v_h the human's speed (1.6 m/s when not measured), v_r the robot's speed, T_r the reaction
time (sensor response + safety cycle), T_s and S_s the robot's stopping time and distance, C the
intrusion distance, Z_d and Z_r the position uncertainties of the sensing and of the robot.

How the safeguard applies it each cycle:

* Separation S: foreground points from the sensors (see
  :mod:`fenceless.safety.perception.foreground`), measured in the horizontal plane to the floor
  projection of **every** robot link capsule, minus its radius (the
  worker is a vertical column: a scanner sees legs, the arm moves at ~1 m). The upper body's reach
  beyond the legs is C, by default ISO 13855:2024's 1.2 m for a horizontal approach at any height
  (``iso13855_edition = "2010"``: ``max(0.85, 1.2 - 0.4 H)`` for the scan height H).
* Robot speed. At path speed τ̇ every point of the robot moves at most ``τ̇ V``, where V bounds
  the speed of ANY robot point per unit path speed -- every link capsule, not only the tool:
  ``V = max(StoppingBehaviour.max_point_speed, the largest link_speeds / path_speed seen so
  far)`` (the cell computes ``max_point_speed`` over the whole nominal path; the second term,
  only when path_speed >= 0.05 where the ratio is well conditioned, guards against a cell that
  under-reports it). If the override is set to s now, the path speed stays below
  ``b = max(s, τ̇ + max(τ̈, 0)²/(2J))`` (the robot may still be accelerating: Ruckig never
  overshoots its target, and a positive τ̈ adds at most τ̈²/(2J) before it is released). So
  ``v_r = b V``, and T_s, S_s are the **worst case over every reachable state with τ̇ <= b**
  (:meth:`~fenceless.safety.stopping.StoppingBehaviour.worst_case`): a stop from any state, not from
  steady speed -- conservative, and state-dependent through b.
* Override. S_p(s) grows with s, so the override is the largest s with S_p(s) <= S, found on
  the 0.0005 grid of the stopping table
  (:func:`~fenceless.safety.standards.max_override_for_separation`,
  at most one grid step below the exact root): s = 1 when S_p(1) <= S, s = 0 when even S_p(0)
  (a stop from where the robot is now) exceeds S. s varies continuously with S: no on/off
  switching. ``Decision.info["margin_m"] = S - S_p(s)``.
* Human speed. ``human_speed="constant"`` uses ``v_h_mps`` (1.6 m/s, ISO 13855). With
  ``"measured"`` the speed is the displacement of the foreground point nearest to the robot
  between successive readings divided by their time difference, the largest value over the last
  ``speed_window_s`` and at least ``v_h_min_mps``; until two readings of a visible worker exist,
  ``v_h_mps`` is used. Jumps of the nearest point (from one leg to the other, or to another
  person) read as high speeds, which only makes the robot slower.
* Stops run to standstill: once the override is 0 (a protective stop or a fault), it stays 0
  until the robot is at rest (reason ``stopping``), then the speed is computed afresh from rest.
  Resuming a half-finished stop would re-accelerate into the same shortfall.
* Headroom. The override commanded is the largest feasible one for the separation minus
  ``v_h * headroom_s`` (one scanner period by default): tracking the boundary exactly, a robot
  that has just accelerated cannot follow an allowance that shrinks as the human approaches,
  and has to stop.
* No blind release (:mod:`fenceless.safety.perception.presence`): a person seen within S_p(1) (the
  separation that limits the robot at full speed) who then vanishes from every scanner without being
  seen leaving keeps the robot stopped (reason ``fault:lost_track``) until someone is seen outside
  that distance or a manual reset.
* PFL floor (``pfl = true``; off by default): a separation slow-down or protective stop never
  goes below the override at which the fastest robot point stays within the ISO/TS 15066 body
  limit of the most restrictive body region the links can reach
  (:func:`fenceless.safety.pfl.floor.pfl_floor`: quasi-static limits when ``pfl_clamping``, the
  default; 0 when the face or skull is reachable). The override is ``max(s, floor)`` with reason
  ``pfl_floor`` where the floor raised it, and ``info["pfl_floor"]`` the floor each cycle. The
  floor divides the permissible speed by the current V, so it only falls if V grows. Faults, a
  person lost from view and a stop running to standstill after them still give 0.
* Fail safe. Any sensor fault (missing, stale, NaN, wrong shape, inconsistent; reason
  ``fault:<kind>``) or a malformed or non-finite robot state (``fault:invalid_robot_state``)
  gives s = 0 in the same cycle.

The formulas are in :mod:`fenceless.safety.standards` (:func:`~fenceless.safety.standards.
protective_separation_distance`, :class:`~fenceless.safety.standards.SsmParameters`).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from fenceless.safety.base import Safeguard, SafeguardConfig, SafeguardContext
from fenceless.safety.decision import Decision, fault_reason
from fenceless.safety.errors import SafetyError
from fenceless.safety.geometry import horizontal_distances_to_segments, segment_distances
from fenceless.safety.perception.foreground import ForegroundFilter, Perception
from fenceless.safety.perception.presence import PresenceMonitor
from fenceless.safety.perception.scanner_filter import scanner_filter
from fenceless.safety.perception.self_filter import DEFAULT_SELF_FILTER_MARGIN_M
from fenceless.safety.pfl.floor import PflFloor, context_floor
from fenceless.safety.registry import register_safeguard
from fenceless.safety.robot import PlannedPathView, RobotState, robot_geometry
from fenceless.safety.sensing import SCANNER_MIN_OBJECT_BEAMS
from fenceless.safety.standards import (
    ISO13855_EDITIONS,
    SeparationSearch,
    SsmParameters,
    iso13855_intrusion_distance,
    separation_at_override,
)
from fenceless.safety.validation import check_count, check_flags

HUMAN_SPEED_MODES = ("constant", "measured")
_MIN_PATH_SPEED_FOR_RATIO = 0.05
_STANDSTILL_PATH_SPEED = 1e-3
"""Path speed below which a stop is complete (the recorder's ``STOPPED_PATH_SPEED``)."""


class HumanSpeedEstimator:
    """Speed of the nearest foreground point from successive readings (``"measured"`` mode).

    Args:
        default_mps: speed used until two readings of a visible worker exist [m/s].
        minimum_mps: lower bound of the estimate [m/s].
        window_s: the estimate is the largest sample over this window [s].
    """

    def __init__(self, *, default_mps: float, minimum_mps: float, window_s: float) -> None:
        self.default_mps = default_mps
        self.minimum_mps = minimum_mps
        self.window_s = window_s
        self._prev: tuple[float, np.ndarray] | None = None
        self._samples: deque[tuple[float, float]] = deque()

    def reset(self) -> None:
        """Forget the history (nobody seen, or a sensor fault)."""
        self._prev = None
        self._samples.clear()

    def update(self, t_reading: float, point_xy: np.ndarray | None) -> float:
        """Feed the nearest point [m] (shape (2,) or None) seen at ``t_reading`` [s]; v_h [m/s]."""
        if point_xy is None:
            self.reset()
            return self.default_mps
        p = np.asarray(point_xy, dtype=float)[:2]
        if self._prev is None:
            self._prev = (t_reading, p)
            return self.default_mps
        t0, p0 = self._prev
        if t_reading > t0:
            self._samples.append((t_reading, float(np.linalg.norm(p - p0)) / (t_reading - t0)))
            self._prev = (t_reading, p)
        while self._samples and self._samples[0][0] < t_reading - self.window_s:
            self._samples.popleft()
        if not self._samples:
            return self.default_mps
        return max(self.minimum_mps, max(v for _, v in self._samples))


@dataclass(frozen=True)
class SsmConfig(SafeguardConfig):
    """Settings of speed and separation monitoring (SI units).

    Attributes:
        scanners: names of the range sensors used; empty = every sensor of kind ``"scanner"``.
        human_speed: ``"constant"`` (v_h = v_h_mps) or ``"measured"`` (see the module docstring).
        v_h_mps: human speed when not measured [m/s] (ISO 13855 / ISO/TS 15066: 1.6).
        v_h_min_mps: lower bound of a measured human speed [m/s].
        speed_window_s: window of the measured speed's maximum [s].
        t_r_s: reaction time T_r [s]; None = the scanners' response time (two scan periods of
            the slowest used scanner) + the safety cycle (``SafeguardContext.cycle_time_s``).
        c_m: intrusion distance C [m]; None = ISO 13855's for the lowest used sensor's height H
            and ``iso13855_edition`` (2024: 1.2 m; 2010: ``max(0.85, 1.2 - 0.4 H)``).
        iso13855_edition: the edition behind the default C (``"2024"`` or ``"2010"``).
        headroom_s: the override is chosen for the separation minus ``v_h * headroom_s`` [s]
            (when the robot does not have to stop anyway); None = one scanner period (the
            human may come that much closer before the next scan). A control choice, not part
            of S_p: on the default scenario it cut the stop/restart cycles from 33 to 7
            (measured in 30 s episodes).
        z_d_m: sensing position uncertainty Z_d [m].
        z_r_m: robot position uncertainty Z_r [m].
        background_margin_m: foreground threshold against the empty-cell reference [m].
        max_nan_run: longest run of NaN rays tolerated per reading (0: any NaN is a fault).
        min_object_beams: adjacent foreground beams that make an object (the scanner's
            resolution; see :data:`fenceless.safety.sensing.SCANNER_MIN_OBJECT_BEAMS`).
        self_filter_margin_m: the self-filter's margin [m]
            (:mod:`fenceless.safety.perception.self_filter`): foreground points within link
            radius + this of a link capsule (3-D, at the reading's time) are the robot itself and
            dropped; None = off.
        pfl: keep at least the PFL floor on separation slow-downs (module docstring,
            :mod:`fenceless.safety.pfl`).
        pfl_clamping: the floor uses the quasi-static limits (a body part can be caught against
            the table or a fixture); False: the transient ones.
    """

    scanners: tuple[str, ...] = ()
    human_speed: str = "constant"
    v_h_mps: float = 1.6
    v_h_min_mps: float = 0.0
    speed_window_s: float = 0.5
    t_r_s: float | None = None
    c_m: float | None = None
    iso13855_edition: str = "2024"
    headroom_s: float | None = None
    z_d_m: float = 0.05
    z_r_m: float = 0.01
    background_margin_m: float = 0.05
    max_nan_run: int = 0
    min_object_beams: int = SCANNER_MIN_OBJECT_BEAMS
    self_filter_margin_m: float | None = DEFAULT_SELF_FILTER_MARGIN_M
    pfl: bool = False
    pfl_clamping: bool = True

    def __post_init__(self) -> None:
        super().__post_init__()
        check_flags(self, ("pfl", "pfl_clamping"))
        object.__setattr__(self, "scanners", tuple(self.scanners))
        if not all(isinstance(n, str) for n in self.scanners):
            raise SafetyError(f"scanners={self.scanners!r}, expected sensor names (strings)")
        if self.human_speed not in HUMAN_SPEED_MODES:
            raise SafetyError(
                f"human_speed={self.human_speed!r}, expected one of {HUMAN_SPEED_MODES}"
            )
        for name in (
            "v_h_mps",
            "v_h_min_mps",
            "speed_window_s",
            "z_d_m",
            "z_r_m",
            "background_margin_m",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise SafetyError(f"{name}={v}, expected a finite value >= 0")
        if self.iso13855_edition not in ISO13855_EDITIONS:
            raise SafetyError(
                f"iso13855_edition={self.iso13855_edition!r}, expected one of {ISO13855_EDITIONS}"
            )
        for name in ("c_m", "self_filter_margin_m", "t_r_s", "headroom_s"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and v >= 0.0):
                raise SafetyError(f"{name}={v}, expected None or a finite value >= 0")
        check_count("max_nan_run", self.max_nan_run)
        if check_count("min_object_beams", self.min_object_beams) < 1:
            raise SafetyError(f"min_object_beams={self.min_object_beams}, expected an integer >= 1")


@register_safeguard
class SsmSafeguard(Safeguard[SsmConfig]):
    """ISO/TS 15066 speed and separation monitoring; see the module docstring.

    Attributes after each update: ``protective_stops`` (entries into s = 0 because of the
    separation), ``fault_stops`` (entries into s = 0 because of a fault), ``robot_speed_bound``
    (V [m/s]), ``last_v_h`` (the human speed used [m/s]).
    """

    name = "ssm"
    config_class = SsmConfig
    filter: ForegroundFilter

    def __init__(self, config: SsmConfig, context: SafeguardContext) -> None:
        super().__init__(config, context)
        names = self.filter.sensor_names
        stop = context.stopping
        self.sensor_height_m = min(float(context.sensor(n).position_in_world[2]) for n in names)
        if config.c_m is None:
            if self.sensor_height_m > 1.0:
                raise SafetyError(
                    f"lowest sensor is at {self.sensor_height_m} m, above ISO 13855's 1.0 m: "
                    "set c_m explicitly"
                )
            self.c_m = iso13855_intrusion_distance(
                max(0.0, self.sensor_height_m), config.iso13855_edition
            )
        else:
            self.c_m = float(config.c_m)
        if config.t_r_s is not None:
            self.t_r_s = float(config.t_r_s)
        else:
            if context.cycle_time_s is None:
                raise SafetyError(
                    "ssm: t_r_s is not set and the cell gives no safety cycle; expected the "
                    "reaction time [s]"
                )
            response = 2.0 / min(context.sensor(n).rate_hz for n in names)
            self.t_r_s = response + context.cycle_time_s
        self.robot_speed_bound = float(stop.max_point_speed)
        self._speed_floor = 0.0
        # Headroom: the human may come closer by v_h before the next scan; a command on the
        # boundary itself cannot follow a shrinking allowance and ends in a stop.
        period = 1.0 / min(context.sensor(n).rate_hz for n in names)
        self._headroom_s = config.headroom_s if config.headroom_s is not None else period
        self._speed = HumanSpeedEstimator(
            default_mps=config.v_h_mps,
            minimum_mps=config.v_h_min_mps,
            window_s=config.speed_window_s,
        )
        self.last_v_h = config.v_h_mps
        self._stopped = False
        self.protective_stops = 0
        self.fault_stops = 0
        # A person seen within the separation that limits the robot at full speed who then
        # vanishes from every scanner is lost, not gone (fenceless.safety.perception.presence).
        self.presence = PresenceMonitor(self.required_separation(1.0, config.v_h_mps))
        self._search = SeparationSearch(stop)
        self._check_coverage(names)
        self.pfl: PflFloor | None = (
            context_floor(context, config.pfl_clamping) if config.pfl else None
        )

    def _check_coverage(self, names: tuple[str, ...]) -> None:
        """Refuse a sizing the scanners cannot serve: S_p(0) (the separation needed even for a
        stop from rest) measured from the hazard envelope must lie within every used scanner's
        range (as zones does for its protective field).

        Raises:
            SafetyError: S_p(0) + envelope beyond the scanners' reach from the robot's axis.
        """
        ctx = self.context
        axis = np.asarray(ctx.axis_xy_m, dtype=float)
        specs = [ctx.sensor(n) for n in names]
        reach = min(s.max_range - float(np.hypot(*(axis - s.position_in_world[:2]))) for s in specs)
        envelope = ctx.envelope_radius_m or 0.0
        sp0 = self.required_separation(0.0, self.config.v_h_mps)
        if not envelope + sp0 <= reach:
            timing = f"T_r = {self.t_r_s:.4g} s"
            if self.config.t_r_s is None and ctx.cycle_time_s is not None:
                timing += f" with a {ctx.cycle_time_s:.4g} s cycle"
            raise SafetyError(
                f"ssm: the separation needs {envelope + sp0:.3f} m from the robot's axis "
                f"(envelope {envelope:.3f} m + S_p(0) = {sp0:.3f} m, {timing}, v_h = "
                f"{self.config.v_h_mps:g} m/s), beyond what the scanners see ({reach:.3f} m); "
                "expected a faster safety cycle or longer-range scanners"
            )

    def reset(self, t: float) -> None:
        """A manual reset: release a hold for a person lost from view."""
        self.presence.reset(t)

    def make_filter(self) -> ForegroundFilter:
        """The scanners' foreground filter (see
        :func:`fenceless.safety.perception.scanner_filter.scanner_filter`)."""
        return scanner_filter(self.context.sensors, self.context.background, self.config)

    def settings(self) -> dict[str, object]:
        """Config plus the derived C and the robot speed bound V for ``summary.json``."""
        out = super().settings()
        out["derived"] = {
            "c_m": self.c_m,
            "t_r_s": self.t_r_s,
            "sensor_height_m": self.sensor_height_m,
            "robot_speed_bound_mps": self.robot_speed_bound,
            "sensors": list(self.filter.sensor_names),
        }
        if self.pfl is not None:
            out["derived"]["pfl_floor"] = self.pfl.summary()  # type: ignore[index]
        return out

    def parameters(self, v_h: float | None = None) -> SsmParameters:
        """The S_p terms with the current V and ``v_h`` (default: the last used)."""
        return SsmParameters(
            v_h=self.last_v_h if v_h is None else v_h,
            robot_speed_bound=self.robot_speed_bound,
            t_r=self.t_r_s,
            c=self.c_m,
            z_d=self.config.z_d_m,
            z_r=self.config.z_r_m,
            speed_floor=self._speed_floor,
        )

    def required_separation(self, s: float, v_h: float | None = None) -> float:
        """S_p [m] at override ``s`` with the current V, speed floor and ``v_h`` (default: the
        last used)."""
        return float(separation_at_override(s, self.parameters(v_h), self.context.stopping))

    def _stop(
        self,
        reason: str,
        *,
        fault: bool,
        distance_m: float | None = None,
        margin_m: float | None = None,
        pfl_floor: float | None = None,
    ) -> Decision:
        if not self._stopped:
            if fault:
                self.fault_stops += 1
            else:
                self.protective_stops += 1
        self._stopped = True
        info: dict[str, float | None] = {"distance_m": distance_m, "margin_m": margin_m}
        if pfl_floor is not None:
            info["pfl_floor"] = pfl_floor
        return Decision(0.0, reason, info)

    def decide(
        self, t: float, seen: Perception, robot: RobotState, path: PlannedPathView
    ) -> Decision:
        """The override from an already computed :class:`Perception` (e.g. oracle)."""
        if seen.faults:
            self._speed.reset()
            return self._stop(seen.faults[0].reason, fault=True)
        geometry = robot_geometry(robot)
        if geometry is None:
            return self._stop(fault_reason("invalid_robot_state"), fault=True)
        segments, radii, speeds, ps = (
            geometry.segments_in_world,
            geometry.radii,
            geometry.speeds,
            geometry.path_speed,
        )
        if ps >= _MIN_PATH_SPEED_FOR_RATIO:
            ratio = max(float(speeds.max()), float(robot.tool_speed)) / ps
            if math.isfinite(ratio):
                self.robot_speed_bound = max(self.robot_speed_bound, ratio)
        pa = float(robot.path_acceleration)
        self._speed_floor = self.context.stopping.speed_bound_after(
            ps, pa if math.isfinite(pa) else self.context.stopping.max_path_acceleration, 0.0
        )
        points = seen.points_in_world  # the robot's own echoes are gone (Safeguard.update)
        if points.shape[0] == 0:
            self._speed.reset()
            if self.presence.update(t, None) == "lost":
                return self._stop(fault_reason("lost_track"), fault=False)
            self._stopped = False
            return Decision(1.0, "clear", {"distance_m": None, "margin_m": None})
        if points.ndim == 2 and points.shape[1] == 3:
            # horizontal_distances_to_segments without re-checking the validated state
            dist = segment_distances(points[:, :2], segments[:, :, :2])[0] - radii[None, :]
        else:
            dist = horizontal_distances_to_segments(points, segments, radii)
        k = int(np.argmin(dist))
        separation = float(dist.flat[k])
        self.presence.update(t, separation)
        nearest = points[k // dist.shape[1]]
        if self.config.human_speed == "measured":
            self.last_v_h = self._speed.update(seen.newest_reading_t, nearest)
        else:
            self.last_v_h = self.config.v_h_mps
        params = self.parameters()
        search = self._search
        # Feasible overrides (from the robot's state: its speed floor) for the separation now;
        # the command keeps a headroom below that so it can follow a shrinking allowance.
        # (SeparationSearch: max_override_for_separation and separation_at_override, fast.)
        s = search.max_override(separation, params)
        if s > 0.0:
            headroom = self.last_v_h * self._headroom_s
            s = min(s, search.max_override(separation - headroom, params, floor=0.0))
        info: dict[str, float | None] = {"distance_m": separation}
        raised = False
        if self.pfl is not None:
            floor = self.pfl.speed_mps / self.robot_speed_bound
            info["pfl_floor"] = floor
            if s < floor and not (self._stopped and ps >= _STANDSTILL_PATH_SPEED):
                s, raised = floor, True
        info["margin_m"] = separation - search.separation(s, params)
        if self._stopped and ps >= _STANDSTILL_PATH_SPEED:
            # A protective stop runs to standstill before the speed is recomputed from rest:
            # resuming from a half-finished stop would re-accelerate into the same shortfall.
            return Decision(0.0, "stopping", info)
        if s <= 0.0:
            return self._stop("protective_stop", fault=False, **info)
        self._stopped = False
        reason = "pfl_floor" if raised else "separation_ok" if s >= 1.0 else "reduced_speed"
        return Decision(s, reason, info)
