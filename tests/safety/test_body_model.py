"""The ISO/TS 15066 Annex A body model (fenceless.safety.body_model): table values and the
permissible-speed formula."""

from __future__ import annotations

import math

import pytest

from fenceless.safety.body_model import BODY_REGIONS, reduced_mass_kg, region
from fenceless.safety.errors import SafetyError


@pytest.mark.parametrize(
    ("name", "force_n", "k_n_per_mm", "m_kg"),
    [  # spot checks against the research note's Table A.2 / A.3 transcription
        ("hand", 140, 75, 0.6),
        ("lower_arm", 160, 40, 2.0),
        ("chest", 140, 25, 40),
        ("lower_leg", 130, 60, 75),
        ("face", 65, 75, 4.4),
    ],
)
def test_table_values_match_the_transcribed_tables(name, force_n, k_n_per_mm, m_kg):
    """Quasi-static force, K (stored in N/m) and m_H are Tables A.2 / A.3's."""
    r = BODY_REGIONS[name]
    assert (r.quasi_static_force_n, r.spring_constant_n_per_m, r.mass_kg) == (
        force_n,
        k_n_per_mm * 1e3,
        m_kg,
    )


def test_transient_is_twice_quasi_static_and_absent_for_the_head():
    """Transient force = 2 x quasi-static; skull and face admit no transient contact (v = 0)."""
    assert BODY_REGIONS["thigh"].transient_force_n == 440.0
    for name in ("skull_forehead", "face"):
        assert BODY_REGIONS[name].transient_force_n is None
        assert BODY_REGIONS[name].permissible_speed_mps(10.0, clamping=False) == 0.0
        assert BODY_REGIONS[name].permissible_speed_mps(10.0, clamping=True) > 0.0


def test_worked_example_chest_against_a_10_kg_robot():
    """Chest, m_R = 10 kg: μ = 8 kg, v = 280 / sqrt(8 x 25000) = 0.626 m/s transient, half
    that clamped (the research note's table)."""
    chest = region("chest")
    assert reduced_mass_kg(40.0, 10.0) == pytest.approx(8.0)
    assert chest.permissible_speed_mps(10.0, clamping=False) == pytest.approx(0.6261, abs=1e-4)
    assert chest.permissible_speed_mps(10.0, clamping=True) == pytest.approx(0.3130, abs=1e-4)
    # an independent implementation's figure: 500 kg robot, chest 140 N -> 0.1455 m/s
    assert chest.permissible_speed_mps(500.0, clamping=True) == pytest.approx(0.1455, abs=1e-4)


def test_a_fixed_robot_part_leaves_the_body_mass_alone():
    """m_R = inf: μ = m_H."""
    assert reduced_mass_kg(0.6, math.inf) == 0.6


def test_bad_masses_and_unknown_regions_are_refused():
    """A mass <= 0 or an unknown region name raises SafetyError naming the value."""
    with pytest.raises(SafetyError, match="m_R=0"):
        reduced_mass_kg(1.0, 0.0)
    with pytest.raises(SafetyError, match="'elbow'"):
        region("elbow")
