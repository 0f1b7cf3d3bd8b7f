"""The worker's articulated arms: kinematics read from the worker URDF (the reach that moves
them is :mod:`fenceless.cell.people.reach`).

Pure numpy (no PyBullet): the arm geometry is read from the shipped ``worker.urdf``
(:mod:`fenceless.cell.assets`) with yourdfpy, so the numbers live in the URDF only.

Arm layout (per side, ``<side>`` = ``left`` | ``right``; the URDF comment has the sources):

* ``shoulder_<side>_yaw`` — about the body's vertical through the shoulder centre; the axis is
  +z on the left and -z on the right, so a positive angle swings either arm outwards. It picks
  the vertical *swing plane* of the arm (0 = straight ahead, pi/2 = straight out to the side).
* ``shoulder_<side>_pitch`` — flexion in the swing plane (axis -y of the yawed frame):
  0 = hanging, pi/2 = horizontal, pi = straight up, negative = extension behind.
* ``elbow_<side>`` — flexion about the same axis as the pitch: 0 = straight.
* the hand is rigid with the forearm; the ``hand_<side>`` link frame is the fingertip.

In the swing plane the arm is a planar two-link arm (upper arm ``L1``; forearm and hand as one
rigid segment ``L2`` to the fingertip), so the inverse kinematics is closed form: the yaw is
the azimuth of the target seen from the shoulder, the elbow follows from the law of cosines and
the pitch from the target's elevation. Only a hand straight below or above the shoulder is
singular (any yaw gives it); there the yaw is a free parameter (``yaw_if_singular_rad``).

Frames: the *body* frame is the worker URDF's root frame (on the floor between the feet, z up,
facing +x). ``T_world_body`` is a translation ``(x, y, 0)`` and a yaw ``heading`` about z.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from fenceless.cell.assets import WORKER_URDF as _WORKER_URDF_NAME
from fenceless.cell.assets import asset_path
from fenceless.cell.errors import CellError
from fenceless.cell.robot.urdf import _load

WORKER_URDF = asset_path(_WORKER_URDF_NAME)
"""The shipped worker URDF."""

SIDES = ("left", "right")
"""The two arms."""

ISO13855_HAND_SPEED_MPS = 2.0
"""Hand approach speed of ISO 13855:2010 (K = 2000 mm/s, for detection zones a hand can reach
through or over) [m/s]: the default reach speed."""

VELOCITY_DT_S = 1e-4
"""Time step of the forward differences that give joint and hand velocities [s]."""

_SINGULAR_M = 1e-9
"""Horizontal distance of the hand from the shoulder's vertical below which the yaw is free."""

_SAME_M = 1e-9
"""Lengths closer than this are equal [m] (IK candidates' errors, arrival, return)."""


def _check_side(side: str) -> None:
    if side not in SIDES:
        raise CellError(f"side={side!r}: expected one of {SIDES}")


def arm_joint_names(side: str) -> tuple[str, str, str]:
    """The arm's revolute joints in chain order: shoulder yaw, shoulder pitch, elbow."""
    _check_side(side)
    return (f"shoulder_{side}_yaw", f"shoulder_{side}_pitch", f"elbow_{side}")


def arm_link_names(side: str) -> tuple[str, str, str, str]:
    """The arm's links in chain order: shoulder (placeholder), upper arm, forearm, hand."""
    _check_side(side)
    return (f"shoulder_{side}", f"upper_arm_{side}", f"forearm_{side}", f"hand_{side}")


ARM_JOINT_ORDER: tuple[str, ...] = arm_joint_names("left") + arm_joint_names("right")
"""Order of the six arm joints in :class:`ReachPose` arrays: left arm, then right arm, each
(shoulder yaw, shoulder pitch, elbow)."""


def _frozen(a: object, shape: tuple[int, ...], what: str) -> np.ndarray:
    """``a`` as a read-only finite float array of ``shape``, or a CellError naming ``what``."""
    arr = np.array(a, dtype=float, copy=True)
    if arr.shape != shape or not np.all(np.isfinite(arr)):
        raise CellError(f"{what}={a!r}: expected finite values of shape {shape}")
    arr.setflags(write=False)
    return arr


def _check_finite(value: float, what: str, unit: str) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise CellError(f"{what}={value!r}: expected a finite number [{unit}]")
    return v


