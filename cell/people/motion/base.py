"""Worker motion models: the protocol, the registry, and the shared piecewise-linear track.

A motion model answers ``state(t) -> (position_xy, velocity_xy)``: where the worker's vertical body
axis meets the floor, in the world frame [m], shape (2,), and how fast it moves [m/s], shape (2,).
Every model is a pure function of ``t`` (no hidden state changes when it is queried), so the same
model can be sampled by the episode, by a plot and by a test and always agree. Every model holds
still (zero velocity) before its start and after its end. Velocities are the exact derivative of
the piecewise-linear position (the slope of the current segment, taken from the right at a
knot), so integrating the velocity reproduces the position.

**Adding a model** is one class in one module of this package: decorate it with
:func:`register_motion`, giving the scenario name of the model and its parameters
(:class:`Param`: a kind and a default), and give it a ``from_params`` classmethod. Scenario files
validate a worker's fields against those parameters (unknown fields, missing ones and wrong
kinds are refused), and the episode builds the model by name.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from fenceless.cell.errors import CellError
from fenceless.cell.people.motion.piecewise_kernels import piecewise_states
from fenceless.safety.validation import check_nonneg, check_positive

_EPS = 1e-12

PARAM_KINDS = ("float", "int", "xy", "xy_list", "float_list", "disc_list", "path")
"""Kinds of model parameters: a number, a whole number >= 1, a point ``[x, y]`` [m], a list of
points, a list of numbers, a list of discs ``[x, y, radius]`` [m], a file path."""

REQUIRED: Any = object()
"""Default of a parameter that must be given."""


class WorkerMotion(Protocol):
    """Anything that gives the worker's floor position and velocity at a time."""

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Position [m], shape (2,), and velocity [m/s], shape (2,), at time ``t`` [s]."""
        ...


def motion_states(motion: WorkerMotion, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions [m] and velocities [m/s], each (m, 2), of ``motion`` at times ``ts`` [s]:
    its vectorised ``states`` when it has one, else ``state`` at each time (a model need
    only define ``state``)."""
    many = getattr(motion, "states", None)
    if many is not None:
        pos, vel = many(ts)
        return np.asarray(pos, dtype=float), np.asarray(vel, dtype=float)
    return states_one_by_one(motion, ts)


