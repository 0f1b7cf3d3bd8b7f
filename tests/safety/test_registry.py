"""The safeguard registry, make_safeguard and the ``none`` baseline."""

from __future__ import annotations

import json
from collections.abc import Mapping

import pytest
from safety.ssm import SsmSafeguard
from safety.zones import ZonesSafeguard

from safety.base import (
    Decision,
    PlannedPathView,
    RobotState,
    Safeguard,
    SafeguardContext,
    SensorReading,
)
from safety.errors import ScenarioError
from safety.registry import SAFEGUARDS, NoneSafeguard, make_safeguard, register_safeguard
from tests.safety.test_perception import (
    StillPath,
    background_of,
    legs,
    readings_of,
    scanner_pair,
    scara_state,
    stopping,
)
from tests.safety.test_zones import FAULTS, _bad_readings


def context() -> SafeguardContext:
    sensors = scanner_pair()
    return SafeguardContext(sensors, stopping(), background_of(sensors))


def test_registry_maps_each_name_to_its_class() -> None:
    """none, zones and ssm are registered under their own names."""
    assert SAFEGUARDS["none"] is NoneSafeguard
    assert SAFEGUARDS["zones"] is ZonesSafeguard
    assert SAFEGUARDS["ssm"] is SsmSafeguard
    assert all(cls.name == name for name, cls in SAFEGUARDS.items())


def test_make_safeguard_builds_each_with_its_settings() -> None:
    """Settings go to the config; the safeguard's settings() are JSON-able."""
    z = make_safeguard("zones", context(), envelope_radius_m=0.6, restart_delay_s=2.0)
    assert isinstance(z, ZonesSafeguard) and z.cfg.restart_delay_s == 2.0
    s = make_safeguard("ssm", context(), v_h_mps=2.0, scanners=["scan_a"])
    assert isinstance(s, SsmSafeguard) and s.cfg.scanners == ("scan_a",)
    n = make_safeguard("none", context())
    for g in (z, s, n):
        json.dumps(g.settings(), allow_nan=False)


def test_unknown_name_lists_the_valid_choices() -> None:
    """An unknown safeguard name raises ScenarioError naming it and the choices."""
    with pytest.raises(ScenarioError, match=r"'fence'.*none, predictive, ssm, zones"):
        make_safeguard("fence", context())


def test_unknown_or_missing_setting_is_a_scenario_error() -> None:
    """A misspelt setting lists the valid ones; a missing required one is named."""
    with pytest.raises(ScenarioError, match=r"unknown setting.*'restart_dealy_s'.*restart_delay_s"):
        make_safeguard("zones", context(), envelope_radius_m=0.6, restart_dealy_s=1.0)
    with pytest.raises(ScenarioError, match=r"required setting.*envelope_radius_m"):
        make_safeguard("zones", context())


def test_none_is_full_speed_whatever_it_sees() -> None:
    """The baseline ignores sensors: s = 1 with a worker on the arm or with broken readings."""
    g = make_safeguard("none", context())
    robot = scara_state(0.0)
    d = g.update(0.0, readings_of(scanner_pair(), 0.0, legs(0.4, 0.0)), robot, StillPath(robot))
    assert d.override == 1.0
    for kind in FAULTS:
        assert g.update(0.0, _bad_readings(kind, 0.0), robot, StillPath(robot)).override == 1.0


def test_register_safeguard_adds_a_name_and_refuses_a_clash() -> None:
    """A new safeguard becomes buildable by name; a second class under a taken name is refused."""

    class Half(Safeguard):
        name = "half_test"

        def update(
            self,
            t: float,
            readings: Mapping[str, SensorReading],
            robot: RobotState,
            path: PlannedPathView,
        ) -> Decision:
            return Decision(0.5, "half")

    class Clash(Half):
        name = "zones"

    try:
        register_safeguard(Half)
        g = make_safeguard("half_test", context())
        robot = scara_state(0.0)
        assert g.update(0.0, {}, robot, StillPath(robot)).override == 0.5
        with pytest.raises(ScenarioError, match="already registered"):
            register_safeguard(Clash)
    finally:
        SAFEGUARDS.pop("half_test", None)
    assert SAFEGUARDS["zones"] is ZonesSafeguard
