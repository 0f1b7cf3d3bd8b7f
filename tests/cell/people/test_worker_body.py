"""The worker's body in a PyBullet world (fenceless.cell.people.body), moved kinematically."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from fenceless.cell.assets import WORKER_URDF, asset_path
from fenceless.cell.errors import CellError
from fenceless.cell.people.body import WorkerBody
from fenceless.cell.people.heading import MAX_YAW_RATE_DPS
from fenceless.cell.people.motion import StraightCrossing
from fenceless.cell.sim.world import World

_POINT_INERTIAL = """<inertial><mass value="0.01"/>
      <inertia ixx="1e-06" iyy="1e-06" izz="1e-06" ixy="0" ixz="0" iyz="0"/></inertial>"""


def _box_arm(side: str, y: float) -> str:
    """A geometry-free arm chain with the worker's joint and hand names (the body needs them)."""
    return f"""
  <joint name="shoulder_{side}_yaw" type="revolute">
    <parent link="body"/><child link="shoulder_{side}"/>
    <origin xyz="0 {y} 1.4"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="shoulder_{side}">{_POINT_INERTIAL}</link>
  <joint name="shoulder_{side}_pitch" type="revolute">
    <parent link="shoulder_{side}"/><child link="upper_arm_{side}"/>
    <axis xyz="0 -1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="upper_arm_{side}">{_POINT_INERTIAL}</link>
  <joint name="elbow_{side}" type="revolute">
    <parent link="upper_arm_{side}"/><child link="forearm_{side}"/>
    <origin xyz="0 0 -0.3"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="forearm_{side}">{_POINT_INERTIAL}</link>
  <joint name="fingertip_{side}" type="fixed">
    <parent link="forearm_{side}"/><child link="hand_{side}"/>
    <origin xyz="0 0 -0.4"/>
  </joint>
  <link name="hand_{side}">{_POINT_INERTIAL}</link>"""


BOX_WORKER_URDF = f"""<?xml version="1.0"?>
<robot name="box_worker">
  <link name="body">
    <inertial>
      <origin xyz="0 0 0.9"/>
      <mass value="75"/>
      <inertia ixx="5" iyy="5" izz="1" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.875"/>
      <geometry><box size="0.3 0.45 1.75"/></geometry>
    </collision>
  </link>{_box_arm("left", 0.1)}{_box_arm("right", -0.1)}
</robot>
"""


@pytest.fixture
def box_urdf(tmp_path: Path) -> Path:
    """A box-shaped worker URDF whose inertial frame is offset from its feet frame (with the
    arm joints every worker body has, inside the box and without geometry)."""
    path = tmp_path / "box_worker.urdf"
    path.write_text(BOX_WORKER_URDF, encoding="utf-8")
    return path


def _yaw(quat_xyzw: np.ndarray) -> float:
    x, y, z, w = quat_xyzw
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def test_worker_body_follows_set_state(world: World, box_urdf: Path) -> None:
    """The feet frame and velocity in Bullet are the ones set; heading turns to the velocity
    at the bounded yaw rate (one step: rate x dt; after 0.3 s: along the velocity)."""
    body = WorkerBody(world, box_urdf)
    body.set_state(np.array([1.0, 2.0]), np.array([0.5, 0.5]))
    assert _yaw(body.pose()[1]) == pytest.approx(
        math.radians(MAX_YAW_RATE_DPS) * world.time_step, abs=1e-6
    )
    for _ in range(round(0.3 / world.time_step)):
        body.set_state(np.array([1.0, 2.0]), np.array([0.5, 0.5]))
    pos, quat = body.pose()
    np.testing.assert_allclose(pos, [1.0, 2.0, 0.0], atol=1e-6)
    assert _yaw(quat) == pytest.approx(math.pi / 4, abs=1e-6)
    np.testing.assert_allclose(body.velocity(), [0.5, 0.5, 0.0], atol=1e-9)
    body.set_state(np.array([-1.0, 0.0]), np.zeros(2))  # standing: heading is held
    pos, quat = body.pose()
    np.testing.assert_allclose(pos, [-1.0, 0.0, 0.0], atol=1e-6)
    assert _yaw(quat) == pytest.approx(math.pi / 4, abs=1e-6)
    np.testing.assert_allclose(body.velocity(), [0.0, 0.0, 0.0], atol=1e-9)


