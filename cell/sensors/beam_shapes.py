"""The shapes of the beam geometry (:mod:`fenceless.cell.sensors.beam_geometry`, and
:mod:`fenceless.cell.sensors.round_geometry` for :class:`Cylinders` and :class:`Spheres`, a robot
link's round primitives): oriented boxes (a
worker's collision geometry) and sensor beams, validated and frozen.

**Beam model.** A :class:`Beam` is the rectangular pyramid, in the sensor frame (x = boresight),
``K = {p : |y| <= x tan(az), |z| <= x tan(el)}`` (``az``, ``el``: the half angles), cut at
``max_range_m`` from the apex. Its four faces are the planes ``y = ±x tan(az)`` and
``z = ±x tan(el)``; ``x >= 0`` follows from them. Relation to ray grids: the direction of azimuth
``a`` and elevation ``e``, ``(cos e cos a, cos e sin a, sin e)`` (:func:`cell.sensors.
fan_directions`), is inside ``K`` iff ``|a| <= az`` and ``tan|e| <= tan(el) cos(a)``. The side
planes match the grid exactly, but the pyramid's upper and lower faces, at azimuth ``a``, are at
elevation ``atan(tan(el) cos a)``: slightly NARROWER than the grid at the sides (14.5 instead of
15 degrees at the corners of a 30 by 30 degree beam), so the grid's corner rays lie just outside.
``half_angle_elevation_rad = atan(tan(el) / cos(az))`` gives the smallest pyramid that contains
the whole grid. A round cone of half angle ``θ`` (:func:`cell.sensors.cone_directions`) lies
inside the pyramid with ``az = el = θ``.

Lengths are in metres; ``R_world_sensor`` maps sensor coordinates to world coordinates. The
query functions of :mod:`fenceless.cell.sensors.beam_geometry` read the derived private arrays
(``_sphere_h``, ``_planes_and_edges``, ``_cull_t``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from fenceless.cell.errors import CellError

_ORTHO_TOL = 1e-6
_EYE3 = np.eye(3)


def _as_rotations(name: str, value: object, k: int | None) -> np.ndarray:
    """``value`` as finite proper rotations, shape (k, 3, 3), or a CellError."""
    R = np.asarray(value, dtype=float)
    if R.ndim != 3 or R.shape[1:] != (3, 3) or (k is not None and R.shape[0] != k):
        want = f"({k}, 3, 3)" if k is not None else "(k, 3, 3)"
        raise CellError(f"{name} has shape {R.shape}, expected {want}")
    if not np.all(np.isfinite(R)):
        raise CellError(f"{name} has non-finite entries, expected rotation matrices")
    err = np.abs(np.einsum("kji,kjl->kil", R, R) - _EYE3).max(initial=0.0)
    det = np.linalg.det(R) if R.shape[0] else np.ones(0)
    if err > _ORTHO_TOL or np.any(det <= 0.0):
        raise CellError(
            f"{name} is not orthonormal with det +1 (|R^T R - I| = {err:.3g}, "
            f"det min {det.min(initial=1.0):.6g}); expected rotation matrices"
        )
    return R


def as_real(v: object) -> float:
    """``v`` as a float, NaN if it is not a real number (so range checks reject it)."""
    if isinstance(v, bool | str) or not hasattr(v, "__float__"):
        return math.nan
    return float(v)


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)  # a private copy
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class OrientedBoxes:
    """``k`` oriented boxes in the world (a worker's collision geometry), read-only arrays.

    Box ``b`` is ``{centers[b] + rotations[b] @ u : |u_j| <= half_extents[b, j]}``.

    Attributes:
        centers: box centres in the world [m], shape (k, 3).
        rotations: ``R_world_box`` (columns = box axes in the world), shape (k, 3, 3).
        half_extents: half edge lengths along the box axes [m], > 0, shape (k, 3).
        radii: bounding-sphere radii ``|half_extents|`` [m], shape (k,) (derived).
    """

    centers: np.ndarray
    rotations: np.ndarray
    half_extents: np.ndarray
    radii: np.ndarray = field(init=False, repr=False)
    _sphere_h: np.ndarray = field(init=False, repr=False)  # (5, k): columns [centre, 1, radius]

    def __post_init__(self) -> None:
        c = np.asarray(self.centers, dtype=float)
        if c.ndim != 2 or c.shape[1] != 3 or not np.all(np.isfinite(c)):
            raise CellError(f"centers has shape {c.shape}, expected finite (k, 3) in metres")
        k = c.shape[0]
        R = _as_rotations("rotations", self.rotations, k)
        h = np.asarray(self.half_extents, dtype=float)
        if h.shape != (k, 3) or not np.all(np.isfinite(h)) or np.any(h <= 0.0):
            raise CellError(
                f"half_extents has shape {h.shape} (min {h.min(initial=math.inf):.6g}), "
                f"expected finite ({k}, 3) > 0 in metres"
            )
        radii = np.linalg.norm(h, axis=1)
        object.__setattr__(self, "centers", _frozen(c))
        object.__setattr__(self, "rotations", _frozen(R))
        object.__setattr__(self, "half_extents", _frozen(h))
        object.__setattr__(self, "radii", _frozen(radii))
        object.__setattr__(self, "_sphere_h", _frozen(np.vstack((c.T, np.ones(k), radii))))

    @classmethod
    def trusted(
        cls,
        centers: np.ndarray,
        rotations: np.ndarray,
        half_extents: np.ndarray,
        copy: bool = True,
    ) -> OrientedBoxes:
        """Boxes from float arrays that are valid by construction (the cell's own worker
        geometry: rotations built from rotations), without the checks of the constructor
        (about 40 µs). The arrays are copied and frozen as by the constructor; ``copy=False``:
        the caller hands them over (they are frozen in place, not copied)."""
        out = object.__new__(cls)

        def own(a: np.ndarray) -> np.ndarray:
            if copy:
                return _frozen(a)
            if a.flags.writeable:
                a.setflags(write=False)
            return a

        c = own(centers)
        h = own(half_extents)
        radii = np.linalg.norm(h, axis=1)
        object.__setattr__(out, "centers", c)
        object.__setattr__(out, "rotations", own(rotations))
        object.__setattr__(out, "half_extents", h)
        object.__setattr__(out, "radii", own(radii))
        object.__setattr__(out, "_sphere_h", own(np.vstack((c.T, np.ones(c.shape[0]), radii))))
        return out

    @classmethod
    def from_poses(cls, poses: Iterable[tuple[np.ndarray, Sequence[float]]]) -> OrientedBoxes:
        """Boxes from ``(T_world_box, size)`` pairs.

        Args:
            poses: per box a 4x4 ``T_world_box`` (box centre and axes in the world) and its
                full edge lengths ``size`` [m], shape (3,) (as in a URDF ``<box size=...>``).
        """
        Ts, sizes = [], []
        for i, (T, size) in enumerate(poses):
            T = np.asarray(T, dtype=float)
            if T.shape != (4, 4) or not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0]):
                raise CellError(
                    f"box {i}: T_world_box has shape {T.shape}, expected a 4x4 homogeneous "
                    "transform with last row [0, 0, 0, 1]"
                )
            s = np.asarray(size, dtype=float)
            if s.shape != (3,):
                raise CellError(f"box {i}: size has shape {s.shape}, expected (3,) in metres")
            Ts.append(T)
            sizes.append(s)
        T_all = np.array(Ts).reshape(-1, 4, 4)
        return cls(T_all[:, :3, 3], T_all[:, :3, :3], np.array(sizes).reshape(-1, 3) / 2.0)

    @classmethod
    def axis_aligned(
        cls, centers: np.ndarray | Sequence[Sequence[float]], half_extents: np.ndarray
    ) -> OrientedBoxes:
        """Boxes with world-aligned axes: centres [m], shape (k, 3); half extents [m], (k, 3)."""
        c = np.asarray(centers, dtype=float).reshape(-1, 3)
        return cls(c, np.broadcast_to(_EYE3, (c.shape[0], 3, 3)), half_extents)

    def __len__(self) -> int:
        return int(self.centers.shape[0])


@dataclass(frozen=True, eq=False)
class Beam:
    """A sensor's beam: the rectangular pyramid described in the module docstring.

    Attributes:
        origin_in_world: the apex (where ranges are measured from) [m], shape (3,).
        R_world_sensor: sensor axes in the world (x = boresight), shape (3, 3).
        half_angle_azimuth_rad: half opening about the sensor's z axis [rad], in (0, pi/2).
        half_angle_elevation_rad: half opening about the sensor's y axis [rad], in (0, pi/2).
        max_range_m: longest range [m], > 0; farther echoes are not seen.
    """

    origin_in_world: np.ndarray
    R_world_sensor: np.ndarray
    half_angle_azimuth_rad: float
    half_angle_elevation_rad: float
    max_range_m: float
    # (8, 3) world frame: rows 0-3 the face planes' inward unit normals (y = +x tan az,
    # y = -x tan az, z = +x tan el, z = -x tan el), rows 4-7 the unit edge-ray directions.
    _planes_and_edges: np.ndarray = field(init=False, repr=False)
    _cull_t: np.ndarray = field(init=False, repr=False)  # (5, 5), see below

    def __post_init__(self) -> None:
        o = np.asarray(self.origin_in_world, dtype=float)
        if o.shape != (3,) or not np.all(np.isfinite(o)):
            raise CellError(f"origin_in_world={self.origin_in_world!r}: expected finite (3,) [m]")
        R = np.asarray(self.R_world_sensor, dtype=float)
        if R.shape != (3, 3):
            raise CellError(f"R_world_sensor has shape {R.shape}, expected (3, 3)")
        R = _as_rotations("R_world_sensor", R[None], 1)[0]
        for label in ("half_angle_azimuth_rad", "half_angle_elevation_rad"):
            v = as_real(getattr(self, label))
            if not 0.0 < v < math.pi / 2.0:
                raise CellError(f"{label}={getattr(self, label)!r}: expected (0, pi/2) rad")
            object.__setattr__(self, label, v)
        max_range = as_real(self.max_range_m)
        if not 0.0 < max_range < math.inf:
            raise CellError(f"max_range_m={self.max_range_m!r}: expected a finite range > 0 [m]")
        object.__setattr__(self, "max_range_m", max_range)
        ta, te = math.tan(self.half_angle_azimuth_rad), math.tan(self.half_angle_elevation_rad)
        na, ne = math.hypot(1.0, ta), math.hypot(1.0, te)
        g_sensor = np.array(
            [
                [ta / na, -1.0 / na, 0.0],
                [ta / na, 1.0 / na, 0.0],
                [te / ne, 0.0, -1.0 / ne],
                [te / ne, 0.0, 1.0 / ne],
                *([1.0, sy * ta, sz * te] for sy in (1, -1) for sz in (1, -1)),
            ]
        )
        g_sensor[4:] /= np.linalg.norm(g_sensor[4:], axis=1, keepdims=True)
        g = g_sensor @ R.T
        # Bounding-sphere cull: a sphere (centre c, radius r) can meet the beam only if
        # n_i . (c - o) + r >= 0 for the four inward normals and x_axis . (c - o) - r <= max
        # range; with the column [c, 1, r] each test is one row of a 5x5 matrix.
        cull = np.zeros((5, 5))
        cull[:3, :4] = g[:4].T
        cull[3, :4] = -(g[:4] @ o)
        cull[:3, 4] = -R[:, 0]
        cull[3, 4] = R[:, 0] @ o + float(self.max_range_m)
        cull[4, :] = 1.0
        object.__setattr__(self, "origin_in_world", _frozen(o))
        object.__setattr__(self, "R_world_sensor", _frozen(R))
        object.__setattr__(self, "_planes_and_edges", _frozen(g))
        object.__setattr__(self, "_cull_t", _frozen(cull.T))

    @classmethod
    def from_transform(
        cls,
        T_world_sensor: np.ndarray,
        half_angle_azimuth_rad: float,
        half_angle_elevation_rad: float,
        max_range_m: float,
    ) -> Beam:
        """A beam from a 4x4 sensor pose ``T_world_sensor`` (apex = its origin)."""
        T = np.asarray(T_world_sensor, dtype=float)
        if T.shape != (4, 4):
            raise CellError(f"T_world_sensor has shape {T.shape}, expected (4, 4)")
        return cls(
            T[:3, 3], T[:3, :3], half_angle_azimuth_rad, half_angle_elevation_rad, max_range_m
        )


def _unit_rows(name: str, value: object, k: int) -> np.ndarray:
    """``value`` as k finite unit vectors (within 1e-6), shape (k, 3), or a CellError."""
    u = np.asarray(value, dtype=float)
    if u.shape != (k, 3) or not np.all(np.isfinite(u)):
        raise CellError(f"{name} has shape {u.shape}, expected finite ({k}, 3) unit vectors")
    n = np.linalg.norm(u, axis=1)
    if k and np.abs(n - 1.0).max() > _ORTHO_TOL:
        raise CellError(f"{name}: norms {n.min():.6g}-{n.max():.6g}, expected unit vectors")
    return u


def _positive(name: str, value: object, k: int) -> np.ndarray:
    """``value`` as k finite lengths > 0 [m], shape (k,), or a CellError."""
    a = np.asarray(value, dtype=float)
    if a.shape != (k,) or not np.all(np.isfinite(a)) or np.any(a <= 0.0):
        raise CellError(
            f"{name} has shape {a.shape} (min {a.min(initial=math.inf):.6g}), expected finite "
            f"({k},) > 0 in metres"
        )
    return a


@dataclass(frozen=True, eq=False)
class Cylinders:
    """``k`` solid right circular cylinders in the world (robot links' collision primitives),
    read-only arrays.

    Cylinder ``b`` is ``{centers[b] + s axes[b] + w : |s| <= half_lengths[b], w ⟂ axes[b],
    |w| <= radii[b]}`` (a URDF ``<cylinder>``: its axis is the shape frame's z).

    Attributes:
        centers: centres [m], shape (k, 3).
        axes: unit axis directions in the world, shape (k, 3).
        radii: radii [m], > 0, shape (k,).
        half_lengths: half lengths along the axis [m], > 0, shape (k,).
        bounding_radii: bounding-sphere radii ``hypot(radius, half_length)`` [m] (derived).
    """

    centers: np.ndarray
    axes: np.ndarray
    radii: np.ndarray
    half_lengths: np.ndarray
    bounding_radii: np.ndarray = field(init=False, repr=False)
    _sphere_h: np.ndarray = field(init=False, repr=False)  # (5, k): columns [centre, 1, radius]

    def __post_init__(self) -> None:
        c = np.asarray(self.centers, dtype=float)
        if c.ndim != 2 or c.shape[1] != 3 or not np.all(np.isfinite(c)):
            raise CellError(f"centers has shape {c.shape}, expected finite (k, 3) in metres")
        k = c.shape[0]
        u = _unit_rows("axes", self.axes, k)
        r = _positive("radii", self.radii, k)
        h = _positive("half_lengths", self.half_lengths, k)
        bound = np.hypot(r, h)
        for name, a in (("centers", c), ("axes", u), ("radii", r), ("half_lengths", h)):
            object.__setattr__(self, name, _frozen(a))
        object.__setattr__(self, "bounding_radii", _frozen(bound))
        object.__setattr__(self, "_sphere_h", _frozen(np.vstack((c.T, np.ones(k), bound))))

    @classmethod
    def from_poses(
        cls, T_world_shape: np.ndarray, sizes: np.ndarray, trusted: bool = False
    ) -> Cylinders:
        """Cylinders from their 4x4 poses (k, 4, 4) (axis = the shape frame's z) and URDF sizes
        ``(radius, length)`` [m], shape (k, 2); ``trusted``: poses built from rigid transforms
        and sizes already validated (a robot's links), without the checks (about 40 µs)."""
        T = np.asarray(T_world_shape, dtype=float).reshape(-1, 4, 4)
        s = np.asarray(sizes, dtype=float).reshape(-1, 2)
        if not trusted:
            return cls(T[:, :3, 3], T[:, :3, 2], s[:, 0], 0.5 * s[:, 1])
        out = object.__new__(cls)
        c, r, h = _frozen(T[:, :3, 3]), _frozen(s[:, 0]), _frozen(0.5 * s[:, 1])
        bound = np.hypot(r, h)
        object.__setattr__(out, "centers", c)
        object.__setattr__(out, "axes", _frozen(T[:, :3, 2]))
        object.__setattr__(out, "radii", r)
        object.__setattr__(out, "half_lengths", h)
        object.__setattr__(out, "bounding_radii", _frozen(bound))
        object.__setattr__(out, "_sphere_h", _frozen(np.vstack((c.T, np.ones(len(r)), bound))))
        return out

    def __len__(self) -> int:
        return int(self.centers.shape[0])


@dataclass(frozen=True, eq=False)
class Spheres:
    """``k`` solid balls in the world, read-only arrays.

    Attributes:
        centers: centres [m], shape (k, 3).
        radii: radii [m], > 0, shape (k,).
    """

    centers: np.ndarray
    radii: np.ndarray
    _sphere_h: np.ndarray = field(init=False, repr=False)  # (5, k): columns [centre, 1, radius]

    def __post_init__(self) -> None:
        c = np.asarray(self.centers, dtype=float)
        if c.ndim != 2 or c.shape[1] != 3 or not np.all(np.isfinite(c)):
            raise CellError(f"centers has shape {c.shape}, expected finite (k, 3) in metres")
        k = c.shape[0]
        r = _positive("radii", self.radii, k)
        object.__setattr__(self, "centers", _frozen(c))
        object.__setattr__(self, "radii", _frozen(r))
        object.__setattr__(self, "_sphere_h", _frozen(np.vstack((c.T, np.ones(k), r))))

    def __len__(self) -> int:
        return int(self.centers.shape[0])
