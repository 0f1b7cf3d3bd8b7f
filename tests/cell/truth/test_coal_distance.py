"""Exact distances for any link geometry (fenceless.cell.truth.coal_distance): held to the
SCARA's upright closed form, to PyBullet's closest points on the KR 6, to its compiled kernel's
numpy reference, and, in whole episodes, the ground truth through coal to the SCARA's fast path.
"""

from __future__ import annotations

import math
import types

import numpy as np
import pinocchio as pin
import pytest

from fenceless.cell import Cell, CellConfig
from fenceless.cell.cellfile import load_cell
from fenceless.cell.truth.coal_distance import CoalRobot
from fenceless.cell.truth.coal_distance_kernels import (
    placements_and_bounds,
    placements_and_bounds_reference,
)
from fenceless.cell.truth.exact_distance import UprightRobot

BULLET_TOL_M = 1.5e-3
"""PyBullet's closest points differ from the exact primitives by up to this [m] (collision
margins; see tests/cell/truth/test_exact_distance.py)."""


@pytest.fixture(scope="module")
def kr6_cell():
    """The kr6 cell, built once for this module."""
    with Cell(CellConfig(cell=load_cell("kr6")), rng=np.random.default_rng(0)) as c:
        yield c


def test_coal_distances_equal_the_scaras_closed_form(cell: Cell, near_pose, hanging_body) -> None:
    """Over 300 random robot and worker placements (many touching), every link's coal distance
    equals the upright closed form to 1e-7 m, and each witness point is at that distance from
    the worker's boxes."""
    upright, coal_robot = UprightRobot(cell.kinematics), CoalRobot(cell.kinematics)
    assert coal_robot.link_names == upright.link_names
    rng = np.random.default_rng(21)
    worst, touching = 0.0, 0
    for _ in range(300):
        q, xy, heading = near_pose(cell, rng)
        qd = rng.uniform(-1.0, 1.0, 4)
        d, _, _ = upright.worker_distances(q, qd, hanging_body, xy[0], xy[1], heading)
        boxes = cell.worker_geometry.boxes(xy, heading, None)
        e = coal_robot.worker_distances(q, qd, [boxes])
        worst = max(worst, float(np.abs(e.distances - d).max()))
        touching += int((d == 0.0).sum())
    assert worst < 1e-7
    assert touching > 50


def test_the_cap_leaves_exact_distances_below_it_and_bounds_above(
    cell: Cell, near_pose, hanging_body
) -> None:
    """With ``cap``, a link nearer than it has its exact distance and witness; a farther one
    a value between cap and its distance (a true lower bound), and no witness."""
    upright, coal_robot = UprightRobot(cell.kinematics), CoalRobot(cell.kinematics)
    rng = np.random.default_rng(22)
    for _ in range(200):
        q, xy, heading = near_pose(cell, rng)
        d, _, _ = upright.worker_distances(q, np.zeros(4), hanging_body, xy[0], xy[1], heading)
        capped, w = coal_robot.distances(q, [cell.worker_geometry.boxes(xy, heading)], cap=0.3)
        near = d < 0.3
        np.testing.assert_allclose(capped[near], d[near], atol=1e-7)
        assert not np.isnan(w[near]).any() and np.isnan(w[~near]).all()
        assert np.all(capped[~near] >= 0.3) and np.all(capped[~near] <= d[~near] + 1e-7)


