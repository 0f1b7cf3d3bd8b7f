"""The predictive safeguard's settings (:class:`PredictiveConfig`, validated once) and the
attenuator calibration; the safeguard itself is :mod:`fenceless.safety.safeguards.predictive`, whose
module docstring describes every setting's role in the cycle.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from fenceless.safety.base import SafeguardConfig
from fenceless.safety.errors import SafetyError
from fenceless.safety.method.collision import DEFAULT_HORIZON_BACKEND, HORIZON_BACKENDS, SHAPE_KINDS
from fenceless.safety.method.cost import CostConfig, inverse_attenuation
from fenceless.safety.perception.self_filter import DEFAULT_SELF_FILTER_MARGIN_M
from fenceless.safety.validation import check_flags

PAPER_ATTENUATOR_A = 1.0 / 0.24
"""The paper's attenuator: ``1/A = 0.24`` (A = max C over its case study)."""

ATTENUATOR_SOURCES = ("paper", "calibrated", "manual")
DISTANCE_TO = ("robot", "tool")

MAX_PREDICTION_SAMPLES = 10_000
"""Most prediction times per cycle (``horizon_s / prediction_step_s``): the defaults give 100;
a finer grid costs memory and time every cycle without bound."""
RANGE_SENSOR_KINDS = ("ultrasonic", "laser")
REASONS = ("clear", "near", "near_partial", "predicted_collision", "inconsistent_fix")
"""Reasons of a non-fault decision; faults are ``"fault:<kind>"`` (and ``"pfl_floor"`` with
``pfl``: a slow-down raised to the PFL floor)."""
PFL_REASONS = ("near", "near_partial", "predicted_collision")
"""The cost's slow-downs that ``pfl`` raises to the floor."""


def _paper_weights(alpha: float) -> tuple[tuple[float, ...], ...]:
    return (
        (1.0, 0.0, 0.0, 0.0),
        (0.0, 1.0, 0.0, 0.0),
        (0.0, 0.0, float(alpha), 0.0),
        (0.0, 0.0, 0.0, 0.0),
    )


