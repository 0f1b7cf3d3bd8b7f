"""The robot removed from what the sensors show, by its known pose (the self-filter).

A range sensor whose beam crosses the arm's sweep echoes off the arm: against the empty-cell
reference (the static scene, without the moving links) that echo is foreground, and a
safeguard would stop for the robot itself. Real speed-and-separation systems subtract the robot's
known pose from what they perceive; :class:`SelfFilter` does it from what a safeguard may see:
the link capsules of the :class:`~fenceless.safety.robot.RobotState` (radii) placed by the
:class:`~fenceless.safety.robot.PlannedPathView` at each reading's own time.

**Where the robot was when the reading was taken.** A reading is up to ``stale_after_s`` old and
the arm moves meanwhile (up to ``V`` = ``StoppingBehaviour.max_point_speed`` per unit path
speed). The capsules are taken from the planned path at ``dt = t_reading - t`` at the current
path speed τ̇. While τ̇ changes by at most ``A`` = ``max_path_acceleration`` per second, the path
time so found is off by at most ``A age² / 2``, so every robot point by at most
``V A age² / 2`` (SCARA cell, V = 1.98 m/s, A = 5 /s: 0.5 mm for a 10 ms old reading, 7.9 mm
for a scanner's 40 ms period); this bound is added to the margin, per reading (it is 0 while
τ̇ cannot change, and it widens what the filter can hide only by the robot's possible motion).

**What is removed** (``margin_m``, default 0.05 m: five standard deviations of the cell's 1 cm
range noise):

* a sensor with one range per ray (scanners, a laser): every foreground point within
  ``link radius + margin`` of a link capsule, in 3-D (the capsules contain every collision
  primitive of their links, so an echo off a link is inside them, up to noise);
* a nearest-echo sensor (ultrasonic: one range, no direction): its echo, when it is no nearer
  than the nearest point of a capsule inside its beam minus the margin (the robot would have
  answered first). That nearest point is computed on balls covering each capsule (grown by at
  most 1 mm: :data:`BALL_GROWTH_M`) inside the beam's pyramid
  (``SensorSpec.beam_half_angles_rad``; without one, along the spec's rays).

**Fail-safe limits (what the filter can hide).** A scanner or laser does not see a body part
inside the filtered tubes: ``link radius + margin`` from the capsule axes (the SCARA's arm 1, arm
2 and quill: 0.081 + 0.05, 0.068 + 0.05, 0.043 + 0.05 m). A person touching the arm is still
seen by every beam that meets them outside the tubes (a body is wider than a tube), and the
safeguard then measures them at the robot. A nearest-echo sensor whose beam holds a capsule
cannot see anything farther than the capsule's nearest point minus the margin: a person there
is behind the robot's own echo, which a real sensor would hear first wherever the link itself
is in the beam; where only the capsule is (its radius exceeds the link's outline) the filter
hides a little more than physics does. Everything nearer than that is seen. A malformed robot
state or path leaves the perception unfiltered (the safeguard then stops for the state).

**Measured** (the SCARA cell, the beams of
``tests/experiments/episode/test_sensors_across_the_sweep.py``): along the issue's laser (z = 1.1 m,
x = 0) over one program cycle (600 firings), an echo up to 61 mm in front of the link's true surface
(median; 120 mm at most, where the beam grazes a capsule) counts as the robot with the default
margin (11 mm, 34 mm at most, with no margin: the capsules' own looseness). The margin is needed: in
a 6.4 s empty-cell cycle with a scanner in the arm's plane, 0.02 m (2 noise sigmas) let noise push
pairs of adjacent beams out of the tubes and zones and ssm were stopped or slowed in 90 % of the
safety cycles; 0.05 m: in none (predictive's ranger and laser: 0.01 m sufficed; 0 m: 95 % of the
cycles)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from types import ModuleType

import numpy as np

from fenceless.safety import jit
from fenceless.safety.errors import SafetyError
from fenceless.safety.geometry import points_near_capsules
from fenceless.safety.perception.foreground import Perception
from fenceless.safety.robot import PlannedPathView, RobotState, robot_geometry
from fenceless.safety.sensing import SensorSpec

DEFAULT_SELF_FILTER_MARGIN_M = 0.05
"""Self-filter margin [m]: five standard deviations of the cell's 1 cm range noise."""

BALL_GROWTH_M = 1e-3
"""How much the balls covering a capsule stick out of it at most [m] (their spacing follows)."""


