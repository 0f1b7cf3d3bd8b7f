"""Reading a cell file (:mod:`fenceless.cell.cellfile.spec`) into a :class:`CellSpec`.

:func:`load_cell` takes a built-in cell's name (:data:`BUILTIN_CELLS`: ``scara``, ``kr6``) or a
path to a TOML file and checks its tables (unknown keys, values of the wrong kind, missing
files). The URDFs it names are read on first use
(:func:`~fenceless.cell.cellfile.program.check_cell`; a cell in an episode is checked when it is
built, a batch checks its cells before it runs): a tool frame that is not
a link, a joint without limits, a collision geometry that is not a primitive (box, cylinder,
sphere: what the ground truth computes with), station frames and layout mounts the fixtures do
not have, a station out of reach within the joint limits
(:func:`fenceless.cell.cellfile.program.cell_program`). Each is a
:class:`~fenceless.cell.cellfile.spec.CellFileError` naming the file and the field. Cells are
read once per process (keyed by file and modification time).
"""

from __future__ import annotations

import copyreg
import math
import tomllib
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from fenceless.cell.assets import asset_path
from fenceless.cell.cellfile.spec import (
    DEFAULT_CELL,
    CellFileError,
    CellSpec,
    ProgramSpec,
    Station,
    Waypoint,
    Where,
)
from fenceless.cell.errors import CellError
from fenceless.cell.sensors.kinds import SENSOR_KINDS
from fenceless.cell.sensors.layout import Layout, SensorMount

BUILTIN_CELLS: dict[str, str] = {"scara": "scara/cell.toml", "kr6": "kr6/cell.toml"}
"""The cells shipped in ``urdf/``, by name (files relative to ``urdf/``)."""

_TOP = ("name", "description", "robot", "program", "fixtures", "layouts")
_ROBOT = ("urdf", "tool_frame", "base_xyz_m", "base_rpy_deg", "joints")
_PROGRAM = (
    "stations", "waypoints", "speed", "approach_m", "dwell_s", "t_acc_s", "t_jerk_s", "tool_z",
    "ik_start",
)  # fmt: skip
_STATION = ("frame", "position_m", "approach_m", "dwell_s")
_WAYPOINT = ("q", "dwell_s")
_FIXTURES = ("urdf",)
_LAYOUT = ("mounts", "extra")
_EXTRA = ("name", "kind", "position_m", "yaw_deg", "pitch_deg", "settings")

_CACHE: dict[tuple[str, int], CellSpec] = {}


def cell_names() -> list[str]:
    """The built-in cells' names."""
    return sorted(BUILTIN_CELLS)


def load_cell(name_or_path: str | Path = DEFAULT_CELL) -> CellSpec:
    """A built-in cell by name, or a cell file by path (read once per process).

    Raises:
        CellFileError: unknown name, missing or malformed file, a bad field (one line).
    """
    text = str(name_or_path)
    builtin = text in BUILTIN_CELLS
    if builtin:
        path = asset_path(BUILTIN_CELLS[text])
    else:
        path = Path(text)
        try:
            exists = path.is_file()
        except (OSError, ValueError):
            exists = False
        if not exists:
            problem = "is a directory" if path.is_dir() else "does not exist"
            if path.suffix != ".toml" and not path.exists():
                raise CellFileError(
                    f"unknown cell {text!r}; valid choices: {cell_names()} or a cell .toml file"
                )
            raise CellFileError(f"cell file {str(path)!r} {problem}; expected a .toml file")
    path = path.resolve()
    key = (str(path), path.stat().st_mtime_ns)
    if key not in _CACHE:
        _CACHE[key] = _read(path, builtin)
    return _CACHE[key]


def _read(path: Path, builtin: bool) -> CellSpec:
    w = Where(path)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise CellFileError(f"cell file {str(path)!r} is not valid TOML: {exc}") from None
    except OSError as exc:
        raise CellFileError(f"cell file {str(path)!r} cannot be read: {exc.strerror}") from None
    _known(w, "the cell file", raw, _TOP)
    for table in ("robot", "program", "fixtures"):
        if not isinstance(raw.get(table), Mapping):
            raise w.error(table, raw.get(table, "(missing)"), f"a [{table}] table")
    name = raw.get("name", path.stem if not builtin else path.parent.name)
    if not (isinstance(name, str) and name and name.replace("_", "").replace("-", "").isalnum()):
        raise w.error("name", name, "a name of letters, digits, '-' and '_'")
    description = raw.get("description", "")
    if not isinstance(description, str):
        raise w.error("description", description, "a string")
    robot_raw = raw["robot"]
    _known(w, "[robot]", robot_raw, _ROBOT)
    tool = robot_raw.get("tool_frame")
    if not (isinstance(tool, str) and tool):
        raise w.error("robot.tool_frame", tool, "the name of a link of the robot URDF")
    joints = robot_raw.get("joints")
    if joints is not None and not (
        isinstance(joints, list) and joints and all(isinstance(j, str) for j in joints)
    ):
        raise w.error("robot.joints", joints, "a list of joint names")
    fixtures_raw = raw["fixtures"]
    _known(w, "[fixtures]", fixtures_raw, _FIXTURES)
    return CellSpec(
        name=name,
        source=path,
        builtin=builtin,
        description=description,
        robot_urdf=_file(w, "robot.urdf", robot_raw.get("urdf"), path.parent),
        tool_frame=tool,
        joints=None if joints is None else tuple(joints),
        base_xyz_m=_xyz(w, "robot.base_xyz_m", robot_raw.get("base_xyz_m", [0, 0, 0])),
        base_rpy_deg=_xyz(w, "robot.base_rpy_deg", robot_raw.get("base_rpy_deg", [0, 0, 0])),
        program=_program(w, raw["program"]),
        fixtures_urdf=_file(w, "fixtures.urdf", fixtures_raw.get("urdf"), path.parent),
        layouts=_layouts(w, raw.get("layouts", {})),
    )


