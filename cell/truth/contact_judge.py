"""A robot-worker contact judged by the ISO/TS 15066 body model
(:mod:`fenceless.safety.body_model`): which body region was hit, how fast the robot point
moved toward it, the two-body reduced mass, whether the part was clamped, the permissible
speed and whether the contact exceeded it.

**Body region.** The worker URDF's links map to the TS's regions; where one link spans
several regions the contact point's height above the floor picks one (the worker stands on
the floor, the URDF's boxes: legs 0-0.88 m, torso 0.88-1.46 m, neck 1.46-1.52 m, head above):

* ``hand_*`` → hand; ``forearm_*`` → lower arm; ``upper_arm_*``, ``shoulder_*`` → upper arm;
* ``legs`` → lower leg below :data:`KNEE_HEIGHT_M`, thigh above;
* ``torso`` → pelvis below :data:`PELVIS_TOP_M`, abdomen below :data:`ABDOMEN_TOP_M`, chest
  above (the front; the back/shoulders region is less strict than the chest, 210 N vs 140 N,
  so the chest is taken for any side: conservative);
* ``head`` → neck below :data:`NECK_TOP_M`, face above (the face is stricter than the skull,
  65 N vs 130 N, and neither admits transient contact: conservative).

The heights are engineering judgement from a 1.75 m worker (knee height about 0.285 x stature
≈ 0.50 m); they are stated here, not taken from the TS.

**Relative speed.** The robot point's velocity (from the commanded joints) along the contact
normal into the body (PyBullet's ``contactNormalOnB`` points from the worker to the robot; its
opposite is the push direction), at least 0. The person's own motion is left out: a person
walking into a stopped arm is not a contact the robot's speed must be limited for (the TS
limits the robot's speed); this is a choice, and it makes a walk-in at 1.6 m/s count as 0.

**Effective mass.** μ = (1/m_H + 1/m_R)⁻¹ with m_H the region's (Table A.3) and m_R the robot's
effective mass at the contact point along the push direction, from the URDF's inertias
(:mod:`fenceless.cell.robot.effective_mass`; its caveat on rotor inertias applies).

**Clamping** (quasi-static limits apply): the touched worker link is also within
:data:`CLAMP_GAP_M` of a fixture, or of the floor, on the far side — the direction from the
contact to that surface lies within :data:`CLAMP_CONE_DEG` of the push direction (a hand pushed
down onto the table, a foot pushed down onto the floor; a leg pushed sideways while standing is
not clamped). Simplification: the person's own other body parts and the robot's other links do
not count as a clamping surface.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from fenceless.cell.sim.bullet import contact_points
from fenceless.safety.body_model import BodyRegion, reduced_mass_kg, region

KNEE_HEIGHT_M = 0.50
"""Below this height a leg contact is the lower leg, above it the thigh [m] (judgement)."""
PELVIS_TOP_M = 1.00
"""Below this height a torso contact is the pelvis [m] (judgement)."""
ABDOMEN_TOP_M = 1.15
"""Below this height (and above the pelvis) a torso contact is the abdomen [m] (judgement)."""
NECK_TOP_M = 1.52
"""Below this height a head-link contact is the neck (the URDF's neck box) [m]."""
CLAMP_GAP_M = 0.01
"""A body part this close to a fixture or the floor, on the far side, is clamped [m]."""
CLAMP_CONE_DEG = 60.0
"""The far side: within this angle of the push direction [°]."""


class ContactKinematics(Protocol):
    """The robot's point velocity and effective mass from the commanded joints."""

    def point_velocity(
        self, q: np.ndarray, qd: np.ndarray, link: str, point_in_world: Sequence[float]
    ) -> np.ndarray: ...

    def effective_mass(
        self,
        q: np.ndarray,
        link: str,
        point_in_world: Sequence[float],
        direction: Sequence[float] | np.ndarray,
    ) -> float: ...


@dataclass(frozen=True)
class ContactJudgement:
    """One contact point judged by the body model (the module docstring says how).

    Attributes:
        body_region: the TS's body region (:data:`fenceless.safety.body_model.BODY_REGIONS`).
        relative_speed_mps: the robot point's speed toward the body [m/s].
        robot_mass_kg: the robot's effective mass at the point along the push [kg] (inf: a
            fixed link).
        effective_mass_kg: the two-body reduced mass μ [kg].
        clamping: the body part is caught against a fixture or the floor.
        permissible_speed_mps: the permissible relative speed [m/s].
    """

    body_region: str
    relative_speed_mps: float
    robot_mass_kg: float
    effective_mass_kg: float
    clamping: bool
    permissible_speed_mps: float

    @property
    def exceeds_body_limit(self) -> bool:
        """The relative speed is above the permissible one."""
        return self.relative_speed_mps > self.permissible_speed_mps

    @property
    def margin_mps(self) -> float:
        """Permissible minus relative speed [m/s] (< 0: over the limit)."""
        return self.permissible_speed_mps - self.relative_speed_mps


def body_region_of(worker_link: str, height_m: float) -> str:
    """The TS body region of a contact on ``worker_link`` at ``height_m`` above the floor."""
    if worker_link.startswith("hand"):
        return "hand"
    if worker_link.startswith("forearm"):
        return "lower_arm"
    if worker_link.startswith(("upper_arm", "shoulder")):
        return "upper_arm"
    if worker_link == "head":
        return "neck" if height_m < NECK_TOP_M else "face"
    if worker_link == "torso":
        if height_m < PELVIS_TOP_M:
            return "pelvis"
        return "abdomen" if height_m < ABDOMEN_TOP_M else "chest"
    # legs, and the root link (no geometry of its own)
    return "lower_leg" if height_m < KNEE_HEIGHT_M else "thigh"


def judge_contact(
    body: BodyRegion,
    robot_velocity: np.ndarray,
    push_direction: np.ndarray,
    robot_mass_kg: float,
    clamping: bool,
) -> ContactJudgement:
    """A contact on ``body`` judged: the speed of ``robot_velocity`` [m/s] along the unit
    ``push_direction`` (robot into body), against the permissible
    speed for ``robot_mass_kg`` [kg], quasi-static if ``clamping``."""
    rel = max(0.0, float(np.dot(np.asarray(robot_velocity), push_direction)))
    return ContactJudgement(
        body_region=body.name,
        relative_speed_mps=rel,
        robot_mass_kg=robot_mass_kg,
        effective_mass_kg=reduced_mass_kg(body.mass_kg, robot_mass_kg),
        clamping=clamping,
        permissible_speed_mps=body.permissible_speed_mps(robot_mass_kg, clamping),
    )


def judge_point(
    kinematics: ContactKinematics,
    q: np.ndarray,
    qd: np.ndarray,
    robot_link: str,
    worker_link: str,
    point_on_robot: Sequence[float],
    normal_on_worker: Sequence[float],
    clamping: bool,
) -> ContactJudgement:
    """One contact point of the simulator judged (module docstring)."""
    n = np.asarray(normal_on_worker, dtype=float)
    norm = float(np.linalg.norm(n))
    push = -n / norm if norm > 0.0 else np.zeros(3)
    v = kinematics.point_velocity(q, qd, robot_link, point_on_robot)
    m_r = kinematics.effective_mass(q, robot_link, point_on_robot, push) if norm > 0 else math.inf
    body = region(body_region_of(worker_link, float(point_on_robot[2])))
    return judge_contact(body, v, push, m_r, clamping)


def clamped_against(push: np.ndarray, to_surface: np.ndarray) -> bool:
    """A surface in direction ``to_surface`` from the contact clamps the part pushed along
    ``push`` (within :data:`CLAMP_CONE_DEG`)."""
    a = np.linalg.norm(push) * np.linalg.norm(to_surface)
    if a <= 0.0:
        return False
    return float(np.dot(push, to_surface)) / a >= math.cos(math.radians(CLAMP_CONE_DEG))


def is_clamped(
    client: Any, body: int, link: int, push: np.ndarray, fixtures: Sequence[int]
) -> bool:
    """Worker ``body``'s ``link`` pushed along ``push`` is clamped: within :data:`CLAMP_GAP_M`
    of the floor (its lowest point) with the push downward, or of a fixture body on the far
    side (the fixture's surface normal against the push, :func:`clamped_against`)."""
    floor = client.getAABB(body, link)[0][2] <= CLAMP_GAP_M
    if floor and clamped_against(push, np.array([0.0, 0.0, -1.0])):
        return True
    for f in fixtures:
        near = contact_points(
            client.getClosestPoints(bodyA=body, bodyB=f, distance=CLAMP_GAP_M, linkIndexA=link)
        )
        if any(clamped_against(push, -np.asarray(g.normal_on_b)) for g in near):
            return True
    return False
