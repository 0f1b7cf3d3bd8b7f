"""Sensor kinds (fenceless.cell.sensors.kinds), the layout from the fixture frames
(fenceless.cell.sensors.layout) and the
simulated range sensors (fenceless.cell.sensors.sim): geometry, no-echo, noise, dropout, schedule,
seeds."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from fenceless.cell.errors import CellError
from fenceless.cell.sensors.kinds import (
    SENSOR_KINDS,
    cone_directions,
    fan_directions,
    laser_distance_sensor,
    register_sensor_kind,
    safety_laser_scanner,
    scanner_angles,
    sensor_pose,
    ultrasonic_sensor,
)
from fenceless.cell.sensors.layout import sensors_from_frames
from fenceless.cell.sensors.sim import (
    OracleSensorSim,
    RangeSensorSim,
    record_background,
    sense_many,
)
from fenceless.cell.sim.world import World
from fenceless.safety.sensing import SensorSpec


def add_box(world: World, center: tuple[float, float, float], half: tuple[float, float, float]):
    """A static box (axis-aligned) in the world; returns (lo, hi) corners."""
    c = world.client
    shape = c.createCollisionShape(c.GEOM_BOX, halfExtents=list(half))
    c.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=shape, basePosition=list(center))
    lo = np.subtract(center, half)
    hi = np.add(center, half)
    return lo, hi


def ray_box_range(origin: np.ndarray, direction: np.ndarray, lo: np.ndarray, hi: np.ndarray):
    """Analytic distance along a unit ray to an axis-aligned box (slab method), inf if missed."""
    t_near, t_far = -math.inf, math.inf
    for ax in range(3):
        if abs(direction[ax]) < 1e-12:
            if not lo[ax] <= origin[ax] <= hi[ax]:
                return math.inf
            continue
        t1 = (lo[ax] - origin[ax]) / direction[ax]
        t2 = (hi[ax] - origin[ax]) / direction[ax]
        t_near = max(t_near, min(t1, t2))
        t_far = min(t_far, max(t1, t2))
    if t_near > t_far or t_far < 0.0:
        return math.inf
    return max(t_near, 0.0)


def expected_ranges(spec: SensorSpec, boxes: list[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """Exact per-ray ranges against the boxes, with the spec's range limits applied."""
    out = np.full(spec.n_rays, math.inf)
    for i, d in enumerate(spec.ray_directions_in_world):
        r = min(ray_box_range(spec.position_in_world, d, lo, hi) for lo, hi in boxes)
        if r <= spec.max_range:
            out[i] = max(r, spec.min_range)
    return out


def sim(spec: SensorSpec, world: World, seed: int = 0, **kw: float) -> RangeSensorSim:
    return RangeSensorSim(spec, world, np.random.default_rng(seed), **kw)


# ---------------------------------------------------------------------- geometry


def test_laser_range_matches_box_distance(world: World) -> None:
    """A laser facing a box face 2 m away reads 2 m (no noise), along its rotated x axis."""
    boxes = [add_box(world, (2.25, 0.0, 0.5), (0.25, 0.5, 0.5))]
    boxes.append(add_box(world, (0.0, 1.6, 0.5), (0.5, 0.1, 0.5)))
    world.step()
    ahead = laser_distance_sensor("ahead", sensor_pose((0.0, 0.0, 0.5)), noise_std=0.0)
    left = laser_distance_sensor(
        "left", sensor_pose((0.0, 0.0, 0.5), yaw=math.pi / 2), noise_std=0.0
    )
    assert sim(ahead, world).measure(0.0).ranges == pytest.approx([2.0], abs=1e-3)
    assert sim(left, world).measure(0.0).ranges == pytest.approx([1.5], abs=1e-3)


