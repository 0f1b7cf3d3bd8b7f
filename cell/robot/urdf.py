"""URDF files read with yourdfpy (and lxml for clear syntax errors): robots and fixture frames.

* :func:`read_robot_spec` reads a robot URDF into a :class:`~fenceless.cell.robot.model.RobotSpec`.
* :func:`read_frames` gives the pose of every link frame of a (fixture) URDF in its root frame,
  for part positions and sensor mounts.

A URDF that is missing, does not parse, references a missing link, lacks the tool frame, has a
link without a valid inertial, or has inconsistent limits is refused with a
:class:`~fenceless.cell.errors.CellError` naming the file, the element and what was expected.
"""

from __future__ import annotations

import contextlib
import io
import logging
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from lxml import etree

from fenceless.cell.errors import CellError
from fenceless.cell.robot.model import ACTUATED_TYPES, SHAPE_KINDS, CollisionShape, RobotSpec

_SUPPORTED_JOINT_TYPES = ("fixed", *ACTUATED_TYPES)


def read_robot_spec(
    path: str | Path, tool_frame: str = "tool", joints: Sequence[str] | None = None
) -> RobotSpec:
    """Read and validate a robot URDF.

    Args:
        path: the URDF file.
        tool_frame: name of the tool frame link.
        joints: the actuated joints to use, each a movable joint on the chain from the root to
            the tool (None: every movable joint, which must then all lie on that chain); the
            URDF's other movable joints are locked at 0 (:attr:`RobotSpec.locked_joints`).

    Raises:
        CellError: missing file, XML that does not parse, a joint referencing a missing
            link, no tool frame, a link without ``<inertial>`` or with mass <= 0 or an
            inertia that is not positive definite, an actuated joint without ``<limit>`` or
            with lower >= upper, velocity <= 0 or effort < 0, an unsupported joint type,
            a collision mesh, actuated joints that are not one chain to the tool, or a
            selected joint that is not a movable joint of that chain.
    """
    p = Path(path).resolve()
    robot = _load(p).robot
    where = f"URDF {str(p)!r}"
    joint_by_name = {j.name: j for j in robot.joints}
    parent_joint, base_link = _tree(where, robot, tool_frame)
    masses: dict[str, float] = {}
    shapes: dict[str, tuple[CollisionShape, ...]] = {}
    for lk in robot.links:
        masses[lk.name] = _check_inertial(where, lk)
        shapes[lk.name] = _collision_shapes(where, lk)
    chain = _chain(where, joint_by_name, parent_joint, base_link, tool_frame)
    actuated = _actuated(where, robot, joint_by_name, chain, joints, base_link, tool_frame)
    locked = [j.name for j in robot.joints if j.type in ACTUATED_TYPES and j.name not in actuated]
    lower, upper, vel, eff = _limits(where, joint_by_name, actuated)
    link_lengths = _scara_link_lengths(where, joint_by_name, chain, actuated)
    return RobotSpec(
        urdf_path=p,
        name=str(robot.name),
        joint_names=tuple(actuated),
        joint_types=tuple(str(joint_by_name[jn].type) for jn in actuated),
        lower=np.array(lower),
        upper=np.array(upper),
        max_velocity=np.array(vel),
        max_effort=np.array(eff),
        link_lengths=link_lengths,
        joint_axes=np.array([_axis(where, joint_by_name[jn]) for jn in actuated]),
        base_link=base_link,
        tool_frame=tool_frame,
        link_names=tuple(_tree_order(base_link, robot.joints)),
        parent_joint=parent_joint,
        masses=masses,
        collision_shapes=shapes,
        max_acceleration=_read_acceleration_limits(p, actuated),
        locked_joints=tuple(locked),
    )


