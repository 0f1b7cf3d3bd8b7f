"""The cell's URDFs: they load everywhere, the spec is read from them, and bad ones are refused."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from lxml import etree

from fenceless.cell.assets import FIXTURES_URDF, ROBOT_URDF, WORKER_URDF, asset_path
from fenceless.cell.errors import CellError
from fenceless.cell.people.arm import arm_link_names
from fenceless.cell.robot.kinematics import Kinematics
from fenceless.cell.robot.model import CollisionShape, RobotSpec
from fenceless.cell.robot.urdf import read_frames, read_robot_spec
from fenceless.cell.sensors.layout import sensors_from_frames
from fenceless.cell.sim.world import World
from fenceless.safety.sensing import SensorSpec

SCARA = asset_path(ROBOT_URDF)
WORKER = asset_path(WORKER_URDF)
FIXTURES = asset_path(FIXTURES_URDF)
ALL_URDFS = [SCARA, WORKER, FIXTURES]
MOVING_LINKS = ("arm1", "arm2", "quill", "flange", "eoat", "tool")
PART_FRAMES = ("pick_left", "place_table", "pick_right")


@pytest.fixture(scope="module")
def spec() -> RobotSpec:
    """The SCARA read from its URDF."""
    return read_robot_spec(SCARA)


@pytest.fixture(scope="module")
def kin(spec: RobotSpec) -> Kinematics:
    """The SCARA's Pinocchio kinematics."""
    return Kinematics(spec)


@pytest.fixture(scope="module")
def frames() -> dict[str, np.ndarray]:
    """The fixtures' frames (part positions, sensor mounts) in the world."""
    return read_frames(FIXTURES)


def _links(world: World, body: int) -> dict[str, int]:
    c = world.client
    out = {c.getBodyInfo(body)[0].decode(): -1}
    for i in range(c.getNumJoints(body)):
        out[c.getJointInfo(body, i)[12].decode()] = i
    return out


def _aabb(world: World, body: int, links: list[int] | None = None) -> tuple[np.ndarray, np.ndarray]:
    c = world.client
    idx = links if links is not None else list(range(-1, c.getNumJoints(body)))
    boxes = [c.getAABB(body, i) for i in idx]
    lo = np.min([b[0] for b in boxes], axis=0)
    hi = np.max([b[1] for b in boxes], axis=0)
    return lo, hi


def _set_q(world: World, body: int, spec: RobotSpec, q: np.ndarray) -> None:
    c = world.client
    by_name = {c.getJointInfo(body, i)[1].decode(): i for i in range(c.getNumJoints(body))}
    for name, v in zip(spec.joint_names, q, strict=True):
        c.resetJointState(body, by_name[name], float(v))


# ------------------------------------------------------------------------ loading


@pytest.mark.parametrize("path", ALL_URDFS, ids=lambda p: p.name)
def test_urdf_loads_in_pybullet_with_its_inertias(world: World, path: Path) -> None:
    """PyBullet loads the URDF, and every non-base link keeps the mass written in the file."""
    body = world.load_urdf(path)
    urdf = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False)
    masses = {lk.name: lk.inertial.mass for lk in urdf.robot.links}
    links = _links(world, body)
    assert set(links) == set(masses)
    for name, idx in links.items():
        if idx >= 0:
            assert world.client.getDynamicsInfo(body, idx)[0] == pytest.approx(masses[name])


@pytest.mark.parametrize("path", ALL_URDFS, ids=lambda p: p.name)
def test_urdf_loads_in_pinocchio(path: Path) -> None:
    """Pinocchio builds a model with one frame per URDF link; the moving mass is the sum of the
    moving links' masses (the robot's arm, the worker's arms; fixed links are merged into the
    fixed base)."""
    model = pin.buildModelFromUrdf(str(path))
    urdf = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False)
    bodies = {f.name for f in model.frames if f.type == pin.FrameType.BODY}
    assert bodies == {lk.name for lk in urdf.robot.links}
    moving_links = {
        SCARA: MOVING_LINKS,
        WORKER: arm_link_names("left") + arm_link_names("right"),
    }.get(path, ())
    moving = sum(urdf.link_map[n].inertial.mass for n in moving_links)
    assert model.nq == {SCARA: 4, WORKER: 6}.get(path, 0)
    assert pin.computeTotalMass(model, model.createData()) == pytest.approx(moving)