def _rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _transform(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


# --------------------------------------------------------------------------------------------
# Arm model
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class ArmModel:
    """One arm of the worker, as the URDF describes it (see :meth:`from_urdf`).

    Attributes:
        side: ``"left"`` or ``"right"``.
        joint_names: shoulder yaw, shoulder pitch, elbow (chain order; the angle order of every
            array here).
        link_names: shoulder (placeholder), upper arm, forearm, hand (frame at the fingertip).
        position_shoulder_in_body: shoulder centre (where the yaw and pitch axes meet), body
            frame [m], shape (3,).
        yaw_sign: the yaw axis is ``(0, 0, yaw_sign)`` in the body frame (+1 left, -1 right).
        pitch_sign: the pitch axis is ``(0, pitch_sign, 0)`` in the yawed frame (-1: a positive
            pitch raises the arm forwards).
        elbow_sign: the elbow axis is ``(0, elbow_sign, 0)`` in the upper-arm frame.
        upper_arm_length_m: shoulder centre to elbow [m].
        forearm_length_m: elbow to wrist [m].
        hand_length_m: wrist to fingertip [m].
        lower: joint lower limits [rad], shape (3,).
        upper: joint upper limits [rad], shape (3,).
        max_velocity: joint velocity limits [rad/s], shape (3,) (not enforced: the body is
            kinematic).
    """

    side: str
    joint_names: tuple[str, ...]
    link_names: tuple[str, ...]
    position_shoulder_in_body: np.ndarray
    yaw_sign: float
    pitch_sign: float
    elbow_sign: float
    upper_arm_length_m: float
    forearm_length_m: float
    hand_length_m: float
    lower: np.ndarray
    upper: np.ndarray
    max_velocity: np.ndarray

    def __post_init__(self) -> None:
        _check_side(self.side)
        if tuple(self.joint_names) != arm_joint_names(self.side):
            raise CellError(
                f"joint_names={self.joint_names!r}: expected {arm_joint_names(self.side)}"
            )
        if tuple(self.link_names) != arm_link_names(self.side):
            raise CellError(f"link_names={self.link_names!r}: expected {arm_link_names(self.side)}")
        object.__setattr__(self, "joint_names", tuple(self.joint_names))
        object.__setattr__(self, "link_names", tuple(self.link_names))
        object.__setattr__(
            self,
            "position_shoulder_in_body",
            _frozen(self.position_shoulder_in_body, (3,), "position_shoulder_in_body"),
        )
        for name in ("yaw_sign", "pitch_sign", "elbow_sign"):
            value = getattr(self, name)
            if value not in (-1.0, 1.0):
                raise CellError(f"{name}={value!r}: expected +1 or -1 (axis direction)")
            object.__setattr__(self, name, float(value))
        for name in ("upper_arm_length_m", "forearm_length_m", "hand_length_m"):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value > 0.0):
                raise CellError(f"{name}={value!r}: expected a finite length > 0 [m]")
            object.__setattr__(self, name, value)
        for name in ("lower", "upper", "max_velocity"):
            object.__setattr__(self, name, _frozen(getattr(self, name), (3,), name))
        for i, jn in enumerate(self.joint_names):
            if not self.lower[i] < self.upper[i]:
                raise CellError(
                    f"joint {jn!r}: lower={self.lower[i]:g} upper={self.upper[i]:g} rad, "
                    "expected lower < upper"
                )
            if not self.max_velocity[i] > 0.0:
                raise CellError(
                    f"joint {jn!r}: max_velocity={self.max_velocity[i]:g} rad/s, expected > 0"
                )

    @property
    def lower_arm_length_m(self) -> float:
        """Elbow to fingertip (forearm and hand as one rigid segment) [m]."""
        return self.forearm_length_m + self.hand_length_m

    @property
    def reach_m(self) -> float:
        """Shoulder centre to fingertip with the arm straight [m]."""
        return self.upper_arm_length_m + self.lower_arm_length_m

    @property
    def hand_link(self) -> str:
        """The hand link (its frame is the fingertip)."""
        return self.link_names[3]

    @classmethod
    def from_urdf(cls, side: str, path: str | Path = WORKER_URDF) -> ArmModel:
        """Read arm ``side`` from a worker URDF.

        Expects the layout of ``worker.urdf``: revolute ``shoulder_<side>_yaw`` (axis
        +-z of the body, origin at the shoulder centre, no rotation, above it only fixed
        joints), revolute ``shoulder_<side>_pitch`` (axis +-y, origin at zero), revolute
        ``elbow_<side>`` (axis +-y, origin ``(0, 0, -L1)``), fixed ``fingertip_<side>``
        (origin ``(0, 0, -L2)``) to the link ``hand_<side>``, whose box collision's z size is
        the hand length.

        Raises:
            CellError: bad side, missing/unparsable URDF, a missing joint or link, a joint of
                the wrong type, axis or origin, a missing or inconsistent limit, no hand box.
        """
        _check_side(side)
        p = Path(path).resolve()
        u = _ArmUrdf(_load(p).robot, f"URDF {str(p)!r}")
        yaw_n, pitch_n, elbow_n = arm_joint_names(side)
        names = (yaw_n, pitch_n, elbow_n, f"fingertip_{side}")
        chain_links = arm_link_names(side)
        u.check_chain(side, names, chain_links)
        T_body_shoulder = u.shoulder_pose(yaw_n)
        u.no_rotation(yaw_n, T_body_shoulder)
        T_pitch = u.origin(pitch_n)
        u.no_rotation(pitch_n, T_pitch)
        if not np.allclose(T_pitch[:3, 3], 0.0, atol=1e-9):
            raise CellError(
                f"{u.where}: joint {pitch_n!r} origin xyz={T_pitch[:3, 3].tolist()}, expected "
                "(0, 0, 0) (the yaw and pitch axes meet at the shoulder centre)"
            )
        T_elbow, T_tip = u.origin(elbow_n), u.origin(names[3])
        u.no_rotation(elbow_n, T_elbow)
        u.no_rotation(names[3], T_tip)
        l1 = u.along_minus_z(elbow_n, T_elbow)
        l2 = u.along_minus_z(names[3], T_tip)
        l_hand = u.hand_length(chain_links[3], l2)
        lower, upper, vel = u.limits(names[:3])
        return cls(
            side=side,
            joint_names=names[:3],
            link_names=chain_links,
            position_shoulder_in_body=T_body_shoulder[:3, 3],
            yaw_sign=u.axis_sign(yaw_n, 2),
            pitch_sign=u.axis_sign(pitch_n, 1),
            elbow_sign=u.axis_sign(elbow_n, 1),
            upper_arm_length_m=l1,
            forearm_length_m=l2 - l_hand,
            hand_length_m=l_hand,
            lower=np.array(lower),
            upper=np.array(upper),
            max_velocity=np.array(vel),
        )