def states_one_by_one(motion: WorkerMotion, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`motion_states` from ``state`` at each time (the fallback of a model without a
    vectorised ``states``, or for the times its ``states`` does not cover)."""
    out = [motion.state(float(t)) for t in ts]
    return np.array([o[0] for o in out]).reshape(-1, 2), np.array([o[1] for o in out]).reshape(
        -1, 2
    )


def motion_facing(motion: WorkerMotion, ts: np.ndarray) -> list[float | None]:
    """The heading [rad] ``motion`` gives at each time ``ts`` [s] (its optional
    ``facings(ts)``, NaN where it gives none), None where it gives none: the body then turns
    toward its velocity (:mod:`fenceless.cell.people.heading`)."""
    many = getattr(motion, "facings", None)
    if many is None:
        return [None] * len(ts)
    out = np.asarray(many(ts), dtype=float).reshape(-1)
    return [None if math.isnan(f) else f for f in out.tolist()]


@dataclass(frozen=True)
class Param:
    """One parameter of a motion model as a scenario gives it.

    Attributes:
        kind: one of ``PARAM_KINDS``.
        default: the value when the scenario omits it (``REQUIRED``: it must be given).
    """

    kind: str
    default: Any = REQUIRED

    def __post_init__(self) -> None:
        if self.kind not in PARAM_KINDS:
            raise CellError(f"parameter kind {self.kind!r}, expected one of {PARAM_KINDS}")

    @property
    def required(self) -> bool:
        """Whether the scenario must give it."""
        return self.default is REQUIRED


@dataclass(frozen=True)
class BuildContext:
    """What a model may need beyond its parameters when an episode builds it.

    Attributes:
        rng: the worker's seeded generator (random models draw from it, once).
        duration_s: the episode's length [s].
    """

    rng: np.random.Generator
    duration_s: float


@dataclass(frozen=True)
class MotionModel:
    """A registered motion model.

    Attributes:
        name: the scenario's ``model`` value.
        params: the parameters, by name.
        build: ``(validated params, context) -> motion``.
    """

    name: str
    params: Mapping[str, Param]
    build: Callable[[Mapping[str, Any], BuildContext], WorkerMotion] = field(repr=False)


MOTION_MODELS: dict[str, MotionModel] = {}
"""Every motion model by scenario name."""


def register_motion(name: str, params: Mapping[str, Param]) -> Callable[[type], type]:
    """Class decorator: register a motion model under ``name`` with its scenario parameters.

    The class needs ``from_params(params, context) -> instance`` (a classmethod).

    Raises:
        CellError: the name is taken by another class.
    """

    def decorate(cls: type) -> type:
        existing = MOTION_MODELS.get(name)
        if existing is not None and existing.build != cls.from_params:  # type: ignore[attr-defined]
            raise CellError(f"motion model {name!r} is already registered")
        MOTION_MODELS[name] = MotionModel(name, dict(params), cls.from_params)  # type: ignore[attr-defined]
        return cls

    return decorate


def build_motion(name: str, params: Mapping[str, Any], context: BuildContext) -> WorkerMotion:
    """Build the registered model ``name`` from validated parameters.

    Raises:
        CellError: unknown model (the valid names are listed) or invalid parameter values.
    """
    model = MOTION_MODELS.get(name)
    if model is None:
        raise CellError(f"unknown worker model {name!r}; valid choices: {sorted(MOTION_MODELS)}")
    return model.build(params, context)


def frozen_array(a: object) -> np.ndarray:
    """A read-only float copy (so a frozen model cannot be changed through its arrays)."""
    out = np.array(a, dtype=float, copy=True)
    out.setflags(write=False)
    return out


def as_xy(value: object, what: str) -> np.ndarray:
    """``value`` as a finite float array of shape (2,), or a CellError naming ``what``."""
    a = np.asarray(value, dtype=float)
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise CellError(f"{what}={value!r}: expected a finite (x, y) pair in metres, shape (2,)")
    return frozen_array(a)


def check_time(value: float, what: str) -> float:
    """``value`` as a float if finite, else a CellError naming ``what``."""
    if not math.isfinite(value):
        raise CellError(f"{what}={value!r}: expected a finite time in seconds")
    return float(value)


def nonneg(value: float, what: str) -> float:
    """``value`` if finite and >= 0, else a CellError."""
    return check_nonneg(what, value, CellError)


def positive(value: float, what: str) -> float:
    """``value`` if finite and > 0, else a CellError."""
    return check_positive(what, value, CellError)


def as_path(value: object) -> Path:
    """A parameter of kind ``path`` as a :class:`~pathlib.Path`."""
    return value if isinstance(value, Path) else Path(str(value))


class PiecewiseLinear:
    """Linear interpolation through knots, held still outside them.

    Args:
        times: knot times [s], shape (n,), non-decreasing (repeated times are allowed: the
            zero-length segment between them is never selected).
        positions: knot positions [m], shape (n, 2).
    """

    def __init__(self, times: np.ndarray, positions: np.ndarray) -> None:
        self.times = frozen_array(times)
        self.positions = frozen_array(positions)
        dt = np.diff(self.times)
        dp = np.diff(self.positions, axis=0)
        with np.errstate(divide="ignore", invalid="ignore"):
            v = np.where(dt[:, None] > 0.0, dp / np.where(dt > 0.0, dt, 1.0)[:, None], 0.0)
        self.velocities = frozen_array(v)

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        t = float(t)
        if not math.isfinite(t):
            raise CellError(f"t={t!r}: expected a finite time in seconds")
        times = self.times
        i = int(np.searchsorted(times, t, side="right")) - 1
        if i < 0:
            return self.positions[0].copy(), np.zeros(2)
        if i >= len(times) - 1:
            return self.positions[-1].copy(), np.zeros(2)
        v = self.velocities[i]
        return self.positions[i] + v * (t - times[i]), v.copy()

    def states(self, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Vectorised :meth:`state`: positions [m] and velocities [m/s], each (m, 2), at the
        finite times ``ts`` [s], shape (m,)."""
        t = np.asarray(ts, dtype=float)
        if not np.all(np.isfinite(t)):
            raise CellError("times hold a non-finite value: expected finite times in seconds")
        if self.velocities.shape[0] == 0:  # one knot: standing still there
            return np.tile(self.positions[0], (t.size, 1)), np.zeros((t.size, 2))
        return piecewise_states(self.times, self.positions, self.velocities, t)

    @property
    def end_time(self) -> float:
        return float(self.times[-1])


class _Track(Protocol):
    def state(self, t: float) -> tuple[np.ndarray, np.ndarray]: ...

    @property
    def end_time(self) -> float: ...


class TrackedMotion:
    """Base of the models that precompute their track in ``_track`` (piecewise linear)."""

    _track: _Track

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Position [m], shape (2,), and velocity [m/s], shape (2,), at time ``t`` [s]."""
        return self._track.state(t)

    def states(self, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions [m] and velocities [m/s], each (m, 2), at times ``ts`` [s], shape (m,)."""
        return motion_states(self._track, ts)

    @property
    def end_time(self) -> float:
        """When the motion ends [s] (the worker stands still afterwards)."""
        return self._track.end_time