@pytest.mark.parametrize("path", ALL_URDFS, ids=lambda p: p.name)
def test_urdf_loads_in_yourdfpy_and_validates(path: Path) -> None:
    """yourdfpy loads the URDF with its scene graph and finds no validation error."""
    urdf = yourdfpy.URDF.load(str(path), load_meshes=False)
    assert urdf.validate()
    assert urdf.base_link in urdf.link_map


def test_every_link_of_every_urdf_has_a_positive_definite_inertial() -> None:
    """Each link in each URDF carries a mass > 0 and a positive-definite inertia matrix."""
    for path in ALL_URDFS:
        urdf = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False)
        for lk in urdf.robot.links:
            assert lk.inertial is not None, (path.name, lk.name)
            assert lk.inertial.mass > 0.0, (path.name, lk.name)
            assert np.all(np.linalg.eigvalsh(lk.inertial.inertia) > 0.0), (path.name, lk.name)


# ------------------------------------------------------------------------ the spec


def test_spec_limits_equal_the_urdf_text(spec: RobotSpec) -> None:
    """Joint names, types and all four limits of the spec are the numbers written in the URDF."""
    root = ET.parse(SCARA).getroot()
    joints = {j.get("name"): j for j in root.iter("joint")}
    assert spec.joint_names == ("j1", "j2", "j3", "j4")
    for i, name in enumerate(spec.joint_names):
        j = joints[name]
        lim = j.find("limit")
        assert lim is not None
        assert spec.joint_types[i] == j.get("type")
        assert spec.lower[i] == float(lim.get("lower", "nan"))
        assert spec.upper[i] == float(lim.get("upper", "nan"))
        assert spec.max_velocity[i] == float(lim.get("velocity", "nan"))
        assert spec.max_effort[i] == float(lim.get("effort", "nan"))


def test_spec_link_lengths_are_the_rh6fhd_arms(spec: RobotSpec) -> None:
    """Arm lengths read from the joint origins are those of the RH-6FH5520: 325 mm and 225 mm."""
    np.testing.assert_allclose(spec.link_lengths, [0.325, 0.225], atol=1e-12)
    assert spec.reach == pytest.approx(0.55)
    assert spec.base_link == "base_link"
    assert spec.tool_frame == "tool"
    assert spec.link_names[0] == "base_link"
    assert spec.link_names[-1] == "tool"


def test_spec_j3_moves_the_tool_down_by_its_stroke(kin: Kinematics, spec: RobotSpec) -> None:
    """Positive q3 lowers the tool; the full 0.2 m stroke takes it from the top to the bottom."""
    assert spec.lower[2] == 0.0
    assert spec.upper[2] == pytest.approx(0.2)
    top = kin.tool_position(np.zeros(4))
    bottom = kin.tool_position(np.array([0.0, 0.0, spec.upper[2], 0.0]))
    np.testing.assert_allclose(top - bottom, [0.0, 0.0, 0.2], atol=1e-12)


def test_spec_refuses_an_out_of_range_joint_name(spec: RobotSpec) -> None:
    """Asking for a joint that does not exist names it and lists the valid ones."""
    with pytest.raises(CellError, match=r"'j9'.*'j1'"):
        spec.joint_index("j9")


# ------------------------------------------------------------------------ refusals

Mutation = Callable[[etree._Element], None]


def _find(root: etree._Element, tag: str, name: str) -> etree._Element:
    el = root.find(f"{tag}[@name='{name}']")
    assert el is not None
    return el


def _set_limit(joint: str, attr: str, value: str) -> Mutation:
    def m(root: etree._Element) -> None:
        lim = _find(root, "joint", joint).find("limit")
        assert lim is not None
        lim.set(attr, value)

    return m


def _remove_link_inertial(link: str) -> Mutation:
    def m(root: etree._Element) -> None:
        lk = _find(root, "link", link)
        inertial = lk.find("inertial")
        assert inertial is not None
        lk.remove(inertial)

    return m


def _set_inertial(link: str, path: str, attr: str, value: str) -> Mutation:
    def m(root: etree._Element) -> None:
        el = _find(root, "link", link).find(path)
        assert el is not None
        el.set(attr, value)

    return m


def _retarget_child(joint: str, child: str) -> Mutation:
    def m(root: etree._Element) -> None:
        el = _find(root, "joint", joint).find("child")
        assert el is not None
        el.set("link", child)

    return m


def _remove_tool(root: etree._Element) -> None:
    root.remove(_find(root, "link", "tool"))
    root.remove(_find(root, "joint", "tool_joint"))


