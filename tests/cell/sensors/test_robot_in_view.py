"""Sensors see the moving robot: a beam across the arm's sweep echoes off the arm where it is,
under both sensor models; the empty-cell reference and the static background leave the moving
links out; the default layout's beams never meet the arm (checked along the whole path)."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest

from fenceless.cell import Cell
from fenceless.cell.config import CellConfig
from fenceless.cell.sensors.layout import Layout, SensorMount
from fenceless.cell.sensors.sim import AnalyticSensorSim
from fenceless.cell.sim.bullet import RayHit

LASER = SensorMount(
    "laser_arm", "laser", (0.0, 1.5, 1.1), yaw_deg=-90.0, settings={"noise_std": 0.0}
)
"""The issue's laser: at the arm's height (J1 at z = 1.1 m), along x = 0 toward the base."""
SONAR = SensorMount(
    "us_arm", "ultrasonic", (0.0, 1.8, 1.1), yaw_deg=-90.0, settings={"noise_std": 0.0}
)
"""An ultrasonic ranger on the same line, its 60 x 8 degree beam across the sweep."""
ACROSS = Layout("across", mounts=("scanner_0",), extra=(LASER, SONAR))


def across_cell(model: str) -> Cell:
    return Cell(CellConfig(layout=ACROSS, sensor_model=model), rng=np.random.default_rng(0))


@pytest.fixture(scope="module", params=["analytic", "rays"])
def cell_across(request: pytest.FixtureRequest) -> Iterator[Cell]:
    """A cell with the laser and the ranger across the sweep, per sensor model."""
    with across_cell(request.param) as c:
        yield c


def bullet_first_hit(cell: Cell, origin, direction, max_range: float) -> float:
    """PyBullet's first hit [m] along a ray with the robot synced to the last step (inf: none)."""
    last = cell.last_step
    cell.robot.set_joint_state(last.q, last.qd)
    o = np.asarray(origin, dtype=float)
    h = cell.world.client.rayTestBatch([o.tolist()], [(o + max_range * direction).tolist()])[0]
    return h[RayHit.FRACTION] * max_range if h[RayHit.BODY] >= 0 else math.inf


def test_a_laser_across_the_sweep_reads_the_arm_where_it_is(cell_across: Cell) -> None:
    """Over 2 s of the program the laser's range follows the arm (it spans more than 0.3 m as
    arm 2 passes and leaves) and equals the true first hit on the robot at the firing's joints:
    PyBullet's ray for the analytic model, the exact primitives for the ray model (PyBullet
    loads URDF cylinders as convex hulls: 3 mm)."""
    c = cell_across
    spec = next(s for s in c.sensor_specs if s.name == "laser_arm")
    d = spec.ray_directions_in_world[0]
    analytic = isinstance(c.sensors[0], AnalyticSensorSim)
    seen = []
    for k in range(2000):
        r = c.step(1.0)
        if k % 40:
            continue
        reading = float(r.readings["laser_arm"].ranges[0])
        if analytic:
            truth = bullet_first_hit(c, spec.position_in_world, d, spec.max_range)
        else:
            truth = float(
                c.moving_solids.at(r.q).ray_ranges(spec.position_in_world, d[None], spec.max_range)[
                    0
                ]
            )
        assert reading == pytest.approx(truth, abs=3e-3)
        seen.append(reading)
    assert max(seen) - min(seen) > 0.3


def test_an_ultrasonic_across_the_sweep_hears_the_arms_nearest_point(cell_across: Cell) -> None:
    """The ranger's reading is the arm's nearest point in its beam: never farther than a dense
    PyBullet ray cast of the beam at the same joints and within its spacing of it (the ray
    model samples 27 rays: never nearer than that cast)."""
    c = cell_across
    spec = next(s for s in c.sensor_specs if s.name == "us_arm")
    assert spec.R_world_sensor is not None and spec.beam_half_angles_rad is not None
    az, el = spec.beam_half_angles_rad
    y, z = np.meshgrid(
        np.tan(np.linspace(-az, az, 121)), np.linspace(-math.tan(el), math.tan(el), 21)
    )
    local = np.stack([np.ones(y.size), y.ravel(), z.ravel()], axis=1)
    dirs = (local / np.linalg.norm(local, axis=1, keepdims=True)) @ spec.R_world_sensor.T
    o = spec.position_in_world
    analytic = isinstance(c.sensors[0], AnalyticSensorSim)
    for k in range(600):
        r = c.step(1.0)
        if k % 100 or "us_arm" not in c.latest or c.latest["us_arm"].t != r.t:
            continue
        reading = float(c.latest["us_arm"].ranges[0])
        c.robot.set_joint_state(r.q, r.qd)
        hits = c.world.client.rayTestBatch(
            np.broadcast_to(o, dirs.shape).tolist(), (o + spec.max_range * dirs).tolist()
        )
        cast = min(h[RayHit.FRACTION] * spec.max_range for h in hits if h[RayHit.BODY] >= 0)
        if analytic:
            assert cast - 0.03 <= reading <= cast + 3e-3
        else:
            assert reading >= cast - 3e-3


def test_the_empty_cell_reference_leaves_the_moving_links_out(cell_across: Cell) -> None:
    """With the arm in both beams, the reference holds what stays: nothing behind the arm on
    the laser's line (inf, though arm 1's joint housing is always on it), the robot's fixed base
    in the ranger's beam (1.71 m: the base's top at y = 0.09 m, 1.8 - 0.09)."""
    c = cell_across
    ref = c.record_background(n_sweeps=1)
    assert ref["laser_arm"][0] == math.inf
    assert ref["us_arm"][0] == pytest.approx(1.71, abs=5e-3)
    now = c.sense(c.t, ["laser_arm"])["laser_arm"].ranges[0]
    assert now < 1.5  # the arm is in the beam when the reference is taken


def test_no_beam_of_the_default_layout_meets_the_moving_arm_anywhere_on_its_path(
    cell: Cell,
) -> None:
    """The default cell's sensors never see the moving links: every one is built without them
    (the capsules' sweep reaches none), and along the path (every 10th row of the 5 ms table)
    their exact ranges on the links are inf; a beam across the sweep is flagged."""
    assert not any(getattr(s, "sees_robot", False) for s in cell.sensors)
    q = cell.path.sample_many(np.linspace(0.0, cell.path.duration, 128, endpoint=False))[0]
    for qi in q:
        solids = cell.moving_solids.at(qi)
        for sim in cell.sensors:
            assert isinstance(sim, AnalyticSensorSim)
            spec = sim.spec
            if sim.beam is not None:
                assert solids.nearest_range(sim.beam) == math.inf, spec.name
            else:
                r = solids.ray_ranges(
                    spec.position_in_world, spec.ray_directions_in_world, spec.max_range
                )
                assert np.isinf(r).all(), spec.name
    with across_cell("analytic") as c:
        flags = {s.name: getattr(s, "sees_robot", None) for s in c.sensors}
    assert flags == {"scanner_0": False, "laser_arm": True, "us_arm": True}
