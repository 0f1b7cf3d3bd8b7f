"""Any policy as a safeguard: ``policy:package.module:name`` wraps a callable
``observation -> override`` in the :class:`~fenceless.safety.base.Safeguard` interface.

The name is the safeguard's name wherever one is taken (``fenceless run --safeguard``,
``compare --safeguards``, ``falsify --safeguard``, ``EpisodeConfig.safeguard``): the registry
(:func:`fenceless.safety.registry.safeguard_class`) resolves it here, importing
``package.module`` and taking its attribute ``name``, which is

* a function (or any callable) ``policy(observation) -> override``;
* a class: one instance per episode, made without arguments, then as below;
* an object with ``__call__``: called every safety cycle, and ``reset(context)`` (or
  ``reset()``) called once at the start of each episode if it has one (``context``: the
  :class:`~fenceless.safety.base.SafeguardContext`: the sensor layout, the empty-cell
  background, the stopping behaviour).

``observation`` is the dict of arrays of :mod:`fenceless.safety.policy.observation`, the same
one the Gymnasium environment (``fenceless.gym``) gives, built by the same code. The override
may be a number or an array of one number (a stable-baselines3 action).

**Fail safe.** An exception raised by the policy, an output that is not one number, NaN or
infinite, or outside [0, 1] stops the robot (override 0) with the reason ``fault:policy``; the
decision's ``info`` names what happened (``policy_error``: ``exception:<type>``,
``not_a_number``, ``nan``, ``out_of_range``) and holds the raw value when it was a number
(``policy_output``). The policy reads every sensor of the layout (all are simulated).
"""

from __future__ import annotations

import importlib
import inspect
import math
import re
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from fenceless.safety.base import Observation, Safeguard, SafeguardConfig, SafeguardContext
from fenceless.safety.decision import Decision, fault_reason
from fenceless.safety.errors import SafetyError
from fenceless.safety.perception.foreground import Perception
from fenceless.safety.policy.observation import (
    DEFAULT_PATH_HORIZONS_S,
    ObservationLayout,
    check_horizons,
)
from fenceless.safety.robot import PlannedPathView, RobotState

POLICY_PREFIX = "policy:"
"""A safeguard name starting with this is a policy spec."""

POLICY_FAULT = fault_reason("policy")
"""The reason of a decision the policy could not make (its exception or a bad output)."""

SPEC_FORM = "policy:package.module:name"

_SPEC = re.compile(r"policy:([A-Za-z_]\w*(?:\.[A-Za-z_]\w*)*):([A-Za-z_]\w*)")


@dataclass(frozen=True)
class PolicyConfig(SafeguardConfig):
    """Settings of a policy safeguard.

    Attributes:
        path_horizons_s: look-ahead times of the observation's path view [s] (the
            environment's ``path_horizons_s``; a trained policy needs the ones it was trained
            with).

    The base's ``stale_after_s`` is not used: the policy sees each reading's age
    (``S/age_s``) and decides itself what is too old.
    """

    path_horizons_s: tuple[float, ...] = DEFAULT_PATH_HORIZONS_S

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "path_horizons_s", check_horizons(self.path_horizons_s))