def _mesh_collision(root: etree._Element) -> None:
    geom = _find(root, "link", "arm1").find("collision/geometry")
    assert geom is not None
    for child in list(geom):
        geom.remove(child)
    etree.SubElement(geom, "mesh", filename="arm1.stl")


BROKEN: dict[str, tuple[Mutation, str]] = {
    "joint_to_missing_link": (_retarget_child("j2", "arm_missing"), r"joint 'j2'.*'arm_missing'"),
    "no_tool_frame": (_remove_tool, r"no link 'tool'"),
    "link_without_inertial": (_remove_link_inertial("arm1"), r"link 'arm1' has no <inertial>"),
    "zero_mass": (_set_inertial("arm2", "inertial/mass", "value", "0"), r"link 'arm2'.*mass"),
    "negative_inertia": (
        _set_inertial("quill", "inertial/inertia", "ixx", "-0.01"),
        r"link 'quill'.*positive-definite",
    ),
    "lower_equals_upper": (_set_limit("j1", "lower", "2.9671"), r"joint 'j1'.*lower < upper"),
    "zero_velocity": (_set_limit("j3", "velocity", "0"), r"joint 'j3'.*velocity=0.*> 0"),
    "negative_effort": (_set_limit("j4", "effort", "-1"), r"joint 'j4'.*effort=-1.*>= 0"),
    "mesh_collision": (_mesh_collision, r"link 'arm1'.*not a primitive"),
}


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_broken_robot_urdf_is_refused_naming_file_and_element(tmp_path: Path, case: str) -> None:
    """A SCARA URDF with one defect is refused with a CellError naming the file and element."""
    mutate, pattern = BROKEN[case]
    tree = etree.parse(str(SCARA))
    mutate(tree.getroot())
    bad = tmp_path / f"{case}.urdf"
    tree.write(str(bad))
    with pytest.raises(CellError, match=pattern) as info:
        read_robot_spec(bad)
    assert str(bad) in str(info.value)


def test_missing_urdf_file_is_refused(tmp_path: Path) -> None:
    """A URDF path that does not exist is a CellError naming the path."""
    missing = tmp_path / "nowhere.urdf"
    with pytest.raises(CellError, match="does not exist") as info:
        read_robot_spec(missing)
    assert str(missing) in str(info.value)
    with pytest.raises(CellError, match="does not exist"):
        read_frames(missing)


def test_urdf_that_does_not_parse_is_refused(tmp_path: Path) -> None:
    """Truncated XML is a CellError saying the XML does not parse, naming the file."""
    bad = tmp_path / "truncated.urdf"
    bad.write_text(SCARA.read_text()[:500])
    with pytest.raises(CellError, match="XML does not parse") as info:
        read_robot_spec(bad)
    assert str(bad) in str(info.value)
    with pytest.raises(CellError, match="XML does not parse"):
        read_frames(bad)


def test_non_robot_xml_is_refused(tmp_path: Path) -> None:
    """Well-formed XML whose root is not <robot> is refused."""
    bad = tmp_path / "sdf.urdf"
    bad.write_text("<sdf version='1.6'><model name='x'/></sdf>")
    with pytest.raises(CellError, match="expected <robot>"):
        read_robot_spec(bad)


# ------------------------------------------------------------------------ the robot in the cell


def test_arm_plane_is_at_torso_height_and_tool_reaches_the_table(
    world: World, kin: Kinematics, spec: RobotSpec
) -> None:
    """The arm capsules lie inside the worker's torso height band; the tool at the bottom of its
    stroke is below the top of a 0.04 m part on the 0.75 m table but above the table top."""
    worker = world.load_urdf(WORKER)
    wl = _links(world, worker)
    torso_lo, torso_hi = _aabb(world, worker, [wl["torso"]])
    seg = kin.link_segments(np.zeros(4))
    r = kin.link_radii
    arm_lo = min(seg[0, :, 2].min() - r[0], seg[1, :, 2].min() - r[1])
    arm_hi = max(seg[0, :, 2].max() + r[0], seg[1, :, 2].max() + r[1])
    assert torso_lo[2] < arm_lo < arm_hi < torso_hi[2]
    z_bottom = kin.tool_position(np.array([0.0, 0.0, spec.upper[2], 0.0]))[2]
    assert 0.75 < z_bottom < 0.79


