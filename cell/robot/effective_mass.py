"""The robot's effective mass at a point along a direction, from the URDF's inertias.

For a contact at point p of a link, pushing along the unit direction n, the robot's apparent
(effective) mass is ``m_R = 1 / (nᵀ J M⁻¹ Jᵀ n)`` (Khatib's operational-space inertia along n),
with M the joint-space mass matrix (Pinocchio's CRBA) and J the point's translational Jacobian
(world axes). This replaces ISO/TS 15066's simplification m_R = M/2 + m_L (half the moving mass
plus the payload) with the robot's own inertias, so it holds for any cell's robot.

Simplification, stated: only the URDF's link inertias enter. The motors' rotor inertias
reflected through the gears (often comparable to a SCARA's link inertia about J1) and any
payload not in the URDF are missing, so m_R is underestimated and the permissible speed that
follows is overestimated (not conservative) by how much the reflected inertias add.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def effective_mass_kg(
    model: pin.Model,
    data: pin.Data,
    q_pin: np.ndarray,
    frame_id: int,
    point_in_world: np.ndarray,
    direction: np.ndarray,
) -> float:
    """The effective mass [kg] of the frame's material point at ``point_in_world`` [m] along
    ``direction`` (normalised here), at Pinocchio configuration ``q_pin``; inf where no joint
    moves the point along it (a fixed link)."""
    n = np.asarray(direction, dtype=float)
    n = n / np.linalg.norm(n)
    pin.computeJointJacobians(model, data, q_pin)
    o = pin.updateFramePlacement(model, data, frame_id).translation
    J = pin.getFrameJacobian(model, data, frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    r = np.asarray(point_in_world, dtype=float) - o
    skew = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    Jp = J[:3] - skew @ J[3:]  # v_p = v_o + ω × r = v_o − [r]× ω
    row = n @ Jp
    if not np.any(np.abs(row) > 1e-12):
        return float("inf")
    M = pin.crba(model, data, q_pin)
    M = np.triu(M) + np.triu(M, 1).T  # CRBA fills the upper triangle
    inv = float(row @ np.linalg.solve(M, row))
    return float("inf") if inv <= 0.0 else 1.0 / inv


def point_velocity(
    model: pin.Model,
    data: pin.Data,
    q_pin: np.ndarray,
    qd_pin: np.ndarray,
    frame_id: int,
    point_in_world: np.ndarray,
) -> np.ndarray:
    """The world velocity [m/s], shape (3,), of the frame's material point at
    ``point_in_world`` [m] at joint positions and rates ``q_pin``, ``qd_pin``."""
    pin.forwardKinematics(model, data, q_pin, qd_pin)
    o = pin.updateFramePlacement(model, data, frame_id).translation
    v = pin.getFrameVelocity(model, data, frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    r = np.asarray(point_in_world, dtype=float) - o
    return np.asarray(v.linear + np.cross(v.angular, r), dtype=float)
