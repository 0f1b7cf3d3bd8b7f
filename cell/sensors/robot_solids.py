"""The moving robot as the analytic sensors see it: its links' collision primitives at the
robot's current joints, exactly (boxes, cylinders, balls; no sampled rays).

:class:`MovingSolids` turns joint positions into :class:`Solids` through the robot's
kinematics (Pinocchio: every primitive's world pose from one forward-kinematics pass), for any
URDF whose moving links carry box, cylinder or sphere collision primitives
(:class:`fenceless.cell.robot.model.CollisionShape`). :class:`Solids` answers the two questions a
sensor asks: a ray fan's first hit per ray (:func:`~fenceless.cell.sensors.beam_geometry.
ray_box_ranges` and :func:`~fenceless.cell.sensors.round_geometry.ray_cylinder_ranges` /
``ray_sphere_ranges``) and a wide beam's nearest echo
(:func:`~fenceless.cell.sensors.beam_geometry.nearest_range_in_beam`,
:func:`~fenceless.cell.sensors.round_geometry.nearest_range_to_cylinders` / ``_spheres``).
A sensor inside a link: rays ignore it (as ``rayTestBatch`` does), a beam reads 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from fenceless.cell.errors import CellError
from fenceless.cell.robot.model import CollisionShape
from fenceless.cell.sensors import round_geometry
from fenceless.cell.sensors.beam_geometry import nearest_range_in_beam, ray_box_ranges
from fenceless.cell.sensors.beam_shapes import Beam, Cylinders, OrientedBoxes, Spheres
from fenceless.cell.sensors.round_geometry import (
    nearest_range_to_cylinders,
    nearest_range_to_spheres,
    ray_cylinder_ranges,
    ray_sphere_ranges,
)
from fenceless.safety.sensing import SensorSpec

SEEN_KINDS = ("box", "cylinder", "sphere")
"""The collision primitives the analytic sensors see exactly."""


class _MovingKinematics(Protocol):
    def moving_shapes(self) -> tuple[CollisionShape, ...]: ...

    def moving_placements(self, q: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True, eq=False)
class Solids:
    """Collision primitives in the world at one instant (any of them may be absent).

    Attributes:
        boxes: the boxes, or None.
        cylinders: the cylinders, or None.
        spheres: the balls, or None.
    """

    boxes: OrientedBoxes | None = None
    cylinders: Cylinders | None = None
    spheres: Spheres | None = None

    def ray_ranges(
        self, origin_in_world: np.ndarray, directions_in_world: np.ndarray, max_range_m: float
    ) -> np.ndarray:
        """Per ray [m], shape (n,), the first hit on any of the primitives; ``inf``: none."""
        out = np.full(np.shape(directions_in_world)[0], math.inf)
        if self.boxes is not None:
            out = ray_box_ranges(origin_in_world, directions_in_world, self.boxes, max_range_m)
        if self.cylinders is not None:
            r = ray_cylinder_ranges(
                origin_in_world, directions_in_world, self.cylinders, max_range_m
            )
            out = np.minimum(out, r)
        if self.spheres is not None:
            r = ray_sphere_ranges(origin_in_world, directions_in_world, self.spheres, max_range_m)
            out = np.minimum(out, r)
        return out

    def nearest_range(self, beam: Beam) -> float:
        """A beam's nearest echo on the primitives [m] (``inf``: none within its range)."""
        out = math.inf
        if self.boxes is not None:
            out = nearest_range_in_beam(beam, self.boxes)
        if self.cylinders is not None:
            out = min(out, nearest_range_to_cylinders(beam, self.cylinders))
        if self.spheres is not None:
            out = min(out, nearest_range_to_spheres(beam, self.spheres))
        return out


