"""The fenceless cell: one headless world you step, observe and close.

Everything geometric comes from the URDFs (:mod:`cell.assets`): the robot's joints, limits and
tool frame (:class:`~cell.model.RobotSpec`), the part positions and sensor mounts (frames of
``cell_fixtures.urdf``). The pick-and-place program (:mod:`cell.program`) is timed once by Ruckig
(:func:`cell.path.time_path`) and followed through the path timer (:mod:`cell.timer`).

One physics step (:meth:`Cell.step`), the control cycle of the design:

1. the worker's pose from its motion model;
2. the path timer steps toward the override; the joints are set to ``q(τ)``, ``q'(τ) τ̇``;
3. collision detection (every body is kinematic), then ground truth: contacts and separation;
4. every sensor that is due fires (one ``rayTestBatch``).

:meth:`Cell.observe` gives what a safeguard may see: the newest reading of every sensor, the
robot state (from the commanded = encoder joints) and a view of the planned path.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from cell.assets import FIXTURES_URDF, ROBOT_URDF, WORKER_URDF, asset_path
from cell.beam_geometry import OrientedBoxes
from cell.broadphase import RobotBounds, Slack
from cell.errors import CellError
from cell.exact_distance import ExactDistances, UprightRobot
from cell.faults import FaultInjector, FaultSpec
from cell.ground_truth import MOVING_CONTACT_SPEED, GroundTruth
from cell.kinematics import Kinematics
from cell.layout import Layout
from cell.limits import MotionLimits
from cell.model import RobotSpec
from cell.motion import PARKED_XY, Parked, WorkerMotion, motion_states
from cell.path import TimedPath, time_path
from cell.path_kinematics import PathKinematics
from cell.planned import PathGeometry, PathView
from cell.program import GRIPPER_DWELL_S, VELOCITY_SCALE, program_waypoints
from cell.reach import ReachSchedule
from cell.robot import Robot
from cell.sensor_sim import (
    SCHEDULE_TOL_S,
    AnalyticSensorSim,
    OracleSensorSim,
    RangeSensorSim,
    next_due,
    record_background,
    sense_many,
    static_ranges,
)
from cell.timer import PathTimer, PathTimerConfig
from cell.urdf import read_frames
from cell.worker_body import WorkerBody
from cell.worker_geometry import WorkerGeometry
from cell.world import World
from safety.base import SafeguardContext
from safety.robot import RobotState
from safety.sensing import SensorReading, SensorSpec
from safety.stopping import StoppingBehaviour


@dataclass(frozen=True)
class CellConfig:
    """How to build a cell.

    Attributes:
        time_step_s: physics time step [s], in (0, 0.1].
        gui: open PyBullet's GUI (needs a display).
        oracle: ablation: sensors see only the workers, with no noise or dropout.
        layout: the sensor layout (:data:`cell.layout.LAYOUTS` has the named ones).
        velocity_scale: share of the catalogue joint speeds the program runs at, in (0, 1].
        sensor_model: ``"analytic"`` (workers from their geometry, fixtures from a static ray
            background: :class:`cell.sensor_sim.AnalyticSensorSim`) or ``"rays"`` (every
            update casts the spec's PyBullet rays: the sparse model, kept for comparison).
        exhaustive_truth: the reference ground truth: every step asks the simulator for the
            contacts and the closest points within ``max_distance`` (no broad phase, no
            exact static distances, no caches); about 200 µs a step. Tests and
            ``tools/check_truth.py`` compare the fast path with it.
    """

    time_step_s: float = 1e-3
    gui: bool = False
    oracle: bool = False
    layout: Layout = field(default_factory=Layout)
    velocity_scale: float = VELOCITY_SCALE
    sensor_model: str = "analytic"
    exhaustive_truth: bool = False

    def __post_init__(self) -> None:
        if not (math.isfinite(self.time_step_s) and 0.0 < self.time_step_s <= 0.1):
            raise CellError(f"time_step_s={self.time_step_s} s, expected in (0, 0.1]")
        if not (math.isfinite(self.velocity_scale) and 0.0 < self.velocity_scale <= 1.0):
            raise CellError(f"velocity_scale={self.velocity_scale}, expected in (0, 1]")
        if self.sensor_model not in SENSOR_MODELS:
            raise CellError(f"sensor_model={self.sensor_model!r}, expected one of {SENSOR_MODELS}")


@dataclass(frozen=True)
class Worker:
    """One person in the cell.

    Attributes:
        motion: where the body goes (a :mod:`cell.motion` model).
        reaches: what the arms do (none: they hang).
    """

    motion: WorkerMotion
    reaches: ReachSchedule = field(default_factory=ReachSchedule)


@dataclass(frozen=True)
class StepResult:
    """What one physics step did (world frame, SI units).

    Attributes:
        t: time after the step [s].
        tau: path time [s]; path_speed: τ̇ [-]; path_acceleration: τ̈ [1/s].
        q: commanded joint positions, shape (n,); qd: their velocities, shape (n,).
        tool_speed: commanded tool speed [m/s].
        worker_position_xy: the first worker's floor position [m], shape (2,).
        worker_velocity_xy: its velocity [m/s], shape (2,).
        in_contact: a worker touches the robot (ground truth).
        separation_m: ground-truth distance robot - nearest worker [m] (:class:`GroundTruth`).
        separation_moving_m: the same, to the robot points moving faster than 0.01 m/s [m].
        workers_xy: every worker's floor position [m], shape (k, 2).
        workers_velocity_xy: their velocities [m/s], shape (k, 2).
        readings: the readings of the sensors that fired in this step.
    """

    t: float
    tau: float
    path_speed: float
    path_acceleration: float
    q: np.ndarray
    qd: np.ndarray
    tool_speed: float
    worker_position_xy: np.ndarray
    worker_velocity_xy: np.ndarray
    in_contact: bool
    separation_m: float
    separation_moving_m: float = math.inf
    readings: Mapping[str, SensorReading] = field(default_factory=dict)
    workers_xy: np.ndarray | None = None
    workers_velocity_xy: np.ndarray | None = None


@dataclass(frozen=True)
class Chunk:
    """What :meth:`Cell.advance` did over its steps.

    Attributes:
        last: the last step.
        tool_speeds: commanded tool speed at each step [m/s], shape (n,).
        path_speeds: τ̇ at each step [-], shape (n,).
    """

    last: StepResult
    tool_speeds: np.ndarray
    path_speeds: np.ndarray


@dataclass(frozen=True)
class Observation:
    """What a safeguard may see now.

    Attributes:
        t: time [s].
        readings: the newest reading of every sensor that has fired (read-only mapping).
        robot: the robot state from the commanded joints.
        path: the planned path from the current path time.
    """

    t: float
    readings: Mapping[str, SensorReading]
    robot: RobotState
    path: PathView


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
        faults: sensor faults to inject (:mod:`cell.faults`).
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
        self._fault_specs = tuple(faults)
        self._fault_rng = fault_rng if fault_rng is not None else np.random.default_rng(0)
        self.config = config or CellConfig()
        rng = np.random.default_rng(0) if rng is None else rng
        if workers is not None and worker is not None:
            raise CellError("give worker= or workers=, not both")
        if workers is None:
            motion = Parked() if worker is None else worker
            workers = [Worker(motion, reaches or ReachSchedule())]
        if not workers:
            workers = [Worker(Parked())]
        self.people: tuple[Worker, ...] = tuple(workers)
        # Every body is moved kinematically (the ideal position-controlled arm, the worker),
        # so a physics step is collision detection only.
        self.world = World(time_step=self.config.time_step_s, gui=self.config.gui, dynamics=False)
        try:
            self._build(rng)
        except BaseException:
            self.world.close()
            raise

    def _build(self, rng: np.random.Generator) -> None:
        fixtures_urdf = asset_path(FIXTURES_URDF)
        self.spec = RobotSpec.from_urdf(asset_path(ROBOT_URDF))
        self.robot = Robot(self.world, self.spec.urdf_path, self.spec.joint_names)
        self.fixtures = self.world.load_urdf(fixtures_urdf, fixed_base=True)
        self.frames = read_frames(fixtures_urdf)
        self.kinematics = Kinematics(self.spec)
        self.bodies = [WorkerBody(self.world, asset_path(WORKER_URDF)) for _ in self.people]
        self.worker_geometry = _worker_geometry()
        n_people = len(self.people)
        self._xy = np.array([_parked(k) for k in range(n_people)])
        self._vel = np.zeros((n_people, 2))
        self._heading = np.zeros(n_people)
        self._arms: list[np.ndarray | None] = [None] * n_people
        self._arms_at = -1
        self._fixed_arms: list[np.ndarray | None] = [None] * n_people
        for k, b in enumerate(self.bodies):
            b.set_state(_parked(k), np.zeros(2))
        self.worker = self.bodies[0]
        """The first worker's body."""
        self.truth = GroundTruth(
            self.robot,
            [b.body_id for b in self.bodies],
            self.kinematics,
            static_links=self.kinematics.static_link_names(),
        )

        self.limits = MotionLimits.from_robot_spec(
            self.spec, velocity_scale=self.config.velocity_scale
        )
        waypoints, grasps = program_waypoints(self.kinematics, self.frames)
        dwell = np.where(grasps, GRIPPER_DWELL_S, 0.0)
        self.path: TimedPath = time_path(waypoints, self.limits, dwell_s=dwell)
        self.grasp_waypoints = np.flatnonzero(grasps)
        """Indices of the waypoints where the tool is on a part frame."""
        self.timer_config = PathTimerConfig.for_limits(self.limits, dt=self.world.time_step)
        self.geometry = PathGeometry(self.path, self.kinematics)
        self.max_tool_speed, self.max_point_speed = self._max_speeds()
        self.stopping: StoppingBehaviour = PathTimer(self.timer_config).stopping_behaviour(
            self.max_tool_speed, self.max_point_speed
        )
        self.link_radii = self.kinematics.link_radii
        self.envelope_radius = float(self.spec.reach + np.max(self.link_radii))
        """Radius of the robot's envelope around the J1 axis [m] (reach + largest link radius)."""

        self.sensor_specs: list[SensorSpec] = self.config.layout.sensors(
            self.frames, noise_free=self.config.oracle
        )
        q0 = self.path.sample(0.0)[0]
        self.robot.set_joint_state(q0, np.zeros_like(q0))
        self.world.client.performCollisionDetection()
        self._boxes_key: tuple[int, int] | None = None
        self._boxes: OrientedBoxes | None = None
        self._pose_version = 0
        self.sensors = self._make_sensor_sims(rng)
        self.active_sensors = list(self.sensors)
        self._activated()
        self.faults = FaultInjector(self._fault_specs, self.sensor_specs, self._fault_rng)
        self._faults_on = False  # not while the empty-cell reference is recorded
        if self.config.sensor_model == "rays" and any(
            f.kind == "occluder" for f in self._fault_specs
        ):
            raise CellError("an occluder fault needs sensor_model='analytic'")

        self.timer = PathTimer(self.timer_config)
        self.latest: dict[str, SensorReading] = {}
        self._last: StepResult | None = None
        self._steps = 0
        self.path_kinematics = _path_kinematics(self.path, self.kinematics)
        self.bounds = RobotBounds(self.geometry, self.kinematics, self.worker_geometry)
        self._upright = UprightRobot(self.kinematics)
        centers, rots = self.worker_geometry.body_boxes(None)
        self._hanging_body = (
            np.ascontiguousarray(centers),
            np.arctan2(rots[:, 1, 0], rots[:, 0, 0]),
            np.ascontiguousarray(self.worker_geometry.half_extents),
        )
        self._slack = Slack()
        self._reach_windows = [_reach_window(p.reaches) for p in self.people]
        self._reaching = [False] * len(self.people)
        self._lb = (math.inf, math.inf)
        self._static_separation: float | None = None

    def _make_sensor_sims(self, rng: np.random.Generator) -> list[RangeSensorSim]:
        children = rng.spawn(len(self.sensor_specs))
        sims: list[RangeSensorSim] = []
        for spec, r in zip(self.sensor_specs, children, strict=True):
            if self.config.sensor_model == "analytic":
                static = (
                    np.full(spec.n_ranges, math.inf)
                    if self.config.oracle
                    else _static_background(self.world, spec)
                )
                sims.append(AnalyticSensorSim(spec, self.world, r, static, self.worker_boxes))
            elif self.config.oracle:
                ids = [b.body_id for b in self.bodies]
                sims.append(OracleSensorSim(spec, self.world, r, ids))
            else:
                sims.append(RangeSensorSim(spec, self.world, r))
        return sims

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
        body = self.bodies[k]
        if heading_rad is not None:
            self._heading[k] = float(heading_rad)
        self._xy[k] = np.asarray(position_xy, dtype=float)
        self._vel[k] = 0.0
        self._fixed_arms[k] = None if arm_angles is None else np.asarray(arm_angles, float)
        body.set_pose(self._xy[k], self._vel[k], float(self._heading[k]))
        body.set_arms(self._fixed_arms[k])
        self._pose_version += 1
        self._slack.invalidate()
        self.world.client.performCollisionDetection()

    def sense(self, t: float, names: Sequence[str] | None = None) -> dict[str, SensorReading]:
        """Measure the named sensors (default: all) now, off schedule, stamped ``t`` [s]."""
        wanted = None if names is None else set(names)
        return {s.name: s.measure(t) for s in self.sensors if wanted is None or s.name in wanted}

    def sensor_layout(self) -> list[dict[str, object]]:
        """Every sensor's pose and beam as plain JSON-able values (for saved results)."""
        out: list[dict[str, object]] = []
        for spec in self.sensor_specs:
            R = spec.R_world_sensor
            bore = spec.ray_directions_in_world.mean(axis=0) if R is None else R[:, 0]
            spread = np.arctan2(
                spec.ray_directions_in_world[:, 1], spec.ray_directions_in_world[:, 0]
            ) - math.atan2(bore[1], bore[0])
            spread = (spread + math.pi) % (2 * math.pi) - math.pi
            out.append(
                {
                    "name": spec.name,
                    "kind": spec.kind,
                    "position_m": [round(float(v), 6) for v in spec.position_in_world],
                    "yaw_deg": round(math.degrees(math.atan2(bore[1], bore[0])), 4),
                    "fov_deg": round(math.degrees(float(spread.max() - spread.min())), 4),
                    "max_range_m": spec.max_range,
                    "rate_hz": spec.rate_hz,
                    "nearest_echo": spec.nearest_echo,
                }
            )
        return out

    def worker_boxes(self) -> OrientedBoxes | None:
        """Every worker's collision boxes now (cached until a body moves), from the body poses
        and arm angles (:class:`cell.worker_geometry.WorkerGeometry`: no simulator query)."""
        key = (self._steps, self._pose_version)
        if key != self._boxes_key:
            g = self.worker_geometry
            parts = [
                g.boxes(self._xy[k], float(self._heading[k]), self._arm_angles(k))
                for k in range(len(self.people))
            ]
            occ = self.faults.occluders(self.t) if self._faults_on else None
            if occ is not None:
                parts.append((occ.centers, occ.rotations, occ.half_extents))
            if len(parts) == 1:  # one worker: its fresh arrays are handed over
                c, r, h = parts[0]
                self._boxes = OrientedBoxes.trusted(c, r, h, copy=False)
            else:
                self._boxes = OrientedBoxes.trusted(
                    np.concatenate([p[0] for p in parts]),
                    np.concatenate([p[1] for p in parts]),
                    np.concatenate([p[2] for p in parts]),
                    copy=False,
                )
            self._boxes_key = key
        return self._boxes

    def _arm_angles(self, k: int) -> np.ndarray | None:
        """Worker ``k``'s six arm angles now [rad] (None: hanging); reach poses are computed
        once per step, when something needs them."""
        if self._fixed_arms[k] is not None:
            return self._fixed_arms[k]
        if not self._reaching[k]:
            return None
        if self._arms_at != self._steps:
            self._arms = [None] * len(self.people)
            self._arm_rates: list[np.ndarray | None] = [None] * len(self.people)
            self._arms_at = self._steps
        if self._arms[k] is None:
            pose = self.people[k].reaches.pose(
                self._steps * self.world.time_step,
                self._xy[k],
                float(self._heading[k]),
                self._vel[k],
            )
            if pose is None:
                self._arms[k] = np.zeros(6)
                self._arm_rates[k] = np.zeros(6)
            else:
                self._arms[k], self._arm_rates[k] = pose
        return self._arms[k]

    def _max_speeds(self) -> tuple[float, float]:
        """Largest tool speed and largest speed of any robot point [m/s] on the nominal path
        (τ̇ = 1; 4001 samples per cycle; a link's point-speed bound covers its whole capsule)."""
        taus = np.linspace(0.0, self.path.duration, 4001)
        q, dq, _ = self.path.sample_many(taus)
        tool = 0.0
        point = 0.0
        for qi, dqi in zip(q, dq, strict=True):
            ks = self.kinematics.evaluate(qi, dqi)
            tool = max(tool, ks.tool_speed)
            point = max(point, float(ks.link_speeds.max()), ks.tool_speed)
        return tool, point

    # ------------------------------------------------------------------ before the episode

    def record_background(self, n_sweeps: int = 10) -> dict[str, np.ndarray]:
        """Empty-cell reference: the workers parked far away, the robot where it stands now."""
        saved = self._xy.copy(), self._vel.copy(), self._heading.copy()
        for k, b in enumerate(self.bodies):
            self._xy[k], self._vel[k] = _parked(k), 0.0
            b.set_pose(self._xy[k], self._vel[k], float(self._heading[k]))
        self.world.client.performCollisionDetection()
        self._pose_version += 1
        ref = record_background(self.sensors, n_sweeps=n_sweeps)
        self._xy, self._vel, self._heading = saved
        self._sync_bodies()
        self._pose_version += 1
        self._slack.invalidate()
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
            axis_xy_m=(0.0, 0.0),
            cycle_time_s=cycle_time_s,
        )

    # ------------------------------------------------------------------ the control cycle

    @property
    def t(self) -> float:
        """Time [s] (0 before the first step)."""
        return self._steps * self.world.time_step

    def use_sensors(self, names: Sequence[str] | None) -> None:
        """Simulate only the named sensors from now on (None: all); the others do not fire.

        An episode simulates the sensors some consumer reads (the safeguard; the trace when it
        asks for all): a sensor nobody reads costs time and changes nothing.

        Raises:
            CellError: an unknown name.
        """
        if names is None:
            self.active_sensors = list(self.sensors)
        else:
            known = {s.name for s in self.sensors}
            unknown = sorted(set(names) - known)
            if unknown:
                raise CellError(f"unknown sensors {unknown}; valid: {sorted(known)}")
            self.active_sensors = [s for s in self.sensors if s.name in set(names)]
        self._activated()

    def _activated(self) -> None:
        self._next_due = next_due(self.active_sensors)
        self._rays_active = any(not isinstance(s, AnalyticSensorSim) for s in self.active_sensors)

    def step(self, override: float) -> StepResult:
        """Advance one physics step with speed override ``override`` (cleaned: NaN -> 0)."""
        return self.advance(override, 1).last

    def advance(self, override: float, n: int, *, exact_last: bool = False) -> Chunk:
        """Advance ``n`` physics steps at the constant override ``override`` (cleaned).

        The same as :meth:`step` ``n`` times (a safeguard's override is constant between its
        updates), with the path timer, the joints, the tool speed and the workers' motion
        computed for all ``n`` steps at once; ground truth and the sensors still run at every
        step where they are due.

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
        k0 = self._steps
        ts = (k0 + np.arange(1, n + 1)) * dt
        states = self.timer.step_many(n)
        taus, tau_dots = states[:, 0], states[:, 1]
        q_all, dq_all, _ = self.path.sample_many(taus)
        qd_all = dq_all * tau_dots[:, None]
        tools = self.path_kinematics.tool_speeds(taus, tau_dots)
        motion = [motion_states(p.motion, ts) for p in self.people]
        # Plain floats for the per-step loop (numpy scalar indexing costs ~100 ns a time).
        ts_l = ts.tolist()
        taus_l = taus.tolist()
        tau_dots_l = tau_dots.tolist()
        tools_l = tools.tolist()
        pos_l = [m[0].tolist() for m in motion]
        vel_l = [m[1].tolist() for m in motion]
        n_people = len(self.people)
        faults = not self.faults.empty
        self._next_due = next_due(self.active_sensors)
        fired: dict[str, SensorReading] = {}
        in_contact = False
        separation = separation_moving = math.inf
        truth = self.truth
        near = truth.near_distance
        point_speed = self.stopping.max_point_speed
        point_speed_dt = point_speed * dt
        bodies = self.bodies
        xy, vel, heading = self._xy, self._vel, self._heading
        for i in range(n):
            self._steps = k0 + i + 1
            t = ts_l[i]
            reach_changed = False
            closing = 0.0  # how far a worker's parts may have moved in this step [m]
            for k in range(n_people):
                px, py = pos_l[k][i]
                vx, vy = vel_l[k][i]
                xy[k, 0], xy[k, 1] = px, py
                vel[k, 0], vel[k, 1] = vx, vy
                before = float(heading[k])
                after = bodies[k].next_heading(before, (vx, vy))
                if after != before:
                    heading[k] = after
                    turn = abs(math.remainder(after - before, math.tau))
                    free = self._reaching[k] or self._fixed_arms[k] is not None
                    turn *= self.bounds.turn_radius(free)
                else:
                    turn = 0.0
                closing = max(closing, math.hypot(vx, vy) * dt + turn)
                window = self._reach_windows[k]
                reaching = window is not None and window[0] <= t <= window[1]
                if reaching != self._reaching[k]:
                    self._reaching[k] = reaching
                    reach_changed = True
            tau_dot = tau_dots_l[i]
            # Some robot point may move faster than the moving-contact speed (V τ̇ bounds every
            # point's speed; 10 % margin for the sampled V).
            moving = 1.1 * point_speed * tau_dot > MOVING_CONTACT_SPEED
            threshold = truth.threshold(moving)
            q, qd = q_all[i], qd_all[i]
            lb, lb_moving, exact = self._lower_bounds(
                taus_l[i], q, qd, closing + point_speed_dt * tau_dot, reach_changed, threshold
            )
            lb_query = lb if self._static_separation is None else lb_moving
            if self.config.exhaustive_truth:  # the reference: no bound, no shortcut
                lb = lb_moving = lb_query = -math.inf
                self._static_separation = None
                threshold = math.inf
                moving = True
                exact = None
            if lb >= threshold:
                # No contact, no near value and no minimum within reach: no query.
                in_contact, separation, separation_moving = truth.skip(lb_query, lb_moving)
            else:
                in_contact, separation, separation_moving = truth.measure(
                    t,
                    q,
                    qd,
                    tools_l[i],
                    lower_bound=lb,
                    lower_bound_moving=lb_moving,
                    sync=self._syncer(q, qd),
                    exact=exact_last and i == n - 1,
                    scene_key=(
                        self._scene(q, qd)
                        if lb < near and not self.config.exhaustive_truth
                        else None
                    ),
                    static_separation=self._static_separation,
                    moving_possible=moving,
                    exhaustive=self.config.exhaustive_truth,
                    link_distances=exact,
                )
            if not moving:
                separation_moving = truth.max_distance  # no robot point moves (skip's too)
            self._faults_on = True
            fired = {}
            if t + SCHEDULE_TOL_S >= self._next_due:
                if self._rays_active:  # rays see the simulator: bring it to the poses now
                    self._sync(q, qd)
                    self.world.client.performCollisionDetection()
                fired = sense_many(self.active_sensors, t)
                self._next_due = next_due(self.active_sensors)
            if faults:
                fired = self.faults.apply(t, fired)
            if fired:
                self.latest.update(fired)
        i = n - 1
        self._last = StepResult(
            t=float(ts[i]),
            tau=float(taus[i]),
            path_speed=float(tau_dots[i]),
            path_acceleration=float(states[i, 2]),
            q=q_all[i],
            qd=qd_all[i],
            tool_speed=float(tools[i]),
            worker_position_xy=self._xy[0].copy(),
            worker_velocity_xy=self._vel[0].copy(),
            in_contact=in_contact,
            separation_m=separation,
            separation_moving_m=separation_moving,
            readings=fired,
            workers_xy=self._xy.copy(),
            workers_velocity_xy=self._vel.copy(),
        )
        return Chunk(last=self._last, tool_speeds=tools, path_speeds=tau_dots)

    def _exact_distances(self, q: np.ndarray, qd: np.ndarray) -> ExactDistances | None:
        """The exact distance from the workers to each robot link, its witness point and the
        point's speed, when the geometry allows it (an upright robot, every worker's arms
        hanging: :mod:`cell.exact_distance`), else None."""
        if (
            not self._upright.upright
            or self.config.exhaustive_truth
            or any(self._reaching)
            or any(a is not None for a in self._fixed_arms)
        ):
            return None
        best: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        for k in range(len(self.people)):
            d, w, v = self._upright.worker_distances(
                q, qd, self._hanging_body, self._xy[k, 0], self._xy[k, 1], self._heading[k]
            )
            if best is None:
                best = (d, w, v)
            else:
                nearer = d < best[0]
                best = (
                    np.where(nearer, d, best[0]),
                    np.where(nearer[:, None], w, best[1]),
                    np.where(nearer, v, best[2]),
                )
        assert best is not None
        return ExactDistances(self._upright.link_names, self._upright.moving, *best)

    def _scene(self, q: np.ndarray, qd: np.ndarray) -> tuple[object, ...] | None:
        """A key of every body's pose and velocity now (None while an arm reaches: its pose
        changes every step)."""
        if any(self._reaching):
            return None
        return (
            q.tobytes(),
            qd.tobytes(),
            self._xy.tobytes(),
            self._vel.tobytes(),
            self._heading.tobytes(),
            self._pose_version,
        )

    def _syncer(self, q: np.ndarray, qd: np.ndarray) -> Callable[[], None] | None:
        """What brings the simulator to this step's poses when a query needs it (with the
        GUI: done now, so the view follows)."""
        if self.config.gui:
            self._sync(q, qd)
            return None

        def sync() -> None:
            self._sync(q, qd)

        return sync

    def _lower_bounds(
        self,
        tau: float,
        q: np.ndarray,
        qd: np.ndarray,
        closing: float,
        reach_changed: bool,
        threshold: float,
    ) -> tuple[float, float, ExactDistances | None]:
        """The broad phase (:mod:`cell.broadphase`): re-evaluated only when the motion since
        the last evaluation (``closing`` [m] in this step: the robot's points at most
        ``V τ̇ dt``, a worker's parts by its speed and turn) could have brought the bound below
        ``threshold`` [m] (:meth:`GroundTruth.threshold`; it only falls during an episode).
        Where the exact distances are available they are the bound (and returned); else the
        capsule bounds."""
        if reach_changed:
            self._slack.invalidate()
        if self._slack.spend(closing):
            lb, lbm = self._lb
            self._static_separation = None
            return lb - self._slack.spent, lbm - self._slack.spent, None
        exact = self._exact_distances(q, qd)
        if exact is not None:
            lb, lbm = exact.minimum, exact.minimum_moving
            self._static_separation = exact.minimum_static
        else:
            lb = lbm = math.inf
            static: float | None = math.inf
            for k in range(len(self.people)):
                free = self._reaching[k] or self._fixed_arms[k] is not None
                a, m, s = self.bounds.distance(
                    tau, self._xy[k], float(self._heading[k]), free, cap=threshold
                )
                lb, lbm = min(lb, a), min(lbm, m)
                static = None if s is None or static is None else min(static, s)
            self._static_separation = static
        self._lb = (lb, lbm)
        self._slack.reset(lb, threshold)
        return lb, lbm, exact

    def _sync(self, q: np.ndarray, qd: np.ndarray) -> None:
        """Bring the simulator's bodies to the current poses (closest points need nothing
        more; the ground truth runs the collision detection before it asks for contacts)."""
        self.robot.set_joint_state(q, qd)
        self._sync_bodies()

    def _sync_bodies(self) -> None:
        for k, body in enumerate(self.bodies):
            body.set_pose(self._xy[k], self._vel[k], float(self._heading[k]))
            if self._reaching[k] or self._fixed_arms[k] is not None:
                angles = self._arm_angles(k)
                rates = None if self._fixed_arms[k] is not None else self._arm_rates[k]
                body.set_arms(angles, rates)
            else:
                body.set_arms(None)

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

    # ------------------------------------------------------------------ kinematics helpers

    def hand_positions(self) -> np.ndarray:
        """Every worker's fingertips (left, right) in the world now [m], shape (k, 2, 3)."""
        g = self.worker_geometry
        return np.array(
            [
                g.hands(self._xy[k], float(self._heading[k]), self._arm_angles(k))
                for k in range(len(self.people))
            ]
        )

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
        ks = self.kinematics.evaluate(q, qd)
        return RobotState(
            t=t,
            q=q,
            qd=qd,
            path_speed=path_speed,
            tool_position_in_world=ks.tool_position,
            tool_speed=ks.tool_speed,
            link_segments_in_world=ks.link_segments,
            link_radii=self.link_radii,
            link_speeds=ks.link_speeds,
            path_acceleration=path_acceleration,
        )

    def nominal_productivity(self, duration_s: float) -> float:
        """Eq 16 for the same path with nobody in the cell: override 1 throughout [m].

        Uses a fresh path timer and the same tool-speed computation as :meth:`step`, so an
        episode whose override stays 1 gives exactly this value; computed once per process for
        each path, time step and duration.
        """
        dt = self.world.time_step
        n = round(duration_s / dt)
        key = (id(self.path_kinematics), self.timer_config, n)
        if key not in _NOMINAL:
            timer = PathTimer(self.timer_config)
            total = 0.0
            for _ in range(n):
                tau, tau_dot, _ = timer.step()
                total += self.path_kinematics.tool_speed(tau, tau_dot) * dt
            _NOMINAL[key] = 0.5 * total
        return _NOMINAL[key]

    # ------------------------------------------------------------------ lifetime

    def parked_xy(self, k: int) -> np.ndarray:
        """Where worker ``k``'s body is parked while nobody is there [m], shape (2,)."""
        return _parked(k)

    def close(self) -> None:
        """Release the world (safe to call twice)."""
        self.world.close()

    def __enter__(self) -> Cell:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _parked(k: int) -> np.ndarray:
    """Parking spot of worker ``k`` [m]: far outside the cell and every sensor's range, 5 m
    apart so parked bodies never touch."""
    return np.array(PARKED_XY) + np.array([5.0 * k, 0.0])


