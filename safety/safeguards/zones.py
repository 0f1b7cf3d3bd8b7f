"""The zone-based safeguard: static scanner fields sized with ISO 13855, a latched protective stop.

Fields. A horizontally mounted safety laser scanner near the robot base watches three static,
concentric circular fields around the J1 axis (as fields are configured in practice, they do not
move with the arm):

* protective (stop) field, radius ``R_p = envelope_radius_m + S``, with S the ISO 13855 minimum
  distance ``S = K T + C + Z`` for a horizontal approach (:mod:`fenceless.safety.standards`; K = 1.6
  m/s; T = scanner response time + the robot's WORST-CASE stopping time over every state its path
  timer can reach (a stop may come while it speeds up, :mod:`fenceless.safety.stopping`) + one
  safety cycle; C = 1.2 m for the 2024 edition, the default, or ``max(0.85, 1.2 - 0.4 H)`` m for the
  2010 edition (``iso13855_edition``), H the scan plane height; Z = ``supplemental_distance_m``);
* slow-down field, ``R_s = R_p + slow_margin_m``;
* warning field, ``R_w = R_s + warning_margin_m``.

The envelope radius is the robot's reach from the J1 axis, from the cell
(``SafeguardContext.envelope_radius_m``, read from the URDF) unless set. A field is occupied
when a foreground point (see :mod:`fenceless.safety.perception.foreground`) lies within its radius,
measured
horizontally from the J1 axis: the scanner sees legs, and the worker is treated as a vertical
column.

State machine (one step per safety cycle):

* ``running``: warning field occupied -> s = 1 (recorded); slow field -> s = slow override
  (a tool speed such as ISO 10218's 0.25 m/s turned into an override with
  ``StoppingBehaviour.max_tool_speed``, or a fixed fraction); leaving the slow field restores s = 1
  at once (automatic speed switching). Protective field occupied, or any sensor fault (reason
  ``fault:<kind>``) -> go to ``stopped`` (a protective stop, counted; faults are counted apart).
* No blind release (:mod:`fenceless.safety.perception.presence`): a person seen inside the restart
  field who then vanishes from every scanner without being seen leaving keeps the robot stopped
  (reason ``fault:lost_track``) until someone is seen outside that field or a manual reset.
* ``stopped``: s = 0. The robot restarts only after every field up to ``restart_clear_of``
  has been clear, with valid readings, for ``restart_delay_s`` without interruption; any
  occupancy of those fields or any fault restarts the clock. Default ``"protective"``: as with
  a scanner's automatic restart, the robot resumes once the protective field has been clear for
  the delay, at the slow-field speed while someone is still in the slow field (``"slow"`` or
  ``"warning"`` demand more fields clear: safer, and a robot that never restarts while anyone
  stands in the aisle).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from fenceless.safety.base import Safeguard, SafeguardConfig, SafeguardContext
from fenceless.safety.decision import Decision, fault_reason
from fenceless.safety.errors import SafetyError
from fenceless.safety.geometry import horizontal_distances_to_axis
from fenceless.safety.perception.foreground import ForegroundFilter, Perception
from fenceless.safety.perception.presence import PresenceMonitor
from fenceless.safety.perception.scanner_filter import scanner_filter
from fenceless.safety.perception.self_filter import DEFAULT_SELF_FILTER_MARGIN_M
from fenceless.safety.registry import register_safeguard
from fenceless.safety.robot import PlannedPathView, RobotState
from fenceless.safety.sensing import SCANNER_MIN_OBJECT_BEAMS
from fenceless.safety.standards import (
    ISO13855_EDITIONS,
    ISO13855_K_MPS,
    iso13855_protective_distance,
)
from fenceless.safety.validation import check_count, check_nonneg

FIELDS = ("protective", "slow", "warning")
SLOW_MODES = ("tool_speed", "fraction")


@dataclass(frozen=True, kw_only=True)
class ZonesConfig(SafeguardConfig):
    """Settings of the zone-based safeguard (SI units).

    Attributes:
        envelope_radius_m: the robot's reach from the J1 axis [m]; None = the cell's
            (``SafeguardContext.envelope_radius_m``, from the URDF).
        scanners: names of the scanners used; empty = every sensor of kind ``"scanner"``.
        axis_xy_m: the J1 axis position in the world xy plane [m]; None = the cell's.
        response_time_s: scanner response time [s]; None = two scan periods of the slowest
            used scanner (a safety scanner's response time is a whole number of scans, at
            least two; 80 ms for the cell's 25 Hz scanners).
        cycle_time_s: safety-cycle period added to the robot's stopping time [s]; None = the
            cell's (``SafeguardContext.cycle_time_s``, from the safety rate).
        iso13855_edition: ``"2024"`` (C = 1.2 m) or ``"2010"`` (C = 1.2 m - 0.4 H >= 0.85 m).
        supplemental_distance_m: ISO 13855's supplemental distance Z [m] (device tolerances
            from the scanner's datasheet; 0 here).
        slow_mode: ``"tool_speed"`` (override = slow_tool_speed_mps / max tool speed) or
            ``"fraction"`` (override = slow_fraction).
        slow_tool_speed_mps: reduced tool speed in the slow field [m/s] (ISO 10218: 0.25).
        slow_fraction: override in the slow field when ``slow_mode == "fraction"``, in (0, 1].
        restart_delay_s: time the fields must stay clear before a restart [s].
        restart_clear_of: outermost field that must be clear for a restart, one of ``FIELDS``.
        slow_margin_m: slow-field radius minus protective-field radius [m].
        warning_margin_m: warning-field radius minus slow-field radius [m].
        background_margin_m: foreground threshold against the empty-cell reference [m].
        max_nan_run: longest run of NaN rays tolerated per reading (0: any NaN is a fault).
        min_object_beams: adjacent foreground beams that make an object (the scanner's
            resolution; see :data:`fenceless.safety.sensing.SCANNER_MIN_OBJECT_BEAMS`).
        self_filter_margin_m: the self-filter's margin [m]
            (:mod:`fenceless.safety.perception.self_filter`): foreground points within link
            radius + this of a link capsule (3-D, at the reading's time) are the robot itself,
            not an occupant of a field; None = off.
    """

    envelope_radius_m: float | None = None
    scanners: tuple[str, ...] = ()
    axis_xy_m: tuple[float, float] | None = None
    response_time_s: float | None = None
    cycle_time_s: float | None = None
    iso13855_edition: str = "2024"
    supplemental_distance_m: float = 0.0
    slow_mode: str = "tool_speed"
    slow_tool_speed_mps: float = 0.25
    slow_fraction: float = 0.3
    restart_delay_s: float = 1.0
    restart_clear_of: str = "protective"
    slow_margin_m: float = 0.5
    warning_margin_m: float = 0.5
    background_margin_m: float = 0.05
    max_nan_run: int = 0
    min_object_beams: int = SCANNER_MIN_OBJECT_BEAMS
    self_filter_margin_m: float | None = DEFAULT_SELF_FILTER_MARGIN_M

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "scanners", tuple(self.scanners))
        if self.self_filter_margin_m is not None:
            check_nonneg("self_filter_margin_m", self.self_filter_margin_m)
        if not all(isinstance(n, str) for n in self.scanners):
            raise SafetyError(f"scanners={self.scanners!r}, expected sensor names (strings)")
        if self.axis_xy_m is not None:
            axis = tuple(float(x) for x in self.axis_xy_m)
            if len(axis) != 2 or not all(math.isfinite(x) for x in axis):
                raise SafetyError(
                    f"axis_xy_m={self.axis_xy_m!r}, expected None or two finite numbers [m]"
                )
            object.__setattr__(self, "axis_xy_m", axis)
        r = self.envelope_radius_m
        if r is not None and not (math.isfinite(r) and r > 0.0):
            raise SafetyError(f"envelope_radius_m={r}, expected None or a finite value > 0 m")
        for name in (
            "restart_delay_s",
            "slow_margin_m",
            "warning_margin_m",
            "background_margin_m",
            "supplemental_distance_m",
        ):
            check_nonneg(name, getattr(self, name))
        for name in ("response_time_s", "cycle_time_s"):
            if getattr(self, name) is not None:
                check_nonneg(name, getattr(self, name))
        if self.iso13855_edition not in ISO13855_EDITIONS:
            raise SafetyError(
                f"iso13855_edition={self.iso13855_edition!r}, expected one of {ISO13855_EDITIONS}"
            )
        if self.slow_mode not in SLOW_MODES:
            raise SafetyError(f"slow_mode={self.slow_mode!r}, expected one of {SLOW_MODES}")
        if not (math.isfinite(self.slow_tool_speed_mps) and self.slow_tool_speed_mps > 0.0):
            raise SafetyError(f"slow_tool_speed_mps={self.slow_tool_speed_mps}, expected > 0")
        if not 0.0 < self.slow_fraction <= 1.0:
            raise SafetyError(f"slow_fraction={self.slow_fraction}, expected in (0, 1]")
        if self.restart_clear_of not in FIELDS:
            raise SafetyError(
                f"restart_clear_of={self.restart_clear_of!r}, expected one of {FIELDS}"
            )
        check_count("max_nan_run", self.max_nan_run)
        if check_count("min_object_beams", self.min_object_beams) < 1:
            raise SafetyError(f"min_object_beams={self.min_object_beams}, expected an integer >= 1")


@register_safeguard
class ZonesSafeguard(Safeguard[ZonesConfig]):
    """Static warning / slow / protective fields around the J1 axis, sized with ISO 13855.

    See the module docstring for the field sizes and the restart state machine. Counters:
    ``protective_stops`` (entries into ``stopped`` because of the protective field) and
    ``fault_stops`` (entries because of a sensor fault).
    """

    name = "zones"
    config_class = ZonesConfig
    filter: ForegroundFilter

    def __init__(self, config: ZonesConfig, context: SafeguardContext) -> None:
        super().__init__(config, context)
        envelope = config.envelope_radius_m or context.envelope_radius_m
        if envelope is None:
            raise SafetyError(
                "zones: envelope_radius_m is not set and the cell gives none; expected the "
                "robot's reach from its base axis [m]"
            )
        self.envelope_radius_m = float(envelope)
        self.axis_xy_m = config.axis_xy_m if config.axis_xy_m is not None else context.axis_xy_m
        names = self.filter.sensor_names
        specs = [context.sensor(n) for n in names]
        self.scan_height_m = min(float(s.position_in_world[2]) for s in specs)
        self.response_time_s = (
            config.response_time_s
            if config.response_time_s is not None
            else 2.0 / min(s.rate_hz for s in specs)
        )
        cycle = config.cycle_time_s if config.cycle_time_s is not None else context.cycle_time_s
        if cycle is None:
            raise SafetyError(
                "zones: cycle_time_s is not set and the cell gives no safety cycle; expected "
                "the safety-cycle period [s]"
            )
        self.cycle_time_s = float(cycle)
        stop = context.stopping
        self.robot_stopping_time_s = stop.worst_case_stop_time_s
        self.stopping_time_s = self.robot_stopping_time_s + self.cycle_time_s
        self.protective_distance_m, self.intrusion_distance_m = iso13855_protective_distance(
            response_time_s=self.response_time_s,
            stopping_time_s=self.stopping_time_s,
            scan_height_m=self.scan_height_m,
            edition=config.iso13855_edition,
            supplemental_m=config.supplemental_distance_m,
        )
        axis = np.asarray(self.axis_xy_m)
        reach = min(s.max_range - float(np.hypot(*(axis - s.position_in_world[:2]))) for s in specs)
        if self.envelope_radius_m + self.protective_distance_m > reach:
            raise SafetyError(
                f"zones: the protective field needs a radius of "
                f"{self.envelope_radius_m + self.protective_distance_m:.3f} m (envelope "
                f"{self.envelope_radius_m:.3f} m + S = {self.protective_distance_m:.3f} m with a "
                f"{self.cycle_time_s:.4g} s cycle), beyond what the scanners see "
                f"({reach:.3f} m); expected a faster safety cycle or longer-range scanners"
            )
        self.radii_m = {
            "protective": self.envelope_radius_m + self.protective_distance_m,
        }
        self.radii_m["slow"] = self.radii_m["protective"] + config.slow_margin_m
        self.radii_m["warning"] = self.radii_m["slow"] + config.warning_margin_m
        if config.slow_mode == "tool_speed":
            v = float(stop.max_tool_speed)
            if not (math.isfinite(v) and v > 0.0):
                raise SafetyError(
                    f"stopping.max_tool_speed={stop.max_tool_speed} m/s, expected > 0 to turn "
                    f"slow_tool_speed_mps={config.slow_tool_speed_mps} into an override"
                )
            self.slow_override = min(1.0, config.slow_tool_speed_mps / v)
        else:
            self.slow_override = config.slow_fraction
        self._restart_radius = self.radii_m[config.restart_clear_of]
        self.presence = PresenceMonitor(self._restart_radius)
        self.state = "running"
        self._clear_since: float | None = None
        self.protective_stops = 0
        self.fault_stops = 0

    def reset(self, t: float) -> None:
        """A manual reset: release a hold for a person lost from view (the restart delay
        still applies)."""
        self.presence.reset(t)

    def make_filter(self) -> ForegroundFilter:
        """The scanners' foreground filter (see
        :func:`fenceless.safety.perception.scanner_filter.scanner_filter`)."""
        return scanner_filter(self.context.sensors, self.context.background, self.config)

    def fields(self) -> dict[str, object]:
        """Field radii and the ISO 13855 inputs, as plain JSON-able values (SI units)."""
        return {
            "scanners": list(self.filter.sensor_names),
            "axis_xy_m": list(self.axis_xy_m),
            "iso13855_edition": self.config.iso13855_edition,
            "K_mps": ISO13855_K_MPS,
            "scanner_response_time_s": self.response_time_s,
            "robot_stopping_time_s": self.robot_stopping_time_s,
            "robot_stopping_time_full_speed_s": self.context.stopping.stop_time_full_speed,
            "cycle_time_s": self.cycle_time_s,
            "T_s": self.response_time_s + self.stopping_time_s,
            "Z_m": self.config.supplemental_distance_m,
            "scan_height_m": self.scan_height_m,
            "C_m": self.intrusion_distance_m,
            "S_m": self.protective_distance_m,
            "envelope_radius_m": self.envelope_radius_m,
            "protective_radius_m": self.radii_m["protective"],
            "slow_radius_m": self.radii_m["slow"],
            "warning_radius_m": self.radii_m["warning"],
            "slow_override": self.slow_override,
            "restart_delay_s": self.config.restart_delay_s,
            "restart_clear_of": self.config.restart_clear_of,
        }

    def settings(self) -> dict[str, object]:
        """Config (envelope and axis as used) plus the derived field sizes (``fields``)."""
        config = asdict(self.config)
        config["envelope_radius_m"] = self.envelope_radius_m
        config["axis_xy_m"] = tuple(self.axis_xy_m)
        config["response_time_s"] = self.response_time_s
        config["cycle_time_s"] = self.cycle_time_s
        return {"name": self.name, **config, "fields": self.fields()}

    def decide(
        self, t: float, seen: Perception, robot: RobotState, path: PlannedPathView
    ) -> Decision:
        """The state-machine step from an already computed :class:`Perception` (e.g. oracle)."""
        if seen.faults:
            if self.state != "stopped":
                self.fault_stops += 1
            self.state = "stopped"
            self._clear_since = None
            return Decision(0.0, seen.faults[0].reason, {"zone": None})
        rho = horizontal_distances_to_axis(seen.points_in_world, self.axis_xy_m)
        nearest = float(rho.min()) if rho.size else math.inf
        if self.presence.update(t, nearest if rho.size else None) == "lost":
            # Seen inside the restart field, then seen nowhere: not seen leaving.
            if self.state != "stopped":
                self.protective_stops += 1
            self.state = "stopped"
            self._clear_since = None
            return Decision(0.0, fault_reason("lost_track"), {"zone": None, "distance_m": None})
        zone: str | None = None
        for f in FIELDS:
            if nearest <= self.radii_m[f]:
                zone = f
                break
        dist = nearest if math.isfinite(nearest) else None
        if zone == "protective":
            if self.state != "stopped":
                self.protective_stops += 1
            self.state = "stopped"
            self._clear_since = None
            return Decision(0.0, "protective_field", {"zone": zone, "distance_m": dist})
        if self.state == "stopped":
            if nearest <= self._restart_radius:
                self._clear_since = None
                return Decision(0.0, "stopped_field_occupied", {"zone": zone, "distance_m": dist})
            if self._clear_since is None:
                self._clear_since = t
            if t - self._clear_since < self.config.restart_delay_s - 1e-9:
                return Decision(0.0, "restart_delay", {"zone": zone, "distance_m": dist})
            self.state = "running"
            self._clear_since = None
        if zone == "slow":
            return Decision(self.slow_override, "slow_field", {"zone": zone, "distance_m": dist})
        if zone == "warning":
            return Decision(1.0, "warning_field", {"zone": zone, "distance_m": dist})
        return Decision(1.0, "clear", {"zone": None, "distance_m": dist})