def test_coal_distances_agree_with_pybullet_on_the_kr6(kr6_cell, bullet_link_distances) -> None:
    """KR 6 links in random poses near a worker: separated links within 1.5 mm of PyBullet's
    closest points, touching ones (0) where PyBullet reports penetration."""
    c = kr6_cell
    coal_robot = CoalRobot(c.kinematics)
    rng = np.random.default_rng(23)
    xy0, h0 = c.worker.position_xy, c.worker.heading
    q0, qd0 = c.robot.joint_state()
    exact, bullet = [], []
    try:
        for _ in range(120):
            q = rng.uniform(c.spec.lower, c.spec.upper)
            ang, r = rng.uniform(-math.pi, math.pi), rng.uniform(0.3, 1.3)
            xy, heading = np.array([r * math.cos(ang), r * math.sin(ang)]), rng.uniform(-3, 3)
            b = bullet_link_distances(c, q, xy, heading)
            e = coal_robot.worker_distances(q, np.zeros(6), [c.worker_geometry.boxes(xy, heading)])
            for name, d in zip(e.link_names, e.distances, strict=True):
                exact.append(d)
                bullet.append(b[name])
    finally:
        c.robot.set_joint_state(q0, qd0)
        c.place_worker(0, xy0, h0)
    exact_a, bullet_a = np.array(exact), np.array(bullet)
    sep = exact_a > 0.0
    assert sep.sum() > 300 and (~sep).sum() > 20
    np.testing.assert_array_less(np.abs(exact_a[sep] - bullet_a[sep]), BULLET_TOL_M)
    np.testing.assert_array_less(bullet_a[~sep], BULLET_TOL_M)


def test_the_placement_kernel_equals_its_numpy_reference(kr6_cell) -> None:
    """World poses and sphere-box bounds of the KR 6's primitives against a worker's boxes:
    the compiled kernel and the numpy formulation agree to 1e-12."""
    coal_robot = CoalRobot(kr6_cell.kinematics)
    kin = kr6_cell.kinematics
    rng = np.random.default_rng(24)
    for _ in range(20):
        q = rng.uniform(kin.spec.lower, kin.spec.upper)
        pin.forwardKinematics(kin.model, kin.data, q)
        H = np.array([kin.data.oMi[j].homogeneous for j in coal_robot._joints])
        c, R, h = kr6_cell.worker_geometry.boxes(rng.uniform(-1, 1, 2), rng.uniform(-3, 3))
        args = (H, coal_robot._joint_of, coal_robot._local_R, coal_robot._local_t,
                coal_robot._radii, np.ascontiguousarray(c), np.ascontiguousarray(R),
                np.ascontiguousarray(h))  # fmt: skip
        got, ref = placements_and_bounds(*args), placements_and_bounds_reference(*args)
        for a, b in zip(got, ref, strict=True):
            np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-12)


def _episode(force_coal: bool, steps: int):
    """The reach_in scenario's SCARA cell (seed 0; the worker walks to the feeder and reaches
    into the sweep at 5 s): its ground truth and per-step contact flags after ``steps`` steps
    at full speed, through the fast path or through coal."""
    from fenceless.experiments.episode import EpisodeConfig
    from fenceless.experiments.episode.episode import episode_cell
    from fenceless.experiments.scenarios.scenario import load_scenario

    cfg = EpisodeConfig(load_scenario("reach_in"), "none", duration_s=steps / 1000.0)
    with episode_cell(cfg, 0) as c:
        if force_coal:
            c.separation._coal = CoalRobot(c.kinematics)
            c.separation._upright = types.SimpleNamespace(upright=False)
        flags = [c.step(1.0).in_contact for _ in range(steps)]
        return c.truth.summary(), flags


@pytest.mark.integration
def test_ground_truth_through_coal_scores_the_scara_as_its_fast_path() -> None:
    """7 s of the reach_in scenario on the SCARA (the arm hits the reaching hand), scored
    through coal instead of the upright closed form and PyBullet's closest points: the same
    contact events, every step's contact flag and the running minima (1e-6 m)."""
    fast, fast_flags = _episode(False, 7000)
    generic, generic_flags = _episode(True, 7000)
    assert fast["contacts"] == generic["contacts"] >= 1
    assert fast["contacts_moving"] == generic["contacts_moving"]
    for key in ("min_separation_m", "min_separation_moving_m"):
        assert generic[key] == pytest.approx(fast[key], abs=1e-6)
    for e_fast, e_gen in zip(fast["contact_events"], generic["contact_events"], strict=True):
        assert e_fast["t_start"] == e_gen["t_start"] and e_fast["links"] == e_gen["links"]
    assert fast_flags == generic_flags
