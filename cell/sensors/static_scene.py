"""The static scene a sensor sees: PyBullet rays that pass through the robot's moving links.

The empty-cell reference of a sensor and the static background of the analytic model hold what
never moves: the fixtures, the floor and the robot's fixed links (base, pedestal). The moving
links are not part of it wherever the arm stands: they are cast at every firing at the robot's
joints of that moment (:mod:`fenceless.cell.sensors.robot_solids`), and a safeguard removes them
from what it perceives by the robot's known pose
(:mod:`fenceless.safety.perception.self_filter`). A reference holding the arm at its start pose
would read the arm's start pose forever, and raise a contour fault as soon as the arm moved out
of a beam.

:func:`cast_past` casts rays in the cell's world as if the moving links were not there: a ray's
first hit, unless that is a moving link; then every hit of that ray (``rayTestBatch`` with
``reportHitNumber``, PyBullet's all-hits query, in no particular order) and the nearest one on
anything else. Rays that meet no moving link cost one ordinary cast.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fenceless.cell.errors import CellError
from fenceless.cell.sim.bullet import RayHit
from fenceless.cell.sim.world import World
from fenceless.safety.sensing import SensorSpec

MAX_HITS = 64
"""Most hits of one ray :func:`cast_past` reads (every collision element it crosses counts)."""

_NO_HIT = (-1, -1, 1.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


@dataclass(frozen=True)
class MovingLinks:
    """The robot's links that a joint carries, as PyBullet knows them.

    Attributes:
        body: the robot's body id.
        links: the link indices of its moving links.
    """

    body: int
    links: frozenset[int]

    def holds(self, hit: Sequence[object]) -> bool:
        """Whether a ``rayTestBatch`` hit is on one of these links."""
        return hit[RayHit.BODY] == self.body and hit[RayHit.LINK] in self.links


def cast_past(
    world: World,
    ray_from: Sequence[Sequence[float]],
    ray_to: Sequence[Sequence[float]],
    moving: MovingLinks | None,
) -> list[tuple]:
    """``rayTestBatch`` results with the moving links ignored (``moving=None``: plain rays).

    Returns:
        one hit tuple per ray (as ``rayTestBatch`` gives it; no hit: body -1, fraction 1).

    Raises:
        CellError: a ray crossing more than ``MAX_HITS`` collision elements.
    """
    c = world.client
    chunk = int(c.MAX_RAY_INTERSECTION_BATCH_SIZE)
    hits: list[tuple] = []
    for i in range(0, len(ray_from), chunk):
        hits.extend(c.rayTestBatch(list(ray_from[i : i + chunk]), list(ray_to[i : i + chunk])))
    if moving is None:
        return hits
    redo = [i for i, h in enumerate(hits) if moving.holds(h)]
    if not redo:
        return hits
    best = {i: _NO_HIT for i in redo}
    froms = [list(ray_from[i]) for i in redo]
    tos = [list(ray_to[i]) for i in redo]
    for k in range(MAX_HITS + 1):
        if k == MAX_HITS:
            raise CellError(f"a ray crosses more than {MAX_HITS} collision elements")
        found = False
        for j0 in range(0, len(redo), chunk):
            batch = c.rayTestBatch(froms[j0 : j0 + chunk], tos[j0 : j0 + chunk], reportHitNumber=k)
            for i, h in zip(redo[j0 : j0 + chunk], batch, strict=True):
                if h[RayHit.BODY] < 0:
                    continue
                found = True
                if not moving.holds(h) and h[RayHit.FRACTION] < best[i][RayHit.FRACTION]:
                    best[i] = tuple(h)
        if not found:
            break
    for i in redo:
        hits[i] = best[i]
    return hits


def static_ranges(
    world: World,
    spec: SensorSpec,
    moving: MovingLinks | None = None,
    dense_step_deg: float = 0.25,
) -> np.ndarray:
    """A sensor's ranges in the world as it is now (workers parked), the ``moving`` links
    ignored, exact per ray [m].

    Per-ray sensors: the spec's rays. Nearest-echo sensors: the nearest echo over a dense grid
    of rays covering the beam's pyramid (``dense_step_deg`` apart in azimuth and elevation),
    shape (1,). ``inf`` where nothing is hit within ``max_range``.
    """
    if spec.nearest_echo:
        dirs = dense_beam_directions(spec, dense_step_deg)
    else:
        dirs = spec.ray_directions_in_world
    origin = spec.position_in_world
    hits = cast_past(
        world,
        np.broadcast_to(origin, dirs.shape).tolist(),
        (origin + spec.max_range * dirs).tolist(),
        moving,
    )
    ranges = np.empty(dirs.shape[0])
    for k, h in enumerate(hits):
        frac = h[RayHit.FRACTION]
        hit = h[RayHit.BODY] >= 0 and frac < 1.0
        ranges[k] = frac * spec.max_range if hit else math.inf
    return np.array([ranges.min()]) if spec.nearest_echo else ranges


def dense_beam_directions(spec: SensorSpec, dense_step_deg: float = 0.25) -> np.ndarray:
    """The dense ray grid covering a nearest-echo sensor's beam pyramid (``dense_step_deg``
    apart in azimuth and elevation) that :func:`static_ranges` casts, unit rays in the world,
    shape (n, 3)."""
    if spec.R_world_sensor is None or spec.beam_half_angles_rad is None:
        raise CellError(f"sensor {spec.name!r}: nearest-echo sensor without a beam")
    az, el = spec.beam_half_angles_rad
    step = math.radians(dense_step_deg)
    a = np.linspace(-az, az, max(2, math.ceil(2 * az / step) + 1))
    ty = np.tan(a)
    tz = np.linspace(-math.tan(el), math.tan(el), max(2, math.ceil(2 * el / step) + 1))
    y, z = np.meshgrid(ty, tz, indexing="ij")
    local = np.stack([np.ones(y.size), y.ravel(), z.ravel()], axis=1)
    local /= np.linalg.norm(local, axis=1, keepdims=True)
    out: np.ndarray = local @ spec.R_world_sensor.T
    return out
