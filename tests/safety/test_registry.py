"""The safeguard registry, make_safeguard, the shared update path and the ``none`` baseline."""

from __future__ import annotations

import importlib
import inspect
import json
import math
import pkgutil
from dataclasses import dataclass

import numpy as np
import pytest

import fenceless.safety.safeguards as safeguards_package
from fenceless.safety.base import Observation, Safeguard, SafeguardConfig, SafeguardContext
from fenceless.safety.decision import Decision
from fenceless.safety.errors import SafetyError
from fenceless.safety.perception.foreground import (
    FAULT_KINDS,
    Perception,
    column_points,
    oracle_perception,
)
from fenceless.safety.registry import (
    SAFEGUARDS,
    make_safeguard,
    register_safeguard,
    safeguard_names,
    settings_fields,
    unregister_safeguard,
)
from fenceless.safety.safeguards.none import NoneSafeguard
from fenceless.safety.safeguards.predictive_zones import PredictiveZonesSafeguard
from fenceless.safety.safeguards.ssm import SsmConfig, SsmSafeguard
from fenceless.safety.safeguards.zones import ZonesSafeguard
from fenceless.safety.sensing import SensorReading, SensorSpec


def _ultrasonic(name: str, x: float, y: float) -> SensorSpec:
    a = math.atan2(-y, 1.0 - x) + np.radians(np.linspace(-15.0, 15.0, 7))
    return SensorSpec(
        name=name,
        kind="ultrasonic",
        position_in_world=np.array([x, y, 1.0]),
        ray_directions_in_world=np.stack([np.cos(a), np.sin(a), np.zeros(7)], axis=1),
        min_range=0.2,
        max_range=7.0,
        rate_hz=20.0,
        nearest_echo=True,
    )


@pytest.fixture
def mixed_context(scanner_pair, stopping, scan_background) -> SafeguardContext:
    """Scanners and two ultrasonic rangers (nothing in their beams): every built-in can run."""
    us = [_ultrasonic("us_a", 4.0, 0.6), _ultrasonic("us_b", 4.0, -0.6)]
    bg = {**scan_background(scanner_pair), "us_a": np.array([np.inf]), "us_b": np.array([np.inf])}
    return SafeguardContext(
        [*scanner_pair, *us], stopping, bg, envelope_radius_m=0.6, cycle_time_s=0.01
    )


def test_every_module_of_the_safeguards_package_registers_its_safeguard() -> None:
    """Built-ins are discovered from safety/safeguards/: every safeguard class a module of the
    package defines is registered, one per module (a module may hold only settings, like
    predictive_config)."""
    modules = {
        f"fenceless.safety.safeguards.{m.name}"
        for m in pkgutil.iter_modules(safeguards_package.__path__)
    }
    defined = {
        obj
        for mod in modules
        for obj in vars(importlib.import_module(mod)).values()
        if isinstance(obj, type)
        and issubclass(obj, Safeguard)
        and obj.__module__ == mod
        and not inspect.isabstract(obj)
    }
    builtin = {name: cls for name, cls in SAFEGUARDS.items() if cls.__module__ in modules}
    assert set(builtin.values()) == defined
    owners = [cls.__module__ for cls in builtin.values()]
    assert len(owners) == len(set(owners))  # one per module
    assert {"none", "zones", "ssm", "predictive", "predictive_zones"} <= set(builtin)
    assert all(cls.name == name for name, cls in SAFEGUARDS.items())
    assert safeguard_names() == sorted(SAFEGUARDS)


@pytest.mark.parametrize("name", ["none", "zones", "ssm", "predictive", "predictive_zones"])
def test_every_built_in_safeguard_runs_full_speed_in_an_empty_cell(
    name: str, mixed_context, scan_readings, robot_state, planned_path
) -> None:
    """Built by name with default settings, each gives s = 1 when nobody is there."""
    g = make_safeguard(name, mixed_context)
    readings = scan_readings(0.0)
    for us in ("us_a", "us_b"):
        readings[us] = SensorReading(us, 0.0, np.array([np.inf]))
    d = g.update(Observation(0.0, readings, robot_state(0.0), planned_path()))
    assert d.override == 1.0 and not d.is_fault
    json.dumps(g.settings(), allow_nan=False)
    assert g.settings()["name"] == name


