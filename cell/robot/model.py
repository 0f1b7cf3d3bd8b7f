"""The robot's description: a frozen, validated record of what its URDF says.

:class:`RobotSpec` holds the actuated joints in chain order with their limits, the SCARA link
lengths when the first three joint axes are parallel (distances between consecutive joint axes,
read from the joint origins; None for any other chain), the base link, the tool frame, the
joints locked at zero and every link's collision primitives (:class:`CollisionShape`). Nothing
here repeats a number that the URDF holds: :func:`fenceless.cell.robot.urdf.read_robot_spec`
reads it.

Effort: an effort limit of 0 is accepted and means *not published* (ROS-Industrial's
descriptions, e.g. KUKA's ``kr6r900sixx_macro.xacro``, write ``effort="0"``). The simulated arm
is kinematic (its joints are set to the commanded trajectory point every step, and PyBullet's
default velocity motors are switched off with an explicit ``force=0``), so no effort limit is
ever applied; a negative one is refused.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np

from fenceless.cell.errors import CellError

ACTUATED_TYPES = ("revolute", "prismatic")
"""Joint types a robot may actuate (each needs finite position and velocity limits and an
effort limit >= 0)."""

SHAPE_KINDS = ("box", "cylinder", "sphere")
"""Collision primitives accepted on a robot link."""


@dataclass(frozen=True, eq=False)
class CollisionShape:
    """One collision primitive of a link.

    Attributes:
        link: name of the link that carries the shape.
        kind: one of ``SHAPE_KINDS``.
        transform_shape_to_link: pose of the shape in the link frame, shape (4, 4).
        size: box: full extents (x, y, z) [m], shape (3,); cylinder: (radius, length) [m] with
            the axis along the shape's z, shape (2,); sphere: (radius,) [m], shape (1,).
    """

    link: str
    kind: str
    transform_shape_to_link: np.ndarray
    size: np.ndarray

    def __post_init__(self) -> None:
        expected = {"box": 3, "cylinder": 2, "sphere": 1}
        if self.kind not in expected:
            raise CellError(
                f"link {self.link!r}: collision kind {self.kind!r}, expected one of {SHAPE_KINDS}"
            )
        size = np.asarray(self.size, dtype=float).reshape(-1)
        if size.shape != (expected[self.kind],) or not np.all(np.isfinite(size)):
            raise CellError(
                f"link {self.link!r}: {self.kind} size {size.tolist()}, expected "
                f"{expected[self.kind]} finite values"
            )
        if np.any(size <= 0.0):
            raise CellError(
                f"link {self.link!r}: {self.kind} size {size.tolist()}, expected all > 0"
            )
        T = np.asarray(self.transform_shape_to_link, dtype=float)
        if T.shape != (4, 4):
            raise CellError(
                f"link {self.link!r}: collision origin shape {T.shape}, expected (4, 4)"
            )
        size = size.copy()
        T = T.copy()
        size.setflags(write=False)
        T.setflags(write=False)
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "transform_shape_to_link", T)

    def points_in_link(self, n_circle: int = 64) -> np.ndarray:
        """Points whose convex hull contains the shape (link frame) [m], shape (k, 3).

        Box: its 8 corners (exact). Cylinder: ``n_circle`` points on each end circle of radius
        ``r / cos(pi / n_circle)`` (the circumscribed polygon, so the hull contains the
        cylinder). Sphere: the 8 corners of its bounding cube.
        """
        if self.kind == "box":
            h = 0.5 * self.size
            signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
            local = signs * h
        elif self.kind == "cylinder":
            r = self.size[0] / np.cos(np.pi / n_circle)
            half = 0.5 * self.size[1]
            a = np.linspace(0.0, 2.0 * np.pi, n_circle, endpoint=False)
            ring = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
            local = np.concatenate(
                [np.column_stack([ring, np.full(n_circle, z)]) for z in (-half, half)]
            )
        else:
            r = self.size[0]
            signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
            local = signs * r
        T = self.transform_shape_to_link
        return local @ T[:3, :3].T + T[:3, 3]


@dataclass(frozen=True, eq=False)
class RobotSpec:
    """A serial robot read from its URDF (see :meth:`from_urdf`).

    Attributes:
        urdf_path: the URDF file (absolute).
        name: the URDF robot name.
        joint_names: actuated joints, in chain order from the base to the tool.
        joint_types: ``"revolute"`` or ``"prismatic"`` per actuated joint.
        lower: lower position limits [rad or m], shape (n,).
        upper: upper position limits [rad or m], shape (n,).
        max_velocity: velocity limits [rad/s or m/s], shape (n,).
        max_effort: effort limits [N m or N], shape (n,) (0: not published; never applied).
        link_lengths: distances between the J1 and J2 axes and between the J2 and J3 axes [m],
            shape (2,), read from the joint origins (for the RH-6FHD: arm 1, arm 2), when the
            J1, J2 and J3 axes are parallel (a SCARA); None otherwise.
        joint_axes: unit axis of each actuated joint in its own joint frame, shape (n, 3).
        base_link: the URDF's root link.
        tool_frame: the tool frame link.
        link_names: all links, root first, in the URDF's tree order (parents before children).
        parent_joint: for each non-root link, the joint whose child it is.
        masses: mass per link [kg].
        collision_shapes: collision primitives per link (links without collision map to ``()``).
        max_acceleration: joint acceleration limits [rad/s² or m/s²], shape (n,), from the
            sidecar ``<urdf stem>.joint_limits.toml`` (a URDF has no field for them), or None.
        locked_joints: the URDF's other movable joints, held at 0 (a cell's ``[robot] joints``
            selects the actuated ones).
    """

    urdf_path: Path
    name: str
    joint_names: tuple[str, ...]
    joint_types: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    max_velocity: np.ndarray
    max_effort: np.ndarray
    link_lengths: np.ndarray | None
    joint_axes: np.ndarray
    base_link: str
    tool_frame: str
    link_names: tuple[str, ...]
    parent_joint: Mapping[str, str] = field(default_factory=dict)
    masses: Mapping[str, float] = field(default_factory=dict)
    collision_shapes: Mapping[str, tuple[CollisionShape, ...]] = field(default_factory=dict)
    max_acceleration: np.ndarray | None = None
    locked_joints: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        n = len(self.joint_names)
        where = f"URDF {str(self.urdf_path)!r}"
        if n == 0:
            raise CellError(f"{where}: no actuated joint, expected at least one")
        if len(self.joint_types) != n:
            raise CellError(
                f"{where}: {len(self.joint_types)} joint types for {n} joints, expected one each"
            )
        for jn, jt in zip(self.joint_names, self.joint_types, strict=True):
            if jt not in ACTUATED_TYPES:
                raise CellError(
                    f"{where}: joint {jn!r} has type {jt!r}, expected one of {ACTUATED_TYPES}"
                )
        arrays = {}
        for attr in ("lower", "upper", "max_velocity", "max_effort"):
            a = np.array(getattr(self, attr), dtype=float).reshape(-1)
            if a.shape != (n,):
                raise CellError(f"{where}: {attr} has shape {a.shape}, expected ({n},)")
            if not np.all(np.isfinite(a)):
                raise CellError(f"{where}: {attr} = {a.tolist()}, expected finite values")
            a.setflags(write=False)
            arrays[attr] = a
            object.__setattr__(self, attr, a)
        for i, jn in enumerate(self.joint_names):
            lo, up = arrays["lower"][i], arrays["upper"][i]
            if not lo < up:
                raise CellError(
                    f"{where}: joint {jn!r} <limit lower={lo:g} upper={up:g}>, "
                    "expected lower < upper"
                )
            if not arrays["max_velocity"][i] > 0.0:
                raise CellError(
                    f"{where}: joint {jn!r} <limit velocity={arrays['max_velocity'][i]:g}>, "
                    "expected > 0"
                )
            if not arrays["max_effort"][i] >= 0.0:
                raise CellError(
                    f"{where}: joint {jn!r} <limit effort={arrays['max_effort'][i]:g}>, "
                    "expected >= 0 (0: not published)"
                )
        if self.link_lengths is not None:
            ll = np.array(self.link_lengths, dtype=float).reshape(-1)
            if ll.shape != (2,) or not np.all(np.isfinite(ll)) or np.any(ll <= 0.0):
                raise CellError(
                    f"{where}: link lengths {ll.tolist()} (J1-J2, J2-J3 axis distances), "
                    "expected two values > 0"
                )
            ll.setflags(write=False)
            object.__setattr__(self, "link_lengths", ll)
        axes = np.array(self.joint_axes, dtype=float)
        norms = np.linalg.norm(axes, axis=1) if axes.ndim == 2 else np.zeros(0)
        if axes.shape != (n, 3) or not np.all(norms > 1e-12):
            raise CellError(f"{where}: joint axes {axes.tolist()}, expected {n} non-zero 3-vectors")
        axes = axes / norms[:, None]
        axes.setflags(write=False)
        object.__setattr__(self, "joint_axes", axes)
        if self.tool_frame not in self.link_names:
            raise CellError(
                f"{where}: no link {self.tool_frame!r} (tool frame); links: {list(self.link_names)}"
            )
        if self.base_link not in self.link_names:
            raise CellError(f"{where}: base link {self.base_link!r} is not a link")
        if self.max_acceleration is not None:
            acc = np.array(self.max_acceleration, dtype=float).reshape(-1)
            if acc.shape != (n,) or not np.all(np.isfinite(acc)) or np.any(acc <= 0.0):
                raise CellError(
                    f"{where}: max_acceleration {acc.tolist()}, expected {n} finite values > 0"
                )
            acc.setflags(write=False)
            object.__setattr__(self, "max_acceleration", acc)
        object.__setattr__(self, "locked_joints", tuple(self.locked_joints))
        object.__setattr__(self, "parent_joint", MappingProxyType(dict(self.parent_joint)))
        object.__setattr__(self, "masses", MappingProxyType(dict(self.masses)))
        object.__setattr__(self, "collision_shapes", MappingProxyType(dict(self.collision_shapes)))

    @property
    def n_joints(self) -> int:
        """Number of actuated joints."""
        return len(self.joint_names)

    @property
    def reach(self) -> float:
        """Largest horizontal distance of the J3 axis from the J1 axis [m] (L1 + L2; a SCARA's,
        see :attr:`link_lengths`).

        Raises:
            CellError: the robot is not a SCARA (no link lengths).
        """
        if self.link_lengths is None:
            raise CellError(
                f"robot {self.name!r} has no SCARA link lengths (its first three joint axes are "
                "not parallel); its reach is the cell's hazard envelope"
            )
        return float(self.link_lengths.sum())

    def joint_index(self, name: str) -> int:
        """Index of actuated joint ``name`` in ``joint_names``."""
        try:
            return self.joint_names.index(name)
        except ValueError:
            raise CellError(
                f"robot {self.name!r} has no actuated joint {name!r}; "
                f"valid joints: {list(self.joint_names)}"
            ) from None

    def within_limits(self, q: np.ndarray, tol: float = 0.0) -> bool:
        """Whether joint positions ``q`` (shape (n,)) lie within [lower - tol, upper + tol]."""
        qa = np.asarray(q, dtype=float)
        return bool(
            qa.shape == (self.n_joints,)
            and np.all(qa >= self.lower - tol)
            and np.all(qa <= self.upper + tol)
        )
