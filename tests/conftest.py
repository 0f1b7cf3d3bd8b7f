"""Shared fixtures: a synthetic scanner cell for the safety tests and a built PyBullet cell.

Test modules never import from each other; everything shared lives here, as fixtures.

The synthetic cell (no simulator): two 541-ray scanners at leg height on opposite corners of the
robot base, an empty-cell background with a pedestal and two table legs, vertical columns as
obstacles (ranges cast in closed form), and a SCARA at ~0.9 m (arm 1 0.325 m, arm 2 0.225 m, a
vertical shaft) whose planned path is a function of its arm angle.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

import numpy as np
import pytest

from fenceless.cell import Cell
from fenceless.cell.sim.world import World
from fenceless.experiments.episode import EpisodeConfig, run_episode
from fenceless.experiments.scenarios.scenario import load_scenario
from fenceless.safety.base import SafeguardContext
from fenceless.safety.robot import RobotState
from fenceless.safety.sensing import SensorReading, SensorSpec
from fenceless.safety.stopping import StoppingBehaviour

SCAN_HEIGHT = 0.2
"""Height of the synthetic scanners' plane [m]."""
PEDESTAL = (0.0, 0.0, 0.15)
"""A column under the J1 axis: (x, y, radius) [m]."""
TABLE_LEGS = [(1.0, -0.6, 0.05), (1.0, 0.6, 0.05)]
"""Table legs inside the fields, in the empty-cell reference: (x, y, radius) [m]."""
SAFETY_CYCLE_S = 0.01
"""The synthetic cell's safety-cycle period (the cell's default 100 Hz) [s]."""
LINK_RADII = np.array([0.06, 0.05, 0.02])
"""Capsule radii of the synthetic SCARA's arm 1, arm 2 and shaft [m]."""

Column = tuple[float, float, float]


# ---------------------------------------------------------------- synthetic sensing


def make_scanner(
    name: str,
    position: Sequence[float],
    heading_rad: float,
    *,
    n_rays: int = 541,
    fov_rad: float = math.radians(270.0),
    max_range: float = 8.0,
    noise_std: float = 0.0,
) -> SensorSpec:
    """A horizontal 2-D scanner: ``n_rays`` rays over ``fov_rad`` centred on ``heading_rad``."""
    angles = heading_rad + np.linspace(-fov_rad / 2, fov_rad / 2, n_rays)
    dirs = np.stack([np.cos(angles), np.sin(angles), np.zeros(n_rays)], axis=1)
    return SensorSpec(
        name=name,
        kind="scanner",
        position_in_world=np.asarray(position, dtype=float),
        ray_directions_in_world=dirs,
        min_range=0.05,
        max_range=max_range,
        rate_hz=40.0,
        noise_std=noise_std,
    )


def scanners(noise_std: float = 0.0) -> list[SensorSpec]:
    """Two 541-ray scanners at opposite corners of the base; together they see all around."""
    return [
        make_scanner("scan_a", (0.3, 0.3, SCAN_HEIGHT), math.radians(45.0), noise_std=noise_std),
        make_scanner("scan_b", (-0.3, -0.3, SCAN_HEIGHT), math.radians(225.0), noise_std=noise_std),
    ]


def cast(spec: SensorSpec, columns: Sequence[Column]) -> np.ndarray:
    """Ranges [m] of ``spec``'s rays against vertical columns (x, y, radius); inf = no echo."""
    o = spec.position_in_world[:2]
    d = spec.ray_directions_in_world[:, :2]
    best = np.full(spec.n_rays, np.inf)
    for cx, cy, r in columns:
        oc = o - np.array([cx, cy])
        b = d @ oc
        disc = b * b - (oc @ oc - r * r)
        hit = disc >= 0.0
        t = -b - np.sqrt(np.where(hit, disc, 0.0))
        ok = hit & (t > 0.0)
        best = np.where(ok, np.minimum(best, t), best)
    best[best > spec.max_range] = np.inf
    return np.where(np.isfinite(best), np.maximum(best, spec.min_range), best)


def background_of(sensors: Sequence[SensorSpec]) -> dict[str, np.ndarray]:
    """Empty-cell references of the synthetic cell: pedestal and table legs."""
    return {s.name: cast(s, [PEDESTAL, *TABLE_LEGS]) for s in sensors}


def readings_of(
    sensors: Sequence[SensorSpec],
    t: float,
    worker: Sequence[Column] = (),
    rng: np.random.Generator | None = None,
) -> dict[str, SensorReading]:
    """Readings at ``t`` with optional worker columns (and Gaussian noise when rng is given)."""
    out = {}
    for s in sensors:
        r = cast(s, [PEDESTAL, *TABLE_LEGS, *worker])
        if rng is not None and s.noise_std > 0.0:
            r = r + rng.normal(0.0, s.noise_std, r.shape)
        out[s.name] = SensorReading(sensor=s.name, t=t, ranges=r)
    return out