def test_make_safeguard_builds_each_with_its_settings(scanner_context) -> None:
    """Settings go to the frozen config; the safeguard's settings() report them."""
    z = make_safeguard("zones", scanner_context, envelope_radius_m=0.6, restart_delay_s=2.0)
    assert isinstance(z, ZonesSafeguard) and z.config.restart_delay_s == 2.0
    s = make_safeguard("ssm", scanner_context, v_h_mps=2.0, scanners=["scan_a"])
    assert isinstance(s, SsmSafeguard) and s.config.scanners == ("scan_a",)
    assert s.filter.sensor_names == ("scan_a",)
    assert s.settings()["v_h_mps"] == 2.0
    n = make_safeguard("none", scanner_context)
    assert isinstance(n, NoneSafeguard)
    with pytest.raises(AttributeError):
        s.config.v_h_mps = 1.0  # type: ignore[misc]


def test_unknown_name_lists_the_valid_choices(scanner_context) -> None:
    """An unknown safeguard name raises SafetyError naming it and the choices."""
    with pytest.raises(
        SafetyError, match=r"'fence'.*none, predictive, predictive_zones, reach_ssm, ssm, zones"
    ):
        make_safeguard("fence", scanner_context)
    with pytest.raises(SafetyError, match="'fence'"):
        settings_fields("fence")


def test_unknown_setting_or_bad_value_is_a_safety_error(scanner_context) -> None:
    """A misspelt setting lists the valid ones; a value of the wrong type is a SafetyError too."""
    with pytest.raises(SafetyError, match=r"unknown setting.*'restart_dealy_s'.*restart_delay_s"):
        make_safeguard("zones", scanner_context, envelope_radius_m=0.6, restart_dealy_s=1.0)
    with pytest.raises(SafetyError, match="restart_delay_s"):
        make_safeguard("zones", scanner_context, envelope_radius_m=0.6, restart_delay_s="soon")
    assert "restart_delay_s" in settings_fields("zones")
    assert "envelope_radius_m" in settings_fields("zones")


def test_a_safeguard_refuses_another_safeguards_config(scanner_context) -> None:
    """The config's class is checked: zones with an SsmConfig is refused."""
    with pytest.raises(SafetyError, match=r"'zones' takes a ZonesConfig, got SsmConfig"):
        ZonesSafeguard(SsmConfig(), scanner_context)  # type: ignore[arg-type]


def test_none_is_full_speed_whatever_it_sees(
    scanner_context, scan_readings, worker_legs, fault_readings, robot_state, planned_path
) -> None:
    """The baseline ignores sensors: s = 1 with a worker on the arm or with broken readings."""
    g = make_safeguard("none", scanner_context)
    robot = robot_state(0.0)
    d = g.update(Observation(0.0, scan_readings(0.0, worker_legs(0.4, 0.0)), robot, planned_path()))
    assert d.override == 1.0
    for kind in FAULT_KINDS:
        assert (
            g.update(Observation(0.0, fault_readings(kind, 0.0), robot, planned_path())).override
            == 1.0
        )
    assert g.update(Observation(0.0, {}, robot, planned_path())).override == 1.0


@dataclass(frozen=True, kw_only=True)
class _HalfConfig(SafeguardConfig):
    """A toy config with a required setting."""

    factor: float


class _Half(Safeguard[_HalfConfig]):
    """A toy safeguard: s = factor, always."""

    name = "half_test"
    config_class = _HalfConfig

    def decide(self, t: float, seen: Perception, robot, path) -> Decision:
        return Decision(self.config.factor, "half", {"factor": self.config.factor})


def test_register_safeguard_adds_a_name_and_refuses_a_clash(
    scanner_context, robot_state, planned_path
) -> None:
    """A new safeguard becomes buildable by name; a second class under a taken name is refused;
    unregistering removes it."""

    class Clash(_Half):
        name = "zones"

    class Nameless(_Half):
        name = "base"

    try:
        assert register_safeguard(_Half) is _Half
        assert register_safeguard(_Half) is _Half  # the same class again is fine
        assert "half_test" in safeguard_names()
        with pytest.raises(SafetyError, match=r"required setting.*'factor'"):
            make_safeguard("half_test", scanner_context)
        g = make_safeguard("half_test", scanner_context, factor=0.5)
        d = g.update(Observation(0.0, {}, robot_state(0.0), planned_path()))
        assert d.override == 0.5 and d.info["factor"] == 0.5
        with pytest.raises(SafetyError, match="already registered"):
            register_safeguard(Clash)
        with pytest.raises(SafetyError, match="no name of its own"):
            register_safeguard(Nameless)
    finally:
        unregister_safeguard("half_test")
    assert "half_test" not in SAFEGUARDS
    assert SAFEGUARDS["zones"] is ZonesSafeguard
    unregister_safeguard("half_test")  # unregistering twice is harmless


