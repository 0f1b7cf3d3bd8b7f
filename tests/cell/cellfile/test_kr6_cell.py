"""The kr6 cell (urdf/kr6): the KR 6 R900 sixx read from its URDF with the maker's ranges and
speeds, Pinocchio and PyBullet agreeing at its base pose, its program reaching every station
with the gripper down, and its sensors' beams clear of the moving arm."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fenceless.cell import Cell, CellConfig
from fenceless.cell.cellfile import cell_program, load_cell
from fenceless.cell.robot.body import Robot
from fenceless.cell.robot.kinematics import Kinematics
from fenceless.cell.sim.world import World

MAKER = {
    # joint: (lower, upper [deg], speed [deg/s], axis): kuka_kr6_support/urdf/
    # kr6r900sixx_macro.xacro @ 62c4af1c3a02141002db9de59e0c8536fab2f28b
    "joint_a1": (-170.0, 170.0, 360.0, (0, 0, -1)),
    "joint_a2": (-190.0, 45.0, 300.0, (0, 1, 0)),
    "joint_a3": (-120.0, 156.0, 360.0, (0, 1, 0)),
    "joint_a4": (-185.0, 185.0, 381.0, (-1, 0, 0)),
    "joint_a5": (-120.0, 120.0, 388.0, (0, 1, 0)),
    "joint_a6": (-350.0, 350.0, 615.0, (-1, 0, 0)),
}


@pytest.fixture(scope="module")
def cell_spec():
    """The built-in kr6 cell file."""
    return load_cell("kr6")


@pytest.fixture(scope="module")
def kin(cell_spec) -> Kinematics:
    """The KR 6 on its pedestal."""
    return Kinematics(cell_spec.robot, base=cell_spec.base_transform())


def test_the_kr6_has_the_makers_ranges_speeds_and_axes(cell_spec) -> None:
    """Every joint's position limits, velocity limit and axis as in KUKA's xacro (exactly:
    ``math.radians`` of the degrees), effort 0 (not published) accepted."""
    spec = cell_spec.robot
    assert spec.joint_names == tuple(MAKER)
    for i, (name, (lo, hi, v, axis)) in enumerate(MAKER.items()):
        assert spec.lower[i] == math.radians(lo) and spec.upper[i] == math.radians(hi), name
        assert spec.max_velocity[i] == math.radians(v), name
        assert np.array_equal(spec.joint_axes[i], axis), name
    assert np.all(spec.max_effort == 0.0)
    assert spec.max_acceleration is None and spec.link_lengths is None
    assert spec.tool_frame == "tcp"


def test_the_wrist_centre_reaches_the_datasheets_901_5_mm(kin) -> None:
    """The wrist centre's largest distance from A1 is 0.025 + 0.455 + hypot(0.420, 0.035)
    = 0.901456 m at A2 = 0, A3 = atan(35/420): the maker's 901.5 mm reach."""
    q = np.array([0.0, 0.0, math.atan2(0.035, 0.420), 0.0, 0.0, 0.0])
    p = kin.frame_positions(q, ["link_5"])[0]
    assert math.hypot(p[0], p[1]) == pytest.approx(0.025 + 0.455 + math.hypot(0.42, 0.035))
    assert p[2] == pytest.approx(0.45 + 0.4)


def test_pinocchio_and_pybullet_agree_on_every_link_at_the_base_pose(cell_spec, kin) -> None:
    """At random joint states the simulated body (loaded at the cell's base pose) and the
    kinematics put every link frame at the same place (1e-6 m)."""
    rng = np.random.default_rng(7)
    spec = cell_spec.robot
    with World() as world:
        robot = Robot(world, spec.urdf_path, spec.joint_names, base=cell_spec.base_transform())
        links = [n for n in spec.link_names if n not in ("base_link",)]
        for _ in range(10):
            q = rng.uniform(spec.lower, spec.upper)
            robot.set_joint_state(q, np.zeros(6))
            expected = kin.frame_positions(q, links)
            for name, p in zip(links, expected, strict=True):
                np.testing.assert_allclose(robot.link_frame_position(name), p, atol=1e-6)