def _tree(where: str, robot: Any, tool_frame: str) -> tuple[dict[str, str], str]:
    """Check that the joints name defined links and supported types, that the tool frame
    exists and that the links form a tree; each link's parent joint and the root link."""
    link_names = [lk.name for lk in robot.links]
    link_set = set(link_names)
    for j in robot.joints:
        for role in ("parent", "child"):
            ref = getattr(j, role)
            if ref not in link_set:
                raise CellError(
                    f"{where}: joint {j.name!r} has {role} link {ref!r}, which is not "
                    f"defined; expected one of {link_names}"
                )
        if j.type not in _SUPPORTED_JOINT_TYPES:
            raise CellError(
                f"{where}: joint {j.name!r} has type {j.type!r}, expected one of "
                f"{_SUPPORTED_JOINT_TYPES}"
            )
    if tool_frame not in link_set:
        raise CellError(
            f"{where}: no link {tool_frame!r} (the tool frame); expected a link named "
            f"{tool_frame!r}; links: {link_names}"
        )
    parent_joint: dict[str, str] = {}
    for j in robot.joints:
        if j.child in parent_joint:
            raise CellError(
                f"{where}: link {j.child!r} is the child of joints "
                f"{parent_joint[j.child]!r} and {j.name!r}, expected one"
            )
        parent_joint[j.child] = j.name
    roots = [name for name in link_names if name not in parent_joint]
    if len(roots) != 1:
        raise CellError(f"{where}: root links {roots}, expected exactly one")
    return parent_joint, roots[0]


def _chain(
    where: str,
    joint_by_name: Mapping[str, Any],
    parent_joint: Mapping[str, str],
    base_link: str,
    tool_frame: str,
) -> list[str]:
    """The joints from the root link to the tool frame, in chain order."""
    chain: list[str] = []
    link = tool_frame
    seen = {link}
    while link != base_link:
        jn = parent_joint[link]
        chain.append(jn)
        link = joint_by_name[jn].parent
        if link in seen:
            raise CellError(f"{where}: kinematic loop through link {link!r}, expected a tree")
        seen.add(link)
    chain.reverse()
    return chain


def _actuated(
    where: str,
    robot: Any,
    joint_by_name: Mapping[str, Any],
    chain: list[str],
    joints: Sequence[str] | None,
    base_link: str,
    tool_frame: str,
) -> list[str]:
    """The actuated joints: the chain's movable ones, or the selected ``joints`` among them."""
    movable = [jn for jn in chain if joint_by_name[jn].type in ACTUATED_TYPES]
    if joints is None:
        actuated = movable
        off_chain = [
            j.name for j in robot.joints if j.type in ACTUATED_TYPES and j.name not in actuated
        ]
        if off_chain:
            raise CellError(
                f"{where}: actuated joints {off_chain} are not on the chain from "
                f"{base_link!r} to {tool_frame!r}; expected one serial chain (or select the "
                "chain's joints and lock the others)"
            )
    else:
        wanted = [str(j) for j in joints]
        bad = [j for j in wanted if j not in movable]
        if bad or len(set(wanted)) != len(wanted):
            raise CellError(
                f"{where}: joints {wanted}: {bad or 'a joint given twice'} not movable joints "
                f"of the chain to {tool_frame!r}; expected some of {movable}, each once"
            )
        actuated = [jn for jn in movable if jn in wanted]  # chain order
    if not actuated:
        raise CellError(
            f"{where}: no actuated joint on the chain to {tool_frame!r}, expected at least one"
        )
    return actuated


def _limits(
    where: str, joint_by_name: Mapping[str, Any], actuated: list[str]
) -> tuple[list[float], list[float], list[float], list[float]]:
    """Each actuated joint's lower, upper, velocity and effort limits (all four required)."""
    lower, upper, vel, eff = [], [], [], []
    for jn in actuated:
        lim = joint_by_name[jn].limit
        if lim is None or any(
            getattr(lim, a) is None for a in ("lower", "upper", "velocity", "effort")
        ):
            raise CellError(
                f"{where}: joint {jn!r} has no complete <limit lower upper velocity effort>, "
                "expected all four attributes"
            )
        lower.append(float(lim.lower))
        upper.append(float(lim.upper))
        vel.append(float(lim.velocity))
        eff.append(float(lim.effort))
    return lower, upper, vel, eff