class MovingSolids:
    """The collision primitives of a robot's moving links at any joint positions.

    Args:
        kinematics: gives ``moving_shapes()`` and ``moving_placements(q)``
            (:class:`fenceless.cell.robot.kinematics.Kinematics`).

    Raises:
        CellError: a moving link carries a primitive that is not a box, cylinder or sphere.
    """

    def __init__(self, kinematics: _MovingKinematics) -> None:
        self._kinematics = kinematics
        shapes = kinematics.moving_shapes()
        kinds = [s.kind for s in shapes]
        for s in shapes:
            if s.kind not in SEEN_KINDS:
                raise CellError(
                    f"link {s.link!r}: collision kind {s.kind!r} cannot be seen by the analytic "
                    f"sensors, expected one of {SEEN_KINDS}"
                )
        self._index = {
            k: np.array([i for i, x in enumerate(kinds) if x == k], dtype=np.intp)
            for k in SEEN_KINDS
        }
        widths = {"box": 3, "cylinder": 2, "sphere": 1}
        self._sizes = {
            k: np.array([s.size for s in shapes if s.kind == k], dtype=float).reshape(-1, widths[k])
            for k in SEEN_KINDS
        }
        self.n_shapes = len(shapes)
        """Number of primitives on the moving links."""

    def at(self, q: np.ndarray) -> Solids:
        """The primitives in the world at joint positions ``q`` (shape (n,))."""
        T = self._kinematics.moving_placements(q)
        return self.placed(T)

    def placed(self, T_world_shape: np.ndarray) -> Solids:
        """The primitives at the poses ``T_world_shape`` (k, 4, 4) of :meth:`at`'s order."""
        T = T_world_shape
        ib, ic, isph = (self._index[k] for k in SEEN_KINDS)
        boxes = (
            OrientedBoxes.trusted(T[ib, :3, 3], T[ib, :3, :3], 0.5 * self._sizes["box"])
            if ib.size
            else None
        )
        cylinders = (
            Cylinders.from_poses(T[ic], self._sizes["cylinder"], trusted=True) if ic.size else None
        )
        spheres = Spheres(T[isph, :3, 3], self._sizes["sphere"][:, 0]) if isph.size else None
        return Solids(boxes, cylinders, spheres)


def warm_up() -> None:
    """Compile (or load) the round primitives' kernels now (the boxes' load with the sims)."""
    round_geometry.warm_up()


@dataclass(frozen=True, eq=False)
class Sweep:
    """Where the moving links can be: their capsules along the program's path (which contain
    every collision primitive of their links), sampled, each grown by ``margin_m`` (at least the
    motion between two samples), so a sensor that no grown capsule's bounding sphere reaches
    never sees the moving robot (:meth:`may_see`) and need not cast against it.

    Attributes:
        segments: capsule axes along the path [m], shape (n, m, 2, 3).
        radii: capsule radii [m], shape (m,).
        margin_m: added to every capsule [m], >= 0.
    """

    segments: np.ndarray
    radii: np.ndarray
    margin_m: float
    _centres: np.ndarray = field(init=False, repr=False)  # (n m, 3) bounding-sphere centres
    _bound: np.ndarray = field(init=False, repr=False)  # (n m,) their radii [m]

    def __post_init__(self) -> None:
        seg = np.asarray(self.segments, dtype=float)
        r = np.asarray(self.radii, dtype=float)
        if seg.ndim != 4 or seg.shape[2:] != (2, 3) or r.shape != (seg.shape[1],):
            raise CellError(
                f"segments {seg.shape} and radii {r.shape}: expected (n, m, 2, 3) and (m,)"
            )
        if not (math.isfinite(self.margin_m) and self.margin_m >= 0.0):
            raise CellError(f"margin_m={self.margin_m!r}: expected a finite value >= 0 [m]")
        centres = 0.5 * (seg[:, :, 0] + seg[:, :, 1])
        half = 0.5 * np.linalg.norm(seg[:, :, 1] - seg[:, :, 0], axis=-1)
        bound = half + r[None, :] + self.margin_m
        object.__setattr__(self, "_centres", centres.reshape(-1, 3))
        object.__setattr__(self, "_bound", bound.reshape(-1))

    def may_see(self, spec: SensorSpec) -> bool:
        """Whether some sample's bounding sphere meets the sensor's beam (a nearest-echo
        sensor's pyramid) or one of its rays, within its range (conservative: False means
        never)."""
        c, R = self._centres, self._bound
        if spec.nearest_echo and spec.R_world_sensor is not None and spec.beam_half_angles_rad:
            az, el = spec.beam_half_angles_rad
            beam = Beam(spec.position_in_world, spec.R_world_sensor, az, el, spec.max_range)
            h = np.vstack((c.T, np.ones(c.shape[0]), R))
            return bool(((beam._cull_t @ h).min(axis=0) >= 0.0).any())
        d = c - spec.position_in_world
        dist2 = (d * d).sum(axis=1)
        near = dist2 <= (spec.max_range + R) ** 2
        if not near.any():
            return False
        d, dist2, R = d[near], dist2[near], R[near]
        if (dist2 <= R * R).any():
            return True
        thr = np.sqrt(dist2 - R * R)
        D = spec.ray_directions_in_world
        for i in range(0, d.shape[0], 4096):
            if ((d[i : i + 4096] @ D.T) >= thr[i : i + 4096, None]).any():
                return True
        return False