class PolicySafeguard(Safeguard[PolicyConfig]):
    """A policy as a safeguard (see the module docstring); one subclass per spec
    (:func:`policy_safeguard_class`), never registered."""

    name = "policy"
    config_class = PolicyConfig
    target: ClassVar[Any] = None

    def __init__(self, config: PolicyConfig, context: SafeguardContext) -> None:
        super().__init__(config, context)
        if context.n_joints is None:
            raise SafetyError(
                f"safeguard {self.name!r}: the context gives no joint count (n_joints); "
                "expected a cell that tells it"
            )
        self.layout = ObservationLayout(
            tuple(context.sensors), context.n_joints, config.path_horizons_s
        )
        target = type(self).target
        self.policy: Any = target() if inspect.isclass(target) else target
        reset = getattr(self.policy, "reset", None)
        if callable(reset):
            _call_reset(reset, context)

    def sensor_names(self) -> tuple[str, ...]:
        """Every sensor of the layout (the observation holds them all)."""
        return tuple(s.name for s in self.context.sensors)

    def update(self, observation: Observation) -> Decision:
        """The policy's override on :meth:`ObservationLayout.build`'s arrays (fail safe)."""
        arrays = self.layout.build(observation)
        try:
            out = self.policy(arrays)
        except Exception as exc:  # the policy is foreign code: any failure stops the robot
            return Decision(0.0, POLICY_FAULT, {"policy_error": f"exception:{type(exc).__name__}"})
        return policy_decision(out)

    def decide(
        self, t: float, seen: Perception, robot: RobotState, path: PlannedPathView
    ) -> Decision:
        """A policy decides on the raw observation (:meth:`update`), not on a Perception:
        called without one, it stops the robot."""
        return Decision(0.0, POLICY_FAULT, {"policy_error": "no_observation"})


def policy_decision(out: object) -> Decision:
    """The decision for a policy's output: the override if it is one number in [0, 1], else a
    stop with the reason :data:`POLICY_FAULT` (see the module docstring)."""
    try:
        arr = np.asarray(out, dtype=float)
    except (TypeError, ValueError):
        return Decision(0.0, POLICY_FAULT, {"policy_error": "not_a_number"})
    if arr.size != 1:
        return Decision(0.0, POLICY_FAULT, {"policy_error": "not_a_number"})
    v = float(arr.reshape(()))
    if not math.isfinite(v):
        return Decision(0.0, POLICY_FAULT, {"policy_error": "nan"})
    if not 0.0 <= v <= 1.0:
        return Decision(0.0, POLICY_FAULT, {"policy_error": "out_of_range", "policy_output": v})
    return Decision(v, "policy", {"policy_output": v})


def _call_reset(reset: Any, context: SafeguardContext) -> None:
    """``reset(context)`` if it takes an argument, else ``reset()``."""
    try:
        params = inspect.signature(reset).parameters.values()
    except (TypeError, ValueError):  # a builtin without a signature
        reset()
        return
    positional = [
        p
        for p in params
        if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD, p.VAR_POSITIONAL)
    ]
    if positional:
        reset(context)
    else:
        reset()


_CLASSES: dict[str, type[PolicySafeguard]] = {}


def policy_safeguard_class(spec: str) -> type[PolicySafeguard]:
    """The safeguard class of the policy ``spec`` (``policy:package.module:name``), made once
    per process (the module imported, the attribute checked).

    Raises:
        SafetyError: a malformed spec, a module that cannot be imported (its error named), a
            missing attribute, or one that is not callable.
    """
    cls = _CLASSES.get(spec)
    if cls is not None:
        return cls
    m = _SPEC.fullmatch(spec)
    if m is None:
        raise SafetyError(
            f"safeguard {spec!r}: expected {SPEC_FORM} (a module on the Python path and a "
            "callable in it)"
        )
    module_name, attr = m.groups()
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:  # the user's module: any import failure is the spec's error
        detail = " ".join(str(exc).split())
        raise SafetyError(
            f"safeguard {spec!r}: cannot import module {module_name!r} "
            f"({type(exc).__name__}: {detail}); expected a module on the Python path "
            "(e.g. PYTHONPATH=folder)"
        ) from None
    target = getattr(module, attr, None)
    if target is None:
        raise SafetyError(f"safeguard {spec!r}: module {module_name!r} has no {attr!r}")
    if not callable(target):
        raise SafetyError(
            f"safeguard {spec!r}: {module_name}.{attr} is a {type(target).__name__}; expected "
            "a function, a class or an object with __call__"
        )
    cls = type(
        f"PolicySafeguard[{module_name}:{attr}]",
        (PolicySafeguard,),
        {"name": spec, "target": target, "__module__": __name__},
    )
    _CLASSES[spec] = cls
    return cls