@dataclass(frozen=True)
class PredictiveConfig(SafeguardConfig):
    """Settings of the predictive safeguard (SI units); paper values as defaults where it has them.

    Attributes:
        stale_after_s: a reading older than this is a fault [s]; >= every used sensor's period
            (the cell's ultrasonic sensors run at 20-40 Hz).
        sensors: names of the range sensors used; empty = every sensor of kind ``"ultrasonic"``
            or ``"laser"``. Each must give one range per update.
        epsilon: ε in ``x2 = 1/(D_c + ε)`` [m]; paper: Δt_p/2 = π/40 = 0.0785.
        delta: δ in ``x1 = 1/(t_c - t_o + δ)`` [s]; paper: 0.001.
        alpha: α, the overlap weight of the paper's ``W = diag(1, 1, α, 0)``; paper: 100.
        weights: any 4x4 ``W`` (nested tuples) instead of the paper's diagonal; None = paper's.
            Giving both ``weights`` and a non-default ``alpha`` is an error.
        auxiliary: the expert/remote input x4 [-] (weight W[3][3], 0 in the paper).
        attenuator_A: A in ``s = 1 - C/A``; paper: 1/0.24.
        attenuator_source: where A comes from, one of ``ATTENUATOR_SOURCES``: ``"paper"`` (A must
            be the paper's), ``"calibrated"`` (from :func:`calibrate_attenuator`), ``"manual"``.
        horizon_s: prediction horizon Δt_f [s]; paper: 2.
        prediction_step_s: prediction sampling Δt_p [s]. The paper used π/20 = 0.157 s for a 10 m
            arm; in a cell the relative speed (~3 m/s) times the step must stay well below the
            areas' sizes or overlaps are stepped over, hence 0.02 s.
        robot_shape: tool area Ω_R kind, one of ``SHAPE_KINDS``.
        robot_size_m: r_R: radius of a circle / side of a square [m].
        worker_shape: worker area Ω_T kind, one of ``SHAPE_KINDS``.
        worker_size_m: r_T: radius of a circle / side of a square [m] (a person's footprint with
            arms: ~0.25 m radius).
        include_links: also test the link capsules (extension of the paper; see module doc).
        distance_to: ``D_c`` measured to the ``"robot"`` (nearest part) or the ``"tool"`` only.
        monitored_distance_m: R_e: without a predicted overlap, a worker farther than this costs
            nothing (x2 = 0) [m].
        body_radius_m: added to every range (measured to the body surface) to reach the body
            centre the localization needs [m].
        background_margin_m: a range shorter than its empty-cell reference by more than this
            sees the worker [m] (> a few noise standard deviations).
        max_residual_m: largest RMS range residual (or circle gap) of a consistent fix [m].
        fov_margin_deg: slack on the field-of-view test of a fix [deg].
        difference_dt_s: baseline h of the backward differences [s] (paper: one sensor period).
        smoothing_s: each difference sample is the mean of the fixes of this preceding window
            [s]; 0 = raw fixes (paper).
        acceleration_deadband_mps2: soft threshold subtracted from ``|a|`` [m/s²]; 0 = paper.
        acceleration_time_s: the acceleration acts for this long in the prediction, then the
            velocity stays constant [s]; >= the horizon = paper.
        max_acceleration_mps2: cap on the estimated ``|acceleration|`` [m/s²].
        max_speed_mps: cap on the estimated and predicted worker speed [m/s].
        hold_s: a vanished fix keeps its prediction this long [s] (0 = release at once).
        single_sensor_proximity: without a fix, use one seeing sensor's echo arc for x2.
        inconsistent_fix_override: ranges that give no consistent fix (circles that do not
            meet, a large residual, a fix outside a seeing cone: typically two sensors seeing
            different parts of a body close to them) slow the robot to at most this override,
            and further through the echo arcs' distance to the robot (as ``near_partial``);
            reason ``"inconsistent_fix"``. 0 = stop (reason ``"fault:inconsistent_fix"``).
        collision_backend: the horizon check
            (:class:`fenceless.safety.method.collision.HorizonCheck`): ``"swept"`` (default: each
            link's and the worker's swept area over every horizon interval, so an overlap between
            two samples is not stepped over), ``"sampled"`` (the areas at the samples only) or
            ``"fcl"`` (the swept areas through
            python-fcl: the reference, about 100x slower).
        self_filter_margin_m: the self-filter's margin [m]
            (:mod:`fenceless.safety.perception.self_filter`): an echo no nearer than the robot's
            own nearest point in the beam (its link capsules at the reading's time, from the
            planned path) minus this is the robot's, not a worker's; None = off.
        pfl: the cost's slow-downs (reasons ``predicted_collision``, ``near``,
            ``near_partial``) never go below the PFL floor
            (:mod:`fenceless.safety.pfl`); reason ``pfl_floor`` where it raised the override.
            Faults, a lost person and an inconsistent fix are not raised.
        pfl_clamping: the floor uses the quasi-static limits (a body part can be caught against
            the table or a fixture); False: the transient ones.
    """

    stale_after_s: float = 0.1
    sensors: tuple[str, ...] = ()
    epsilon: float = math.pi / 40.0
    delta: float = 1e-3
    alpha: float = 100.0
    weights: tuple[tuple[float, ...], ...] | None = None
    auxiliary: float = 0.0
    attenuator_A: float = PAPER_ATTENUATOR_A  # noqa: N815 (the paper's symbol A)
    attenuator_source: str = "paper"
    horizon_s: float = 2.0
    prediction_step_s: float = 0.02
    robot_shape: str = "circle"
    robot_size_m: float = 0.15
    worker_shape: str = "circle"
    worker_size_m: float = 0.25
    include_links: bool = True
    distance_to: str = "robot"
    monitored_distance_m: float = 1.0
    body_radius_m: float = 0.15
    background_margin_m: float = 0.1
    max_residual_m: float = 0.1
    fov_margin_deg: float = 3.0
    difference_dt_s: float = 0.3
    max_acceleration_mps2: float = 2.5
    max_speed_mps: float = 2.0
    smoothing_s: float = 0.2
    acceleration_deadband_mps2: float = 1.0
    acceleration_time_s: float = 0.5
    hold_s: float = 0.3
    single_sensor_proximity: bool = True
    self_filter_margin_m: float | None = DEFAULT_SELF_FILTER_MARGIN_M
    inconsistent_fix_override: float = 0.5
    collision_backend: str = DEFAULT_HORIZON_BACKEND
    pfl: bool = False
    pfl_clamping: bool = True

    def __post_init__(self) -> None:
        super().__post_init__()
        check_flags(self, ("pfl", "pfl_clamping"))
        object.__setattr__(self, "sensors", tuple(self.sensors))
        if not all(isinstance(n, str) for n in self.sensors):
            raise SafetyError(f"sensors={self.sensors!r}, expected sensor names (strings)")
        for name in (
            "epsilon",
            "delta",
            "alpha",
            "background_margin_m",
            "max_residual_m",
            "fov_margin_deg",
            "hold_s",
            "body_radius_m",
            "monitored_distance_m",
            "smoothing_s",
            "acceleration_deadband_mps2",
            "acceleration_time_s",
        ):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v >= 0.0):
                raise SafetyError(f"{name}={getattr(self, name)!r}, expected a finite value >= 0")
        if not 0.0 <= self.inconsistent_fix_override < 1.0:
            raise SafetyError(
                f"inconsistent_fix_override={self.inconsistent_fix_override!r}, expected a value "
                "in [0, 1) (an inconsistent fix must slow the robot)"
            )
        for name in (
            "horizon_s",
            "prediction_step_s",
            "robot_size_m",
            "worker_size_m",
            "difference_dt_s",
            "max_acceleration_mps2",
            "max_speed_mps",
            "attenuator_A",
        ):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v > 0.0):
                raise SafetyError(f"{name}={getattr(self, name)!r}, expected a finite value > 0")
        self._check_sampling()
        self._check_choices()
        if self.weights is not None:
            if self.alpha != 100.0:
                raise SafetyError(
                    f"weights and alpha={self.alpha} both given; alpha only builds the paper's "
                    "diag(1, 1, alpha, 0): put it in weights instead"
                )
            try:
                rows = tuple(tuple(float(v) for v in row) for row in self.weights)
            except (TypeError, ValueError) as exc:
                raise SafetyError(f"weights={self.weights!r} is not a 4x4 numeric matrix") from exc
            object.__setattr__(self, "weights", rows)
        if self.self_filter_margin_m is not None and not (
            math.isfinite(self.self_filter_margin_m) and self.self_filter_margin_m >= 0.0
        ):
            raise SafetyError(
                f"self_filter_margin_m={self.self_filter_margin_m}, expected None or >= 0"
            )
        # Validates W (4x4, positive semidefinite) and the constants once, here.
        self.cost_config()

    def _check_sampling(self) -> None:
        """The prediction's sampling and the cost's zero-time bounds."""
        if self.prediction_step_s > self.horizon_s:
            raise SafetyError(
                f"prediction_step_s={self.prediction_step_s} s exceeds horizon_s="
                f"{self.horizon_s} s; expected step <= horizon"
            )
        if self.horizon_s / self.prediction_step_s > MAX_PREDICTION_SAMPLES:
            raise SafetyError(
                f"horizon_s={self.horizon_s} s / prediction_step_s={self.prediction_step_s} s "
                f"gives {self.horizon_s / self.prediction_step_s:.3g} prediction times per cycle, "
                f"expected at most {MAX_PREDICTION_SAMPLES} (a coarser step or a shorter horizon)"
            )
        if self.delta <= 0.0 or self.epsilon <= 0.0:
            raise SafetyError(
                f"epsilon={self.epsilon}, delta={self.delta}: expected both > 0 (they bound x1 "
                "and x2 at zero time to impact / distance)"
            )

    def _check_choices(self) -> None:
        """The named choices (shapes, backend, distance, attenuator source)."""
        if not math.isfinite(float(self.auxiliary)):
            raise SafetyError(f"auxiliary={self.auxiliary!r}, expected a finite value")
        for name in ("robot_shape", "worker_shape"):
            if getattr(self, name) not in SHAPE_KINDS:
                raise SafetyError(f"{name}={getattr(self, name)!r}, expected one of {SHAPE_KINDS}")
        if self.collision_backend not in HORIZON_BACKENDS:
            raise SafetyError(
                f"collision_backend={self.collision_backend!r}, expected one of {HORIZON_BACKENDS}"
            )
        if self.distance_to not in DISTANCE_TO:
            raise SafetyError(f"distance_to={self.distance_to!r}, expected one of {DISTANCE_TO}")
        if self.attenuator_source not in ATTENUATOR_SOURCES:
            raise SafetyError(
                f"attenuator_source={self.attenuator_source!r}, expected one of "
                f"{ATTENUATOR_SOURCES}"
            )
        if self.attenuator_source == "paper" and not math.isclose(
            self.attenuator_A, PAPER_ATTENUATOR_A, rel_tol=1e-9
        ):
            raise SafetyError(
                f"attenuator_A={self.attenuator_A} with attenuator_source='paper', expected the "
                f"paper's {PAPER_ATTENUATOR_A:.6g} (1/0.24); set attenuator_source to "
                "'calibrated' or 'manual' for another value"
            )

    def weight_matrix(self) -> tuple[tuple[float, ...], ...]:
        """W used: ``weights`` or the paper's ``diag(1, 1, alpha, 0)``."""
        return self.weights if self.weights is not None else _paper_weights(self.alpha)

    def cost_config(self) -> CostConfig:
        """The :class:`fenceless.safety.method.cost.CostConfig` (ε, δ, W) of these settings."""
        return CostConfig(epsilon=self.epsilon, delta=self.delta, weights=self.weight_matrix())


def calibrate_attenuator(costs: Iterable[float | None]) -> float:
    """The paper's attenuator constant from a calibration run: ``A = max C``.

    Args:
        costs: the cost C of every cycle of a calibration run (e.g. ``Decision.cost`` of each
            cycle); None entries (cycles without a cost: faults) are skipped.

    Returns:
        A > 0, to pass as ``attenuator_A`` with ``attenuator_source="calibrated"``.

    Raises:
        SafetyError: no cost, a NaN/inf cost, or a series never above 0.
    """
    values = np.array([float(c) for c in costs if c is not None], dtype=float)
    return 1.0 / inverse_attenuation(values)