def test_worker_body_fixed_heading_ignores_velocity(world: World, box_urdf: Path) -> None:
    """In fixed heading mode the body keeps its initial heading."""
    body = WorkerBody(world, box_urdf, heading_mode="fixed", initial_heading=math.pi / 2)
    body.set_state(np.array([0.0, 1.0]), np.array([1.0, 0.0]))
    assert _yaw(body.pose()[1]) == pytest.approx(math.pi / 2, abs=1e-6)


def test_worker_body_ignores_gravity_and_coasts_at_its_velocity(
    world: World, box_urdf: Path
) -> None:
    """Between resets gravity does not move the body; it coasts at the velocity set."""
    body = WorkerBody(world, box_urdf)
    body.set_state(np.array([1.0, 0.0]), np.zeros(2))
    for _ in range(300):
        world.step()
    np.testing.assert_allclose(body.pose()[0], [1.0, 0.0, 0.0], atol=1e-6)
    body.set_state(np.array([1.0, 0.0]), np.array([0.0, 1.0]))
    for _ in range(100):
        world.step()
    np.testing.assert_allclose(body.pose()[0], [1.0, 0.1, 0.0], atol=1e-6)


def test_worker_body_geometry_is_where_the_feet_frame_says(world: World, box_urdf: Path) -> None:
    """A ray sees the body's front face where its feet frame puts it (inertial offset handled)."""
    body = WorkerBody(world, box_urdf)
    body.set_state(np.array([2.0, 0.0]), np.zeros(2))
    world.step()
    hits = world.client.rayTestBatch([[0.0, 0.0, 1.7]], [[5.0, 0.0, 1.7]])
    assert hits[0][0] == body.body_id
    assert hits[0][2] * 5.0 == pytest.approx(2.0 - 0.15, abs=1e-6)
    miss = world.client.rayTestBatch([[0.0, 0.0, 1.8]], [[5.0, 0.0, 1.8]])  # above the head
    assert miss[0][0] == -1


def test_worker_body_follows_a_motion_model(world: World, box_urdf: Path) -> None:
    """follow() puts the body where the model says at that time."""
    body = WorkerBody(world, box_urdf)
    m = StraightCrossing(np.array([-2.0, 1.0]), np.array([2.0, 1.0]), speed=1.0)
    p, v = body.follow(m, 1.5)
    np.testing.assert_allclose(body.pose()[0], [-0.5, 1.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(body.velocity(), [1.0, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(body.position_xy, p)
    np.testing.assert_allclose(body.velocity_xy, v)


def test_worker_body_rejects_bad_heading_mode(world: World, box_urdf: Path) -> None:
    """An unknown heading mode is refused with the valid choices."""
    with pytest.raises(CellError, match="'velocity', 'fixed'"):
        WorkerBody(world, box_urdf, heading_mode="sideways")


def test_a_worker_urdf_without_the_arm_joints_is_refused(world: World, tmp_path: Path) -> None:
    """A body with no arms is a CellError naming the file and the missing joints."""
    armless = tmp_path / "armless.urdf"
    armless.write_text(BOX_WORKER_URDF.split("<joint")[0] + "</robot>\n", encoding="utf-8")
    with pytest.raises(CellError, match=r"armless\.urdf.*arm joints \['shoulder_left_yaw'"):
        WorkerBody(world, armless)


def test_worker_body_missing_urdf_is_a_cell_error(world: World, tmp_path: Path) -> None:
    """A missing worker URDF raises a CellError naming the file."""
    with pytest.raises(CellError, match=re.escape("missing.urdf")):
        WorkerBody(world, tmp_path / "missing.urdf")


def test_project_worker_urdf_stands_on_the_floor(world: World) -> None:
    """The project's worker URDF loads; its feet are on the floor where set and gravity is off."""
    body = WorkerBody(world, asset_path(WORKER_URDF))
    body.set_state(np.array([1.5, -0.5]), np.zeros(2))
    for _ in range(200):
        world.step()
    np.testing.assert_allclose(body.pose()[0], [1.5, -0.5, 0.0], atol=1e-6)
    c = world.client
    boxes = [c.getAABB(body.body_id, link) for link in range(-1, c.getNumJoints(body.body_id))]
    assert min(lo[2] for lo, _ in boxes) == pytest.approx(0.0, abs=0.05)  # reaches the floor
    assert max(hi[2] for _, hi in boxes) == pytest.approx(1.75, abs=0.1)  # a person's height
