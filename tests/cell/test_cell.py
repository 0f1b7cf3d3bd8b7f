"""The assembled cell: program from the part frames, sensor layout, stopping behaviour, and the
control cycle (step, observe, close)."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from fenceless.cell import Cell, CellConfig, CellError, StepResult
from fenceless.cell.assets import FIXTURES_URDF, asset_path
from fenceless.cell.people.motion import ScriptedWaypoints
from fenceless.cell.people.reach import Reach, ReachSchedule
from fenceless.cell.people.worker import Worker
from fenceless.cell.robot.planned import PathView
from fenceless.cell.robot.timer import PathTimer
from fenceless.cell.sensors.faults import FaultSpec
from fenceless.safety.robot import robot_geometry


def test_program_grasps_exactly_at_the_part_frames(cell: Cell) -> None:
    """Every grasp/release waypoint puts the tool tip on its part frame (1e-9 m)."""
    grasps = cell.path.waypoints[cell.grasp_waypoints]
    stations = [s.frame for s in cell.cell_spec.program.stations]
    assert len(grasps) == len(stations) == 4
    for q, name in zip(grasps, stations, strict=True):
        np.testing.assert_allclose(
            cell.kinematics.tool_position(q), cell.frames[name][:3, 3], atol=1e-9
        )


def test_the_arm_never_dips_below_the_part_height_on_the_path(cell: Cell) -> None:
    """Along the whole timed cycle the tool stays at or above the grasp height (no table hit)."""
    taus = np.linspace(0.0, cell.path.duration, 2000)
    z = cell.geometry.tool_at(taus)[:, 2]
    assert z.min() >= cell.frames["place_table"][2, 3] - 1e-6


def test_a_sensor_stands_on_every_mount_frame_looking_along_its_x_axis(cell: Cell) -> None:
    """Each mount_<name> frame of the fixtures carries sensor <name> at its origin (the default
    layout adds its explicit ones, scanner_2, after them); scanners sweep the frame's x-y plane,
    ultrasonic beams are centred on its x axis."""
    mounts = {k.removeprefix("mount_"): T for k, T in cell.frames.items() if k.startswith("mount_")}
    extra = [m.name for m in cell.config.layout.extra]
    assert extra == ["scanner_2"]
    assert [s.name for s in cell.sensor_specs] == sorted(mounts) + extra
    for spec in cell.sensor_specs[: len(mounts)]:
        T = mounts[spec.name]
        np.testing.assert_allclose(spec.position_in_world, T[:3, 3], atol=1e-12)
        bore = spec.ray_directions_in_world.mean(axis=0)
        if spec.kind == "scanner":
            np.testing.assert_allclose(spec.ray_directions_in_world @ T[:3, 2], 0.0, atol=1e-12)
        else:
            assert spec.kind == "ultrasonic" and spec.nearest_echo
            assert bore @ T[:3, 0] / np.linalg.norm(bore) > math.cos(math.radians(1.0))
    assert {s.kind for s in cell.sensor_specs} == {"scanner", "ultrasonic"}


def test_the_stopping_behaviour_is_the_timers_and_the_paths(cell: Cell) -> None:
    """The timer's bounds (a stop from full speed 1/a + a/j = 0.25 s, the longest from any
    state 1/a + 2a/j = 0.3 s); the max tool speed is the largest tool speed on the nominal path,
    the max point speed the largest speed of any link point (at least the tool's)."""
    timer = cell.timer_config
    assert cell.stopping == PathTimer(timer).stopping_behaviour(
        cell.stopping.max_tool_speed, cell.stopping.max_point_speed
    )
    a, j = timer.max_path_acceleration, timer.max_path_jerk
    assert cell.stopping.stop_time_full_speed == pytest.approx(1 / a + a / j, abs=1e-12)
    assert cell.stopping.stop_time_full_speed == pytest.approx(0.25, abs=1e-6)
    assert cell.stopping.worst_case_stop_time_s == pytest.approx(1 / a + 2 * a / j, abs=1e-9)
    taus = np.linspace(0.0, cell.path.duration, 20001)
    q, dq, _ = cell.path.sample_many(taus)
    speeds = [cell.tool_speed(a, b) for a, b in zip(q[::5], dq[::5], strict=True)]
    assert cell.stopping.max_tool_speed == pytest.approx(max(speeds), rel=2e-3)
    assert cell.stopping.max_tool_speed >= max(speeds) - 1e-9
    points = [
        float(cell.kinematics.evaluate(a, b).link_speeds.max())
        for a, b in zip(q[::25], dq[::25], strict=True)
    ]
    assert cell.stopping.max_point_speed >= max(max(points), cell.stopping.max_tool_speed) - 1e-9
    assert cell.stopping.max_point_speed == pytest.approx(
        max(max(points), cell.stopping.max_tool_speed), rel=2e-3
    )


def test_the_safeguard_context_describes_the_cell(cell: Cell, cell_background) -> None:
    """Sensors, stopping, background and the envelope (reach + largest link radius) on J1."""
    ctx = cell.safeguard_context(cell_background)
    assert [s.name for s in ctx.sensors] == [s.name for s in cell.sensor_specs]
    assert ctx.stopping == cell.stopping
    assert ctx.envelope_radius_m == pytest.approx(
        cell.spec.reach + float(np.max(cell.kinematics.link_radii))
    )
    assert ctx.axis_xy_m == (0.0, 0.0)
    assert set(ctx.background) == {s.name for s in cell.sensor_specs}


def test_the_context_gives_the_pfl_floor_the_robots_energy_and_link_heights(
    cell: Cell, cell_background
) -> None:
    """The SCARA's largest kinetic energy on its path (10.06 J, from the URDF's inertias) and its
    links' height band (0.727-1.235 m) reach the safeguards, and give the PFL floor: chest,
    quasi-static, m_eq = 2 T / V² = 5.15 kg, 0.415 m/s, override 0.210 (fenceless.safety.pfl)."""
    from fenceless.safety.pfl.floor import context_floor

    ctx = cell.safeguard_context(cell_background)
    assert ctx.robot_kinetic_energy_j == pytest.approx(10.06, abs=0.01)
    assert ctx.robot_height_band_m == pytest.approx((0.727, 1.235), abs=1e-3)
    f = context_floor(ctx, clamping=True)
    assert f.region == "chest" and "face" not in f.regions and "neck" not in f.regions
    assert f.robot_mass_kg == pytest.approx(5.15, abs=0.01)
    assert f.speed_mps == pytest.approx(0.415, abs=1e-3)
    assert f.override == pytest.approx(0.210, abs=1e-3)


def test_the_empty_cell_background_is_finite_where_fixtures_are_seen(cell_background) -> None:
    """The empty-cell reference of each range sensor sees the pedestal/feeders (finite, < 3 m)."""
    for name, ref in cell_background.items():
        if name.startswith("us_"):
            assert ref.shape == (1,)
            assert 0.5 < float(ref[0]) < 3.0


def test_two_cells_live_in_one_process_independently() -> None:
    """Each cell owns its world: moving one cell's robot or adding a body leaves the other alone."""
    a, b = Cell(rng=np.random.default_rng(1)), Cell(rng=np.random.default_rng(1))
    try:
        link = a.spec.tool_frame
        before = b.robot.link_frame_position(link)
        bodies = b.world.client.getNumBodies()
        q = np.array([0.5, -0.5, 0.1, 0.3])
        a.robot.set_joint_state(q, np.zeros(4))
        a.world.load_urdf(asset_path(FIXTURES_URDF))
        a.world.client.performCollisionDetection()
        np.testing.assert_allclose(b.robot.link_frame_position(link), before, atol=1e-12)
        np.testing.assert_allclose(
            a.robot.link_frame_position(link), a.kinematics.tool_position(q), atol=1e-6
        )
        assert a.world.client.getNumBodies() == bodies + 1
        assert b.world.client.getNumBodies() == bodies
    finally:
        a.close()
        b.close()


def test_the_real_program_respects_the_urdf_limits(cell: Cell) -> None:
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


def test_the_planned_path_view_is_where_the_robot_goes_at_constant_speed(cell: Cell) -> None:
    """The look-ahead at constant τ̇ equals the tool and links the timer then commands (within
    the 5 ms table's interpolation)."""
    tau0, speed = 0.3, 0.6
    timer = PathTimer(cell.timer_config, tau=tau0, path_speed=speed, override=speed)
    view = PathView(cell.geometry, tau0, speed)
    n = 800
    dts = cell.timer_config.dt * np.arange(1, n + 1)
    taus = np.array([timer.step()[0] for _ in range(n)])
    np.testing.assert_allclose(taus, tau0 + speed * dts, atol=1e-9)
    q = cell.path.sample_many(taus)[0]
    tool = np.array([cell.kinematics.tool_position(qi) for qi in q])
    links = np.array([cell.kinematics.link_segments(qi) for qi in q])
    np.testing.assert_allclose(view.tool_positions(dts), tool, atol=2e-3)
    np.testing.assert_allclose(view.link_segments(dts), links, atol=2e-3)
    nominal = PathView(cell.geometry, tau0, 0.0).tool_positions(dts, path_speed=speed)
    np.testing.assert_allclose(nominal, view.tool_positions(dts), atol=1e-12)


def test_oracle_sensors_see_only_the_worker() -> None:
    """Ablation: with oracle sensing the empty cell gives no echo at all, the worker does."""
    with Cell(CellConfig(oracle=True), rng=np.random.default_rng(0)) as c:
        bg = c.record_background(n_sweeps=2)
        assert all(np.all(np.isinf(v)) for v in bg.values())
        assert all(s.noise_std == 0.0 for s in c.sensor_specs)
        c.place_worker(0, np.array([-1.2, 0.0]))
        r = {s.name: s.measure(0.0).ranges for s in c.sensors}
        assert np.isfinite(r["us_2"][0]) and np.isfinite(r["us_3"][0])
        # Line of sight and beam width still limit what an oracle sensor sees.
        assert any(np.isinf(v[0]) for k, v in r.items() if k.startswith("us_"))


def test_collision_detection_only_steps_report_contacts_like_full_steps() -> None:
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


def test_the_cell_config_is_validated() -> None:
    """A time step outside (0, 0.1] s is refused."""
    for bad in (0.0, 0.5, math.nan):
        with pytest.raises(CellError, match="time_step_s"):
            CellConfig(time_step_s=bad)


# ---------------------------------------------------------------- the control cycle


RUN_S = 0.4
"""Length of the recorded run at override 1, then the same again with a NaN override [s]."""


@pytest.fixture(scope="module")
def stepped():
    """A fresh cell stepped for RUN_S at override 1 then RUN_S at NaN, with every step result,
    the observation after the first phase and the nominal productivity over the first phase."""
    with Cell(rng=np.random.default_rng(5)) as c:
        with pytest.raises(CellError, match="before the first step"):
            c.observe()
        n = round(RUN_S / c.world.time_step)
        first = [c.step(1.0) for _ in range(n)]
        seen = c.observe()
        second = [c.step(math.nan) for _ in range(n)]
        nominal = c.nominal_productivity(RUN_S)
        expected_robot = c.robot_state(first[-1].t, first[-1].q, first[-1].qd, first[-1].path_speed)
        yield {
            "cell": c,
            "first": first,
            "second": second,
            "seen": seen,
            "nominal": nominal,
            "robot": expected_robot,
        }
    assert not c.world.client.isConnected()  # the context manager closed the world


def test_steps_advance_time_and_path_monotonically(stepped) -> None:
    """Each step is one time step later; path time never runs backwards; τ̇ stays in [0, 1]."""
    steps: list[StepResult] = stepped["first"] + stepped["second"]
    dt = stepped["cell"].world.time_step
    t = np.array([s.t for s in steps])
    np.testing.assert_allclose(t, dt * np.arange(1, len(steps) + 1), atol=1e-12)
    tau = np.array([s.tau for s in steps])
    assert np.all(np.diff(tau) >= 0.0)
    assert all(0.0 <= s.path_speed <= 1.0 for s in steps)


def test_a_nan_override_stops_the_robot_within_the_stopping_time(stepped) -> None:
    """After NaN overrides the path speed is 0 within the stated stop time from its speed."""
    c = stepped["cell"]
    v0 = stepped["first"][-1].path_speed
    stop = c.stopping.stop_time(v0)
    dt = c.world.time_step
    after = [s for s in stepped["second"] if s.t >= stepped["first"][-1].t + stop + 2 * dt]
    assert after and all(s.path_speed == 0.0 and s.tool_speed < 1e-9 for s in after)


def test_observe_gives_the_newest_readings_and_the_commanded_robot(stepped) -> None:
    """observe(): the newest reading of every sensor, the robot state from the commanded joints
    and the planned path from the current path time."""
    seen, last = stepped["seen"], stepped["first"][-1]
    c = stepped["cell"]
    assert seen.t == last.t
    assert set(seen.readings) == {s.name for s in c.sensor_specs}
    for spec in c.sensor_specs:
        r = seen.readings[spec.name]
        assert r.ranges.shape == (spec.n_ranges,)
        assert last.t - r.t < 1.0 / spec.rate_hz + 1e-9
    robot = stepped["robot"]
    np.testing.assert_array_equal(seen.robot.q, last.q)
    np.testing.assert_array_equal(seen.robot.link_segments_in_world, robot.link_segments_in_world)
    assert seen.robot.path_acceleration == last.path_acceleration
    assert robot_geometry(seen.robot) is not None
    np.testing.assert_allclose(
        seen.path.tool_positions(np.array([0.0]))[0], seen.robot.tool_position_in_world, atol=2e-3
    )
    with pytest.raises(TypeError):
        seen.readings["x"] = None  # type: ignore[index]


def test_nominal_productivity_is_the_run_at_full_speed(stepped) -> None:
    """Eq 16 with nobody in the cell equals ½ Σ tool speed dt of the steps at override 1."""
    dt = stepped["cell"].world.time_step
    run = 0.5 * dt * sum(s.tool_speed for s in stepped["first"])
    assert stepped["nominal"] == pytest.approx(run, rel=1e-12)
    assert run > 0.0


def test_the_worker_is_where_its_motion_model_says(stepped) -> None:
    """Without a worker model the body is parked far away and never touches the robot."""
    steps = stepped["first"]
    assert all(not s.in_contact for s in steps)
    assert all(s.separation_m > 10.0 - 1e-9 for s in steps)
    np.testing.assert_allclose(steps[-1].worker_position_xy, [50.0, 50.0])


# ---------------------------------------------------------------- chunks against single steps

ADVANCE_PLAN = (
    (1.0, 7), (1.0, 10), (0.4, 43), (0.0, 150), (1.0, 200), (math.nan, 40), (1.0, 500),
    (0.7, 1), *[(1.0, 10)] * 120, *[(0.5, 20)] * 30, (1.0, 777), *[(0.0, 10)] * 60, (0.0, 500),
)  # fmt: skip
"""(override, steps) of the chunks, 4.65 s: full speed, slowing, a stop, restarts, a NaN, one
step, safety cycles, long chunks, a stop at the end. A worker touches the arm (about 0.5 s)
and leaves; another reaches toward the arm (1.5-1.9 s) and leaves; a third stands 0.4 m from
the stopped arm and reaches into it (4.0 s). From about 2.8 s most steps need no ground-truth
query (the cell skips them)."""


def _advance_workers() -> list[Worker]:
    """The three workers of ADVANCE_PLAN."""
    a = ScriptedWaypoints(
        np.array([[0.6, 1.2], [0.15, 0.62], [1.2, 1.8]]),
        np.array([1.5, 1.5]),
        pauses=np.array([0.0, 0.1, 0.0]),
    )
    b = ScriptedWaypoints(
        np.array([[0.6, -1.8], [0.2, -0.75], [0.8, -1.8]]),
        np.array([1.0, 1.5]),
        start_time=0.3,
        pauses=np.array([0.0, 1.0, 0.0]),
    )
    reach_b = ReachSchedule((Reach("right", np.array([0.0, -0.45, 1.0]), 1.5, 1.9, 2.0),))
    c = ScriptedWaypoints(np.array([[-0.065, -2.6], [-0.065, -1.12]]), np.array([1.0]), 1.5)
    reach_c = ReachSchedule((Reach("right", np.array([0.122, -0.42, 1.1]), 4.0, 4.45, 2.0),))
    return [Worker(a), Worker(b, reach_b), Worker(c, reach_c)]


NEVER = FaultSpec("dies", ("*",), start_s=100.0, end_s=101.0)
"""A fault that never becomes active: a cell with faults measures every step (no skipping),
and this one changes no reading."""


@functools.cache
def _advance_run(mode: str, sensors: bool, exact_last: bool) -> tuple[list[dict], int]:
    """The state after each chunk of ADVANCE_PLAN, advanced in one call (``"chunks"``), step by
    step (``"steps"``: the last step of each chunk through ``advance(.., 1, exact_last)``), or
    in chunks by a cell that skips no step (``"unskipped"``); and how many steps were skipped."""
    out = []
    faults = (NEVER,) if mode == "unskipped" else ()
    with Cell(rng=np.random.default_rng(3), workers=_advance_workers(), faults=faults) as c:
        if not sensors:
            c.use_sensors(())
        skipped: list[int] = []
        skip_steps = c.truth.skip_steps

        def counting(m: int) -> None:
            skipped.append(m)
            skip_steps(m)

        c.truth.skip_steps = counting  # type: ignore[method-assign]
        for override, n in ADVANCE_PLAN:
            if mode == "steps":
                steps = [c.step(override) for _ in range(n - 1)]
                chunk = c.advance(override, 1, exact_last=exact_last)
                tools = np.array([s.tool_speed for s in steps] + [chunk.tool_speeds[0]])
                speeds = np.array([s.path_speed for s in steps] + [chunk.path_speeds[0]])
            else:
                chunk = c.advance(override, n, exact_last=exact_last)
                tools, speeds = chunk.tool_speeds, chunk.path_speeds
            out.append(
                {
                    "last": chunk.last,
                    "tools": tools,
                    "speeds": speeds,
                    "timer": c.timer.state,
                    "events": [e.as_dict() for e in c.truth.events],
                    "minima": (c.truth.min_separation, c.truth.min_separation_moving),
                    "latest": {k: (r.t, r.ranges.copy()) for k, r in c.latest.items()},
                }
            )
    return out, sum(skipped)


def _same_scores(a: dict, b: dict) -> None:
    """Contacts, running minima (1e-9 m) and the newest readings agree."""
    assert a["last"].in_contact == b["last"].in_contact
    assert a["events"] == b["events"]
    np.testing.assert_allclose(a["minima"], b["minima"], rtol=0.0, atol=1e-9)
    assert sorted(a["last"].readings) == sorted(b["last"].readings)
    assert a["latest"].keys() == b["latest"].keys()
    for k, (t, r) in a["latest"].items():
        assert t == b["latest"][k][0]
        np.testing.assert_array_equal(r, b["latest"][k][1])


@pytest.mark.integration
@pytest.mark.parametrize(("sensors", "exact_last"), [(True, True), (False, False)])
def test_a_chunk_of_steps_ends_where_as_many_single_steps_end(sensors, exact_last) -> None:
    """``advance(override, n)`` ends in the state of n single steps, chunk after chunk through
    override changes, contacts and reaches, with sensors simulated or not: time, path state,
    joints, tool speeds, workers, contacts, readings identical (path quantities to 1e-12: the
    timer's closed form rounds otherwise), separations and running minima to 1e-9 (exact
    ones, when the last step asks for them)."""
    chunked, skipped = _advance_run("chunks", sensors, exact_last)
    single, _ = _advance_run("steps", sensors, exact_last)
    for a, b in zip(chunked, single, strict=True):
        x, y = a["last"], b["last"]
        assert x.t == y.t
        for name in ("tau", "path_speed", "path_acceleration", "tool_speed"):
            assert getattr(x, name) == pytest.approx(getattr(y, name), rel=0.0, abs=1e-12), name
        np.testing.assert_allclose(a["timer"], b["timer"], rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(x.q, y.q, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(x.qd, y.qd, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(a["tools"], b["tools"], rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(a["speeds"], b["speeds"], rtol=0.0, atol=1e-12)
        for name in ("worker_position_xy", "worker_velocity_xy", "workers_xy"):
            np.testing.assert_array_equal(getattr(x, name), getattr(y, name))
        np.testing.assert_array_equal(x.workers_velocity_xy, y.workers_velocity_xy)
        _same_scores(a, b)
        if exact_last:
            assert x.separation_m == pytest.approx(y.separation_m, abs=1e-9)
            assert x.separation_moving_m == pytest.approx(y.separation_moving_m, abs=1e-9)
    final = chunked[-1]
    # the walk-in touched the still arm 2 (the quill moved), the last reach the stopped arm
    assert [e["worker"] for e in final["events"]] == [0, 2]
    assert final["minima"][0] == 0.0 and 0.0 < final["minima"][1] < 0.3
    assert bool(final["latest"]) == sensors
    assert skipped > 1000  # most steps after 2.8 s


@pytest.mark.integration
def test_the_steps_a_cell_skips_change_no_contact_minimum_or_reading() -> None:
    """Chunks of a cell that skips the steps that need nothing give the contacts, running
    minima and sensor readings of a cell that measures every step."""
    skipping, skipped = _advance_run("chunks", True, True)
    reference, none = _advance_run("unskipped", True, True)
    assert skipped > 1000 and none == 0
    for a, b in zip(skipping, reference, strict=True):
        assert a["last"].t == b["last"].t
        _same_scores(a, b)