class _ArmUrdf:
    """The checks and readings :meth:`ArmModel.from_urdf` makes of a worker URDF's arm."""

    def __init__(self, robot: Any, where: str) -> None:
        self.where = where
        self.joints = {j.name: j for j in robot.joints}
        self.links = {lk.name: lk for lk in robot.links}
        self.parent_joint = {j.child: j for j in robot.joints}

    def check_chain(self, side: str, names: tuple[str, ...], chain_links: tuple[str, ...]) -> None:
        """The arm's joints exist with their types, children and parents."""
        where, joints = self.where, self.joints
        for jn, jt in zip(names, ("revolute", "revolute", "revolute", "fixed"), strict=True):
            if jn not in joints:
                raise CellError(f"{where}: no joint {jn!r}, expected the {side} arm's {jt} joint")
            if joints[jn].type != jt:
                raise CellError(
                    f"{where}: joint {jn!r} has type {joints[jn].type!r}, expected {jt!r}"
                )
        for jn, child in zip(names, chain_links, strict=True):
            if joints[jn].child != child:
                raise CellError(
                    f"{where}: joint {jn!r} has child {joints[jn].child!r}, expected {child!r}"
                )
        for jn, parent in zip(names[1:], chain_links[:3], strict=True):
            if joints[jn].parent != parent:
                raise CellError(
                    f"{where}: joint {jn!r} has parent {joints[jn].parent!r}, expected {parent!r}"
                )

    def origin(self, jn: str) -> np.ndarray:
        o = self.joints[jn].origin
        return np.eye(4) if o is None else np.asarray(o, dtype=float)

    def shoulder_pose(self, yaw_n: str) -> np.ndarray:
        """``T_body_shoulder``: the yaw joint's pose in the root frame, through fixed joints
        only."""
        T_root_parent = np.eye(4)
        link = self.joints[yaw_n].parent
        while link in self.parent_joint:
            j = self.parent_joint[link]
            if j.type != "fixed":
                raise CellError(
                    f"{self.where}: joint {j.name!r} above {yaw_n!r} has type {j.type!r}, "
                    "expected fixed (the shoulder must be fixed in the body)"
                )
            T_root_parent = self.origin(j.name) @ T_root_parent
            link = j.parent
        out: np.ndarray = T_root_parent @ self.origin(yaw_n)
        return out

    def no_rotation(self, jn: str, T: np.ndarray) -> None:
        if not np.allclose(T[:3, :3], np.eye(3), atol=1e-9):
            raise CellError(
                f"{self.where}: joint {jn!r} origin rotates the frame (rpy != 0 in the body), "
                "expected no rotation"
            )

    def along_minus_z(self, jn: str, T: np.ndarray) -> float:
        xyz = T[:3, 3]
        if not (abs(xyz[0]) < 1e-9 and abs(xyz[1]) < 1e-9 and xyz[2] < 0.0):
            raise CellError(
                f"{self.where}: joint {jn!r} origin xyz={xyz.tolist()}, expected (0, 0, -L) "
                "with L > 0 (along the hanging arm)"
            )
        return float(-xyz[2])

    def axis_sign(self, jn: str, k: int) -> float:
        ax = self.joints[jn].axis
        a = np.array([1.0, 0.0, 0.0]) if ax is None else np.asarray(ax, dtype=float)
        n = float(np.linalg.norm(a))
        unit = np.zeros(3)
        unit[k] = 1.0
        if not (n > 1e-12 and abs(abs(float(a @ unit)) / n - 1.0) < 1e-9):
            raise CellError(
                f"{self.where}: joint {jn!r} <axis xyz={a.tolist()}>, expected +-{'xyz'[k]}"
            )
        return 1.0 if a[k] > 0.0 else -1.0

    def hand_length(self, hand_link: str, l2: float) -> float:
        """The hand link's one box collision's z size, checked shorter than elbow to tip."""
        hand = self.links.get(hand_link)
        boxes = [] if hand is None else [c for c in hand.collisions if c.geometry.box is not None]
        if len(boxes) != 1:
            raise CellError(
                f"{self.where}: link {hand_link!r} has {len(boxes)} box collisions, expected "
                "one (its z size is the hand length)"
            )
        l_hand = float(np.asarray(boxes[0].geometry.box.size, dtype=float)[2])
        if not 0.0 < l_hand < l2:
            raise CellError(
                f"{self.where}: hand length {l_hand:g} m (box z size), expected in (0, {l2:g}) "
                "(less than elbow to fingertip)"
            )
        return l_hand

    def limits(self, names: tuple[str, ...]) -> tuple[list[float], list[float], list[float]]:
        lower, upper, vel = [], [], []
        for jn in names:
            lim = self.joints[jn].limit
            if lim is None or any(getattr(lim, a) is None for a in ("lower", "upper", "velocity")):
                raise CellError(
                    f"{self.where}: joint {jn!r} has no complete <limit lower upper velocity>, "
                    "expected all three"
                )
            lower.append(float(lim.lower))
            upper.append(float(lim.upper))
            vel.append(float(lim.velocity))
        return lower, upper, vel


