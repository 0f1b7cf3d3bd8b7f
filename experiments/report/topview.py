"""What the top view of an episode shows, from static data and saved results only: the box
footprints of the episode's cell (its fixtures, its robot's pedestal and base; the worker's
body), the arm's capsules, and a run folder's ``trace.csv`` and ``summary.json``
(:mod:`fenceless.experiments.report.render` draws them). The cell is the one the summary names
(``cell``, ``cell_source``; ``scara`` for runs made before cells existed)."""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from fenceless.experiments.errors import ScenarioError

MIN_HEADING_SPEED_MPS = 0.05  # fenceless.cell.people.heading.MIN_HEADING_SPEED_MPS
BASE_COLUMNS = (
    *("t", "tool_x", "tool_y", "override", "separation_m", "contact"),
    *("worker_x", "worker_y", "worker_vx", "worker_vy"),
)
"""The trace columns a frame needs (and ``q_<joint>`` for each of the robot's joints)."""


def _fixed_links(robot: Any) -> set[str]:
    """Links joined to the root by fixed joints only."""
    parent = {j.child: j for j in robot.joints}
    out = set()
    for link in robot.links:
        name, fixed = link.name, True
        while name in parent:
            fixed = fixed and parent[name].type == "fixed"
            name = parent[name].parent
        if fixed:
            out.add(link.name)
    return out


def cell_of(summary: Mapping[str, Any] | None) -> str:
    """The cell a summary names: a built-in cell's name or the cell file (``scara`` when it
    names none)."""
    if not summary:
        return "scara"
    source = summary.get("cell_source")
    if isinstance(source, str) and source != "built-in":
        return source
    return str(summary.get("cell") or "scara")


@functools.cache
def box_footprints(
    urdf_name: str, skip: tuple[str, ...] = (), base_xy_yaw: tuple[float, float, float] = (0, 0, 0)
) -> tuple[np.ndarray, ...]:
    """Top-view outlines (4, 2) [m] of the box visuals of the links fixed to the root of the
    URDF ``urdf_name`` (a file shipped in ``urdf/`` or a path), in the world with its root at
    ``base_xy_yaw`` (x [m], y [m], yaw [rad]; the boxes' z axes are vertical)."""
    import yourdfpy

    from fenceless.cell.assets import asset_path
    from fenceless.cell.robot.urdf import read_frames

    path = Path(urdf_name) if Path(urdf_name).is_absolute() else asset_path(urdf_name)
    frames = read_frames(path)
    robot = yourdfpy.URDF.load(
        str(path), build_scene_graph=False, load_meshes=False, build_collision_scene_graph=False
    ).robot
    fixed = _fixed_links(robot)
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float) / 2
    out = []
    for link in robot.links:
        if link.name not in fixed or link.name in skip:
            continue
        for vis in link.visuals:
            if vis.geometry.box is None:
                continue
            T = frames[link.name] @ (np.eye(4) if vis.origin is None else vis.origin)
            local = corners * np.asarray(vis.geometry.box.size[:2])
            xy = local @ T[:2, :2].T + T[:2, 3]
            c, sn = math.cos(base_xy_yaw[2]), math.sin(base_xy_yaw[2])
            out.append(xy @ np.array([[c, sn], [-sn, c]]) + np.array(base_xy_yaw[:2]))
    return tuple(out)


@functools.cache
def cell_outlines(cell: str = "scara") -> tuple[np.ndarray, ...]:
    """The box footprints of a cell's fixtures (the floor left out) and of its robot's links
    that never move, at its base pose."""
    from fenceless.cell.cellfile import load_cell

    spec = load_cell(cell)
    base = spec.base_transform()
    pose = (float(base[0, 3]), float(base[1, 3]), math.atan2(base[1, 0], base[0, 0]))
    return (
        *box_footprints(str(spec.fixtures_urdf), ("floor",)),
        *box_footprints(str(spec.robot_urdf), (), pose),
    )