def test_every_station_is_reached_with_the_gripper_pointing_down(cell_spec, kin) -> None:
    """Each grasp waypoint puts the tool centre point on its part frame and the approach
    waypoint 0.12 m above it, the tool's z axis down (1e-7), within the joint limits."""
    prog = cell_program(cell_spec, kin)
    down = np.array([0.0, 0.0, -1.0])
    grasps = np.flatnonzero(prog.grasps)
    for i, st in zip(grasps, cell_spec.program.stations, strict=True):
        p = cell_spec.frames[st.frame][:3, 3]
        for q, target in (
            (prog.waypoints[i], p),
            (prog.waypoints[i - 1], p + np.array([0, 0, 0.12])),
        ):
            e_p, e_z = kin.ik_error(q, target, down)
            assert e_p < 1e-7 and e_z < 1e-7
            assert cell_spec.robot.within_limits(q)


@pytest.fixture(scope="module")
def kr6_cell():
    """The kr6 cell built (its timed program and sensors)."""
    with Cell(CellConfig(cell=load_cell("kr6")), rng=np.random.default_rng(0)) as c:
        yield c


def test_no_sensor_sees_the_arm_move_over_the_program_cycle(kr6_cell) -> None:
    """Every ray of every sensor (scanners and range sensors) gives the same range at 40 joint
    states of the program cycle as at its start: the arm moves in no beam, so the empty-cell
    background (recorded with the robot at its start pose) holds. The A1 column is a cylinder
    about A1, the same at every A1 up to PyBullet's faceting of it (2 mm)."""
    c = kr6_cell
    client = c.world.client
    q0, qd0 = c.robot.joint_state()

    def ranges() -> np.ndarray:
        starts, ends, lengths = [], [], []
        for spec in c.sensor_specs:
            for d in spec.ray_directions_in_world:
                starts.append(spec.position_in_world)
                ends.append(spec.position_in_world + spec.max_range * d)
                lengths.append(spec.max_range)
        client.performCollisionDetection()
        return np.array([h[2] for h in client.rayTestBatch(starts, ends)]) * lengths

    try:
        c.robot.set_joint_state(c.path.sample(0.0)[0], np.zeros(6))
        start = ranges()
        assert np.isfinite(start).all() and (start < 3.0).any()  # the fixtures are seen
        for tau in np.linspace(0.0, c.path.duration, 40, endpoint=False):
            c.robot.set_joint_state(c.path.sample(float(tau))[0], np.zeros(6))
            np.testing.assert_allclose(ranges(), start, rtol=0.0, atol=2e-3)
    finally:
        c.robot.set_joint_state(q0, qd0)


def test_the_hazard_envelope_and_the_fields_fit_the_scanners(kr6_cell) -> None:
    """The envelope is the capsules' reach plus the largest radius (1.20 m), centred on A1, and
    zones' protective field (envelope + ISO 13855's S) lies within the scanners' range."""
    from fenceless.safety.registry import make_safeguard

    c = kr6_cell
    assert c.envelope_radius == pytest.approx(1.2047, abs=1e-3)
    ctx = c.safeguard_context(c.record_background(n_sweeps=1), cycle_time_s=0.01)
    assert ctx.axis_xy_m == (0.0, 0.0)
    zones = make_safeguard("zones", ctx)
    assert zones.radii_m["protective"] == c.envelope_radius + zones.protective_distance_m


def test_the_kr6s_pfl_floor_is_zero_because_a_short_workers_face_is_within_its_reach(
    kr6_cell,
) -> None:
    """The KR 6's links rise to 1.374 m over its program, above where a 1.50 m adult's face
    begins (1.52 m x 1.50/1.75 = 1.303 m): a contact there is never permissible, so the PFL
    floor is 0 and pfl changes nothing on this cell (fenceless.safety.pfl)."""
    from fenceless.safety.pfl.floor import context_floor

    ctx = kr6_cell.safeguard_context({}, cycle_time_s=0.01)
    assert ctx.robot_height_band_m[1] == pytest.approx(1.374, abs=1e-3)
    f = context_floor(ctx, clamping=True)
    assert f.override == 0.0 and f.region in ("face", "skull_forehead")