SENSOR_MODELS = ("analytic", "rays")


_STATIC: dict[tuple[object, ...], np.ndarray] = {}


def _static_background(world: World, spec: SensorSpec) -> np.ndarray:
    """The sensor's static ranges (fixtures, robot at its start pose), cached per process: every
    cell built from the same URDFs has the same static scene."""
    key = (
        spec.name,
        spec.kind,
        spec.position_in_world.tobytes(),
        spec.ray_directions_in_world.tobytes(),
        spec.max_range,
        spec.beam_half_angles_rad,
        None if spec.R_world_sensor is None else spec.R_world_sensor.tobytes(),
    )
    if key not in _STATIC:
        ranges = static_ranges(world, spec)
        ranges.setflags(write=False)
        _STATIC[key] = ranges
    return _STATIC[key]


_NOMINAL: dict[tuple[object, ...], float] = {}
_PATH_KINEMATICS: dict[tuple[object, ...], PathKinematics] = {}


def _path_kinematics(path: TimedPath, kinematics: Kinematics) -> PathKinematics:
    """The path's tool table, built once per process for each robot and path."""
    key = (str(kinematics.spec.urdf_path), path.duration, path.times.size, path.q_table.tobytes())
    if key not in _PATH_KINEMATICS:
        _PATH_KINEMATICS[key] = PathKinematics(path, kinematics)
    return _PATH_KINEMATICS[key]


@functools.cache
def _worker_geometry() -> WorkerGeometry:
    return WorkerGeometry()


def _reach_window(schedule: ReachSchedule) -> tuple[float, float] | None:
    """A time span [s] that holds every reach of the schedule, hand out and back (None: no
    reach): from the first start to the last end plus the time the hand takes to come back
    from its farthest reach at its speed, plus a margin."""
    if not schedule.reaches:
        return None
    start = min(r.start_s for r in schedule.reaches)
    back = max(r.end_s + 2.0 / r.hand_speed_mps for r in schedule.reaches)
    return start, back + 0.1
