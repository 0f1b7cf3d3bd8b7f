"""A cell is data: the built-in cell files, the cell file's checks (one line naming the file and
the field) and a cell moved to another base pose."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from fenceless.cell.assets import FIXTURES_URDF, ROBOT_URDF, asset_path
from fenceless.cell.cellfile import (
    BUILTIN_CELLS,
    CellFileError,
    cell_program,
    check_cell,
    load_cell,
)
from fenceless.cell.robot.kinematics import Kinematics
from fenceless.cell.robot.urdf import read_frames, read_robot_spec
from fenceless.cell.sensors.layout import LAYOUTS

SCARA_STATIONS = ("pick_left", "place_table", "pick_right", "place_table")


def test_the_scara_cell_file_is_todays_cell() -> None:
    """The built-in ``scara`` cell names the shipped SCARA and fixtures URDFs at the origin,
    today's four stations, 0.5 of the catalogue speeds and the named layouts of before."""
    cell = load_cell("scara")
    assert cell.is_default and cell.name == "scara"
    assert cell.robot_urdf == asset_path(ROBOT_URDF).resolve()
    assert cell.fixtures_urdf == asset_path(FIXTURES_URDF).resolve()
    assert np.array_equal(cell.base_transform(), np.eye(4))
    assert tuple(s.frame for s in cell.program.stations) == SCARA_STATIONS
    assert {s.approach_m for s in cell.program.stations} == {0.12}
    assert {s.dwell_s for s in cell.program.stations} == {0.25}
    assert cell.program.speed == 0.5
    assert dict(cell.layouts) == LAYOUTS


def test_the_scara_programs_waypoints_are_the_analytic_ik_of_its_part_frames() -> None:
    """Each grasp waypoint is the SCARA's analytic IK (elbow +1, yaw 0) of its part frame, and
    the one before it the same 0.12 m higher: the program of before, bit for bit."""
    spec = read_robot_spec(asset_path(ROBOT_URDF))
    kin = Kinematics(spec)
    frames = read_frames(asset_path(FIXTURES_URDF))
    prog = cell_program(load_cell("scara"))
    grasps = np.flatnonzero(prog.grasps)
    assert len(grasps) == 4
    for i, name in zip(grasps, SCARA_STATIONS, strict=True):
        p = frames[name][:3, 3]
        assert np.array_equal(prog.waypoints[i], kin.inverse_kinematics(p))
        above = p + np.array([0.0, 0.0, 0.12])
        assert np.array_equal(prog.waypoints[i - 1], kin.inverse_kinematics(above))
    assert np.array_equal(prog.dwells, np.where(prog.grasps, 0.25, 0.0))


@pytest.mark.parametrize("name", sorted(BUILTIN_CELLS))
def test_every_built_in_cell_loads_solves_its_program_and_pickles_by_name(name: str) -> None:
    """A built-in cell reads its URDFs, reaches every station within the joint limits, and a
    pickled cell comes back as the same (cached) object."""
    cell = check_cell(load_cell(name))
    prog = cell_program(cell)
    assert prog.grasps.sum() == len(cell.program.stations)
    for q in prog.waypoints:
        assert cell.robot.within_limits(q)
    assert pickle.loads(pickle.dumps(cell)) is cell


# ------------------------------------------------------------------ a cell file of one's own

SCARA_DIR = asset_path("scara/cell.toml").parent


def _cell_text(**replace: str) -> str:
    """The scara cell file with absolute URDF paths, lines replaced by key."""
    text = (SCARA_DIR / "cell.toml").read_text()
    text = text.replace('"scara_rh6fhd.urdf"', f'"{SCARA_DIR / "scara_rh6fhd.urdf"}"')
    text = text.replace('"cell_fixtures.urdf"', f'"{SCARA_DIR / "cell_fixtures.urdf"}"')
    text = text.replace('name = "scara"', 'name = "mine"')
    for old, new in replace.items():
        assert old in text, old
        text = text.replace(old, new)
    return text


def _broken_urdf(tmp_path: Path, mutate) -> str:
    tree = etree.parse(str(SCARA_DIR / "scara_rh6fhd.urdf"))
    mutate(tree.getroot())
    path = tmp_path / "robot.urdf"
    tree.write(str(path))
    return str(path)


def _without_limit(root) -> None:
    joint = next(j for j in root.iter("joint") if j.get("name") == "j2")
    joint.remove(joint.find("limit"))