def _read_acceleration_limits(urdf: Path, joints: list[str]) -> np.ndarray | None:
    """Acceleration limits from ``<stem>.joint_limits.toml`` beside the URDF, or None if absent.

    Raises:
        CellError: the file does not parse, lacks a joint, or has a bad value.
    """
    import tomllib

    path = urdf.with_name(f"{urdf.stem}.joint_limits.toml")
    if not path.is_file():
        return None
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise CellError(f"joint limits {str(path)!r} are not valid TOML: {exc}") from None
    out = []
    for jn in joints:
        entry = data.get(jn)
        value = entry.get("max_acceleration") if isinstance(entry, dict) else None
        if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
            raise CellError(
                f"joint limits {str(path)!r}: [{jn}] max_acceleration = {value!r}, expected a "
                "number > 0"
            )
        out.append(float(value))
    return np.array(out)


def read_frames(urdf_path: str | Path) -> dict[str, np.ndarray]:
    """Pose of every link frame in the URDF's root frame, at zero joint positions.

    For fixture URDFs (part positions, sensor mounts): ``frames["mount_us_0"][:3, 3]`` is the
    sensor's optical centre and ``[:3, 0]`` its boresight.

    Returns:
        link name -> homogeneous transform link-to-root, shape (4, 4).

    Raises:
        CellError: missing file, XML that does not parse, a joint referencing a missing link.
    """
    p = Path(urdf_path).resolve()
    urdf = _load(p)
    where = f"URDF {str(p)!r}"
    names = {lk.name for lk in urdf.robot.links}
    for j in urdf.robot.joints:
        for role in ("parent", "child"):
            if getattr(j, role) not in names:
                raise CellError(
                    f"{where}: joint {j.name!r} has {role} link {getattr(j, role)!r}, which is "
                    f"not defined; expected one of {sorted(names)}"
                )
    import yourdfpy

    try:
        with _quiet_yourdfpy():
            full = yourdfpy.URDF(robot=urdf.robot, build_scene_graph=True, load_meshes=False)
    except Exception as exc:
        raise CellError(f"{where}: yourdfpy could not build the frame tree: {exc}") from None
    base = full.base_link
    return {
        name: np.array(full.get_transform(frame_to=name, frame_from=base), dtype=float)
        for name in full.link_map
    }


# ----------------------------------------------------------------------------- helpers


@contextlib.contextmanager
def _quiet_yourdfpy() -> Iterator[None]:
    """Silence yourdfpy's logger (it logs parse problems that we report as CellError)."""
    logger = logging.getLogger("yourdfpy")
    level = logger.level
    logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        logger.setLevel(level)


def _load(p: Path):  # -> yourdfpy.URDF (untyped package)
    """Parse ``p`` with lxml (for a clear syntax error), then with yourdfpy (no scene graph)."""
    if not p.is_file():
        raise CellError(f"URDF file {str(p)!r} does not exist")
    try:
        data = p.read_bytes()
        root = etree.fromstring(data)
    except (OSError, etree.XMLSyntaxError) as exc:
        raise CellError(
            f"URDF {str(p)!r}: XML does not parse ({exc}), expected a URDF document"
        ) from None
    if root.tag != "robot":
        raise CellError(f"URDF {str(p)!r}: root element <{root.tag}>, expected <robot>")
    import yourdfpy

    try:
        with _quiet_yourdfpy():
            urdf = yourdfpy.URDF.load(io.BytesIO(data), build_scene_graph=False, load_meshes=False)
    except Exception as exc:
        raise CellError(f"URDF {str(p)!r}: yourdfpy could not read it ({exc})") from None
    return urdf