def legs(x: float, y: float) -> list[Column]:
    """A worker seen at leg height: two legs 0.2 m apart, radius 0.07 m, centred on (x, y)."""
    return [(x, y - 0.1, 0.07), (x, y + 0.1, 0.07)]


def faulty_readings(
    sensors: Sequence[SensorSpec], kind: str, t: float, name: str | None = None
) -> dict[str, SensorReading]:
    """Empty-cell readings at ``t`` with sensor ``name``'s (default: the first) broken by
    ``kind``: one of ``fenceless.safety.perception.foreground.FAULT_KINDS`` (``contour``: no echo on
    the first ray whose reference has one)."""
    r = readings_of(sensors, t)
    name = sensors[0].name if name is None else name
    other = next(s.name for s in sensors if s.name != name)
    a = r[name]
    if kind == "missing":
        del r[name]
    elif kind == "stale":
        r[name] = SensorReading(name, t - 0.2, a.ranges)
    elif kind == "nan":
        ranges = a.ranges.copy()
        ranges[len(ranges) // 5] = np.nan
        r[name] = SensorReading(name, t, ranges)
    elif kind == "wrong_shape":
        r[name] = SensorReading(name, t, a.ranges[:-1])
    elif kind == "inconsistent":
        r[name] = SensorReading(other, t, a.ranges)
    elif kind == "contour":
        # No echo on a ray whose empty-cell reference has one (blinded or masked).
        ranges = a.ranges.copy()
        ranges[int(np.flatnonzero(np.isfinite(ranges))[0])] = np.inf
        r[name] = SensorReading(name, t, ranges)
    elif kind == "sensor_self_test":
        # The sensor's own self-test switched its output off (a safety-rated scanner's lockout).
        r[name] = SensorReading(name, t, a.ranges, lockout=True)
    else:
        raise ValueError(f"unknown fault kind {kind!r}")
    return r


# ---------------------------------------------------------------- synthetic robot


def scara_geometry(angle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tool positions (n, 3) and link segments (n, 3, 2, 3) of the test SCARA at arm angles."""
    ang = np.atleast_1d(np.asarray(angle, dtype=float))
    c, s = np.cos(ang), np.sin(ang)
    z = np.full_like(ang, 0.9)
    base = np.stack([np.zeros_like(ang), np.zeros_like(ang), z], axis=1)
    elbow = np.stack([0.325 * c, 0.325 * s, z], axis=1)
    tip = np.stack([0.55 * c, 0.55 * s, z], axis=1)
    down, up = np.array([0.0, 0.0, 0.3]), np.array([0.0, 0.0, 0.1])
    segs = np.stack(
        [
            np.stack([base, elbow], 1),
            np.stack([elbow, tip], 1),
            np.stack([tip - down, tip + up], 1),
        ],
        axis=1,
    )
    return tip - down, segs


def scara_state(
    t: float = 0.0,
    *,
    angle_rad: float = 0.0,
    path_speed: float = 1.0,
    path_acceleration: float = 0.0,
    link_speeds: Sequence[float] = (0.5, 1.0, 1.0),
    tool_position: Sequence[float] | None = None,
    link_segments: np.ndarray | None = None,
) -> RobotState:
    """The test SCARA pointing at ``angle_rad``; ``tool_position`` / ``link_segments`` replace
    the computed geometry (to build malformed states)."""
    tool, segs = scara_geometry(np.array([angle_rad]))
    return RobotState(
        t=t,
        q=np.zeros(4),
        qd=np.zeros(4),
        path_speed=path_speed,
        path_acceleration=path_acceleration,
        tool_position_in_world=tool[0] if tool_position is None else np.asarray(tool_position),
        tool_speed=float(link_speeds[-1]),
        link_segments_in_world=segs[0] if link_segments is None else np.asarray(link_segments),
        link_radii=LINK_RADII.copy(),
        link_speeds=np.asarray(link_speeds, dtype=float),
    )


class ScaraPath:
    """Planned path of the test SCARA: arm angle ``angle_of(tau)``, path time ``tau`` now.

    Honours ``path_speed`` like the cell's view (default: the current path speed) and records
    the path speeds it was asked for in ``asked``.
    """

    def __init__(
        self,
        angle_of: Callable[[np.ndarray], np.ndarray] | float = 0.0,
        tau: float = 0.0,
        path_speed: float = 1.0,
    ) -> None:
        if not callable(angle_of):
            angle = float(angle_of)

            def angle_of(tau: np.ndarray) -> np.ndarray:
                return np.full_like(np.asarray(tau, dtype=float), angle)

        self.angle_of, self.tau, self.path_speed = angle_of, tau, path_speed
        self.asked: list[float | None] = []

    def _angles(self, dt: np.ndarray, path_speed: float | None) -> np.ndarray:
        self.asked.append(path_speed)
        s = self.path_speed if path_speed is None else path_speed
        return self.angle_of(self.tau + s * np.asarray(dt, dtype=float))

    def tool_positions(self, dt: np.ndarray, path_speed: float | None = None) -> np.ndarray:
        return scara_geometry(self._angles(dt, path_speed))[0]

    def link_segments(self, dt: np.ndarray, path_speed: float | None = None) -> np.ndarray:
        return scara_geometry(self._angles(dt, path_speed))[1]


def stopping_behaviour() -> StoppingBehaviour:
    """a = 4 /s, j = 40 /s^2: knee at path speed 0.4, 0.35 s to stop from steady full speed,
    0.45 s at worst (stopped at the full-acceleration corner of the reachable states)."""
    return StoppingBehaviour(
        max_path_acceleration=4.0,
        max_path_jerk=40.0,
        max_tool_speed=1.5,
    )


# ---------------------------------------------------------------- fixtures: synthetic cell


@pytest.fixture(scope="session")
def scan_height() -> float:
    """Height of the synthetic scanners' plane [m]."""
    return SCAN_HEIGHT


@pytest.fixture(scope="session")
def scanner_pair() -> list[SensorSpec]:
    """The two noise-free synthetic scanners (``scan_a``, ``scan_b``)."""
    return scanners()


@pytest.fixture(scope="session")
def make_scanners() -> Callable[..., list[SensorSpec]]:
    """``make_scanners(noise_std=0.0)``: the scanner pair with range noise."""
    return scanners


@pytest.fixture(scope="session")
def single_scanner() -> Callable[..., SensorSpec]:
    """``single_scanner(name, position, heading_rad, *, n_rays, fov_rad, max_range, noise_std)``."""
    return make_scanner


@pytest.fixture(scope="session")
def stopping() -> StoppingBehaviour:
    """a = 4 /s, j = 40 /s^2 (knee at path speed 0.4), 0.35 s from steady full speed (0.45 s
    at worst), V = 1.5 m/s."""
    return stopping_behaviour()


@pytest.fixture(scope="session")
def scan_background() -> Callable[[Sequence[SensorSpec]], dict[str, np.ndarray]]:
    """``scan_background(sensors)``: the synthetic cell's empty-cell references."""
    return background_of


@pytest.fixture(scope="session")
def scanner_context(
    scanner_pair: list[SensorSpec], stopping: StoppingBehaviour
) -> SafeguardContext:
    """The synthetic scanner cell as a safeguard is told it (frozen, so shared), with the
    cell's default 100 Hz safety cycle."""
    return SafeguardContext(
        scanner_pair, stopping, background_of(scanner_pair), cycle_time_s=SAFETY_CYCLE_S
    )


@pytest.fixture(scope="session")
def ray_cast() -> Callable[[SensorSpec, Sequence[Column]], np.ndarray]:
    """``ray_cast(spec, columns)``: exact per-ray ranges against vertical columns (x, y, r)."""
    return cast


@pytest.fixture(scope="session")
def scan_readings(scanner_pair: list[SensorSpec]) -> Callable[..., dict[str, SensorReading]]:
    """``scan_readings(t, worker=(), rng=None, sensors=scanner_pair)``: synthetic readings."""

    def build(
        t: float,
        worker: Sequence[Column] = (),
        rng: np.random.Generator | None = None,
        sensors: Sequence[SensorSpec] | None = None,
    ) -> dict[str, SensorReading]:
        return readings_of(scanner_pair if sensors is None else sensors, t, worker, rng)

    return build


@pytest.fixture(scope="session")
def worker_legs() -> Callable[[float, float], list[Column]]:
    """``worker_legs(x, y)``: two leg columns 0.2 m apart (radius 0.07 m) centred on (x, y)."""
    return legs


@pytest.fixture(scope="session")
def fault_readings(scanner_pair: list[SensorSpec]) -> Callable[..., dict[str, SensorReading]]:
    """``fault_readings(kind, t)``: empty-cell scanner readings with ``scan_a`` broken by
    ``kind`` (missing, stale, nan, wrong_shape, inconsistent)."""

    def build(kind: str, t: float) -> dict[str, SensorReading]:
        return faulty_readings(scanner_pair, kind, t)

    return build


@pytest.fixture(scope="session")
def robot_state() -> Callable[..., RobotState]:
    """``robot_state(t, *, angle_rad, path_speed, path_acceleration, link_speeds, tool_position,
    link_segments)``: the synthetic SCARA."""
    return scara_state


@pytest.fixture(scope="session")
def planned_path() -> type[ScaraPath]:
    """``planned_path(angle_of=0.0, tau=0.0, path_speed=1.0)``: the synthetic SCARA's planned
    path (``angle_of`` a constant angle [rad] or a function of path time)."""
    return ScaraPath


@pytest.fixture(scope="session")
def robot_geometry_at() -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """``robot_geometry_at(angles)``: tool positions (n, 3), link segments (n, 3, 2, 3)."""
    return scara_geometry


# ---------------------------------------------------------------- fixtures: the PyBullet cell


@pytest.fixture(scope="session")
def cell() -> Iterator[Cell]:
    """The default cell, built once per test process (about 0.5 s).

    Shared: a test may read it and measure with it, and must put back anything it moves (the
    worker, the robot's joints); tests that step it or change it build their own.
    """
    with Cell(rng=np.random.default_rng(0)) as c:
        yield c


@pytest.fixture(scope="session")
def cell_background(cell: Cell) -> dict[str, np.ndarray]:
    """The shared cell's empty-cell references (3 sweeps)."""
    return cell.record_background(n_sweeps=3)


@pytest.fixture(scope="session")
def cell_context(cell: Cell, cell_background: dict[str, np.ndarray]) -> SafeguardContext:
    """What a safeguard is told about the shared cell, updated at the default 100 Hz."""
    return cell.safeguard_context(cell_background, cycle_time_s=SAFETY_CYCLE_S)


@pytest.fixture
def world() -> Iterator[World]:
    """A fresh, empty headless PyBullet world (closed after the test)."""
    with World() as w:
        yield w


# ---------------------------------------------------------------- fixtures: episodes

DEFAULT_EPISODE_S = 9.0
"""Long enough for the default scenario's worker to reach the arm's sweep (about 7.5 s)."""


@pytest.fixture(scope="session")
def default_none_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path]:
    """The default scenario for 9 s without a safeguard (summary and the folder with its trace):
    shared by every test that needs the unprotected reference run."""
    out = tmp_path_factory.mktemp("default_none")
    cfg = EpisodeConfig(
        scenario=load_scenario("default"), safeguard="none", duration_s=DEFAULT_EPISODE_S
    )
    return run_episode(cfg, out), out


@pytest.fixture
def posed_cell(cell: Cell) -> Iterator[Cell]:
    """The shared cell for a test that moves its first worker and the robot's joints (with
    ``place_worker`` and ``robot.set_joint_state``): both are put back afterwards."""
    xy, heading = cell.worker.position_xy, cell.worker.heading
    q, qd = cell.robot.joint_state()
    yield cell
    cell.robot.set_joint_state(q, qd)
    cell.place_worker(0, xy, heading)


def random_near_pose(
    cell: Cell, rng: np.random.Generator, reach: tuple[float, float] = (0.15, 1.1)
) -> tuple[np.ndarray, np.ndarray, float]:
    """Joints uniform within the URDF limits, and a worker floor position and heading drawn so
    that it often stands near or in the arm's sweep: its distance from the J1 axis uniform in
    ``reach`` [m], direction and heading uniform."""
    q = rng.uniform(cell.spec.lower, cell.spec.upper)
    r, a = rng.uniform(*reach), rng.uniform(-math.pi, math.pi)
    return q, np.array([r * math.cos(a), r * math.sin(a)]), float(rng.uniform(-math.pi, math.pi))


@pytest.fixture(scope="session")
def near_pose() -> Callable[..., tuple[np.ndarray, np.ndarray, float]]:
    """``near_pose(cell, rng, reach=(0.15, 1.1))``: random joints within the limits and a worker
    (x, y) [m], heading [rad] at ``reach`` from the J1 axis (often touching the robot)."""
    return random_near_pose


def bullet_distances(cell: Cell, q: np.ndarray, xy: np.ndarray, heading: float, arm_angles=None):
    """Put the robot at joints ``q`` (at rest) and worker 0 at ``xy``, ``heading`` (arms at
    ``arm_angles``, default hanging), run the collision detection and return PyBullet's
    distance [m] from each robot link to the worker (``getClosestPoints``; negative:
    penetration), keyed by link name."""
    c = cell.world.client
    cell.robot.set_joint_state(q, np.zeros_like(q))
    cell.place_worker(0, xy, heading, arm_angles)
    c.performCollisionDetection()
    names = {i: n for n, i in cell.robot.link_index.items()}
    out: dict[str, float] = {}
    for p in c.getClosestPoints(cell.robot.body, cell.worker.body_id, distance=10.0):
        name = names[p[3]]
        out[name] = min(out.get(name, math.inf), float(p[8]))
    return out


@pytest.fixture(scope="session")
def bullet_link_distances() -> Callable[..., dict[str, float]]:
    """``bullet_link_distances(cell, q, xy, heading, arm_angles=None)``: poses the cell (use
    ``posed_cell``) and gives PyBullet's closest-point distance [m] per robot link."""
    return bullet_distances


def box_surface(center: np.ndarray, R: np.ndarray, half: np.ndarray, h: float) -> np.ndarray:
    """Points [m] on the surface of a box (centre (3,), rotation R_world_box (3, 3), half
    extents (3,)), on a grid no coarser than ``h`` [m] on every face (edges included), (k, 3):
    every surface point is within ``h / sqrt(2)`` of one."""
    pts = []
    for axis in range(3):
        u, v = [i for i in range(3) if i != axis]
        gu = np.linspace(-half[u], half[u], math.ceil(2 * half[u] / h) + 1)
        gv = np.linspace(-half[v], half[v], math.ceil(2 * half[v] / h) + 1)
        U, V = np.meshgrid(gu, gv, indexing="ij")
        for sign in (-1.0, 1.0):
            p = np.zeros((U.size, 3))
            p[:, axis] = sign * half[axis]
            p[:, u], p[:, v] = U.ravel(), V.ravel()
            pts.append(p)
    return np.concatenate(pts) @ np.asarray(R).T + np.asarray(center)


def cylinder_surface(T_world_shape: np.ndarray, radius: float, length: float, h: float):
    """Points [m] on the surface of a cylinder (axis along the shape frame's z, centred) placed
    by ``T_world_shape`` (4, 4), no coarser than ``h`` [m] apart, (k, 3)."""
    n_ang = math.ceil(2 * math.pi * radius / h)
    ang = np.linspace(0.0, 2 * math.pi, n_ang, endpoint=False)
    z = np.linspace(-0.5 * length, 0.5 * length, math.ceil(length / h) + 1)
    A, Z = np.meshgrid(ang, z, indexing="ij")
    side = np.stack([radius * np.cos(A).ravel(), radius * np.sin(A).ravel(), Z.ravel()], 1)
    caps = []
    for r in np.linspace(0.0, radius, math.ceil(radius / h) + 1):
        k = max(1, math.ceil(2 * math.pi * r / h))
        a = np.linspace(0.0, 2 * math.pi, k, endpoint=False)
        for zc in (-0.5 * length, 0.5 * length):
            caps.append(np.stack([r * np.cos(a), r * np.sin(a), np.full(k, zc)], 1))
    local = np.concatenate([side, *caps])
    return local @ T_world_shape[:3, :3].T + T_world_shape[:3, 3]


@pytest.fixture(scope="session")
def surface_points() -> dict[str, Callable[..., np.ndarray]]:
    """Dense surface samplers: ``["box"](center, R, half, h)`` and
    ``["cylinder"](T_world_shape, radius, length, h)`` (points [m], (k, 3), spacing <= h)."""
    return {"box": box_surface, "cylinder": cylinder_surface}


def point_box_distance(
    points: np.ndarray, center: np.ndarray, R: np.ndarray, half: np.ndarray
) -> np.ndarray:
    """Exact distances [m] from points (k, 3) to a solid box (0 inside), (k,)."""
    local = (np.atleast_2d(points) - center) @ np.asarray(R)
    return np.linalg.norm(np.maximum(np.abs(local) - half, 0.0), axis=1)


@pytest.fixture(scope="session")
def point_to_box() -> Callable[..., np.ndarray]:
    """``point_to_box(points, center, R_world_box, half)``: exact point-box distances [m]."""
    return point_box_distance


@pytest.fixture(scope="session")
def hanging_body(cell: Cell) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The worker's boxes with the arms hanging, in the body frame, as
    ``UprightRobot.worker_distances`` takes them: centres [m] (k, 3), yaws [rad] (k,), half
    extents [m] (k, 3)."""
    g = cell.worker_geometry
    centers, rots = g.body_boxes(None)
    yaws = np.arctan2(rots[:, 1, 0], rots[:, 0, 0])
    return np.ascontiguousarray(centers), yaws, np.ascontiguousarray(g.half_extents)