@lru_cache(maxsize=8)
def _cached_arm(side: str, path: str) -> ArmModel:
    return ArmModel.from_urdf(side, path)


def worker_arm(side: str, path: str | Path = WORKER_URDF) -> ArmModel:
    """:meth:`ArmModel.from_urdf`, read once per (side, file) and shared (it is immutable)."""
    _check_side(side)
    return _cached_arm(side, str(Path(path).resolve()))


# --------------------------------------------------------------------------------------------
# Kinematics
# --------------------------------------------------------------------------------------------


def _angles(arm: ArmModel, angles: object) -> np.ndarray:
    q = np.asarray(angles, dtype=float)
    if q.shape != (3,) or not np.all(np.isfinite(q)):
        raise CellError(
            f"angles={angles!r}: expected 3 finite joint angles [rad] in the order "
            f"{arm.joint_names}"
        )
    return q


def arm_link_transforms(arm: ArmModel, angles: np.ndarray) -> dict[str, np.ndarray]:
    """Forward kinematics of every arm link frame.

    Args:
        arm: the arm.
        angles: joint angles [rad], shape (3,), order ``arm.joint_names``.

    Returns:
        link name (``arm.link_names``) -> ``T_body_link``, shape (4, 4): the URDF link frame
        (what PyBullet's ``getLinkState(...)[4:6]`` gives), body frame.
    """
    q = _angles(arm, angles)
    T_shoulder = _transform(_rot_z(arm.yaw_sign * q[0]), arm.position_shoulder_in_body)
    T_upper = T_shoulder @ _transform(_rot_y(arm.pitch_sign * q[1]), np.zeros(3))
    T_fore = T_upper @ _transform(
        _rot_y(arm.elbow_sign * q[2]), np.array([0.0, 0.0, -arm.upper_arm_length_m])
    )
    T_hand = T_fore @ _transform(np.eye(3), np.array([0.0, 0.0, -arm.lower_arm_length_m]))
    return dict(zip(arm.link_names, (T_shoulder, T_upper, T_fore, T_hand), strict=True))


