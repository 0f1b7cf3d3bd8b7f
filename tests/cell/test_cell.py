"""The assembled cell: program from the part frames, sensor layout, stopping behaviour."""

from __future__ import annotations

import numpy as np
import pytest
from cell.sensors import fan_directions

from cell.cell import STATIONS, Cell
from safety.errors import CellError


@pytest.fixture(scope="module")
def cell():
    c = Cell(rng=np.random.default_rng(0))
    yield c
    c.close()


def test_program_grasps_exactly_at_the_part_frames(cell):
    """Every grasp/release waypoint puts the tool tip on its part frame (1e-9 m)."""
    grasps = cell.path.waypoints[cell.grasp_waypoints]
    assert len(grasps) == len(STATIONS)
    for q, name in zip(grasps, STATIONS, strict=True):
        np.testing.assert_allclose(
            cell.kinematics.tool_position(q), cell.frames[name][:3, 3], atol=1e-9
        )


def test_the_arm_never_dips_below_the_part_height_on_the_path(cell):
    """Along the whole timed cycle the tool stays at or above the grasp height (no table hit)."""
    taus = np.linspace(0.0, cell.path.duration, 2000)
    z = cell.geometry.tool_at(taus)[:, 2]
    assert z.min() >= cell.frames["place_table"][2, 3] - 1e-6


def test_every_direction_around_the_robot_has_range_sensors_and_scanners(cell):
    """Two scanners and four ultrasonic pairs are built from the mounts in the fixtures URDF."""
    kinds = [s.kind for s in cell.sensor_specs]
    assert kinds.count("scanner") == 2
    assert kinds.count("ultrasonic") == 8
    assert cell.stopping.stop_time_full_speed == pytest.approx(0.25, abs=1e-6)
    assert 0.5 < cell.max_tool_speed < 3.0


def test_the_empty_cell_background_is_finite_where_fixtures_are_seen(cell):
    """The empty-cell reference of each range sensor sees the pedestal/feeders (finite, < 3 m)."""
    bg = cell.record_background(n_sweeps=3)
    for name, ref in bg.items():
        if name.startswith("us_"):
            assert ref.shape == (1,)
            assert 0.5 < float(ref[0]) < 3.0


def test_fan_beam_spans_its_angles():
    """A 60 x 8 deg fan has unit rays reaching +-30 deg across and +-4 deg up and down."""
    d = fan_directions(60.0, 8.0, 27)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0)
    az = np.degrees(np.arctan2(d[:, 1], d[:, 0]))
    el = np.degrees(np.arcsin(d[:, 2]))
    assert az.min() == pytest.approx(-30.0) and az.max() == pytest.approx(30.0)
    assert el.min() == pytest.approx(-4.0) and el.max() == pytest.approx(4.0)
    with pytest.raises(CellError, match="vertical_fov_deg"):
        fan_directions(60.0, 0.0, 27)


def test_two_cells_live_in_one_process_independently():
    """Each cell owns its BulletClient: moving one world's robot leaves the other's alone."""
    a, b = Cell(rng=np.random.default_rng(1)), Cell(rng=np.random.default_rng(1))
    try:
        assert a.world.client._client != b.world.client._client
        link = a.spec.tool_frame
        before = b.robot.link_frame_position(link)
        q = np.array([0.5, -0.5, 0.1, 0.3])
        a.robot.set_joint_state(q, np.zeros(4))
        a.world.client.performCollisionDetection()
        np.testing.assert_allclose(b.robot.link_frame_position(link), before, atol=1e-12)
        np.testing.assert_allclose(
            a.robot.link_frame_position(link), a.kinematics.tool_position(q), atol=1e-6
        )
    finally:
        a.close()
        b.close()


def test_the_real_program_respects_the_urdf_limits(cell):
    """Sampled along the timed cycle, joints stay within the URDF position and velocity limits
    and within the documented acceleration and jerk limits (1e-6 relative slack)."""
    taus = np.linspace(0.0, cell.path.duration, 20001)
    q, dq, ddq = cell.path.sample_many(taus)
    lim = cell.limits
    assert np.all(q >= cell.spec.lower - 1e-9) and np.all(q <= cell.spec.upper + 1e-9)
    assert np.all(np.abs(dq) <= lim.max_velocity * (1 + 1e-6))
    assert np.all(lim.max_velocity <= cell.spec.max_velocity)  # read from the URDF, scaled
    assert np.all(np.abs(ddq) <= lim.max_acceleration * (1 + 1e-6))
    jerk = np.diff(ddq, axis=0) / np.diff(taus)[:, None]
    assert np.all(np.abs(jerk) <= lim.max_jerk * (1 + 1e-3))


def test_oracle_sensors_see_only_the_worker():
    """Ablation: with oracle sensing the empty cell gives no echo at all, the worker does."""
    c = Cell(rng=np.random.default_rng(0), oracle=True)
    try:
        bg = c.record_background(n_sweeps=2)
        assert all(np.all(np.isinf(v)) for v in bg.values())
        c.worker.set_state(np.array([-1.2, 0.0]), np.zeros(2))
        c.world.client.performCollisionDetection()
        r = {s.name: s.measure(0.0).ranges for s in c.sensors}
        assert np.isfinite(r["us_2"][0]) and np.isfinite(r["us_3"][0])
        # Line of sight and beam width still limit what an oracle sensor sees.
        assert any(np.isinf(v[0]) for k, v in r.items() if k.startswith("us_"))
    finally:
        c.close()


def test_collision_detection_only_steps_report_contacts_like_full_steps():
    """A kinematic world stepped by collision detection alone reports the same contacts."""
    worlds = [Cell(rng=np.random.default_rng(0)) for _ in range(2)]
    try:
        worlds[1].world.dynamics = True  # the second one runs full stepSimulation
        q = worlds[0].path.sample(0.0)[0]  # at the left feeder: the arm's reach
        counts = []
        for c in worlds:
            c.robot.set_joint_state(q, np.zeros(4))
            c.worker.set_state(np.array([0.05, 0.48]) + np.array([0.0, 0.15]), np.zeros(2))
            c.world.step()
            pts = c.world.client.getContactPoints(bodyA=c.robot.body, bodyB=c.worker.body_id)
            counts.append(len(pts))
        assert counts[0] > 0
        assert counts[0] == counts[1]
    finally:
        for c in worlds:
            c.close()