# ----------------------------------------------------------------------------- tables


def _program(w: Where, raw: Mapping[str, Any]) -> ProgramSpec:
    _known(w, "[program]", raw, _PROGRAM)
    if ("stations" in raw) == ("waypoints" in raw):
        raise w.error("program", "(stations and waypoints)" if raw else "{}",
                      "either stations or waypoints")  # fmt: skip
    approach = _number(w, "program.approach_m", raw.get("approach_m", 0.12), lo=0.0)
    dwell = _number(w, "program.dwell_s", raw.get("dwell_s", 0.25), lo=0.0)
    kwargs: dict[str, Any] = {
        "speed": _number(w, "program.speed", raw.get("speed", 0.5), lo=0.0, open_lo=True, hi=1.0),
        "t_acc_s": _number(w, "program.t_acc_s", raw.get("t_acc_s", 0.2), lo=0.0, open_lo=True),
        "t_jerk_s": _number(w, "program.t_jerk_s", raw.get("t_jerk_s", 0.05), lo=0.0,
                            open_lo=True),
    }  # fmt: skip
    if "tool_z" in raw:
        z = _xyz(w, "program.tool_z", raw["tool_z"])
        norm = math.sqrt(sum(v * v for v in z))
        if not norm > 0.0:
            raise w.error("program.tool_z", raw["tool_z"], "a non-zero direction [x, y, z]")
        kwargs["tool_z"] = (z[0] / norm, z[1] / norm, z[2] / norm)
    if "ik_start" in raw:
        kwargs["ik_start"] = _numbers(w, "program.ik_start", raw["ik_start"])
    if "stations" in raw:
        items = raw["stations"]
        if not (isinstance(items, list) and len(items) >= 1):
            raise w.error("program.stations", items, "a list of station tables")
        kwargs["stations"] = tuple(
            _station(w, f"program.stations[{i}]", s, approach, dwell) for i, s in enumerate(items)
        )
    else:
        items = raw["waypoints"]
        if not (isinstance(items, list) and len(items) >= 2):
            raise w.error("program.waypoints", items, "a list of at least 2 waypoint tables")
        kwargs["waypoints"] = tuple(
            _waypoint(w, f"program.waypoints[{i}]", p) for i, p in enumerate(items)
        )
    return ProgramSpec(**kwargs)


def _station(w: Where, key: str, raw: Any, approach: float, dwell: float) -> Station:
    if not isinstance(raw, Mapping):
        raise w.error(key, raw, "a table {frame = ...} or {position_m = [x, y, z]}")
    _known(w, key, raw, _STATION)
    if ("frame" in raw) == ("position_m" in raw):
        raise w.error(key, dict(raw), "either frame or position_m")
    frame = raw.get("frame")
    position: tuple[float, float, float] | None = None
    if frame is not None:
        if not (isinstance(frame, str) and frame):
            raise w.error(f"{key}.frame", frame, "the name of a frame of the fixtures URDF")
    else:
        position = _xyz(w, f"{key}.position_m", raw["position_m"])
    return Station(
        name=frame if frame is not None else key,
        frame=frame,
        position_m=position,
        approach_m=_number(w, f"{key}.approach_m", raw.get("approach_m", approach), lo=0.0),
        dwell_s=_number(w, f"{key}.dwell_s", raw.get("dwell_s", dwell), lo=0.0),
    )


def _waypoint(w: Where, key: str, raw: Any) -> Waypoint:
    if not isinstance(raw, Mapping):
        raise w.error(key, raw, "a table {q = [...], dwell_s = ...}")
    _known(w, key, raw, _WAYPOINT)
    if "q" not in raw:
        raise w.error(f"{key}.q", "(missing)", "joint positions [rad | m], one per joint")
    return Waypoint(
        q=_numbers(w, f"{key}.q", raw["q"]),
        dwell_s=_number(w, f"{key}.dwell_s", raw.get("dwell_s", 0.0), lo=0.0),
    )


