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

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from cell.assets import FIXTURES_URDF, ROBOT_URDF, WORKER_URDF, asset_path
from cell.errors import CellError
from cell.ground_truth import GroundTruth
from cell.kinematics import Kinematics
from cell.layout import sensors_from_frames
from cell.limits import MotionLimits
from cell.model import RobotSpec
from cell.motion import PARKED_XY, Parked, WorkerMotion
from cell.path import TimedPath, time_path
from cell.planned import PathGeometry, PathView
from cell.program import GRIPPER_DWELL_S, VELOCITY_SCALE, program_waypoints
from cell.robot import Robot
from cell.sensor_sim import OracleSensorSim, RangeSensorSim, record_background, sense_many
from cell.timer import PathTimer, PathTimerConfig
from cell.urdf import read_frames
from cell.worker_body import WorkerBody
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
        oracle: ablation: sensors see only the worker, with no noise or dropout.
    """

    time_step_s: float = 1e-3
    gui: bool = False
    oracle: bool = False

    def __post_init__(self) -> None:
        if not (math.isfinite(self.time_step_s) and 0.0 < self.time_step_s <= 0.1):
            raise CellError(f"time_step_s={self.time_step_s} s, expected in (0, 0.1]")


@dataclass(frozen=True)
class StepResult:
    """What one physics step did (world frame, SI units).

    Attributes:
        t: time after the step [s].
        tau: path time [s]; path_speed: τ̇ [-]; path_acceleration: τ̈ [1/s].
        q: commanded joint positions, shape (n,); qd: their velocities, shape (n,).
        tool_speed: commanded tool speed [m/s].
        worker_position_xy: the worker's floor position [m], shape (2,).
        worker_velocity_xy: its velocity [m/s], shape (2,).
        in_contact: the worker touches the robot (ground truth).
        separation_m: ground-truth distance worker-robot [m] (see :class:`GroundTruth`).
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
    readings: Mapping[str, SensorReading] = field(default_factory=dict)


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
        worker: the worker's motion model (None: nobody in the cell).
        rng: seeded generator for sensor noise and dropout (each sensor gets its own child).
    """

    def __init__(
        self,
        config: CellConfig | None = None,
        worker: WorkerMotion | None = None,
        rng: np.random.Generator | None = None,
    ) -> None:
        self.config = config or CellConfig()
        rng = np.random.default_rng(0) if rng is None else rng
        self.motion: WorkerMotion = Parked() if worker is None else worker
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
        self.worker = WorkerBody(self.world, asset_path(WORKER_URDF))
        self.worker.set_state(np.array(PARKED_XY), np.zeros(2))
        self.truth = GroundTruth(self.robot, self.worker.body_id, self.kinematics)

        self.limits = MotionLimits.from_robot_spec(self.spec, velocity_scale=VELOCITY_SCALE)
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

        self.sensor_specs: list[SensorSpec] = sensors_from_frames(
            self.frames, noise_free=self.config.oracle
        )
        self.sensors = self._make_sensor_sims(rng)
        q0 = self.path.sample(0.0)[0]
        self.robot.set_joint_state(q0, np.zeros_like(q0))
        self.world.client.performCollisionDetection()

        self.timer = PathTimer(self.timer_config)
        self.latest: dict[str, SensorReading] = {}
        self._last: StepResult | None = None

    def _make_sensor_sims(self, rng: np.random.Generator) -> list[RangeSensorSim]:
        children = rng.spawn(len(self.sensor_specs))
        sims: list[RangeSensorSim] = []
        for spec, r in zip(self.sensor_specs, children, strict=True):
            if self.config.oracle:
                sims.append(OracleSensorSim(spec, self.world, r, self.worker.body_id))
            else:
                sims.append(RangeSensorSim(spec, self.world, r))
        return sims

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
        """Empty-cell reference: the worker parked far away, the robot where it stands now."""
        saved = self.worker.position_xy.copy(), self.worker.velocity_xy.copy()
        self.worker.set_state(np.array(PARKED_XY), np.zeros(2))
        self.world.client.performCollisionDetection()
        ref = record_background(self.sensors, n_sweeps=n_sweeps)
        self.worker.set_state(*saved)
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
        return self.world.t

    def step(self, override: float) -> StepResult:
        """Advance one physics step with speed override ``override`` (cleaned: NaN -> 0)."""
        self.timer.set_override(override)
        t = (self.world.steps + 1) * self.world.time_step
        p_w, v_w = self.motion.state(t)
        self.worker.set_state(p_w, v_w)
        tau, tau_dot, tau_ddot = self.timer.step()
        q, dq, _ = self.path.sample(tau)
        qd = dq * tau_dot
        self.robot.set_joint_state(q, qd)
        self.world.step()  # contact detection at the commanded pose
        if self.world.dynamics:
            # An ideal position-controlled arm: undo what gravity or a contact impulse did
            # during the step, so separation and sensors see the commanded pose.
            self.robot.set_joint_state(q, qd)
        tool_speed = self.tool_speed(q, qd)
        in_contact = self.truth.update_contacts(t, q, qd, tool_speed)
        separation = self.truth.separation()
        fired = sense_many(self.sensors, t)
        self.latest.update(fired)
        self._last = StepResult(
            t=t,
            tau=tau,
            path_speed=tau_dot,
            path_acceleration=tau_ddot,
            q=q,
            qd=qd,
            tool_speed=tool_speed,
            worker_position_xy=p_w,
            worker_velocity_xy=v_w,
            in_contact=in_contact,
            separation_m=separation,
            readings=fired,
        )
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

    # ------------------------------------------------------------------ kinematics helpers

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
        episode whose override stays 1 gives exactly this value.
        """
        timer = PathTimer(self.timer_config)
        dt = self.world.time_step
        n = round(duration_s / dt)
        total = 0.0
        for _ in range(n):
            tau, tau_dot, _ = timer.step()
            q, dq, _ = self.path.sample(tau)
            total += self.tool_speed(q, dq * tau_dot) * dt
        return 0.5 * total

    # ------------------------------------------------------------------ lifetime

    def close(self) -> None:
        """Release the world (safe to call twice)."""
        self.world.close()

    def __enter__(self) -> Cell:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