def _mesh(root) -> None:
    link = next(lk for lk in root.iter("link") if lk.get("name") == "arm2")
    geom = link.find("collision/geometry")
    for child in list(geom):
        geom.remove(child)
    etree.SubElement(geom, "mesh", filename="arm2.stl")


BAD_CELLS = {
    "unknown_top_key": ({'name = "mine"': 'name = "mine"\ncolour = "red"'}, None, r"colour"),
    "unknown_robot_key": (
        {'tool_frame = "tool"': 'tool_frame = "tool"\nspeed = 1'},
        None,
        r"unknown fields \['speed'\] in \[robot\]",
    ),
    "missing_tool_frame": (
        {'tool_frame = "tool"': 'tool_frame = "tool9"'},
        None,
        r"robot\.tool_frame: .*no link 'tool9'",
    ),
    "joint_without_limits": ({}, _without_limit, r"robot\.urdf: .*joint 'j2'.*<limit"),
    "mesh_collision": ({}, _mesh, r"robot\.urdf: .*link 'arm2'.*not a primitive"),
    "station_frame_missing": (
        {'{ frame = "pick_right" }': '{ frame = "pick_nowhere" }'},
        None,
        r"program\.stations\[2\]\.frame = 'pick_nowhere'",
    ),
    "unreachable_station": (
        {'{ frame = "pick_right" }': "{ position_m = [2.0, 0.0, 0.8] }"},
        None,
        r"program\.stations\[2\]: station .* 2\.0000 m from the J1 axis",
    ),
    "unknown_mount": (
        {'mounts = ["scanner_0", "scanner_1"]': 'mounts = ["scanner_9"]'},
        None,
        r"layouts\.scanners_only: .*\['scanner_9'\]",
    ),
    "speed_out_of_range": ({"speed = 0.5": "speed = 2.0"}, None, r"program\.speed = 2\.0"),
    "stations_and_waypoints": (
        {"approach_m = 0.12": "approach_m = 0.12\nwaypoints = []"},
        None,
        r"either stations or waypoints",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_CELLS))
def test_a_bad_cell_file_is_refused_naming_the_file_and_the_field(tmp_path: Path, case) -> None:
    """Each defect gives one CellFileError naming the cell file and the field."""
    replace, mutate, pattern = BAD_CELLS[case]
    text = _cell_text(**replace)
    if mutate is not None:
        text = text.replace(str(SCARA_DIR / "scara_rh6fhd.urdf"), _broken_urdf(tmp_path, mutate))
    path = tmp_path / "cell.toml"
    path.write_text(text)
    with pytest.raises(CellFileError, match=pattern) as info:
        check_cell(load_cell(path))
    message = str(info.value)
    assert str(path.resolve()) in message and "\n" not in message


def test_an_unknown_cell_name_lists_the_built_in_cells() -> None:
    """A name that is neither a built-in cell nor a file lists the valid names."""
    with pytest.raises(CellFileError, match=r"unknown cell 'kr7'; valid choices: \['kr6'"):
        load_cell("kr7")


def test_a_cell_moved_on_its_base_moves_the_robot_in_pinocchio_and_pybullet(tmp_path) -> None:
    """With ``base_xyz_m``/``base_rpy_deg`` the kinematics and the simulated body agree on every
    link frame, and the tool is the unmoved tool carried by the base pose."""
    from fenceless.cell.robot.body import Robot
    from fenceless.cell.sim.world import World

    moved = {
        "base_xyz_m = [0.0, 0.0, 0.0]": "base_xyz_m = [0.3, -0.2, 0.1]",
        "base_rpy_deg = [0.0, 0.0, 0.0]": "base_rpy_deg = [0.0, 0.0, 30.0]",
    }
    text = _cell_text(**moved)
    path = tmp_path / "cell.toml"
    path.write_text(text)
    cell = load_cell(path)
    base = cell.base_transform()
    kin = Kinematics(cell.robot, base=base)
    plain = Kinematics(cell.robot)
    rng = np.random.default_rng(3)
    with World() as world:
        robot = Robot(world, cell.robot_urdf, cell.robot.joint_names, base=base)
        for _ in range(5):
            q = rng.uniform(cell.robot.lower, cell.robot.upper)
            robot.set_joint_state(q, np.zeros_like(q))
            T = kin.transform_tool_to_world(q)
            assert np.allclose(T, base @ plain.transform_tool_to_world(q), atol=1e-12)
            for link in ("arm1", "arm2", "tool"):
                p = kin.frame_positions(q, [link])[0]
                assert np.allclose(robot.link_frame_position(link), p, atol=1e-6)
    assert np.allclose(kin.base_axis_xy, [0.3, -0.2])