def test_laser_pitched_down_hits_the_floor_at_the_expected_range(world: World) -> None:
    """A laser 1 m up pitched 30 degrees down meets a floor slab at 1/sin(30 deg) = 2 m."""
    boxes = [add_box(world, (0.0, 0.0, -0.05), (10.0, 10.0, 0.05))]
    world.step()
    spec = laser_distance_sensor(
        "down", sensor_pose((0.0, 0.0, 1.0), pitch=math.radians(30.0)), noise_std=0.0
    )
    r = sim(spec, world).measure(0.0).ranges
    assert r == pytest.approx([2.0], abs=1e-3)
    assert r == pytest.approx(expected_ranges(spec, boxes), abs=1e-3)


def test_ultrasonic_reports_the_nearest_echo_over_its_cone(world: World) -> None:
    """An ultrasonic sensor gives one range: the nearest echo of any ray in its cone."""
    wall = add_box(world, (3.1, 0.0, 1.0), (0.1, 3.0, 1.0))
    post = add_box(world, (1.5, 0.3, 1.0), (0.05, 0.05, 1.0))  # ~11 deg off axis, in a 30 deg cone
    world.step()
    spec = ultrasonic_sensor("us", sensor_pose((0.0, 0.0, 1.0)), fov_deg=30.0, noise_std=0.0)
    r = sim(spec, world).measure(0.0).ranges
    exact = expected_ranges(spec, [wall, post])
    assert r.shape == (1,) and spec.n_ranges == 1 and spec.nearest_echo
    assert r[0] == pytest.approx(exact.min(), abs=1e-3)
    assert r[0] < 3.0 - 0.5  # the post, not the wall, answered


def test_ultrasonic_does_not_hear_outside_its_cone(world: World) -> None:
    """An object outside the cone gives no echo (inf) when nothing else is in range."""
    add_box(world, (1.5, 1.5, 1.0), (0.1, 0.1, 1.0))  # 45 deg off axis, cone half-angle 15 deg
    world.step()
    spec = ultrasonic_sensor("us", sensor_pose((0.0, 0.0, 1.0)), fov_deg=30.0, noise_std=0.0)
    assert sim(spec, world).measure(0.0).ranges[0] == math.inf


def test_cone_directions_fill_the_cone() -> None:
    """Cone rays are unit vectors, the first on the axis, all within the half-angle, one on it."""
    d = cone_directions(30.0, 37)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(d[0], [1.0, 0.0, 0.0])
    angles = np.degrees(np.arccos(np.clip(d[:, 0], -1.0, 1.0)))
    assert angles.max() == pytest.approx(15.0, abs=1e-9)
    # both sides of the axis are sampled in y and z
    assert d[:, 1].min() < -0.1 and d[:, 1].max() > 0.1
    assert d[:, 2].min() < -0.1 and d[:, 2].max() > 0.1


def test_scanner_ranges_match_box_geometry_beam_by_beam(world: World) -> None:
    """Each of a scanner's 541 beams matches the exact ray-box distance (1e-3 m), inf if none."""
    boxes = [
        add_box(world, (2.0, 0.5, 0.5), (0.2, 0.3, 0.5)),
        add_box(world, (-1.0, -2.0, 0.5), (0.4, 0.2, 0.5)),
        add_box(world, (0.0, 0.0, -0.05), (20.0, 20.0, 0.05)),  # the floor: not in the plane
    ]
    world.step()
    spec = safety_laser_scanner("scan", sensor_pose((0.0, 0.0, 0.2), yaw=0.3), noise_std=0.0)
    assert spec.n_rays == 541
    r = sim(spec, world).measure(0.0).ranges
    exact = expected_ranges(spec, boxes)
    assert r.shape == (541,)
    np.testing.assert_array_equal(np.isinf(r), np.isinf(exact))
    np.testing.assert_allclose(r[np.isfinite(exact)], exact[np.isfinite(exact)], atol=1e-3)
    assert np.isfinite(r).sum() > 20  # both boxes were seen


def test_scanner_beams_span_its_field_of_view() -> None:
    """Beams go from -fov/2 to +fov/2 about the sensor's z axis, turned by its yaw."""
    spec = safety_laser_scanner("scan", sensor_pose((0.0, 0.0, 0.2), yaw=math.pi / 2))
    d = spec.ray_directions_in_world
    az = np.degrees(np.arctan2(d[:, 1], d[:, 0]))
    assert az[0] == pytest.approx(90.0 - 135.0, abs=1e-9)
    assert az[-1] == pytest.approx(-180.0 + 45.0, abs=1e-9)  # 90 + 135 wrapped
    np.testing.assert_allclose(d[:, 2], 0.0, atol=1e-12)


