"""Power and force limiting (PFL) as a floor under speed and separation monitoring.

ISO/TS 15066:2016 lets speed and separation monitoring (clause 5.5.4) be combined with power and
force limiting (clause 5.5.5): where a contact cannot be excluded, the robot may keep moving at
a speed at which a contact with the body region it could hit stays within that region's
Annex A limit. (Clause numbers as summarised in the project's research note; the TS text itself
was not read, see :mod:`fenceless.safety.body_model`.) A safeguard with ``pfl = true`` never
slows a separation or prediction slow-down below :func:`pfl_floor`'s override; faults, a person
lost from view and invalid data still stop the robot.

**The floor.** At override s every robot point moves at most ``s V`` (V: the largest speed of any
robot point on the nominal path, every link capsule included) and the robot's kinetic energy is
``s² T`` (T: its largest kinetic energy on the nominal path at τ̇ = 1, from the URDF's
inertias; both scale with τ̇ because the path is timed). For a contact at a point moving at v
along the push direction n, Annex A's two-body model takes the energy ``½ μ v_n²`` with
``μ = (1/m_H + 1/m_R(n))⁻¹``. Two bounds hold for every point and every direction:
``m_H v_n² <= m_H s² V²``, and ``m_R(n) v_n² <= 2 s² T`` (the effective mass along n is the least
kinetic energy of any joint motion giving that point a unit speed along n, and the actual motion
is one such motion). μ v² grows with both terms, so the contact is within the limit F²/k
whenever ``s <= v_perm(m_eq) / V`` with the **equivalent robot mass** ``m_eq = 2 T / V²``:
the override floor is :meth:`~fenceless.safety.body_model.BodyRegion.permissible_speed_mps` of
the most restrictive reachable region at m_eq, divided by V. This is conservative against the
per-point judgement of :mod:`fenceless.cell.truth.contact_judge` in two ways: the fastest point
is paired with the robot's whole kinetic energy (on the SCARA m_eq = 2 x 10.06 J / 1.977² m²/s²
= 5.15 kg against a 110 kg robot), and V is the fastest point anywhere on the path. By how
much, on the SCARA: the floor 0.2097 against 0.2198 from each point's own effective mass and
speed (801 samples of the nominal path, 5 points on each capsule axis, pushed along their
velocity; the chest binds at a point of arm 2 of 8.2 kg moving at 1.54 m/s): 4.6 % lower.
Unknown T: m_eq = inf (μ = m_H, the body region's own mass: the most conservative).

**Where it is not conservative** (stated with the floor): only the URDF's link inertias enter T
(the motors' reflected rotor inertias and a payload not in the URDF are missing, as in
:mod:`fenceless.cell.robot.effective_mass`), so m_eq is low and the floor high by at most
``sqrt(1 + m_H/m_eq)`` against the true one; pressure limits (Table A.2's N/cm² with the contact
area) are not applied (a sharp edge binds first); the robot settles at the floor only after it
has decelerated from a higher command (a contact during that deceleration is faster); and the
robot is assumed to stop on contact (a PFL robot's force monitoring), which the cell's robot
does not model: it keeps pushing at the floor speed.

**Which body regions** (:mod:`fenceless.safety.pfl.regions`): those whose height band on an
upright worker meets the robot links' height band over the nominal path; the face or the
skull among them gives floor 0 (no PFL): a contact there is never allowed.

**Clamping** (``clamping = True``, the default of the safeguards' ``pfl_clamping``): the
quasi-static force (Table A.2) for every region, since a robot working over a table or feeders
can catch a hand, an arm or the torso against them; ``False`` uses the transient force (2x,
Table A.2 footnote c), for a cell with nothing to be caught against.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from fenceless.safety.body_model import BODY_REGIONS
from fenceless.safety.errors import SafetyError
from fenceless.safety.pfl.regions import STATURE_RANGE_M, reachable_regions

if TYPE_CHECKING:
    from fenceless.safety.base import SafeguardContext


@dataclass(frozen=True)
class PflFloor:
    """The PFL floor of one robot (see the module docstring).

    Attributes:
        override: the override floor in [0, 1] (0: no PFL, a non-permissible region reachable).
        speed_mps: the largest robot point speed at that override [m/s] (``override * V``).
        region: the binding body region (None: the robot does not move).
        regions: the reachable regions considered.
        robot_mass_kg: the equivalent robot mass m_eq = 2 T / V² [kg] (inf: T unknown).
        clamping: quasi-static limits used.
    """

    override: float
    speed_mps: float
    region: str | None
    regions: tuple[str, ...]
    robot_mass_kg: float
    clamping: bool

    def summary(self) -> dict[str, object]:
        """Plain JSON-able values for ``summary.json`` (a safeguard's derived settings)."""
        m = self.robot_mass_kg
        return {
            "override": round(self.override, 6),
            "speed_mps": round(self.speed_mps, 6),
            "region": self.region,
            "regions": list(self.regions),
            "robot_mass_kg": None if math.isinf(m) else round(m, 6),
            "clamping": self.clamping,
        }


def pfl_floor(
    height_band_m: tuple[float, float] | None,
    point_speed_bound_mps: float,
    kinetic_energy_j: float | None,
    clamping: bool,
    stature_range_m: tuple[float, float] = STATURE_RANGE_M,
) -> PflFloor:
    """The override floor for a robot whose points move at most ``point_speed_bound_mps`` [m/s]
    (V) and whose kinetic energy is at most ``kinetic_energy_j`` [J] (T; None: unknown) at full
    override, with links in ``height_band_m`` [m] (None: unknown).

    Raises:
        SafetyError: V or T negative or not finite.
    """
    v = float(point_speed_bound_mps)
    if not (math.isfinite(v) and v >= 0.0):
        raise SafetyError(f"point_speed_bound_mps={v!r}, expected a finite speed >= 0 [m/s]")
    if kinetic_energy_j is not None and not (
        math.isfinite(kinetic_energy_j) and kinetic_energy_j >= 0.0
    ):
        raise SafetyError(f"kinetic_energy_j={kinetic_energy_j!r}, expected None or >= 0 [J]")
    regions = reachable_regions(height_band_m, stature_range_m)
    if kinetic_energy_j is None or v == 0.0:
        m_eq = math.inf
    else:
        m_eq = 2.0 * kinetic_energy_j / (v * v) if kinetic_energy_j > 0.0 else 0.0
    if v == 0.0 or m_eq == 0.0:
        return PflFloor(0.0, 0.0, None, regions, m_eq, clamping)
    banned = [n for n in regions if BODY_REGIONS[n].transient_force_n is None]
    if banned:
        # The face or the skull can be hit: a contact there is never allowed, so no floor.
        return PflFloor(0.0, 0.0, banned[0], regions, m_eq, clamping)
    speeds = {n: BODY_REGIONS[n].permissible_speed_mps(m_eq, clamping) for n in regions}
    region = min(speeds, key=lambda n: speeds[n])
    override = min(1.0, speeds[region] / v)
    return PflFloor(override, override * v, region, regions, m_eq, clamping)


def context_floor(context: SafeguardContext, clamping: bool) -> PflFloor:
    """The floor of the robot a safeguard is told about: V = the stopping behaviour's
    ``max_point_speed``, T and the links' height band from the context."""
    return pfl_floor(
        context.robot_height_band_m,
        context.stopping.max_point_speed,
        context.robot_kinetic_energy_j,
        clamping,
    )