def hand_position(arm: ArmModel, angles: np.ndarray) -> np.ndarray:
    """The fingertip (hand link frame origin), body frame [m], shape (3,).

    Args:
        arm: the arm.
        angles: joint angles [rad], shape (3,), order ``arm.joint_names``.
    """
    q = _angles(arm, angles)
    a1 = -arm.pitch_sign * q[1]  # in-plane angle of the upper arm from straight down, forwards
    a2 = a1 - arm.elbow_sign * q[2]  # same for the forearm and hand
    l1, l2 = arm.upper_arm_length_m, arm.lower_arm_length_m
    f = l1 * math.sin(a1) + l2 * math.sin(a2)  # along the swing plane's forward direction
    h = -l1 * math.cos(a1) - l2 * math.cos(a2)  # up
    az = arm.yaw_sign * q[0]  # azimuth of the swing plane in the body frame
    return arm.position_shoulder_in_body + np.array([f * math.cos(az), f * math.sin(az), h])


def _into_limits(q: float, lo: float, hi: float) -> float:
    """``q`` shifted by a multiple of 2 pi into [lo, hi] if possible, else clamped."""
    best, best_gap = q, math.inf
    for k in (0, -1, 1, -2, 2):
        c = q + 2.0 * math.pi * k
        gap = max(lo - c, c - hi, 0.0)
        if gap < best_gap - 1e-12:
            best, best_gap = c, gap
    return min(max(best, lo), hi)


def _ik(
    arm: ArmModel, position_hand_in_body: np.ndarray, yaw_if_singular_rad: float
) -> tuple[np.ndarray, bool]:
    """Inverse kinematics; also whether the hand is on the yaw axis (the yaw is free)."""
    d = position_hand_in_body - arm.position_shoulder_in_body
    rho = math.hypot(d[0], d[1])
    h = float(d[2])
    singular = rho < _SINGULAR_M
    if singular:
        branches = [(arm.yaw_sign * yaw_if_singular_rad, 0.0)]
    else:
        az = math.atan2(d[1], d[0])
        branches = [(az, rho), (az + math.pi, -rho)]  # arm in front of / behind the plane
    l1, l2 = arm.upper_arm_length_m, arm.lower_arm_length_m
    lo, hi = arm.lower, arm.upper
    cos_g = min(max((rho * rho + h * h - l1 * l1 - l2 * l2) / (2.0 * l1 * l2), -1.0), 1.0)
    g = math.acos(cos_g)  # |relative in-plane angle of forearm to upper arm|, 0 = straight
    best: np.ndarray | None = None
    best_err = math.inf
    for az, f in branches:
        for gamma in (g, -g):
            beta = min(max(-arm.elbow_sign * gamma, lo[2]), hi[2])
            gamma_c = -arm.elbow_sign * beta
            a1 = math.atan2(f, -h) - math.atan2(l2 * math.sin(gamma_c), l1 + l2 * math.cos(gamma_c))
            q = np.array(
                [
                    _into_limits(arm.yaw_sign * az, lo[0], hi[0]),
                    _into_limits(-arm.pitch_sign * a1, lo[1], hi[1]),
                    beta,
                ]
            )
            err = float(np.linalg.norm(hand_position(arm, q) - position_hand_in_body))
            if err < best_err - _SAME_M:
                best, best_err = q, err
            if err < _SAME_M:  # exact: no later candidate can be better
                return q, singular
    assert best is not None
    return best, singular


def arm_angles_for_hand(
    arm: ArmModel, position_hand_in_body: np.ndarray, yaw_if_singular_rad: float = 0.0
) -> np.ndarray:
    """Joint angles that put the fingertip at (or as near as possible to) a point.

    Closed form (see the module docstring). Within reach and joint limits the fingertip lands
    on the point. Beyond reach the straight arm points at it; closer than the fully bent elbow
    allows, the bent arm points at it; a swing plane or pitch outside its limits is clamped
    (the nearer of the two solutions, arm in front of or behind the swing plane, wins).

    Args:
        arm: the arm.
        position_hand_in_body: the fingertip target, body frame [m], shape (3,).
        yaw_if_singular_rad: the yaw to use when the point is straight below or above the
            shoulder (where every yaw gives the same hand position) [rad].

    Returns:
        joint angles [rad], shape (3,), order ``arm.joint_names``, within the joint limits.
    """
    p = np.asarray(position_hand_in_body, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise CellError(
            f"position_hand_in_body={position_hand_in_body!r}: expected a finite point [m], "
            "shape (3,)"
        )
    yaw = _check_finite(yaw_if_singular_rad, "yaw_if_singular_rad", "rad")
    return _ik(arm, p, yaw)[0]
