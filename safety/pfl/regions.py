"""Which ISO/TS 15066 body regions a robot can hit: the regions whose height band on an upright
worker meets the robot links' height band (for the PFL floor, :mod:`fenceless.safety.pfl.floor`).

The robot's band is the lowest and highest point of its link capsules (radii included) over the
nominal path (``SafeguardContext.robot_height_band_m``). The bands are the simulated worker's
(``urdf/worker/worker.urdf``, stature 1.75 m, and the judgement heights of
:mod:`fenceless.cell.truth.contact_judge`: :data:`REGION_HEIGHTS_M`), scaled to every stature in
:data:`STATURE_RANGE_M`; hands and arms count at any height (a hand reaches wherever the robot
is). The skull/forehead and the face admit no transient contact and their quasi-static force is
for a clamped head, so if either is reachable the floor is 0: no PFL. Unknown link heights:
every region, so the floor is 0. A person who bends over the work table, sits or kneels
presents the head at the links' heights: the option assumes a task where people stand upright,
which is what the simulated worker does; a risk assessment must confirm it for a real cell.
"""

from __future__ import annotations

import math

from fenceless.safety.body_model import BODY_REGIONS

WORKER_STATURE_M = 1.75
"""The simulated worker's stature [m] (``urdf/worker/worker.urdf``: head box top at 1.75 m)."""

STATURE_RANGE_M = (1.50, 1.90)
"""Statures the floor covers [m]: the worker's bands are scaled to each. A round range around
roughly the 5th-percentile woman to the 95th-percentile man of adult anthropometric tables
(engineering judgement, not a cited table: check it against ISO 7250 / DIN 33402-2 data for
the cell's population)."""

_ANY = (0.0, math.inf)

REGION_HEIGHTS_M: dict[str, tuple[float, float]] = {
    # The 1.75 m worker's boxes (urdf/worker/worker.urdf): legs 0-0.88 m, torso 0.88-1.46 m,
    # neck 1.46-1.5225 m, head 1.5225-1.75 m; the splits are contact_judge's (KNEE_HEIGHT_M
    # 0.50, PELVIS_TOP_M 1.00, ABDOMEN_TOP_M 1.15, NECK_TOP_M 1.52: the face from 1.52 m).
    "lower_leg": (0.0, 0.50),
    "thigh": (0.50, 0.88),
    "pelvis": (0.88, 1.00),
    "abdomen": (1.00, 1.15),
    "chest": (1.15, 1.46),
    "back_shoulders": (1.15, 1.46),
    "neck": (1.46, 1.52),
    "face": (1.52, 1.75),
    "skull_forehead": (1.52, 1.75),
    "upper_arm": _ANY,
    "lower_arm": _ANY,
    "hand": _ANY,
}
"""Height band [m] of each ISO/TS 15066 body region on the upright 1.75 m worker."""


def reachable_regions(
    height_band_m: tuple[float, float] | None,
    stature_range_m: tuple[float, float] = STATURE_RANGE_M,
) -> tuple[str, ...]:
    """The body regions whose band (:data:`REGION_HEIGHTS_M` scaled to any stature in
    ``stature_range_m``) meets the robot's ``height_band_m`` [m]; None: every region."""
    if height_band_m is None:
        return tuple(BODY_REGIONS)
    lo, hi = height_band_m
    f_lo, f_hi = (s / WORKER_STATURE_M for s in stature_range_m)
    return tuple(
        name for name, (a, b) in REGION_HEIGHTS_M.items() if a * f_lo <= hi and lo <= b * f_hi
    )