def test_no_echo_is_inf_and_beyond_max_range_is_inf(world: World) -> None:
    """Nothing in range reads inf: an empty world, and a box just beyond max_range."""
    add_box(world, (5.8, 0.0, 0.5), (0.2, 5.0, 0.5))  # near face at 5.6 m > 5.5 m
    world.step()
    scan = safety_laser_scanner("scan", sensor_pose((0.0, 0.0, 0.5)), noise_std=0.0)
    r = sim(scan, world).measure(0.0).ranges
    assert np.all(np.isinf(r[np.abs(np.arange(541) - 270) < 40]))  # the beams toward the box
    laser = laser_distance_sensor("l", sensor_pose((0.0, 0.0, 0.5), yaw=math.pi), noise_std=0.0)
    assert sim(laser, world).measure(0.0).ranges[0] == math.inf


def test_echo_closer_than_min_range_reads_min_range(world: World) -> None:
    """An object nearer than min_range reads exactly min_range."""
    add_box(world, (0.12, 0.0, 1.0), (0.1, 0.5, 0.5))  # near face 0.02 m ahead
    world.step()
    spec = ultrasonic_sensor("us", sensor_pose((0.0, 0.0, 1.0)), min_range=0.2, noise_std=0.0)
    assert sim(spec, world).measure(0.0).ranges[0] == 0.2


# ---------------------------------------------------------------------- noise, dropout, seeds


def test_dropout_gives_nan_at_about_the_configured_rate(world: World) -> None:
    """With dropout p, about a fraction p of the ranges are NaN (the others are valid)."""
    add_box(world, (2.0, 0.0, 0.5), (0.2, 1.0, 0.5))
    world.step()
    spec = safety_laser_scanner("scan", sensor_pose((0.0, 0.0, 0.2)), noise_std=0.0, dropout=0.2)
    s = sim(spec, world, seed=4)
    r = np.stack([s.measure(0.0).ranges for _ in range(20)])  # 10,820 beams
    rate = np.isnan(r).mean()
    assert rate == pytest.approx(0.2, abs=0.02)
    assert np.isfinite(r).sum() > 0 and np.isinf(r).sum() > 0  # valid echoes and no-echo remain


def test_noise_has_the_configured_std(world: World) -> None:
    """Range noise is unbiased Gaussian with the configured standard deviation."""
    add_box(world, (2.5, 0.0, 0.5), (0.5, 1.0, 0.5))
    world.step()
    spec = laser_distance_sensor("l", sensor_pose((0.0, 0.0, 0.5)), noise_std=0.01)
    s = sim(spec, world, seed=11)
    r = np.array([s.measure(0.0).ranges[0] for _ in range(2000)])
    assert r.mean() == pytest.approx(2.0, abs=1.5e-3)  # 7 standard errors
    assert r.std(ddof=1) == pytest.approx(0.01, rel=0.1)


def test_same_seed_same_readings_other_seed_differs(world: World) -> None:
    """Two sensors with the same seed give identical readings; another seed differs."""
    add_box(world, (2.0, 0.0, 0.5), (0.3, 1.5, 0.5))
    world.step()
    spec = safety_laser_scanner("scan", sensor_pose((0.0, 0.0, 0.2)), dropout=0.05)
    a, b, c = sim(spec, world, 5), sim(spec, world, 5), sim(spec, world, 6)
    ra = [a.measure(0.0).ranges for _ in range(3)]
    rb = [b.measure(0.0).ranges for _ in range(3)]
    rc = [c.measure(0.0).ranges for _ in range(3)]
    for x, y in zip(ra, rb, strict=True):
        np.testing.assert_array_equal(x, y)
    assert not all(np.array_equal(x, z, equal_nan=True) for x, z in zip(ra, rc, strict=True))