def test_robot_base_and_pedestal_keep_clear_of_the_table(world: World) -> None:
    """The pedestal, robot base and floor plate do not overlap the work table or the feeders."""
    robot = world.load_urdf(SCARA)
    fixtures = world.load_urdf(FIXTURES)
    rl, fl = _links(world, robot), _links(world, fixtures)
    for r_name in ("base_link", "pedestal", "robot_base"):
        rlo, rhi = _aabb(world, robot, [rl[r_name]])
        for f_name in ("work_table", "feeder_left", "feeder_right"):
            flo, fhi = _aabb(world, fixtures, [fl[f_name]])
            overlap = np.all(rlo < fhi) and np.all(flo < rhi)
            assert not overlap, (r_name, f_name)


# ------------------------------------------------------------------------ the worker


def test_worker_is_175_tall_and_045_wide_standing_on_the_floor(world: World) -> None:
    """The worker's collision geometry spans z 0..1.75 m and 0.40-0.50 m across, centred on its
    feet frame, and weighs about 75 kg."""
    body = world.load_urdf(WORKER, base_position=(1.0, 2.0, 0.0))
    lo, hi = _aabb(world, body)
    pad = 0.002  # PyBullet's AABB margin
    assert lo[2] == pytest.approx(0.0, abs=pad)
    assert hi[2] == pytest.approx(1.75, abs=pad)
    width = hi[1] - lo[1] - 2 * 0.001
    assert 0.40 <= width <= 0.50 + 2 * pad
    assert (lo[0] + hi[0]) / 2 == pytest.approx(1.0, abs=pad)
    assert (lo[1] + hi[1]) / 2 == pytest.approx(2.0, abs=pad)
    urdf = yourdfpy.URDF.load(str(WORKER), build_scene_graph=False, load_meshes=False)
    total = sum(lk.inertial.mass for lk in urdf.robot.links)
    assert total == pytest.approx(75.0, abs=1.0)


@pytest.mark.parametrize(
    ("z", "part"),
    [
        (0.1, "legs"),
        (0.2, "legs"),
        (0.4, "legs"),
        (1.2, "torso"),
        (0.75, "hand_left"),
        (1.0, "forearm_left"),
        (1.3, "upper_arm_left"),
    ],
)
def test_worker_is_seen_at_its_real_heights(world: World, z: float, part: str) -> None:
    """Horizontal rays at scanner, torso and hanging-arm heights hit the body part that is
    there (a ray from the left side meets the left arm's hand, forearm or upper arm)."""
    body = world.load_urdf(WORKER)
    links = _links(world, body)
    c = world.client
    c.performCollisionDetection()
    side_on = part.endswith("_left")
    y = {"legs": 0.09, "torso": 0.0}.get(part, 0.0)
    start = (0.0, 2.0, z) if side_on else (2.0, y, z)
    end = (0.0, -2.0, z) if side_on else (-2.0, y, z)
    hit = c.rayTest(start, end)[0]
    assert hit[0] == body
    assert hit[1] == links[part]


def test_worker_head_top_is_at_175(world: World) -> None:
    """A ray down the body axis first meets the head at 1.75 m."""
    body = world.load_urdf(WORKER)
    world.client.performCollisionDetection()
    hit = world.client.rayTest((0.0, 0.0, 3.0), (0.0, 0.0, 0.0))[0]
    assert hit[0] == body
    assert hit[1] == _links(world, body)["head"]
    assert hit[3][2] == pytest.approx(1.75, abs=1e-3)


# ------------------------------------------------------------------------ fixtures


def test_fixture_frames_are_all_present(frames: dict[str, np.ndarray]) -> None:
    """The fixtures name three part positions, two scanner mounts and eight range-sensor mounts."""
    for name in PART_FRAMES:
        assert name in frames
    assert sorted(k for k in frames if k.startswith("mount_scanner_")) == [
        f"mount_scanner_{k}" for k in range(2)
    ]
    assert sorted(k for k in frames if k.startswith("mount_us_")) == [
        f"mount_us_{k}" for k in range(8)
    ]


