"""The PFL floor: ISO/TS 15066 Table A.2/A.3 limits turned into an override floor."""

from __future__ import annotations

import math

import pytest

from fenceless.safety.errors import SafetyError
from fenceless.safety.pfl.floor import pfl_floor

SCARA_BAND = (0.727, 1.235)
"""The SCARA's link capsules over its nominal path, rounded [m] (cell/robot/timed_program)."""


def test_the_floor_is_the_quasi_static_chest_speed_at_the_equivalent_mass_by_hand() -> None:
    """V = 2 m/s, T = 10 J: m_eq = 2 T / V² = 5 kg; the chest (Table A.2: 140 N quasi-static;
    Table A.3: K = 25 N/mm, m_H = 40 kg) binds: μ = 40·5/45 kg, v = 140 / sqrt(μ·25000)
    = 0.42 m/s, override 0.42 / 2 = 0.21."""
    f = pfl_floor(SCARA_BAND, 2.0, 10.0, clamping=True)
    assert f.region == "chest"
    assert f.robot_mass_kg == pytest.approx(5.0)
    assert f.speed_mps == pytest.approx(0.42, rel=1e-12)
    assert f.override == pytest.approx(0.21, rel=1e-12)


def test_without_clamping_the_floor_is_the_transient_limit_twice_as_high() -> None:
    """Transient contact (Table A.2 footnote c: 2 x the quasi-static force): 280 N on the
    chest gives 0.84 m/s, override 0.42 (so swapping the two limits fails the test above)."""
    f = pfl_floor(SCARA_BAND, 2.0, 10.0, clamping=False)
    assert f.region == "chest"
    assert f.speed_mps == pytest.approx(0.84, rel=1e-12)
    assert f.override == pytest.approx(0.42, rel=1e-12)


def test_an_unknown_kinetic_energy_takes_the_body_regions_own_mass() -> None:
    """T unknown: m_R = inf, μ = m_H: the thigh (75 kg, 220 N, 50 N/mm) binds now, 220 /
    sqrt(75·50000) = 0.1136 m/s (the chest's 140 / sqrt(40·25000) = 0.14 m/s is above it)."""
    f = pfl_floor(SCARA_BAND, 2.0, None, clamping=True)
    assert math.isinf(f.robot_mass_kg) and f.region == "thigh"
    assert f.speed_mps == pytest.approx(220.0 / math.sqrt(75.0 * 50_000.0), rel=1e-12)
    assert f.speed_mps == pytest.approx(0.11361, abs=1e-5)
    assert f.override == pytest.approx(f.speed_mps / 2.0, rel=1e-12)


@pytest.mark.parametrize("clamping", [True, False])
def test_the_floor_is_zero_when_the_face_or_skull_can_be_hit(clamping: bool) -> None:
    """A short adult's face starts at 1.52 m x 1.50/1.75 = 1.303 m: links up to 1.31 m can
    hit it and the floor is 0 (no PFL), whether or not a head could be clamped; up to 1.30 m
    they cannot. Unknown link heights: every region, so 0."""
    assert pfl_floor((0.6, 1.31), 2.0, 10.0, clamping).override == 0.0
    assert pfl_floor((0.6, 1.31), 2.0, 10.0, clamping).region in ("face", "skull_forehead")
    assert pfl_floor((0.6, 1.30), 2.0, 10.0, clamping).override > 0.0
    assert pfl_floor(None, 2.0, 10.0, clamping).override == 0.0


def test_the_floor_is_at_most_one_and_zero_for_a_still_robot() -> None:
    """A slow robot's floor saturates at 1; V = 0 gives 0 (nothing to limit, no change)."""
    assert pfl_floor(SCARA_BAND, 0.01, 0.0001, True).override == 1.0
    assert pfl_floor(SCARA_BAND, 0.0, 10.0, True).override == 0.0


def test_bad_speed_or_energy_is_refused() -> None:
    """A negative or non-finite V or T raises SafetyError naming it."""
    with pytest.raises(SafetyError, match="point_speed_bound_mps"):
        pfl_floor(SCARA_BAND, math.nan, 10.0, True)
    with pytest.raises(SafetyError, match="kinetic_energy_j"):
        pfl_floor(SCARA_BAND, 2.0, -1.0, True)
