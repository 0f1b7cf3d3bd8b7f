"""ISO/TS 15066:2016 Annex A body model: per body region, the permissible force and the
two-body model that turns it into a permissible relative speed (power and force limiting).

Pure data and formulas (no simulator): :mod:`fenceless.cell.truth.contact_judge` judges the
cell's contacts with it, and a safeguard may use it too.

**Sources.** The values of :data:`BODY_REGIONS` are ISO/TS 15066:2016 Table A.2 (maximum
permissible quasi-static force per body region, the lowest over the region's body areas) and
Table A.3 (effective spring constant K and effective mass m_H per region, for a 75 kg adult),
as transcribed in ``davideferrari95/blind_handover_controller``
``scripts/safety_controller.py`` at commit ``146ab01d0336134d094bc777d16ff2328918dea6``
(docstring of ``compute_PFL_vel_lim``), checked against ``KyleM73/human-robot-collision-RL``
``human_robot_collision_RL/script/config/collision_params.py`` at commit
``c5c8eba477b04ab4b0ff661fcf820a47b5ecc576`` (K and m_H) and further transcriptions listed in
the project's research note ``iso_ts_15066_body_model.md``. **The text of the TS itself was not
read**: the values are from independent public transcriptions that agree with each other; check
them against the standard (or ISO 10218-2:2025, which is said to carry Annex A over; not
verified) before relying on them.

**Transient contact** (the body region can recoil): the permissible force is twice the
quasi-static one (Table A.2, footnote c, as transcribed); for the skull/forehead and the face
the TS gives no transient value — transient contact there is not permissible, so the
permissible transient speed is 0. **Quasi-static contact** (clamping: the body part is caught
between the robot and something else) uses the quasi-static force.

**Formulas** (Annex A, clause A.3.2, as transcribed; equation numbers not verified): the energy
a region of spring constant k absorbs at force F is E = F²/(2k); the two-body system's relative
kinetic energy is E = ½ μ v²; with μ = (1/m_H + 1/m_R)⁻¹ the permissible relative speed is
``v_rel,max = F_max / sqrt(μ k)``. The TS's robot effective mass is m_R = M/2 + m_L (half the
moving mass plus the payload); the cell uses the robot's own inertias instead
(:meth:`fenceless.cell.robot.kinematics.Kinematics.effective_mass`). Pressure limits (Table A.2's
N/cm² with the contact area) are not applied: the robot's contact area is not modelled, so for
a sharp edge the pressure limit, which would bind first, is missed (stated where it matters:
a contact judged within the force limit may still exceed the pressure limit).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from fenceless.safety.errors import SafetyError


@dataclass(frozen=True)
class BodyRegion:
    """One body region of ISO/TS 15066:2016 Annex A.

    Attributes:
        name: the region's key in :data:`BODY_REGIONS`.
        quasi_static_force_n: Table A.2's maximum permissible quasi-static force [N].
        transient_force_n: the permissible transient force [N] (2 x quasi-static, Table A.2
            footnote c); None: transient contact is not permissible.
        spring_constant_n_per_m: Table A.3's effective spring constant K [N/m] (the table
            gives N/mm).
        mass_kg: Table A.3's effective mass m_H [kg].
    """

    name: str
    quasi_static_force_n: float
    transient_force_n: float | None
    spring_constant_n_per_m: float
    mass_kg: float

    def permissible_force_n(self, clamping: bool) -> float:
        """The permissible force [N]: quasi-static when clamped, else transient (0 where
        transient contact is not permissible)."""
        if clamping:
            return self.quasi_static_force_n
        return 0.0 if self.transient_force_n is None else self.transient_force_n

    def permissible_speed_mps(self, robot_mass_kg: float, clamping: bool) -> float:
        """The permissible relative speed [m/s] against a robot of effective mass
        ``robot_mass_kg`` [kg] (inf: a fixed part, the region's own mass alone)."""
        mu = reduced_mass_kg(self.mass_kg, robot_mass_kg)
        return self.permissible_force_n(clamping) / math.sqrt(mu * self.spring_constant_n_per_m)


def _region(name: str, force_n: float, k_n_per_mm: float, m_kg: float, transient: bool = True):
    return BodyRegion(name, force_n, 2.0 * force_n if transient else None, k_n_per_mm * 1e3, m_kg)


BODY_REGIONS: dict[str, BodyRegion] = {
    r.name: r
    for r in (
        # ISO/TS 15066:2016 Table A.2 (F, quasi-static [N]) and Table A.3 (K [N/mm], m_H [kg]),
        # transcribed in blind_handover_controller@146ab01 (see the module docstring).
        _region("skull_forehead", 130.0, 150.0, 4.4, transient=False),  # body areas 1, 2
        _region("face", 65.0, 75.0, 4.4, transient=False),  # 3
        _region("neck", 150.0, 50.0, 1.2),  # 4, 5
        _region("back_shoulders", 210.0, 35.0, 40.0),  # 6, 7
        _region("chest", 140.0, 25.0, 40.0),  # 8, 9
        _region("abdomen", 110.0, 10.0, 40.0),  # 10
        _region("pelvis", 180.0, 25.0, 40.0),  # 11
        _region("upper_arm", 150.0, 30.0, 3.0),  # 12, 13: upper arms and elbow joints
        _region("lower_arm", 160.0, 40.0, 2.0),  # 14-16: lower arms and wrist joints
        _region("hand", 140.0, 75.0, 0.6),  # 17-25: hands and fingers
        _region("thigh", 220.0, 50.0, 75.0),  # 26, 27: thighs and knees
        _region("lower_leg", 130.0, 60.0, 75.0),  # 28, 29
    )
}
"""The body regions of ISO/TS 15066:2016 Tables A.2 and A.3, by name."""


def reduced_mass_kg(body_mass_kg: float, robot_mass_kg: float) -> float:
    """The two-body reduced mass μ = (1/m_H + 1/m_R)⁻¹ [kg] (Annex A; ``robot_mass_kg`` inf:
    μ = m_H).

    Raises:
        SafetyError: a mass not > 0.
    """
    if not (body_mass_kg > 0.0 and robot_mass_kg > 0.0):
        raise SafetyError(
            f"masses m_H={body_mass_kg!r} kg, m_R={robot_mass_kg!r} kg: expected both > 0"
        )
    if math.isinf(robot_mass_kg):
        return float(body_mass_kg)
    return 1.0 / (1.0 / body_mass_kg + 1.0 / robot_mass_kg)


def region(name: str) -> BodyRegion:
    """The body region ``name``.

    Raises:
        SafetyError: an unknown region (the message lists the valid ones).
    """
    try:
        return BODY_REGIONS[name]
    except KeyError:
        raise SafetyError(f"body region {name!r}: expected one of {sorted(BODY_REGIONS)}") from None
