"""The body regions a robot's links can reach (heights of an upright worker, any stature)."""

from __future__ import annotations

from fenceless.safety.body_model import BODY_REGIONS
from fenceless.safety.pfl.regions import REGION_HEIGHTS_M, reachable_regions

SCARA_BAND = (0.727, 1.235)
"""The SCARA's link capsules over its nominal path, rounded [m] (cell/robot/timed_program)."""


def test_regions_are_those_whose_height_band_meets_the_links_at_any_stature() -> None:
    """The SCARA's 0.727-1.235 m meets thigh to chest and the arms; not the lower leg (its top
    at 0.50 m x 1.90/1.75 = 0.543 m), not the neck (1.46 m x 1.50/1.75 = 1.251 m)."""
    assert set(reachable_regions(SCARA_BAND)) == {
        "thigh",
        "pelvis",
        "abdomen",
        "chest",
        "back_shoulders",
        "upper_arm",
        "lower_arm",
        "hand",
    }
    assert "neck" in reachable_regions((0.7, 1.26))
    assert "lower_leg" in reachable_regions((0.54, 1.0))
    assert set(reachable_regions(None)) == set(BODY_REGIONS) == set(REGION_HEIGHTS_M)