def _layouts(w: Where, raw: Any) -> dict[str, Layout]:
    if not isinstance(raw, Mapping):
        raise w.error("layouts", raw, "tables [layouts.<name>]")
    out: dict[str, Layout] = {}
    for name, table in {"default": {}, **raw}.items():
        key = f"layouts.{name}"
        if not isinstance(table, Mapping):
            raise w.error(key, table, "a table {mounts = [...], extra = [...]}")
        _known(w, f"[{key}]", table, _LAYOUT)
        mounts = table.get("mounts")
        if mounts is not None and not (
            isinstance(mounts, list) and all(isinstance(m, str) for m in mounts)
        ):
            raise w.error(f"{key}.mounts", mounts, "a list of mounted sensor names")
        extra = table.get("extra", [])
        if not isinstance(extra, list):
            raise w.error(f"{key}.extra", extra, "a list of sensor tables")
        out[name] = Layout(
            name=name,
            mounts=None if mounts is None else tuple(mounts),
            extra=tuple(_mount(w, f"{key}.extra[{i}]", e) for i, e in enumerate(extra)),
        )
    return out


def _mount(w: Where, key: str, raw: Any) -> SensorMount:
    if not isinstance(raw, Mapping):
        raise w.error(key, raw, "a table {name, kind, position_m, yaw_deg, pitch_deg}")
    _known(w, key, raw, _EXTRA)
    kind = raw.get("kind")
    if kind not in SENSOR_KINDS:
        raise w.error(f"{key}.kind", kind, f"one of {sorted(SENSOR_KINDS)}")
    settings = raw.get("settings", {})
    if not isinstance(settings, Mapping):
        raise w.error(f"{key}.settings", settings, "a table of the kind's settings")
    try:
        return SensorMount(
            name=str(raw.get("name", "")),
            kind=kind,
            position_m=_xyz(w, f"{key}.position_m", raw.get("position_m")),
            yaw_deg=_number(w, f"{key}.yaw_deg", raw.get("yaw_deg", 0.0)),
            pitch_deg=_number(w, f"{key}.pitch_deg", raw.get("pitch_deg", 0.0)),
            settings=dict(settings),
        )
    except CellError as exc:
        raise w.problem(key, str(exc)) from None


# ----------------------------------------------------------------------------- values


def _known(w: Where, table: str, raw: Mapping[str, Any], valid: tuple[str, ...]) -> None:
    unknown = sorted(set(raw) - set(valid))
    if unknown:
        raise w.unknown(table, unknown, list(valid))


def _file(w: Where, key: str, v: Any, base: Path) -> Path:
    """A file relative to the cell file, else one shipped in ``urdf/``."""
    if not (isinstance(v, str) and v):
        raise w.error(key, v, "a file path (relative to the cell file) or a shipped name")
    p = Path(v)
    local = p if p.is_absolute() else base / p
    if local.is_file():
        return local.resolve()
    try:
        return asset_path(v)
    except CellError:
        pass
    raise w.error(key, v, f"an existing file (looked for {str(local)!r} and urdf/{v})")


def _number(
    w: Where,
    key: str,
    v: Any,
    *,
    lo: float | None = None,
    hi: float | None = None,
    open_lo: bool = False,
) -> float:
    ok = not isinstance(v, bool) and isinstance(v, int | float) and math.isfinite(v)
    if ok and lo is not None and (v < lo or (open_lo and v == lo)):
        ok = False
    if ok and hi is not None and v > hi:
        ok = False
    if not ok:
        rng = ""
        if lo is not None:
            rng = f" {'>' if open_lo else '>='} {lo:g}"
        if hi is not None:
            rng += f"{' and' if rng else ''} <= {hi:g}"
        raise w.error(key, v, f"a finite number{rng}")
    return float(v)


def _xyz(w: Where, key: str, v: Any) -> tuple[float, float, float]:
    x, y, z = _vector(w, key, v, 3)
    return x, y, z


def _numbers(w: Where, key: str, v: Any) -> tuple[float, ...]:
    if not (isinstance(v, list | tuple) and v):
        raise w.error(key, v, "a list of numbers")
    return tuple(_number(w, key, x) for x in v)


def _vector(w: Where, key: str, v: Any, n: int) -> tuple[float, ...]:
    if not (isinstance(v, list | tuple) and len(v) == n):
        raise w.error(key, v, f"a list of {n} numbers")
    return tuple(_number(w, key, x) for x in v)


def _reduce(cell: CellSpec) -> tuple[Callable[..., CellSpec], tuple[str]]:
    """A cell pickles as its name or file: the receiving process reads it (once) itself."""
    return load_cell, (cell.name if cell.builtin else str(cell.source),)


copyreg.pickle(CellSpec, _reduce)

__all__ = ["BUILTIN_CELLS", "CellFileError", "cell_names", "load_cell"]