def test_noise_never_pushes_a_range_outside_the_limits(world: World) -> None:
    """Noisy ranges stay within [min_range, max_range]; no-echo stays inf."""
    add_box(world, (0.25, 0.0, 1.0), (0.1, 0.5, 0.5))  # near face at 0.15 m < min 0.2
    world.step()
    spec = ultrasonic_sensor("us", sensor_pose((0.0, 0.0, 1.0)), noise_std=0.5)
    s = sim(spec, world, seed=2)
    r = np.array([s.measure(0.0).ranges[0] for _ in range(200)])
    assert r.min() >= spec.min_range and r.max() <= spec.max_range


# ---------------------------------------------------------------------- schedule and batching


def test_sensor_fires_on_its_rate_schedule(world: World) -> None:
    """A 25 Hz sensor polled at 1 kHz for 1 s fires 25 times, at t = k / 25."""
    world.step()
    spec = safety_laser_scanner("scan", sensor_pose((0.0, 0.0, 0.2)), rate_hz=25.0)
    s = sim(spec, world)
    times = []
    for k in range(1000):
        reading = s.maybe_update(k * 1e-3)
        if reading is not None:
            times.append(reading.t)
    np.testing.assert_allclose(times, np.arange(25) / 25.0, atol=1e-12)


def test_coarse_polling_does_not_burst(world: World) -> None:
    """Polled more slowly than its rate, a sensor fires once per poll (no catch-up burst)."""
    world.step()
    spec = laser_distance_sensor("l", sensor_pose((0.0, 0.0, 0.5)), rate_hz=1000.0)
    s = sim(spec, world, phase_s=0.0005)
    assert s.maybe_update(0.0) is None  # first update due at the phase
    assert s.maybe_update(0.1) is not None
    assert s.maybe_update(0.1) is None
    assert s.next_due == pytest.approx(0.1005)  # the first due time after the poll


def test_sense_many_gives_the_same_readings_as_separate_updates(world: World) -> None:
    """Batched sensing of several sensors equals each sensor's own maybe_update."""
    add_box(world, (2.0, 0.5, 0.5), (0.3, 0.4, 0.5))
    world.step()
    specs = [
        safety_laser_scanner("scan", sensor_pose((0.0, 0.0, 0.2)), dropout=0.05),
        ultrasonic_sensor("us", sensor_pose((0.0, 0.0, 0.6), yaw=0.2), rate_hz=10.0),
        laser_distance_sensor("laser", sensor_pose((0.0, 0.5, 0.5))),
    ]
    alone = [sim(s, world, seed=i) for i, s in enumerate(specs)]
    batched = [sim(s, world, seed=i) for i, s in enumerate(specs)]
    for k in range(120):
        t = k * 1e-3
        expected = {r.sensor: r for s in alone if (r := s.maybe_update(t)) is not None}
        got = sense_many(batched, t)
        assert expected.keys() == got.keys()
        for name, reading in expected.items():
            np.testing.assert_array_equal(reading.ranges, got[name].ranges)
            assert reading.t == got[name].t
    assert batched[1].last_reading is not None and batched[1].last_reading.t == pytest.approx(0.1)


def test_sense_many_rejects_duplicate_names(world: World) -> None:
    """Sensors with the same name cannot be sensed together."""
    spec = laser_distance_sensor("l", sensor_pose((0.0, 0.0, 0.5)))
    with pytest.raises(CellError, match="not unique"):
        sense_many([sim(spec, world), sim(spec, world)], 0.0)


# ---------------------------------------------------------------------- background


