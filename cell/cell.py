"""The fenceless cell: one headless world you step, observe and close.

:class:`Cell` composes the parts each room builds: the robot and its timed program
(:mod:`fenceless.cell.robot`), the people (:class:`~fenceless.cell.people.state.PeopleState`),
the sensors and their faults (:mod:`fenceless.cell.sensors`), ground truth and the bounds that
let it skip its queries (:mod:`fenceless.cell.truth`), all in one world
(:class:`~fenceless.cell.sim.world.World`). Everything geometric comes from the URDFs
(:mod:`fenceless.cell.assets`).

One physics step (:meth:`Cell.step`; :meth:`Cell.advance` runs several at one override), the
control cycle of the design:

1. the worker's pose from its motion model;
2. the path timer steps toward the override; the joints are set to ``q(τ)``, ``q'(τ) τ̇``;
3. collision detection (every body is kinematic), then ground truth: contacts and separation;
4. every sensor that is due fires (one ``rayTestBatch``).

:meth:`Cell.observe` gives what a safeguard may see (:class:`~fenceless.safety.base.Observation`):
the newest reading of every sensor, the robot state (from the commanded = encoder joints) and a
view of the planned path.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Self

import numpy as np

from fenceless.cell.cellfile import cell_program
from fenceless.cell.config import CellConfig
from fenceless.cell.errors import CellError
from fenceless.cell.outputs import Chunk, StepResult, robot_state
from fenceless.cell.people.geometry import WorkerGeometry
from fenceless.cell.people.motion import WorkerMotion
from fenceless.cell.people.reach import ReachSchedule
from fenceless.cell.people.state import PeopleState, joined_boxes, parked_xy
from fenceless.cell.people.steps import worker_steps
from fenceless.cell.people.worker import Worker, cell_people
from fenceless.cell.robot.body import Robot
from fenceless.cell.robot.kinematics import Kinematics
from fenceless.cell.robot.path import TimedPath
from fenceless.cell.robot.planned import PathView
from fenceless.cell.robot.timed_program import nominal_productivity, timed_program
from fenceless.cell.robot.timer import PathTimer
from fenceless.cell.sensors.beam_shapes import OrientedBoxes
from fenceless.cell.sensors.faults import FaultInjector, FaultSpec
from fenceless.cell.sensors.robot_solids import MovingSolids, Solids, Sweep
from fenceless.cell.sensors.setup import make_sensor_sims, select_sensors, sensor_layout
from fenceless.cell.sensors.sim import (
    SCHEDULE_TOL_S,
    AnalyticSensorSim,
    next_due,
    record_background,
    sense_many,
)
from fenceless.cell.sensors.static_scene import MovingLinks
from fenceless.cell.sim.world import World
from fenceless.cell.truth.broadphase import RobotBounds
from fenceless.cell.truth.coal_distance import CoalRobot
from fenceless.cell.truth.exact_distance import UprightRobot
from fenceless.cell.truth.ground_truth import MOVING_CONTACT_SPEED, GroundTruth
from fenceless.cell.truth.separation import SeparationBounds
from fenceless.safety.base import Observation, SafeguardContext
from fenceless.safety.robot import RobotState
from fenceless.safety.sensing import SensorReading, SensorSpec
from fenceless.safety.stopping import StoppingBehaviour


class Cell:
    """The assembled cell in its own headless world: step it, observe it, close it.

    Args:
        config: how to build it.
        worker: one worker's motion model (a shorthand for ``workers=[Worker(worker,
            reaches)]``; None with no ``workers``: nobody in the cell).
        rng: seeded generator for sensor noise and dropout (each sensor gets its own child).
        reaches: that worker's reaches.
        workers: the people in the cell (each gets a body; at least one body is always
            built, parked far away when nobody is there).
        faults: sensor faults to inject (:mod:`fenceless.cell.sensors.faults`).
        fault_rng: the injector's seeded generator.
    """

    def __init__(
        self,
        config: CellConfig | None = None,
        worker: WorkerMotion | None = None,
        rng: np.random.Generator | None = None,
        reaches: ReachSchedule | None = None,
        workers: Sequence[Worker] | None = None,
        faults: Sequence[FaultSpec] = (),
        fault_rng: np.random.Generator | None = None,
    ) -> None:
        self.config = config or CellConfig()
        self.people: tuple[Worker, ...] = cell_people(worker, reaches, workers)
        # Every body is moved kinematically (the ideal position-controlled arm, the worker),
        # so a physics step is collision detection only.
        self.world = World(time_step=self.config.time_step_s, gui=self.config.gui, dynamics=False)
        try:
            self._build_robot()
            self._build_people()
            self._build_sensors(
                np.random.default_rng(0) if rng is None else rng,
                tuple(faults),
                fault_rng if fault_rng is not None else np.random.default_rng(0),
            )
            self._build_truth()
        except BaseException:
            self.world.close()
            raise

    # ------------------------------------------------------------------ its parts

    def _build_robot(self) -> None:
        """The robot from its URDF at its base pose, the fixtures, the timed program and the
        path timer, as the cell file says (:mod:`fenceless.cell.cellfile`)."""
        cell = self.config.cell
        self.cell_spec = cell
        self.spec = cell.robot
        base = cell.base_transform()
        self.robot = Robot(self.world, self.spec.urdf_path, self.spec.joint_names, base=base)
        self.fixtures = self.world.load_urdf(cell.fixtures_urdf, fixed_base=True)
        self.frames = cell.frames
        self.kinematics = Kinematics(self.spec, base=base)
        waypoints = cell_program(cell, self.kinematics)
        program = timed_program(
            self.spec,
            self.kinematics,
            waypoints.waypoints,
            waypoints.grasps,
            waypoints.dwells,
            self.config.velocity_scale,
            self.world.time_step,
            t_acc=cell.program.t_acc_s,
            t_jerk=cell.program.t_jerk_s,
        )
        self.limits = program.limits
        self.path: TimedPath = program.path
        self.grasp_waypoints = program.grasp_waypoints
        """Indices of the waypoints where the tool is on a station."""
        self.timer_config = program.timer_config
        self.geometry = program.geometry
        self.max_tool_speed, self.max_point_speed = program.max_tool_speed, program.max_point_speed
        self.stopping: StoppingBehaviour = program.stopping
        self.path_kinematics = program.path_kinematics
        self.max_kinetic_energy_j = program.max_kinetic_energy_j
        self.height_band_m = program.height_band_m
        """The moving links' lowest and highest point over the nominal path [m]."""
        self.link_radii = self.kinematics.link_radii
        self.envelope_radius = self.kinematics.envelope_radius()
        """Radius of the robot's hazard envelope around its base axis [m]: the capsule axes'
        reach over the joint limits plus the largest link radius
        (:meth:`~fenceless.cell.robot.kinematics.Kinematics.envelope_radius`)."""
        self.axis_xy = self.kinematics.base_axis_xy
        """The robot's base (J1) axis in the floor plane [m], shape (2,)."""
        self.timer = PathTimer(self.timer_config)
        q0 = self.path.sample(0.0)[0]
        self.robot.set_joint_state(q0, np.zeros_like(q0))
        self.moving_solids = MovingSolids(self.kinematics)
        """The moving links' collision primitives at any joints (what the sensors see)."""
        self._q_sensed = q0  # the joints the sensors see (the last sensing step's)
        self._solids: tuple[bytes, Solids] | None = None

    def _build_people(self) -> None:
        """A body per person (parked far away until their motion brings them in)."""
        self.worker_geometry = _worker_geometry()
        self.people_state = PeopleState(self.world, self.people, self.worker_geometry)
        self.bodies = self.people_state.bodies
        self.worker = self.bodies[0]
        """The first worker's body."""

    def _build_sensors(
        self,
        rng: np.random.Generator,
        faults: tuple[FaultSpec, ...],
        fault_rng: np.random.Generator,
    ) -> None:
        """The layout's sensors (each with its own child of ``rng``) and the fault injector."""
        self.sensor_specs: list[SensorSpec] = self.config.layout.sensors(
            self.frames, noise_free=self.config.oracle
        )
        self.world.client.performCollisionDetection()
        self._boxes_key: tuple[int, int] | None = None
        self._boxes: OrientedBoxes | None = None
        static = set(self.kinematics.static_link_names())
        moving = MovingLinks(
            self.robot.body,
            frozenset(i for n, i in self.robot.link_index.items() if n not in static and i >= 0),
        )
        self.sensors = make_sensor_sims(
            self.sensor_specs,
            self.world,
            rng,
            sensor_model=self.config.sensor_model,
            oracle=self.config.oracle,
            worker_boxes=self.worker_boxes,
            body_ids=[b.body_id for b in self.bodies],
            robot_solids=self.robot_solids,
            moving=moving,
            # the capsules along the path, grown by the motion between two table rows
            sweep=Sweep(
                self.geometry.links,
                self.link_radii,
                1.1 * self.stopping.max_point_speed * self.geometry.step,
            ),
            scene=(self.cell_spec.key, self.kinematics.key, self.path.sample(0.0)[0].tobytes()),
        )
        self.active_sensors = list(self.sensors)
        self._activated()
        self.faults = FaultInjector(faults, self.sensor_specs, fault_rng)
        self._faults_on = False  # not while the empty-cell reference is recorded
        if self.config.sensor_model == "rays" and any(f.kind == "occluder" for f in faults):
            raise CellError("an occluder fault needs sensor_model='analytic'")
        self.latest: dict[str, SensorReading] = {}

    def _build_truth(self) -> None:
        """Ground truth and the separation bounds that let it skip its queries."""
        self.truth = GroundTruth(
            self.robot,
            [b.body_id for b in self.bodies],
            self.kinematics,
            static_links=self.kinematics.static_link_names(),
            fixtures=(self.fixtures,),
        )
        self._last: StepResult | None = None
        self.bounds = RobotBounds(self.geometry, self.kinematics, self.worker_geometry)
        upright = UprightRobot(self.kinematics)
        self.separation = SeparationBounds(
            robot=self.robot,
            bounds=self.bounds,
            upright=upright,
            coal=None if upright.upright else CoalRobot(self.kinematics),
            people=self.people_state,
            exhaustive=self.config.exhaustive_truth,
            gui=self.config.gui,
        )

    # ------------------------------------------------------------------ the control cycle

    def step(self, override: float) -> StepResult:
        """Advance one physics step with speed override ``override`` (cleaned: NaN -> 0)."""
        return self.advance(override, 1).last

    def advance(self, override: float, n: int, *, exact_last: bool = False) -> Chunk:
        """Advance ``n`` physics steps at the constant override ``override`` (cleaned).

        The same as :meth:`step` ``n`` times (a safeguard's override is constant between its
        updates), with the path timer, the joints, the tool speed and the workers' motion
        computed for all ``n`` steps at once; ground truth and the sensors still run at every
        step where they are due, and steps that need neither are skipped while the separation
        bounds' slack holds (:meth:`SeparationBounds.skip_run`).

        Args:
            override: the speed override in force.
            n: steps, >= 1.
            exact_last: the last step's separations are exact within the near distance (a
                trace row records them), not only when they could lower a running minimum.

        Returns:
            the last step's :class:`StepResult` and the per-step tool and path speeds.
        """
        if n < 1:
            raise CellError(f"advance: n={n}, expected at least one step")
        self.timer.set_override(override)
        dt = self.world.time_step
        ps = self.people_state
        k0 = ps.steps
        ts = (k0 + np.arange(1, n + 1)) * dt
        states = self.timer.step_many(n)
        taus, tau_dots = states[:, 0], states[:, 1]
        q_all, dq_all, _ = self.path.sample_many(taus)
        qd_all = dq_all * tau_dots[:, None]
        tools = self.path_kinematics.tool_speeds(taus, tau_dots)
        # Per-step worker quantities (positions, headings, reach windows) and how far each
        # step may close the gap (robot points at most V τ̇ dt, the workers' parts more).
        pos_l, vel_l, heads, reach, reach_change, closing = worker_steps(
            ps, ts, dt, self.bounds, self.stopping.max_point_speed * dt * tau_dots
        )
        chunk = _ChunkSteps(
            ts=ts,
            ts_l=ts.tolist(),
            cum=np.cumsum(closing),
            closing_l=closing.tolist(),
            taus_l=taus.tolist(),
            tau_dots_l=tau_dots.tolist(),
            tools_l=tools.tolist(),
            q_all=q_all,
            qd_all=qd_all,
            reach_change=reach_change,
        )
        self._next_due = next_due(self.active_sensors)
        values = (False, math.inf, math.inf)
        fired: dict[str, SensorReading] = {}
        sep, truth = self.separation, self.truth
        may_skip = not (not self.faults.empty or self.config.gui or self.config.exhaustive_truth)
        i = 0
        while i < n:
            if may_skip and sep.may_skip(truth):
                # Steps that need nothing: the slack holds, no sensor is due, no reach begins
                # or ends, and the last step is not wanted exactly.
                limit = n - 1 if exact_last else n
                due = int(np.searchsorted(ts, self._next_due - SCHEDULE_TOL_S, side="left"))
                limit = min(limit, due)
                changes = np.flatnonzero(reach_change[i:limit])
                if changes.size:
                    limit = i + int(changes[0])
                m = sep.skip_run(truth, i, limit, chunk.cum, chunk.cum_l)
                if m > 0:
                    i += m
                    if i == n:  # the chunk ends in a skipped run: its last step's values
                        ps.set_step(k0 + n, pos_l, vel_l, heads, reach, n - 1)
                        values = self._skipped_values(chunk.tau_dots_l[n - 1])
                        fired = {}
                    continue
            ps.set_step(k0 + i + 1, pos_l, vel_l, heads, reach, i)
            values = self._measure_step(chunk, i, exact_last and i == n - 1)
            fired = self._sense_step(chunk, i)
            i += 1
        in_contact, separation, separation_moving = values
        i = n - 1
        xy, vel = ps.xy, ps.vel
        self._last = StepResult(
            t=float(ts[i]),
            tau=float(taus[i]),
            path_speed=float(tau_dots[i]),
            path_acceleration=float(states[i, 2]),
            q=q_all[i],
            qd=qd_all[i],
            tool_speed=float(tools[i]),
            worker_position_xy=xy[0].copy(),
            worker_velocity_xy=vel[0].copy(),
            in_contact=in_contact,
            separation_m=separation,
            separation_moving_m=separation_moving,
            readings=fired,
            workers_xy=xy.copy(),
            workers_velocity_xy=vel.copy(),
        )
        return Chunk(last=self._last, tool_speeds=tools, path_speeds=tau_dots)

    def _skipped_values(self, tau_dot: float) -> tuple[bool, float, float]:
        """Ground truth's values after a skipped run ending at path speed ``tau_dot``."""
        in_contact, separation, separation_moving = self.separation.skipped_values(self.truth)
        if not 1.1 * self.stopping.max_point_speed * tau_dot > MOVING_CONTACT_SPEED:
            separation_moving = self.truth.max_distance
        return in_contact, separation, separation_moving

    def _measure_step(self, c: _ChunkSteps, i: int, exact: bool) -> tuple[bool, float, float]:
        """Ground truth at step ``i`` of the chunk: a query only when the lower bounds cannot
        settle it (the exhaustive reference always queries)."""
        sep, truth = self.separation, self.truth
        exhaustive = self.config.exhaustive_truth
        # Some robot point may move faster than the moving-contact speed (V τ̇ bounds every
        # point's speed; 10 % margin for the sampled V).
        moving = 1.1 * self.stopping.max_point_speed * c.tau_dots_l[i] > MOVING_CONTACT_SPEED
        threshold = truth.threshold(moving)
        q, qd = c.q_all[i], c.qd_all[i]
        lb, lb_moving, distances = sep.lower_bounds(
            c.taus_l[i], q, qd, c.closing_l[i], bool(c.reach_change[i]), threshold
        )
        lb_query = lb if sep.static_separation is None else lb_moving
        if exhaustive:  # the reference: no bound, no shortcut
            lb = lb_moving = lb_query = -math.inf
            sep.static_separation = None
            threshold = math.inf
            moving = True
            distances = None
        if lb >= threshold:
            # No contact, no near value and no minimum within reach: no query.
            values = truth.skip(lb_query, lb_moving)
        else:
            values = truth.measure(
                c.ts_l[i],
                q,
                qd,
                c.tools_l[i],
                lower_bound=lb,
                lower_bound_moving=lb_moving,
                sync=sep.syncer(q, qd),
                exact=exact,
                scene_key=(
                    sep.scene(q, qd, self.people_state.pose_version)
                    if lb < truth.near_distance and not exhaustive
                    else None
                ),
                static_separation=sep.static_separation,
                moving_possible=moving,
                exhaustive=exhaustive,
                link_distances=distances,
            )
        if not moving:
            return values[0], values[1], truth.max_distance  # no robot point moves
        return values

    def _sense_step(self, c: _ChunkSteps, i: int) -> dict[str, SensorReading]:
        """Every sensor due at step ``i`` fires (rays see the simulator: brought to the poses
        first); faults applied; the newest readings kept."""
        self._faults_on = True
        fired: dict[str, SensorReading] = {}
        t = c.ts_l[i]
        if t + SCHEDULE_TOL_S >= self._next_due:
            self._q_sensed = c.q_all[i]
            if self._rays_active:
                self.separation.sync(c.q_all[i], c.qd_all[i])
                self.world.client.performCollisionDetection()
            fired = sense_many(self.active_sensors, t)
            self._next_due = next_due(self.active_sensors)
        if not self.faults.empty:
            fired = self.faults.apply(t, fired)
        if fired:
            self.latest.update(fired)
        return fired

    @property
    def last_step(self) -> StepResult:
        """The last physics step's result.

        Raises:
            CellError: before the first step.
        """
        if self._last is None:
            raise CellError("last_step before the first step(): nothing has been measured")
        return self._last

    def observe(self) -> Observation:
        """What a safeguard may see after the last step.

        Raises:
            CellError: before the first step.
        """
        last = self._last
        if last is None:
            raise CellError("observe() before the first step(): nothing has been measured")
        return Observation(
            t=last.t,
            readings=MappingProxyType(dict(self.latest)),
            robot=self.robot_state(
                last.t, last.q, last.qd, last.path_speed, last.path_acceleration
            ),
            path=PathView(self.geometry, last.tau, last.path_speed),
        )

    # ------------------------------------------------------------------ outside the cycle

    def place_worker(
        self,
        k: int,
        position_xy: np.ndarray,
        heading_rad: float | None = None,
        arm_angles: np.ndarray | None = None,
    ) -> None:
        """Put worker ``k``'s body at ``position_xy`` [m] (standing still), facing
        ``heading_rad`` [rad] if given, arms at ``arm_angles`` [rad] (6,) if given (else
        hanging), outside the step sequence (for coverage maps and tests); the next
        measurement sees it."""
        self.people_state.place(k, position_xy, heading_rad, arm_angles)
        self.separation.slack.invalidate()
        self.world.client.performCollisionDetection()

    def sense(self, t: float, names: Sequence[str] | None = None) -> dict[str, SensorReading]:
        """Measure the named sensors (default: all) now, off schedule, stamped ``t`` [s]."""
        wanted = None if names is None else set(names)
        return {s.name: s.measure(t) for s in self.sensors if wanted is None or s.name in wanted}

    def sensor_layout(self) -> list[dict[str, object]]:
        """Every sensor's pose and beam as plain JSON-able values (for saved results)."""
        return sensor_layout(self.sensor_specs)

    def worker_boxes(self) -> OrientedBoxes | None:
        """Every worker's collision boxes now (cached until a body moves), from the body poses
        and arm angles (:class:`fenceless.cell.people.geometry.WorkerGeometry`: no simulator
        query)."""
        ps = self.people_state
        key = (ps.steps, ps.pose_version)
        if key != self._boxes_key:
            parts = ps.boxes()
            occ = self.faults.occluders(self.t) if self._faults_on else None
            if occ is not None:
                parts.append((occ.centers, occ.rotations, occ.half_extents))
            self._boxes = joined_boxes(parts)
            self._boxes_key = key
        return self._boxes

    def robot_solids(self) -> Solids:
        """The moving links' collision primitives at the joints of the last sensing step (the
        start of the path before the first), cached until the joints change."""
        key = self._q_sensed.tobytes()
        if self._solids is None or self._solids[0] != key:
            self._solids = (key, self.moving_solids.at(self._q_sensed))
        return self._solids[1]

    def record_background(self, n_sweeps: int = 10) -> dict[str, np.ndarray]:
        """Empty-cell reference: the workers parked far away, the robot's moving links left
        out (the static scene, :func:`fenceless.cell.sensors.sim.record_background`)."""
        saved = self.people_state.park()
        self.world.client.performCollisionDetection()
        ref = record_background(self.sensors, n_sweeps=n_sweeps)
        self.people_state.restore(saved)
        self.separation.slack.invalidate()
        self.world.client.performCollisionDetection()
        return ref

    def safeguard_context(
        self, background: Mapping[str, np.ndarray], cycle_time_s: float | None = None
    ) -> SafeguardContext:
        """What a safeguard is told about this cell (sensors, stopping, background, envelope)
        and the period [s] at which it will be updated."""
        return SafeguardContext(
            sensors=self.sensor_specs,
            stopping=self.stopping,
            background=background,
            envelope_radius_m=self.envelope_radius,
            axis_xy_m=(float(self.axis_xy[0]) + 0.0, float(self.axis_xy[1]) + 0.0),
            cycle_time_s=cycle_time_s,
            n_joints=self.spec.n_joints,
            robot_kinetic_energy_j=self.max_kinetic_energy_j,
            robot_height_band_m=self.height_band_m,
        )

    # ------------------------------------------------------------------ time and sensors

    @property
    def t(self) -> float:
        """Time [s] (0 before the first step)."""
        return self.people_state.steps * self.world.time_step

    def use_sensors(self, names: Sequence[str] | None) -> None:
        """Simulate only the named sensors from now on (None: all); the others do not fire.

        An episode simulates the sensors some consumer reads (the safeguard; the trace when it
        asks for all): a sensor nobody reads costs time and changes nothing.

        Raises:
            CellError: an unknown name.
        """
        self.active_sensors = select_sensors(self.sensors, names)
        self._activated()

    def _activated(self) -> None:
        self._next_due = next_due(self.active_sensors)
        self._rays_active = any(not isinstance(s, AnalyticSensorSim) for s in self.active_sensors)

    # ------------------------------------------------------------------ kinematics helpers

    def hand_positions(self) -> np.ndarray:
        """Every worker's fingertips (left, right) in the world now [m], shape (k, 2, 3)."""
        return self.people_state.hands()

    def tool_speed(self, q: np.ndarray, qd: np.ndarray) -> float:
        """Tool speed [m/s] at joints ``q`` moving at ``qd`` (Pinocchio)."""
        return float(np.linalg.norm(self.kinematics.tool_velocity(q, qd)[:3]))

    def robot_state(
        self,
        t: float,
        q: np.ndarray,
        qd: np.ndarray,
        path_speed: float,
        path_acceleration: float = 0.0,
    ) -> RobotState:
        """The robot state handed to a safeguard (from the commanded = encoder joints)."""
        return robot_state(
            self.kinematics, self.link_radii, t, q, qd, path_speed, path_acceleration
        )

    def nominal_productivity(self, duration_s: float) -> float:
        """Eq 16 for the same path with nobody in the cell: override 1 throughout [m].

        Uses a fresh path timer and the same tool-speed computation as a step, so an
        episode whose override stays 1 gives exactly this value; computed once per process for
        each path, time step and duration.
        """
        return nominal_productivity(
            self.path_kinematics, self.timer_config, self.world.time_step, duration_s
        )

    # ------------------------------------------------------------------ lifetime

    def parked_xy(self, k: int) -> np.ndarray:
        """Where worker ``k``'s body is parked while nobody is there [m], shape (2,)."""
        return parked_xy(k)

    def close(self) -> None:
        """Release the world (safe to call twice)."""
        self.world.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass(slots=True)
class _ChunkSteps:
    """One chunk's per-step quantities, as arrays and as lists (scalar reads of a list cost
    less than of an array)."""

    ts: np.ndarray
    ts_l: list[float]
    cum: np.ndarray
    closing_l: list[float]
    taus_l: list[float]
    tau_dots_l: list[float]
    tools_l: list[float]
    q_all: np.ndarray
    qd_all: np.ndarray
    reach_change: np.ndarray
    cum_l: list[float] = field(init=False)

    def __post_init__(self) -> None:
        self.cum_l = self.cum.tolist()


@functools.cache
def _worker_geometry() -> WorkerGeometry:
    return WorkerGeometry()
