"""A policy as a safeguard (fenceless.safety.policy.safeguard): resolved by name without a
registered class, fed the policy observation, fail safe on anything but one number in [0, 1]."""

from __future__ import annotations

import dataclasses
from types import MappingProxyType

import pytest

from fenceless.safety.base import Observation, SafeguardContext
from fenceless.safety.errors import SafetyError
from fenceless.safety.policy.safeguard import POLICY_FAULT, PolicySafeguard
from fenceless.safety.registry import SAFEGUARDS, make_safeguard, safeguard_class
from tests.conftest import ScaraPath, readings_of, scara_state
from tests.gym import toy_policies

SPEC = "policy:tests.gym.toy_policies:"


@pytest.fixture(scope="module")
def context(scanner_context: SafeguardContext) -> SafeguardContext:
    """The synthetic scanner cell with the test SCARA's four joints."""
    return dataclasses.replace(scanner_context, n_joints=4)


def _observation(context: SafeguardContext, t: float = 0.5) -> Observation:
    readings = readings_of(list(context.sensors), t, [])
    return Observation(t, MappingProxyType(readings), scara_state(t), ScaraPath())


def test_a_policy_name_resolves_without_registering_a_class(context) -> None:
    """policy:module:name gives a PolicySafeguard subclass named by the spec; SAFEGUARDS is
    unchanged and the same spec gives the same class."""
    before = dict(SAFEGUARDS)
    cls = safeguard_class(SPEC + "full_speed")
    assert issubclass(cls, PolicySafeguard) and cls.name == SPEC + "full_speed"
    assert safeguard_class(SPEC + "full_speed") is cls
    assert before == SAFEGUARDS
    g = make_safeguard(SPEC + "full_speed", context)
    assert g.sensor_names() == tuple(s.name for s in context.sensors)
    d = g.update(_observation(context))
    assert (d.override, d.reason) == (1.0, "policy")


def test_an_array_of_one_value_is_an_override(context) -> None:
    """A stable-baselines3 action (array of shape (1,)) is taken as the override."""
    d = make_safeguard(SPEC + "half_speed", context).update(_observation(context))
    assert d.override == 0.5 and not d.is_fault


@pytest.mark.parametrize(
    ("name", "error"),
    [
        ("broken", "exception:KeyError"),
        ("nan_out", "nan"),
        ("too_fast", "out_of_range"),
        ("two_values", "not_a_number"),
    ],
)
def test_a_failing_policy_stops_the_robot_with_the_reason(context, name, error) -> None:
    """An exception, NaN, a value above 1 or more than one number -> override 0,
    fault:policy, the cause in info."""
    d = make_safeguard(SPEC + name, context).update(_observation(context))
    assert d.override == 0.0 and d.reason == POLICY_FAULT and d.is_fault
    assert d.info["policy_error"] == error


def test_a_class_is_made_per_safeguard_and_reset_with_the_context(context) -> None:
    """A class target: one instance per safeguard, reset(context) once, fed the arrays of the
    policy observation."""
    toy_policies.Recording.instances.clear()
    a = make_safeguard(SPEC + "Recording", context)
    b = make_safeguard(SPEC + "Recording", context)
    pa, pb = toy_policies.Recording.instances
    assert (a.policy, b.policy) == (pa, pb) and pa is not pb  # type: ignore[attr-defined]
    assert pa.context is context and pa.resets == 1
    a.update(_observation(context))
    (obs,) = pa.observations
    assert set(obs) == {f.key for f in a.layout.fields()}  # type: ignore[attr-defined]
    assert obs["robot/valid"][0] == 1.0


@pytest.mark.parametrize(
    ("spec", "needle"),
    [
        ("policy:nowhere_at_all:act", "cannot import module 'nowhere_at_all'"),
        ("policy:tests.gym.toy_policies:missing", "has no 'missing'"),
        ("policy:tests.gym.toy_policies:NOT_CALLABLE", "expected a function"),
        ("policy:no colon", "expected policy:package.module:name"),
    ],
)
def test_a_policy_that_cannot_be_loaded_is_a_safety_error_naming_the_spec(spec, needle) -> None:
    """Unimportable module, missing or non-callable attribute, malformed spec."""
    with pytest.raises(SafetyError, match=needle) as info:
        safeguard_class(spec)
    assert repr(spec) in str(info.value)


def test_a_context_without_a_joint_count_is_refused(scanner_context) -> None:
    """The observation's shapes need the joint count: a context without it is an error."""
    with pytest.raises(SafetyError, match="n_joints"):
        make_safeguard(SPEC + "full_speed", scanner_context)


def test_an_unknown_plain_name_still_lists_the_choices() -> None:
    """A name that is not a policy spec is unknown, with the choices and the policy form."""
    with pytest.raises(SafetyError, match=r"'fence'.*none, predictive.*policy:package"):
        safeguard_class("fence")
