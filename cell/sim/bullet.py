"""PyBullet's result tuples read by name (PyBullet returns plain tuples).

:class:`ContactPoint` wraps one entry of ``getContactPoints`` / ``getClosestPoints`` (few per
query, so a named tuple costs nothing that matters); :class:`RayHit` names the fields of a
``rayTestBatch`` entry, read by index in the hot loop (hundreds of rays per update).
"""

from __future__ import annotations

from typing import NamedTuple


class ContactPoint(NamedTuple):
    """One contact or closest point, as ``getContactPoints`` / ``getClosestPoints`` give it."""

    contact_flag: int
    body_a: int
    body_b: int
    link_a: int
    link_b: int
    position_on_a: tuple[float, float, float]
    position_on_b: tuple[float, float, float]
    normal_on_b: tuple[float, float, float]
    distance: float
    """Contact distance [m]: positive = separated, negative = penetration."""
    normal_force: float
    lateral_friction_1: float
    lateral_friction_dir_1: tuple[float, float, float]
    lateral_friction_2: float
    lateral_friction_dir_2: tuple[float, float, float]


def contact_points(raw: object) -> list[ContactPoint]:
    """PyBullet's list of contact/closest-point tuples as :class:`ContactPoint` records."""
    return [ContactPoint._make(p) for p in raw or ()]  # type: ignore[attr-defined]


class RayHit:
    """Field indices of one ``rayTestBatch`` result (a tuple)."""

    BODY = 0
    """Hit body id, -1 for no hit."""
    LINK = 1
    """Hit link index."""
    FRACTION = 2
    """Hit fraction along the ray in [0, 1] (1: no hit)."""
    POSITION = 3
    """Hit position in the world [m]."""
    NORMAL = 4
    """Hit normal in the world."""


class JointInfo:
    """Field indices of ``getJointInfo``."""

    INDEX = 0
    NAME = 1
    """Joint name (bytes)."""
    CHILD_LINK_NAME = 12
    """Name of the joint's child link (bytes)."""


class BodyInfo:
    """Field indices of ``getBodyInfo``."""

    BASE_NAME = 0
    """Base link name (bytes)."""


class DynamicsInfo:
    """Field indices of ``getDynamicsInfo``."""

    MASS = 0
    LOCAL_INERTIAL_POSITION = 3
    """Centre of mass in the link frame [m]."""
    LOCAL_INERTIAL_ORIENTATION = 4
    """Inertial frame orientation in the link frame (quaternion xyzw)."""


class LinkState:
    """Field indices of ``getLinkState``."""

    COM_POSITION = 0
    """Centre of mass in the world [m] -- not the link frame."""
    COM_ORIENTATION = 1
    """Centre-of-mass frame orientation in the world (quaternion xyzw)."""
    LINK_FRAME_POSITION = 4
    """Link frame origin in the world [m] (what Pinocchio's frame placement gives)."""
    LINK_FRAME_ORIENTATION = 5
    WORLD_LINEAR_VELOCITY = 6
    """Velocity of the centre of mass in the world [m/s] (with ``computeLinkVelocity=1``)."""
    WORLD_ANGULAR_VELOCITY = 7
    """Angular velocity in the world [rad/s] (with ``computeLinkVelocity=1``)."""


class CollisionShapeData:
    """Field indices of one ``getCollisionShapeData`` entry."""

    GEOMETRY_TYPE = 2
    DIMENSIONS = 3
    """Box: full extents [m]."""
    LOCAL_POSITION = 5
    """Position in the link's inertial (centre-of-mass) frame [m]."""
    LOCAL_ORIENTATION = 6