def test_background_is_the_median_empty_cell_reference(world: World) -> None:
    """The background is the per-beam median over sweeps: near the exact range, inf for no echo."""
    boxes = [add_box(world, (2.0, 0.0, 0.5), (0.3, 1.0, 0.5))]
    world.step()
    spec = safety_laser_scanner("scan", sensor_pose((0.0, 0.0, 0.2)), noise_std=0.02, dropout=0.1)
    bg = record_background([sim(spec, world, seed=9)], n_sweeps=25)
    exact = expected_ranges(spec, boxes)
    assert set(bg) == {"scan"} and bg["scan"].shape == (541,)
    hit = np.isfinite(exact)
    np.testing.assert_array_equal(np.isinf(bg["scan"]), ~hit)
    np.testing.assert_allclose(bg["scan"][hit], exact[hit], atol=0.02)  # ~4 std errors
    assert not np.isnan(bg["scan"]).any()  # a beam dropping all 25 sweeps is ~1e-25 likely


def test_background_of_an_ultrasonic_sensor_has_one_range(world: World) -> None:
    """An ultrasonic background holds one range, like its readings."""
    add_box(world, (1.5, 0.0, 1.0), (0.1, 1.0, 1.0))
    world.step()
    spec = ultrasonic_sensor("us", sensor_pose((0.0, 0.0, 1.0)), noise_std=0.0)
    bg = record_background([sim(spec, world)], n_sweeps=3)
    np.testing.assert_allclose(bg["us"], [1.4], atol=1e-3)


# ---------------------------------------------------------------------- bad input


def test_non_rigid_pose_is_refused() -> None:
    """A sensor pose whose rotation is not orthonormal is refused."""
    T = np.eye(4)
    T[0, 0] = 2.0
    with pytest.raises(CellError, match="not orthonormal"):
        laser_distance_sensor("l", T)


def test_scanner_fov_must_be_a_whole_number_of_steps() -> None:
    """A scan angle that is not a whole number of resolution steps is refused."""
    with pytest.raises(CellError, match=re.escape("fov_deg / resolution_deg")):
        safety_laser_scanner("s", np.eye(4), fov_deg=270.0, resolution_deg=0.7)


def test_sim_requires_a_generator(world: World) -> None:
    """A sensor without a seeded Generator is refused."""
    spec = laser_distance_sensor("l", np.eye(4))
    with pytest.raises(CellError, match=re.escape("numpy.random.Generator")):
        RangeSensorSim(spec, world, 3)  # type: ignore[arg-type]


# ---------------------------------------------------------------------- kinds and layout


def test_fan_beam_spans_its_angles() -> None:
    """A 60 x 8 deg fan has unit rays reaching +-30 deg across and +-4 deg up and down."""
    d = fan_directions(60.0, 8.0, 27)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0)
    az = np.degrees(np.arctan2(d[:, 1], d[:, 0]))
    el = np.degrees(np.arcsin(d[:, 2]))
    assert az.min() == pytest.approx(-30.0) and az.max() == pytest.approx(30.0)
    assert el.min() == pytest.approx(-4.0) and el.max() == pytest.approx(4.0)
    assert d.shape == (27, 3)
    with pytest.raises(CellError, match="vertical_fov_deg"):
        fan_directions(60.0, 0.0, 27)


def test_a_full_circle_scanner_does_not_cast_a_beam_twice() -> None:
    """360 deg at 1 deg gives 360 distinct beams; 270 deg at 0.5 deg gives 541 inclusive."""
    full = scanner_angles(360.0, 1.0)
    assert full.shape == (360,)
    assert np.degrees(full[-1] - full[0]) == pytest.approx(359.0)
    assert scanner_angles(270.0, 0.5).shape == (541,)


def test_each_kind_sets_what_its_reading_looks_like() -> None:
    """Scanners and lasers report one range per ray; an ultrasonic ranger one nearest echo."""
    pose = sensor_pose((0.0, 0.0, 0.5))
    assert not safety_laser_scanner("s", pose).nearest_echo
    assert laser_distance_sensor("l", pose).n_ranges == 1
    us = ultrasonic_sensor("u", pose, n_rays=19)
    assert us.nearest_echo and us.n_rays == 19 and us.n_ranges == 1
    assert {"scanner", "ultrasonic", "laser"} <= set(SENSOR_KINDS)