def capsule_balls(segments: np.ndarray, radii: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Balls whose union contains the capsules and lies within ``BALL_GROWTH_M`` of them.

    Along an axis of length L, balls of radius ``sqrt(r^2 + (h/2)^2)`` at spacing ``h <= L``
    cover the capsule of radius r (every point is within ``h/2`` of a centre along the axis);
    ``h = 2 sqrt((r + g)^2 - r^2)`` keeps the growth at ``g``.

    Args:
        segments: capsule axes [m], shape (m, 2, 3).
        radii: capsule radii [m], shape (m,).

    Returns:
        centres [m], shape (b, 3), and radii [m], shape (b,).
    """
    centres, out = [], []
    g = BALL_GROWTH_M
    for (a, b), r in zip(segments, radii, strict=True):
        length = float(np.linalg.norm(b - a))
        h_max = 2.0 * math.sqrt((r + g) ** 2 - r * r)
        n = max(2, math.ceil(length / h_max) + 1)
        h = length / (n - 1)
        s = np.linspace(0.0, 1.0, n)[:, None]
        centres.append(a + s * (b - a))
        out.append(np.full(n, math.sqrt(r * r + 0.25 * h * h)))
    return np.concatenate(centres), np.concatenate(out)


def beam_pyramid(spec: SensorSpec) -> tuple[np.ndarray, np.ndarray] | None:
    """The beam's inward unit plane normals (4, 3) and unit edge rays (4, 3) in the world, or
    None for a sensor without a pyramid beam."""
    R, half = spec.R_world_sensor, spec.beam_half_angles_rad
    if R is None or half is None:
        return None
    ta, te = math.tan(half[0]), math.tan(half[1])
    na, ne = math.hypot(1.0, ta), math.hypot(1.0, te)
    normals = np.array(
        [
            [ta / na, -1.0 / na, 0.0],
            [ta / na, 1.0 / na, 0.0],
            [te / ne, 0.0, -1.0 / ne],
            [te / ne, 0.0, 1.0 / ne],
        ]
    )
    edges = np.array([[1.0, sy * ta, sz * te] for sy in (1, -1) for sz in (1, -1)])
    edges /= np.linalg.norm(edges, axis=1, keepdims=True)
    return normals @ R.T, edges @ R.T


def nearest_ball_range_in_pyramid(
    normals: np.ndarray, edges: np.ndarray, centres: np.ndarray, radii: np.ndarray
) -> float:
    """Smallest distance [m] from the apex (the origin) to a point of the balls inside the
    pyramid ``{p : normals @ p >= 0}`` (edges: its four edge rays); inf if none.

    Exact: the nearest point of a ball ∩ pyramid is the ball's point nearest the apex, or on a
    face plane the nearest point of the disc it cuts from the ball, or on an edge ray the ray's
    entry point (the candidates of :mod:`fenceless.cell.sensors.round_geometry` for a ball); the
    answer is the nearest candidate inside both.
    """
    c, rho = centres, radii
    tol = 1e-9
    norm_c = np.linalg.norm(c, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        cand = [c * np.maximum(0.0, 1.0 - rho / norm_c)[:, None]]
        d = c @ normals.T  # (b, 4) centres' distances from the face planes
        disc = rho[:, None] ** 2 - d * d
        foot = c[:, None, :] - d[..., None] * normals[None]
        r_disc = np.sqrt(np.where(disc >= 0.0, disc, math.nan))
        norm_f = np.linalg.norm(foot, axis=-1)
        cand.append((foot * np.maximum(0.0, 1.0 - r_disc / norm_f)[..., None]).reshape(-1, 3))
        B = c @ edges.T  # (b, 4): entry t = B - sqrt(B^2 - |c|^2 + rho^2) along each edge ray
        q = B * B - (norm_c * norm_c - rho * rho)[:, None]
        t = np.maximum(B - np.sqrt(np.where(q >= 0.0, q, math.nan)), 0.0)
        cand.append((t[..., None] * edges[None]).reshape(-1, 3))
        owner = np.concatenate(
            [
                np.arange(c.shape[0]),
                np.repeat(np.arange(c.shape[0]), 4),
                np.repeat(np.arange(c.shape[0]), 4),
            ]
        )
        p = np.concatenate(cand)
        inside = np.linalg.norm(p - c[owner], axis=1) <= rho[owner] + tol
        in_beam = (p @ normals.T >= -tol).all(axis=1)
        ok = inside & in_beam & np.isfinite(p).all(axis=1)
    if not ok.any():
        return math.inf
    return float(np.linalg.norm(p[ok], axis=1).min())


def nearest_ball_range_on_rays(
    directions: np.ndarray, centres: np.ndarray, radii: np.ndarray
) -> float:
    """Smallest distance [m] from the origin along any unit ray ``directions`` (n, 3) to the
    balls (0 if the origin is in one); inf if no ray meets one."""
    B = directions @ centres.T  # (n, b)
    c2 = (centres * centres).sum(axis=1) - radii * radii
    q = B * B - c2[None, :]
    if (c2 <= 0.0).any():
        return 0.0
    with np.errstate(invalid="ignore"):
        t = B - np.sqrt(np.where(q >= 0.0, q, math.nan))
    ok = np.isfinite(t) & (t >= 0.0)
    return float(t[ok].min()) if ok.any() else math.inf


class SelfFilter:
    """Removes the robot itself from a :class:`Perception` (see the module docstring).

    Args:
        sensors: the perception's sensors, in its ``sensor_names`` order.
        margin_m: the margin [m], >= 0.
        max_point_speed_mps: ``V``, the fastest robot point per unit path speed [m/s].
        max_path_acceleration: ``A``, the bound on ``|τ̈|`` [1/s].
    """

    def __init__(
        self,
        sensors: Sequence[SensorSpec],
        margin_m: float,
        *,
        max_point_speed_mps: float,
        max_path_acceleration: float,
    ) -> None:
        if not (math.isfinite(margin_m) and margin_m >= 0.0):
            raise SafetyError(f"self_filter_margin_m={margin_m}, expected None or a value >= 0")
        for name, v in (
            ("max_point_speed_mps", max_point_speed_mps),
            ("max_path_acceleration", max_path_acceleration),
        ):
            if not (math.isfinite(v) and v >= 0.0):
                raise SafetyError(f"self-filter {name}={v}, expected a finite value >= 0")
        self.sensors = tuple(sensors)
        self.margin_m = float(margin_m)
        self._drift = 0.5 * float(max_point_speed_mps) * float(max_path_acceleration)
        self._speed = float(max_point_speed_mps)
        self._pyramids = [beam_pyramid(s) for s in self.sensors]
        if jit.ENABLED:
            _kernels()  # compiled or loaded now, not in the first control cycle
        self.removed = 0
        """Points removed by the last call."""

    def grow_m(self, age_s: float) -> float:
        """The margin plus the timing bound for a reading ``age_s`` [s] old [m]."""
        return self.margin_m + self._drift * age_s * age_s

    def __call__(
        self, t: float, seen: Perception, robot: RobotState, path: PlannedPathView
    ) -> Perception:
        """``seen`` without the points the robot explains at each reading's time (a new
        Perception; ``seen`` itself when nothing is removed or the robot state or the path is
        malformed)."""
        self.removed = 0
        points = seen.points_in_world
        if points.shape[0] == 0 or seen.is_oracle:
            return seen
        idx = seen.sensor_index
        counts = np.bincount(idx, minlength=len(self.sensors))
        present = np.flatnonzero(counts).tolist()
        ages = [
            max(0.0, float(t) - float(seen.reading_times.get(self.sensors[i].name, t)))
            for i in present
        ]
        pads = [self.grow_m(a) + self._speed * a for a in ages]
        if not any(self.sensors[i].nearest_echo for i in present) and _far_from(
            points, robot, max(pads)
        ):
            return seen  # the usual case: what is seen is nowhere near the robot
        geometry = robot_geometry(robot)
        if geometry is None:
            return seen
        radii = geometry.radii
        # The robot now: no link point was farther from it than V age at the reading (τ̇ <= 1).
        now = geometry.segments_in_world
        lo = now.min(axis=(0, 1)) - float(radii.max())
        hi = now.max(axis=(0, 1)) + float(radii.max())
        grouped = bool(np.all(idx[1:] >= idx[:-1]))  # each sensor's points together (the rule)
        ends = np.cumsum(counts)
        keep: np.ndarray | None = None
        for i, age, pad in zip(present, ages, pads, strict=True):
            spec = self.sensors[i]
            grow = self.grow_m(age)
            if grouped:
                mine: slice | np.ndarray = slice(int(ends[i] - counts[i]), int(ends[i]))
            else:
                mine = np.flatnonzero(idx == i)
            pts = points[mine]
            if spec.nearest_echo:
                if not self._may_be_in_beam(i, now, radii, pad):
                    continue  # no capsule can be in the beam: the echo is not the robot's
            elif not ((pts >= lo - pad) & (pts <= hi + pad)).all(axis=1).any():
                continue  # every point is farther than the tubes from the robot
            segs = _segments_at(path, -age, radii.shape[0])
            if segs is None:
                return seen
            if spec.nearest_echo:
                drop = np.full(pts.shape[0], self._explains_echo(i, pts[0], segs, radii, grow))
            else:
                drop = points_near_capsules(pts, segs, radii, grow)
            if drop.any():
                if keep is None:
                    keep = np.ones(points.shape[0], dtype=bool)
                keep[np.arange(points.shape[0])[mine][drop]] = False
        if keep is None:
            return seen
        self.removed = int((~keep).sum())
        return replace(seen, points_in_world=points[keep], sensor_index=idx[keep])

    def _may_be_in_beam(self, i: int, segs: np.ndarray, radii: np.ndarray, pad: float) -> bool:
        """Whether a link capsule grown by ``pad`` [m] may meet sensor i's beam (conservative:
        False means it cannot). A capsule's farthest reach across a face plane is at an end of
        its axis plus its radius, so it is outside the pyramid if both ends are outside one face
        plane by more than that; outside a ray fan if its bounding sphere meets no ray."""
        spec = self.sensors[i]
        pyramid = self._pyramids[i]
        if pyramid is not None and jit.ENABLED:
            return not _kernels().outside_beam(segs, spec.position_in_world, pyramid[0], radii, pad)
        e = segs - spec.position_in_world  # (m, 2, 3)
        reach = radii + pad
        if pyramid is not None:
            side = (e @ pyramid[0].T).max(axis=1)  # (m, 4): each face plane's farthest end
            return bool((side >= -reach[:, None]).all(axis=1).any())
        c = 0.5 * (e[:, 0] + e[:, 1])
        R = 0.5 * np.linalg.norm(e[:, 1] - e[:, 0], axis=1) + reach
        dist = np.linalg.norm(c, axis=1)
        if (dist <= R).any():
            return True
        thr = np.sqrt(dist * dist - R * R)
        return bool((c @ spec.ray_directions_in_world.T >= thr[:, None]).any())

    def _explains_echo(
        self, i: int, point: np.ndarray, segs: np.ndarray, radii: np.ndarray, grow: float
    ) -> bool:
        """Whether sensor i's echo (one of its arc points) is no nearer than the robot's
        nearest point in its beam minus ``grow``."""
        spec = self.sensors[i]
        o = spec.position_in_world
        echo = float(np.linalg.norm(point - o))
        pyramid = self._pyramids[i]
        if pyramid is not None and jit.ENABLED:
            kernel = _kernels().robot_range_in_pyramid
            robot_range = kernel(segs - o, radii, BALL_GROWTH_M, *pyramid)
            return echo >= robot_range - grow
        centres, rho = capsule_balls(segs - o, radii)
        if pyramid is not None:
            robot_range = nearest_ball_range_in_pyramid(*pyramid, centres, rho)
        else:
            robot_range = nearest_ball_range_on_rays(spec.ray_directions_in_world, centres, rho)
        return echo >= robot_range - grow


def _far_from(points: np.ndarray, robot: RobotState, pad: float) -> bool:
    """Whether the points' bounding box is farther than ``pad`` [m] + the largest link radius
    from the link axes' bounding box along some axis (False when the state is malformed: the
    full check decides); compiled in :func:`~fenceless.safety.perception.self_filter_kernels.
    far_from`."""
    try:
        segs = np.asarray(robot.link_segments_in_world, dtype=float)
        radii = np.asarray(robot.link_radii, dtype=float)
        if segs.ndim != 3 or segs.shape[1:] != (2, 3) or radii.shape != (segs.shape[0],):
            return False
        if jit.ENABLED and points.dtype == np.float64 and radii.size:
            return bool(_kernels().far_from(points, segs, radii, pad))
        reach = float(np.max(radii)) + pad
        lo, hi = segs.min(axis=(0, 1)) - reach, segs.max(axis=(0, 1)) + reach
    except (TypeError, ValueError):
        return False
    return bool(((points.max(axis=0) < lo) | (points.min(axis=0) > hi)).any())


def _kernels() -> ModuleType:
    """:mod:`fenceless.safety.perception.self_filter_kernels`, imported at the first use."""
    global _KERNELS
    if _KERNELS is None:
        from fenceless.safety.perception import self_filter_kernels

        _KERNELS = self_filter_kernels
    return _KERNELS


_KERNELS: ModuleType | None = None


def _segments_at(path: PlannedPathView, dt: float, m: int) -> np.ndarray | None:
    """The link capsule axes at ``t + dt`` [s] from the planned path (current path speed),
    shape (m, 2, 3); None if the path gives a malformed or non-finite answer."""
    try:
        segs = np.asarray(path.link_segments(np.array([dt])), dtype=float)
    except (TypeError, ValueError):
        return None
    if segs.shape != (1, m, 2, 3) or not np.all(np.isfinite(segs)):
        return None
    return segs[0]
