"""The robot in the PyBullet world: joints by name, commanded state, link frames.

The robot is an ideal position-controlled arm: every physics step its joints are set to the
commanded trajectory point ``q(τ)`` with velocity ``q'(τ) τ̇`` (``resetJointState``), so it follows
its path exactly and a contact never pushes it off; contacts are detected by the physics step.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from fenceless.cell.errors import CellError
from fenceless.cell.sim.bullet import BodyInfo, JointInfo, LinkState
from fenceless.cell.sim.world import World


class Robot:
    """A fixed-base robot loaded from its URDF into ``world``.

    Args:
        world: the world that owns the body.
        urdf_path: the robot URDF.
        joint_names: the actuated joints, in the order of every ``q`` array, shape (n,).
        base: the pose of the URDF's root link frame in the world, (4, 4) (None: the origin).
    """

    def __init__(
        self,
        world: World,
        urdf_path: object,
        joint_names: Sequence[str],
        base: np.ndarray | None = None,
    ) -> None:
        self.world = world
        self.client = world.client
        if base is None or np.array_equal(base, np.eye(4)):
            self.body = world.load_urdf(str(urdf_path), fixed_base=True)
        else:
            quat = _quaternion_xyzw(np.asarray(base, dtype=float)[:3, :3])
            pos = tuple(float(v) for v in np.asarray(base, dtype=float)[:3, 3])
            self.body = world.load_urdf(
                str(urdf_path), base_position=(pos[0], pos[1], pos[2]), base_quat_xyzw=quat,
                fixed_base=True,
            )  # fmt: skip
        self.joint_names = tuple(joint_names)
        by_name: dict[str, int] = {}
        self.link_index: dict[str, int] = {}
        base_name = self.client.getBodyInfo(self.body)[BodyInfo.BASE_NAME].decode()
        self.link_index[base_name] = -1
        for j in range(self.client.getNumJoints(self.body)):
            info = self.client.getJointInfo(self.body, j)
            by_name[info[JointInfo.NAME].decode()] = j
            self.link_index[info[JointInfo.CHILD_LINK_NAME].decode()] = j
        missing = [n for n in self.joint_names if n not in by_name]
        if missing:
            raise CellError(
                f"robot URDF {urdf_path!s}: joints {missing} not found; "
                f"valid joint names: {sorted(by_name)}"
            )
        self.joint_indices = [by_name[n] for n in self.joint_names]
        self.n = len(self.joint_indices)
        # Disable the default velocity motors so nothing fights the commanded state.
        self.client.setJointMotorControlArray(
            self.body,
            self.joint_indices,
            self.client.VELOCITY_CONTROL,
            forces=[0.0] * self.n,
        )

    def set_joint_state(self, q: np.ndarray, qd: np.ndarray) -> None:
        """Command joint positions ``q`` [rad | m] and velocities ``qd`` [rad/s | m/s], (n,)."""
        self.client.resetJointStatesMultiDof(
            self.body,
            self.joint_indices,
            [[float(v)] for v in q],
            targetVelocities=[[float(v)] for v in qd],
        )

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Measured joint positions and velocities, each shape (n,)."""
        states = self.client.getJointStates(self.body, self.joint_indices)
        q = np.array([s[0] for s in states])
        qd = np.array([s[1] for s in states])
        return q, qd

    def link_frame_position(self, link: str) -> np.ndarray:
        """Origin of link frame ``link`` in the world [m], shape (3,) (``getLinkState[4]``)."""
        idx = self.link_index.get(link)
        if idx is None:
            raise CellError(f"robot has no link {link!r}; valid links: {sorted(self.link_index)}")
        if idx < 0:
            pos, _ = self.client.getBasePositionAndOrientation(self.body)
            return np.asarray(pos, dtype=float)
        state = self.client.getLinkState(self.body, idx, computeForwardKinematics=True)
        return np.asarray(state[LinkState.LINK_FRAME_POSITION], dtype=float)


def _quaternion_xyzw(R: np.ndarray) -> tuple[float, float, float, float]:
    """The unit quaternion (x, y, z, w) of rotation ``R`` (3, 3)."""
    from scipy.spatial.transform import Rotation

    x, y, z, w = (float(v) for v in Rotation.from_matrix(R).as_quat())
    return x, y, z, w