def test_the_layout_mounts_a_sensor_of_the_registered_kind_on_each_mount_frame() -> None:
    """Frames mount_<prefix><id> carry a sensor <prefix><id> with the kind's cell defaults;
    other frames are ignored; noise_free builds them without noise."""
    frames = {
        "mount_scanner_0": sensor_pose((0.3, 0.3, 0.2)),
        "mount_us_7": sensor_pose((2.0, 0.0, 0.5), yaw=math.pi),
        "pick_left": sensor_pose((0.4, 0.4, 0.8)),
        "mount_sonar_0": sensor_pose((1.0, 1.0, 0.5)),  # no kind with that prefix
    }
    specs = sensors_from_frames(frames)
    assert [(s.name, s.kind) for s in specs] == [("scanner_0", "scanner"), ("us_7", "ultrasonic")]
    us = specs[1]
    assert us.rate_hz == SENSOR_KINDS["ultrasonic"].defaults["rate_hz"]
    np.testing.assert_allclose(us.position_in_world, [2.0, 0.0, 0.5])
    assert us.noise_std > 0.0
    assert all(s.noise_std == 0.0 for s in sensors_from_frames(frames, noise_free=True))


def test_a_new_sensor_kind_is_one_registration() -> None:
    """A registered kind is mounted by its prefix; a clashing name or prefix is refused."""
    with pytest.raises(CellError, match="clashes with 'ultrasonic'"):
        register_sensor_kind("sonar", "us_", ultrasonic_sensor)
    with pytest.raises(CellError, match="clashes with 'laser'"):
        register_sensor_kind("laser", "lidar_", laser_distance_sensor)
    try:
        register_sensor_kind("sonar", "sonar_", ultrasonic_sensor, fov_deg=20.0, rate_hz=10.0)
        specs = sensors_from_frames({"mount_sonar_0": sensor_pose((1.0, 1.0, 0.5))})
        assert [(s.name, s.rate_hz) for s in specs] == [("sonar_0", 10.0)]
    finally:
        SENSOR_KINDS.pop("sonar", None)  # there is no unregister_sensor_kind
    assert "sonar" not in SENSOR_KINDS


def test_an_oracle_sensor_sees_only_the_worker_body(world: World) -> None:
    """The oracle ablation's sensor ignores every body but the workers'."""
    add_box(world, (1.0, 0.0, 0.5), (0.1, 1.0, 0.5))  # a wall in front
    c = world.client
    shape = c.createCollisionShape(c.GEOM_BOX, halfExtents=[0.1, 0.1, 0.5])
    worker = c.createMultiBody(
        baseMass=0.0, baseCollisionShapeIndex=shape, basePosition=[3.0, 0, 0.5]
    )
    world.step()
    spec = laser_distance_sensor("l", sensor_pose((0.0, 0.0, 0.5)), noise_std=0.0)
    assert sim(spec, world).measure(0.0).ranges[0] == pytest.approx(0.9, abs=1e-3)
    oracle = OracleSensorSim(spec, world, np.random.default_rng(0), [worker])
    assert oracle.measure(0.0).ranges[0] == math.inf  # the wall blocks the ray: no worker echo
    c.resetBasePositionAndOrientation(worker, [0.5, 0.0, 0.5], [0, 0, 0, 1])
    world.step()
    assert oracle.measure(0.0).ranges[0] == pytest.approx(0.4, abs=1e-3)


def test_a_layout_with_explicit_sensors_pickles_to_an_equal_layout() -> None:
    """Batch workers receive the layout by pickle: a layout with explicit mounts (the default's
    scanner_2, settings included) comes back equal and builds the same sensors."""
    import pickle

    from fenceless.cell.sensors.layout import LAYOUTS, Layout, SensorMount

    mount = SensorMount(
        "laser_9", "laser", (1.0, 2.0, 0.3), yaw_deg=10.0, settings={"rate_hz": 5.0}
    )
    for layout in (LAYOUTS["default"], Layout("x", mounts=("us_0",), extra=(mount,))):
        back = pickle.loads(pickle.dumps(layout))
        assert back == layout
        assert dict(back.extra[-1].settings) == dict(layout.extra[-1].settings)