def test_scanner_mounts_are_at_02_just_outside_the_pedestal(
    world: World, frames: dict[str, np.ndarray]
) -> None:
    """Both scanners sit at H = 0.2 m, level, within 0.1 m outside the pedestal, on opposite
    corners, with no robot geometry at their optical centres."""
    robot = world.load_urdf(SCARA)
    plo, phi = _aabb(world, robot, [_links(world, robot)["pedestal"]])
    centres = []
    for k in range(2):
        T = frames[f"mount_scanner_{k}"]
        p = T[:3, 3]
        assert p[2] == pytest.approx(0.2, abs=1e-12)
        assert T[2, 0] == pytest.approx(0.0, abs=1e-12)  # boresight horizontal
        outside = np.maximum(np.maximum(plo[:2] - p[:2], p[:2] - phi[:2]), 0.0)
        assert 0.0 < np.linalg.norm(outside) < 0.1
        centres.append(p[:2])
    assert np.dot(centres[0], centres[1]) < 0.0  # opposite corners


def test_two_270_degree_scanners_see_all_around_the_robot(
    world: World, frames: dict[str, np.ndarray]
) -> None:
    """Every direction around the J1 axis (a 1.0 m circle at scan height) lies in the 270 deg
    field of view of a scanner whose line of sight to it is not blocked by the robot."""
    robot = world.load_urdf(SCARA)
    c = world.client
    c.performCollisionDetection()
    for a in np.linspace(0.0, 2.0 * math.pi, 180, endpoint=False):
        target = np.array([math.cos(a), math.sin(a), 0.2])
        seen = False
        for k in range(2):
            T = frames[f"mount_scanner_{k}"]
            d = target - T[:3, 3]
            off_boresight = math.acos(np.clip(d @ T[:3, 0] / np.linalg.norm(d), -1.0, 1.0))
            if off_boresight <= math.radians(135.0):
                hit = c.rayTest(T[:3, 3].tolist(), target.tolist())[0]
                seen = seen or hit[0] != robot
        assert seen, f"direction {math.degrees(a):.0f} deg is blind"


def _range_sensor_beams(frames: dict[str, np.ndarray]) -> dict[str, SensorSpec]:
    """The mounted range sensors (the default layout's ``us_*``), by mount name."""
    specs = sensors_from_frames(frames)
    return {f"mount_{s.name}": s for s in specs if s.name.startswith("us_")}


def test_range_sensor_mounts_surround_the_robot_below_the_arms(
    frames: dict[str, np.ndarray], kin: Kinematics
) -> None:
    """The 8 range sensors are at 0.5 m, 1.6-2.0 m from the J1 axis, below the lowest point of
    the arms, with level boresights looking within 15 deg of the J1 axis, on four sides; the
    lower edge of their beam meets the floor beyond their range (no floor echo)."""
    seg = kin.link_segments(np.zeros(4))
    arm_bottom = min(seg[0, :, 2].min() - kin.link_radii[0], seg[1, :, 2].min() - kin.link_radii[1])
    beams = _range_sensor_beams(frames)
    assert sorted(beams) == [f"mount_us_{k}" for k in range(8)]
    sides = set()
    for k in range(8):
        T = frames[f"mount_us_{k}"]
        p, x = T[:3, 3], T[:3, 0]
        assert p[2] == pytest.approx(0.5)
        assert p[2] < arm_bottom
        assert 1.6 <= np.hypot(p[0], p[1]) <= 2.0
        assert x[2] == pytest.approx(0.0, abs=1e-9)  # level
        inward = -p[:2] / np.linalg.norm(p[:2])
        horizontal = x[:2] / np.linalg.norm(x[:2])
        assert math.degrees(math.acos(float(horizontal @ inward))) < 15.0
        sides.add(round(math.degrees(math.atan2(p[1], p[0])) / 45.0) % 8)
        spec = beams[f"mount_us_{k}"]
        half_elevation = spec.beam_half_angles_rad[1]  # type: ignore[index]
        assert half_elevation == pytest.approx(math.radians(4.0))
        assert p[2] / math.tan(half_elevation) > spec.max_range  # 7.15 m > 7 m
    assert len(sides) == 4