@functools.cache
def robot_geometry(cell: str = "scara") -> tuple[Any, tuple[str, ...], np.ndarray, float]:
    """The cell's arm: its kinematics, joint names, capsule radii [m] and sweep radius [m]."""
    from fenceless.cell.cellfile import load_cell
    from fenceless.cell.robot.kinematics import Kinematics

    cell_spec = load_cell(cell)
    spec = cell_spec.robot
    kin = Kinematics(spec, base=cell_spec.base_transform())
    radii = kin.link_radii
    seg = kin.link_segments(np.zeros(spec.n_joints))  # stretched out (q2 = 0)
    sweep = float(max(np.hypot(*s[:, :2].T).max() + r for s, r in zip(seg, radii, strict=True)))
    return kin, tuple(spec.joint_names), radii, sweep


@functools.cache
def worker_geometry() -> tuple[np.ndarray, np.ndarray]:
    """The worker's footprint polygon in the body frame (facing +x, a nose in front) and the
    shoulder offsets (2, 2) [m], from the worker URDF."""
    from fenceless.cell.assets import WORKER_URDF, asset_path
    from fenceless.cell.robot.urdf import read_frames

    pts = np.vstack(box_footprints(WORKER_URDF))
    (x0, y0), (x1, y1) = pts.min(axis=0), pts.max(axis=0)
    poly = np.array([[x0, y0], [x1, y0], [x1 + 0.08, 0.5 * (y0 + y1)], [x1, y1], [x0, y1]])
    frames = read_frames(asset_path(WORKER_URDF))
    shoulders = np.array([frames[f"upper_arm_{s}"][:2, 3] for s in ("left", "right")])
    return poly, shoulders


# --------------------------------------------------------------------------- saved results


def read_run(run_dir: Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The trace columns and the summary (empty when there is none) of a run folder.

    Raises:
        ScenarioError: no such folder, no trace, or a trace without the columns a frame needs.
    """
    from fenceless.experiments.report.plots import read_trace

    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise ScenarioError(
            f"{str(run_dir)!r} is not a folder; expected a run folder with trace.csv "
            "(fenceless run --out DIR)"
        )
    tr = read_trace(run_dir)
    path = run_dir / "summary.json"
    try:
        summary = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else {}
    except (OSError, ValueError) as exc:
        raise ScenarioError(f"{str(path)!r} is not readable JSON: {exc}") from None
    summary = summary if isinstance(summary, dict) else {}
    need = [*BASE_COLUMNS, *(f"q_{j}" for j in robot_geometry(cell_of(summary))[1])]
    missing = [c for c in need if c not in tr]
    if missing:
        raise ScenarioError(
            f"{str(run_dir / 'trace.csv')!r} lacks the columns {missing}; expected a trace "
            "written by fenceless run"
        )
    return tr, summary


def headings(
    vx: np.ndarray, vy: np.ndarray, initial: float = 0.0, t: np.ndarray | None = None
) -> np.ndarray:
    """The body's yaw [rad] per row, by the simulator's rule
    (:func:`fenceless.cell.people.heading.heading_step`): toward the velocity at the bounded
    yaw rate over the rows' times ``t`` [s]; without ``t``, along the velocity when faster than
    :data:`MIN_HEADING_SPEED_MPS`, else the last one (the rule before headings were bounded).
    Sampled at the trace's rows, not at every physics step, so a turn may end up to one row's
    turn apart from the simulator's."""
    from fenceless.cell.people.heading import heading_step

    out = np.empty(len(vx))
    h = initial
    for i, (a, b) in enumerate(zip(vx, vy, strict=True)):
        if t is not None:
            dt = float(t[i] - t[i - 1]) if i > 0 else 0.0
            h = heading_step(h, float(a), float(b), dt)
        elif math.hypot(a, b) > MIN_HEADING_SPEED_MPS:
            h = math.atan2(b, a)
        out[i] = h
    return out


def zone_fields(settings: Any) -> Mapping[str, Any] | None:
    """The first mapping with ``protective_radius_m`` in a safeguard's settings (nested or
    not), e.g. ``zones``' ``fields``, ``predictive_zones``' ``zones.fields``; None if none."""
    if isinstance(settings, Mapping):
        if isinstance(settings.get("protective_radius_m"), int | float):
            return settings
        for v in settings.values():
            found = zone_fields(v)
            if found is not None:
                return found
    return None


def worker_prefixes(tr: Mapping[str, np.ndarray]) -> Iterator[str]:
    """Column prefixes of the traced workers (``worker_``, ``worker1_``, ...)."""
    yield "worker_"
    k = 1
    while f"worker{k}_x" in tr:
        yield f"worker{k}_"
        k += 1
