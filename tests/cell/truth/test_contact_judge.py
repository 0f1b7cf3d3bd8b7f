"""Contacts judged by the ISO/TS 15066 body model (fenceless.cell.truth.contact_judge): body
regions, the limit, clamping, the robot's effective mass, and a contact in the real cell."""

from __future__ import annotations

import numpy as np
import pytest

from fenceless.cell.assets import WORKER_URDF, asset_path
from fenceless.cell.people.body import WorkerBody
from fenceless.cell.robot.kinematics import Kinematics
from fenceless.cell.robot.urdf import read_robot_spec
from fenceless.cell.sim.world import World
from fenceless.cell.truth.contact_judge import (
    body_region_of,
    is_clamped,
    judge_contact,
)
from fenceless.safety.body_model import region


@pytest.mark.parametrize(
    ("link", "z", "expected"),
    [
        ("hand_right", 1.0, "hand"),
        ("forearm_left", 1.0, "lower_arm"),
        ("upper_arm_right", 1.3, "upper_arm"),
        ("legs", 0.3, "lower_leg"),
        ("legs", 0.7, "thigh"),
        ("torso", 0.95, "pelvis"),
        ("torso", 1.1, "abdomen"),
        ("torso", 1.3, "chest"),
        ("head", 1.5, "neck"),
        ("head", 1.65, "face"),
    ],
)
def test_worker_links_map_to_the_ts_body_regions(link, z, expected):
    """Each worker link (and height where a link spans several) gets its TS region."""
    assert body_region_of(link, z) == expected


def test_the_pfl_floors_height_bands_are_the_judges_regions() -> None:
    """fenceless.safety.pfl.regions's bands for the 1.75 m worker give the judge's region at every
    height of the torso, legs and head (the safety side cannot import the judge)."""
    from fenceless.cell.truth import contact_judge as judge
    from fenceless.safety.pfl.regions import REGION_HEIGHTS_M

    links = (("legs", 0.0, 0.88), ("torso", 0.88, 1.46), ("head", 1.46, 1.75))
    for link, lo, hi in links:
        for z in np.linspace(lo + 1e-6, hi - 1e-6, 200):
            name = judge.body_region_of(link, float(z))
            a, b = REGION_HEIGHTS_M[name]
            assert a <= z <= b, (link, z, name)
    assert REGION_HEIGHTS_M["face"][0] == judge.NECK_TOP_M


def test_exceeds_body_limit_flips_at_the_permissible_speed():
    """Just below the permissible relative speed the contact is within the limit, just above
    it is over; only the part along the push counts; clamped, half the speed is over."""
    hand = region("hand")
    v_max = hand.permissible_speed_mps(6.0, clamping=False)
    push = np.array([1.0, 0.0, 0.0])
    below = judge_contact(hand, np.array([0.999 * v_max, 0, 0]), push, 6.0, False)
    above = judge_contact(hand, np.array([1.001 * v_max, 0, 0]), push, 6.0, False)
    assert not below.exceeds_body_limit and above.exceeds_body_limit
    glancing = judge_contact(hand, np.array([0.5 * v_max, 5.0, 0]), push, 6.0, False)
    assert glancing.relative_speed_mps == pytest.approx(0.5 * v_max)
    clamped = judge_contact(hand, np.array([0.6 * v_max, 0, 0]), push, 6.0, True)
    assert clamped.exceeds_body_limit  # quasi-static: half the transient speed


def test_scara_effective_mass_along_the_quill_is_the_mass_it_carries():
    """Along z at the tool the SCARA's effective mass is the mass J3 moves (quill, flange,
    EOAT, tool: 1 + 0.2 + 0.5 + 0.001 kg in the URDF); radially at full stretch it is inf."""
    spec = read_robot_spec("urdf/scara/scara_rh6fhd.urdf")
    kin = Kinematics(spec)
    q = np.zeros(spec.n_joints)
    p = kin.tool_position(q)
    assert kin.effective_mass(q, spec.tool_frame, p, [0, 0, 1]) == pytest.approx(1.701, rel=1e-6)
    assert kin.effective_mass(q, spec.tool_frame, p, [1, 0, 0]) == float("inf")
    assert 1.0 < kin.effective_mass(q, spec.tool_frame, p, [0, 1, 0]) < 50.0


def _box(world: World, center, half) -> int:
    c = world.client
    shape = c.createCollisionShape(c.GEOM_BOX, halfExtents=list(half))
    return c.createMultiBody(baseMass=0, baseCollisionShapeIndex=shape, basePosition=list(center))


def test_a_hand_pushed_onto_a_table_is_clamped_and_pushed_sideways_is_not():
    """A hand lying on a box (the table) and pushed down is clamped; pushed sideways, or with
    the box 5 cm below, it is not; a leg pushed down onto the floor is, sideways it is not."""
    world = World(time_step=1e-3)
    try:
        body = WorkerBody(world, asset_path(WORKER_URDF))
        body.set_pose(np.zeros(2), np.zeros(2), 0.0)
        c = world.client
        hand = body._hand_links[1]
        low = c.getAABB(body.body_id, hand)[0]
        table = _box(world, [low[0] + 0.02, low[1] + 0.02, low[2] - 0.1 - 0.003], [0.1, 0.1, 0.1])
        down, side = np.array([0.0, 0, -1]), np.array([0.0, 1, 0])
        assert is_clamped(c, body.body_id, hand, down, [table])
        assert not is_clamped(c, body.body_id, hand, side, [table])
        far = _box(world, [low[0], low[1], low[2] - 0.1 - 0.05], [0.1, 0.1, 0.1])
        assert not is_clamped(c, body.body_id, hand, down, [far])
        legs = 0  # the legs link (first joint's child)
        assert is_clamped(c, body.body_id, legs, down, [])
        assert not is_clamped(c, body.body_id, legs, side, [])
    finally:
        world.close()


def test_reach_in_under_none_touches_a_hand_within_a_plausible_speed():
    """The real cell: reach_in with no safeguard has a moving contact on the hand or lower arm,
    judged with a relative speed between 0 and the robot's top speed and a finite mass."""
    from fenceless.experiments.episode.config import EpisodeConfig
    from fenceless.experiments.episode.episode import run_episode
    from fenceless.experiments.scenarios.scenario import load_scenario

    cfg = EpisodeConfig(load_scenario("reach_in"), safeguard="none", duration_s=7.0, trace=False)
    s = run_episode(cfg)  # its first contact: t = 6.39 s
    events = [e for e in s["contact_events"] if e["moving"]]
    assert events
    e = events[0]
    assert e["body_region"] in ("hand", "lower_arm")
    assert 0.0 < e["relative_speed_mps"] <= e["max_link_speed_mps"] + 1e-6
    assert 0.0 < e["effective_mass_kg"] <= 2.0  # μ below the hand/lower arm's m_H
    assert e["exceeds_body_limit"] == (e["relative_speed_mps"] > e["permissible_speed_mps"])
    assert s["contacts_over_body_limit"] == sum(
        x["exceeds_body_limit"] for x in s["contact_events"]
    )