def _check_inertial(where: str, link) -> float:
    """Validate ``link``'s inertial; return its mass [kg]."""
    inertial = link.inertial
    if inertial is None or inertial.mass is None:
        raise CellError(
            f"{where}: link {link.name!r} has no <inertial> with <mass>, expected one "
            "(PyBullet would silently give it 1 kg)"
        )
    m = float(inertial.mass)
    if not (np.isfinite(m) and m > 0.0):
        raise CellError(f"{where}: link {link.name!r} <mass value={m:g}>, expected > 0")
    inertia = inertial.inertia
    if inertia is None:
        raise CellError(f"{where}: link {link.name!r} has no <inertia>, expected one")
    J = np.asarray(inertia, dtype=float)
    with np.errstate(all="ignore"):  # 1e300 moments overflow: refused below, not warned about
        finite = np.all(np.isfinite(J)) and np.all(np.isfinite(0.5 * (J + J.T)))
        eig = np.linalg.eigvalsh(0.5 * (J + J.T)) if finite else np.array([np.nan])
    if not np.all(eig > 0.0):
        raise CellError(
            f"{where}: link {link.name!r} <inertia> has eigenvalues "
            f"[{', '.join(f'{v:.9g}' for v in eig)}], "
            "expected a positive-definite inertia matrix"
        )
    return m


def _collision_shapes(where: str, link) -> tuple[CollisionShape, ...]:
    out = []
    for c in link.collisions:
        g = c.geometry
        T = np.eye(4) if c.origin is None else np.asarray(c.origin, dtype=float)
        if g.box is not None:
            out.append(CollisionShape(link.name, "box", T, np.asarray(g.box.size, dtype=float)))
        elif g.cylinder is not None:
            size = np.array([g.cylinder.radius, g.cylinder.length], dtype=float)
            out.append(CollisionShape(link.name, "cylinder", T, size))
        elif g.sphere is not None:
            out.append(CollisionShape(link.name, "sphere", T, np.array([g.sphere.radius])))
        else:
            raise CellError(
                f"{where}: link {link.name!r} has a collision that is not a primitive, "
                f"expected one of {SHAPE_KINDS}"
            )
    return tuple(out)


def _axis(where: str, joint) -> np.ndarray:
    a = np.array([1.0, 0.0, 0.0]) if joint.axis is None else np.asarray(joint.axis, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)) or np.linalg.norm(a) < 1e-12:
        raise CellError(
            f"{where}: joint {joint.name!r} <axis xyz={a.tolist()}>, expected a non-zero 3-vector"
        )
    return a / np.linalg.norm(a)


def _tree_order(base: str, joints) -> list[str]:
    children: dict[str, list[str]] = {}
    for j in joints:
        children.setdefault(j.parent, []).append(j.child)
    order, stack = [], [base]
    while stack:
        link = stack.pop(0)
        order.append(link)
        stack[:0] = children.get(link, [])
    return order


def _scara_link_lengths(
    where: str, joint_by_name, chain: list[str], actuated: list[str]
) -> np.ndarray | None:
    """The J1-J2 and J2-J3 axis distances [m] when the first three actuated joints' axes are
    parallel (a SCARA's arms), else None."""
    if len(actuated) < 3:
        return None
    d01 = _axis_distance(where, joint_by_name, chain, actuated[0], actuated[1])
    d12 = _axis_distance(where, joint_by_name, chain, actuated[1], actuated[2])
    if d01 is None or d12 is None or d01 <= 0.0 or d12 <= 0.0:
        return None
    return np.array([d01, d12])


def _axis_distance(where: str, joint_by_name, chain: list[str], ja: str, jb: str) -> float | None:
    """Distance [m] between the axes of joints ``ja`` and ``jb``, or None when they are not
    parallel."""
    T = np.eye(4)
    i0, i1 = chain.index(ja), chain.index(jb)
    for jn in chain[i0 + 1 : i1 + 1]:
        T = T @ np.asarray(joint_by_name[jn].origin, dtype=float)
    # axis of ja in its own (child) frame passes through the origin
    ua = _axis(where, joint_by_name[ja])
    ub = T[:3, :3] @ _axis(where, joint_by_name[jb])
    if abs(abs(float(ua @ ub)) - 1.0) > 1e-9:
        return None
    d = T[:3, 3]
    return float(np.linalg.norm(d - (d @ ua) * ua))