def test_update_checks_the_readings_before_decide_sees_them(
    scanner_context, fault_readings, robot_state, planned_path
) -> None:
    """The shared update path: a faulty reading reaches decide() as a Perception fault."""
    seen: list[Perception] = []

    class Spy(SsmSafeguard):
        def decide(self, t, perception, robot, path):  # type: ignore[override]
            seen.append(perception)
            return super().decide(t, perception, robot, path)

    g = Spy(SsmConfig(), scanner_context)
    d = g.update(Observation(0.0, fault_readings("nan", 0.0), robot_state(0.0), planned_path()))
    assert d.reason == "fault:nan"
    assert [f.kind for f in seen[0].faults] == ["nan"]
    assert seen[0].sensor_names == ("scan_a", "scan_b")


def test_safeguard_context_is_frozen_and_finds_sensors_by_name(
    scanner_pair, stopping, scan_background
) -> None:
    """The context copies its inputs read-only and names the valid sensors on a miss."""
    bg = scan_background(scanner_pair)
    ctx = SafeguardContext(scanner_pair, stopping, bg)
    assert ctx.sensor("scan_b") is scanner_pair[1]
    assert ctx.cycle_time_s is None  # unknown unless the cell gives it
    with pytest.raises(SafetyError, match=r"unknown sensor 'x'.*'scan_a', 'scan_b'"):
        ctx.sensor("x")
    with pytest.raises(TypeError):
        ctx.background["scan_a"] = np.zeros(541)  # type: ignore[index]
    bg["extra"] = np.zeros(1)
    assert "extra" not in ctx.background
    with pytest.raises(SafetyError, match="envelope_radius_m"):
        SafeguardContext(scanner_pair, stopping, envelope_radius_m=0.0)
    with pytest.raises(SafetyError, match="axis_xy_m"):
        SafeguardContext(scanner_pair, stopping, axis_xy_m=(0.0, math.nan))
    for bad in (0.0, -0.01, math.nan, math.inf):
        with pytest.raises(SafetyError, match="cycle_time_s"):
            SafeguardContext(scanner_pair, stopping, cycle_time_s=bad)


def test_layered_settings_take_a_mapping_or_dotted_keys(mixed_context) -> None:
    """A setting that is itself a config (a layer) takes a mapping or dotted keys, both merged;
    an unknown sub-setting or sub-settings of a plain setting are refused by name."""
    g = make_safeguard(
        "predictive_zones",
        mixed_context,
        predictive={"alpha": 10.0},
        **{"zones.restart_delay_s": 2.0, "predictive.horizon_s": 1.5},
    )
    assert isinstance(g, PredictiveZonesSafeguard)
    assert g.config.predictive.alpha == 10.0 and g.config.predictive.horizon_s == 1.5
    assert g.zones.config.restart_delay_s == 2.0 and g.predictive.config.alpha == 10.0
    with pytest.raises(SafetyError, match=r"'predictive_zones.zones'.*unknown setting.*'nope'"):
        make_safeguard("predictive_zones", mixed_context, **{"zones.nope": 1})
    with pytest.raises(SafetyError, match=r"setting 'use_slow_field' has no sub-settings"):
        make_safeguard("predictive_zones", mixed_context, **{"use_slow_field.x": 1})


def test_the_layered_safeguard_lets_the_protective_field_stop_win(
    mixed_context, robot_state, planned_path
) -> None:
    """predictive_zones applies min(predictive, zones stopped ? 0 : 1): a worker in the
    protective field far from the arm stops the robot (zones' reason, both reasons in info); a
    worker beyond every field leaves the predictive layer's override."""
    g = make_safeguard("predictive_zones", mixed_context)
    assert set(g.sensor_names()) == {"scan_a", "scan_b", "us_a", "us_b"}
    robot, path = robot_state(0.0), planned_path()
    r_p = g.zones.radii_m["protective"]
    inside = oracle_perception(0.0, column_points((-(r_p - 0.2), 0.0), 0.15, 1.0))
    d = g.decide(0.0, inside, robot, path)
    assert d.override == 0.0 and d.reason == "protective_field"
    assert d.info["zones_reason"] == "protective_field" and "predictive_reason" in d.info
    assert any(k.startswith("predictive.") for k in d.info)
    g = make_safeguard("predictive_zones", mixed_context)
    far = oracle_perception(
        0.0, column_points((-(g.zones.radii_m["warning"] + 1.0), 0.0), 0.15, 1.0)
    )
    d = g.decide(0.0, far, robot, path)
    p = make_safeguard("predictive", mixed_context).decide(0.0, far, robot, path)
    assert d.override == p.override and d.reason == p.reason == d.info["predictive_reason"]