def test_range_sensors_do_not_see_the_moving_robot(
    world: World, frames: dict[str, np.ndarray], spec: RobotSpec, kin: Kinematics
) -> None:
    """Rays filling each range sensor's beam (60 deg across, 8 deg up-down, to its range) never
    hit a moving robot link, even with the tool at the bottom of its stroke over each part
    position or anywhere within the joint limits."""
    robot = world.load_urdf(SCARA)
    world.load_urdf(FIXTURES)
    moving = {_links(world, robot)[n] for n in MOVING_LINKS}
    c = world.client
    rng = np.random.default_rng(3)
    configs = [
        kin.inverse_kinematics(frames[n][:3, 3] - [0, 0, 0.01], 0.0, e)
        for n in PART_FRAMES
        for e in (1, -1)
    ]
    configs += [rng.uniform(spec.lower, spec.upper) for _ in range(6)]
    beams = _range_sensor_beams(frames)
    for q in configs:
        _set_q(world, robot, spec, q)
        c.performCollisionDetection()
        starts, ends = [], []
        for k in range(8):
            T = frames[f"mount_us_{k}"]
            us = beams[f"mount_us_{k}"]
            ta, te = (math.tan(h) for h in us.beam_half_angles_rad)  # type: ignore[union-attr]
            for u in np.linspace(-1.0, 1.0, 13):  # the pyramid |y| <= x tan a, |z| <= x tan e
                for v in np.linspace(-1.0, 1.0, 5):
                    d = T[:3, :3] @ np.array([1.0, u * ta, v * te])
                    starts.append(T[:3, 3])
                    ends.append(T[:3, 3] + us.max_range * d / np.linalg.norm(d))
        for hit in c.rayTestBatch(starts, ends):
            assert not (hit[0] == robot and hit[1] in moving), q


def test_part_positions_are_reachable_in_both_elbow_configurations(
    frames: dict[str, np.ndarray], kin: Kinematics, spec: RobotSpec
) -> None:
    """Each part position is within the SCARA's reach and its tool z range, and the analytic IK
    puts the tool exactly there within the joint limits with either elbow."""
    z_top = kin.tool_position(np.zeros(4))[2]
    z_bottom = kin.tool_position(np.array([0.0, 0.0, spec.upper[2], 0.0]))[2]
    for name in PART_FRAMES:
        p = frames[name][:3, 3]
        assert 0.2 < np.hypot(p[0], p[1]) < spec.reach
        assert z_bottom < p[2] < z_top
        for elbow in (1, -1):
            q = kin.inverse_kinematics(p, 0.0, elbow)
            assert spec.within_limits(q)
            np.testing.assert_allclose(kin.tool_position(q), p, atol=1e-9)


def test_part_positions_sit_on_their_stations(world: World, frames: dict[str, np.ndarray]) -> None:
    """Straight below each part position, 0.02 m down, is the surface of a table or feeder tray."""
    body = world.load_urdf(FIXTURES)
    links = _links(world, body)
    c = world.client
    c.performCollisionDetection()
    expect = {"pick_left": "feeder_left", "place_table": "work_table", "pick_right": "feeder_right"}
    for name, station in expect.items():
        p = frames[name][:3, 3]
        hit = c.rayTest(p.tolist(), (p - [0, 0, 0.5]).tolist())[0]
        assert hit[0] == body
        assert hit[1] == links[station]
        assert hit[3][2] == pytest.approx(p[2] - 0.02, abs=1e-4)


# ------------------------------------------------------------------------ package data


def test_the_urdfs_ship_inside_the_urdf_package() -> None:
    """asset_path finds each URDF in the top-level urdf/ folder (the package fenceless.urdf),
    one folder per robot; an unknown name is a CellError."""
    for name in (ROBOT_URDF, FIXTURES_URDF, WORKER_URDF):
        p = asset_path(name)
        assert p.is_file() and p.parent.parent.name == "urdf"
    with pytest.raises(CellError, match=r"'nothing\.urdf' is not installed"):
        asset_path("nothing.urdf")


def test_spec_and_collision_arrays_are_read_only(spec: RobotSpec) -> None:
    """The spec's limits and its collision shapes' arrays cannot be changed in place."""
    with pytest.raises(ValueError, match="read-only"):
        spec.upper[0] = 10.0
    shape = next(s for shapes in spec.collision_shapes.values() for s in shapes)
    with pytest.raises(ValueError, match="read-only"):
        shape.size[0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        shape.transform_shape_to_link[0, 3] = 1.0


def test_a_collision_shape_is_validated() -> None:
    """Unknown kinds, wrong size counts and non-positive sizes are refused naming the link."""
    with pytest.raises(CellError, match=r"link 'x'.*'cone'"):
        CollisionShape("x", "cone", np.eye(4), np.ones(1))
    with pytest.raises(CellError, match=r"link 'x'.*expected 3"):
        CollisionShape("x", "box", np.eye(4), np.ones(2))
    with pytest.raises(CellError, match="expected all > 0"):
        CollisionShape("x", "sphere", np.eye(4), np.zeros(1))
