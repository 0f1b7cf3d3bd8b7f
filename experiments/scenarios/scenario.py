"""Scenarios as data: who is in the cell and what they do, which sensors, how fast the robot runs.

A scenario is a TOML table (a file given by path, or one of the built-in library in
``experiments/scenarios/library/``, by name) validated into a frozen :class:`Scenario`:

* ``name``, ``description``, ``expect`` (what each safeguard is expected to do),
  ``assumptions`` (empty when the worker stays within the safeguards' design assumptions; else
  why not, e.g. running faster than ISO 13855's walking speed);
* ``duration_s``, ``physics_hz``, ``safety_hz``, ``trace_hz``;
* ``cell``: the cell it runs in (a built-in name, ``scara`` by default, or a cell file relative
  to the scenario file; :mod:`fenceless.cell.cellfile`); a command's ``--cell`` or ``--cells``
  overrides it;
* ``[cells.<name>]``: what differs in the cell called ``<name>``: its own ``worker`` /
  ``workers`` (their positions are the cell's), ``resets``, ``layout``, ``faults``,
  ``duration_s``, ``description``, ``expect``, ``assumptions`` (each replaces the scenario's);
  a cell without a section runs the scenario as written;
* ``layout``: a named sensor layout of the cell (its file's ``[layouts]``; the built-in cells
  have ``default``, ``scanners_only``, ``ultrasonic_only``, ``paper_pair``) or a table
  ``{base = "default", sensors = [...], extra = [{name, kind, position, yaw_deg, pitch_deg,
  settings}]}``;
* ``program_speed``: share of the catalogue joint speeds the robot's program runs at (default:
  the cell's ``[program] speed``, 0.5 for the built-in cells);
* ``faults``: sensor faults to inject, ``[{kind, sensors, start_s, end_s, value, hidden,
  position, size, self_test}]`` (:mod:`fenceless.cell.sensors.faults`: ``noise``, ``dropout``,
  ``stuck``, ``blind``, ``latency``, ``dies``, ``occluder``; ``sensors`` a list of names,
  ``kind:<kind>`` or ``*``);
* ``resets``: times [s] of a manual reset (a person outside the hazard zone presses the reset
  button; it releases a safeguard that holds the robot for a person it lost from view);
* ``[worker]`` or ``[[workers]]``: each with a ``model``
  (``fenceless.cell.people.motion.MOTION_MODELS``), that model's parameters, and optional ``reaches
  = [{side, target, start_s, end_s, hand_speed_mps}]`` (``side``: ``left`` or ``right``; ``target``
  [x, y, z] in the world).

SI units, positions in the world frame (each coordinate within +-10 m). Unknown keys are errors;
an error names the scenario, its file, the field, the bad value and what was expected.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from fenceless.cell.cellfile import CellSpec, load_cell
from fenceless.cell.errors import CellError
from fenceless.cell.people.motion import MOTION_MODELS
from fenceless.cell.robot.program import VELOCITY_SCALE
from fenceless.cell.sensors.faults import FAULT_KINDS, FaultSpec
from fenceless.cell.sensors.kinds import SENSOR_KINDS
from fenceless.cell.sensors.layout import Layout, SensorMount, default_layout
from fenceless.experiments.errors import ScenarioError
from fenceless.experiments.scenarios.fields import Where, model_params, number, point, text

MAX_DURATION_S = 3600.0
"""Longest episode [s] (an hour of simulated time; longer runs are refused)."""

MAX_PHYSICS_HZ = 10_000.0
"""Highest physics rate [Hz]."""

REACH_SIDES = ("left", "right")

_TOP_KEYS = (
    "name",
    "description",
    "expect",
    "assumptions",
    "duration_s",
    "physics_hz",
    "safety_hz",
    "trace_hz",
    "layout",
    "program_speed",
    "resets",
    "faults",
    "worker",
    "workers",
    "cell",
    "cells",
)
_CELL_KEYS = (
    "worker",
    "workers",
    "resets",
    "layout",
    "faults",
    "duration_s",
    "description",
    "expect",
    "assumptions",
)
"""What a ``[cells.<name>]`` section may replace."""
_REACH_KEYS = ("side", "target", "start_s", "end_s", "hand_speed_mps")
_LAYOUT_KEYS = ("base", "sensors", "extra")
_EXTRA_KEYS = ("name", "kind", "position", "yaw_deg", "pitch_deg", "settings")


@dataclass(frozen=True)
class ReachSpec:
    """One reach of a worker (see :class:`fenceless.cell.people.reach.Reach`).

    Attributes:
        side: ``left`` or ``right``.
        target: fingertip goal in the world [m], (x, y, z).
        start_s: when the hand leaves the hanging pose [s].
        end_s: when it starts retracting [s].
        hand_speed_mps: fingertip speed [m/s] (ISO 13855: 2.0).
    """

    side: str
    target: tuple[float, float, float]
    start_s: float
    end_s: float
    hand_speed_mps: float = 2.0


@dataclass(frozen=True)
class WorkerSpec:
    """What one worker does.

    Attributes:
        model: a registered motion model (``fenceless.cell.people.motion.MOTION_MODELS``).
        params: the model's parameters (SI units; positions [m] in the world frame).
        reaches: the worker's reaches.
    """

    model: str
    params: Mapping[str, Any] = field(default_factory=dict)
    reaches: tuple[ReachSpec, ...] = ()


@dataclass(frozen=True)
class Scenario:
    """One scenario (see the module docstring for the fields).

    Attributes:
        workers: the people in the cell (at least one; ``absent`` for nobody).
        source: where the scenario came from (``"built-in"`` or the TOML file's path).
        cell: the cell it runs in (its positions and layout are that cell's).
    """

    name: str
    description: str
    workers: tuple[WorkerSpec, ...]
    duration_s: float = 30.0
    physics_hz: float = 1000.0
    safety_hz: float = 100.0
    trace_hz: float = 50.0
    expect: str = ""
    assumptions: str = ""
    layout: Layout = field(default_factory=default_layout)
    program_speed: float = VELOCITY_SCALE
    resets: tuple[float, ...] = ()
    faults: tuple[FaultSpec, ...] = ()
    source: str = "built-in"
    cell: CellSpec = field(default_factory=load_cell)

    def __post_init__(self) -> None:
        w = Where(self.name, self.source)
        number(w, "duration_s", self.duration_s, positive=True)
        if self.duration_s > MAX_DURATION_S:
            raise w.error("duration_s", self.duration_s, f"at most {MAX_DURATION_S:g} s")
        for key in ("physics_hz", "safety_hz", "trace_hz"):
            number(w, key, getattr(self, key), positive=True)
        if self.physics_hz > MAX_PHYSICS_HZ or 1.0 / self.physics_hz > 0.1:
            raise w.error(
                "physics_hz", self.physics_hz, f"in [10, {MAX_PHYSICS_HZ:g}] Hz (a step <= 0.1 s)"
            )
        if self.safety_hz > self.physics_hz:
            raise w.error("safety_hz", self.safety_hz, f"<= physics_hz = {self.physics_hz}")
        if self.trace_hz > self.physics_hz:
            raise w.error("trace_hz", self.trace_hz, f"<= physics_hz = {self.physics_hz}")
        for key in ("safety_hz", "trace_hz"):
            # The loop runs the safeguard and the trace every k-th physics step.
            ratio = self.physics_hz / getattr(self, key)
            if abs(ratio - round(ratio)) > 1e-9 * ratio:
                raise w.error(
                    key,
                    getattr(self, key),
                    f"a divisor of physics_hz = {self.physics_hz:g} (a whole number of steps, "
                    f"e.g. {self.physics_hz / max(1, math.floor(ratio)):g})",
                )
        number(w, "program_speed", self.program_speed, positive=True)
        if self.program_speed > 1.0:
            raise w.error("program_speed", self.program_speed, "in (0, 1]")
        if not self.workers:
            raise w.error("workers", [], "at least one worker (model 'absent' for nobody)")

    @property
    def worker(self) -> WorkerSpec:
        """The first worker."""
        return self.workers[0]


def _reach(w: Where, key: str, raw: Any) -> ReachSpec:
    if not isinstance(raw, Mapping):
        raise w.error(key, raw, "a table {side, target, start_s, end_s}")
    unknown = sorted(set(raw) - set(_REACH_KEYS))
    if unknown:
        raise w.unknown(key, unknown, list(_REACH_KEYS))
    for k in ("target", "start_s", "end_s"):
        if k not in raw:
            raise w.error(f"{key}.{k}", "(missing)", "a value")
    start = number(w, f"{key}.start_s", raw["start_s"])
    end = number(w, f"{key}.end_s", raw["end_s"])
    if end < start:
        raise w.error(f"{key}.end_s", end, f">= start_s = {start}")
    target = point(w, f"{key}.target", raw["target"], dims=3)
    return ReachSpec(
        side=text(w, f"{key}.side", raw.get("side", "right"), REACH_SIDES),
        target=(target[0], target[1], target[2]),
        start_s=start,
        end_s=end,
        hand_speed_mps=number(
            w, f"{key}.hand_speed_mps", raw.get("hand_speed_mps", 2.0), positive=True
        ),
    )


def _worker(w: Where, key: str, raw: Any, base_dir: Path | None) -> WorkerSpec:
    if not isinstance(raw, Mapping):
        raise w.error(key, raw, "a table with a model")
    model = raw.get("model")
    if model not in MOTION_MODELS:
        raise w.error(f"{key}.model", model, f"one of {sorted(MOTION_MODELS)}")
    fields = MOTION_MODELS[model].params
    unknown = sorted(set(raw) - set(fields) - {"model", "reaches"})
    if unknown:
        raise w.unknown(f"{key} (model {model!r})", unknown, sorted([*fields, "reaches"]))
    reaches = raw.get("reaches", [])
    if not isinstance(reaches, list):
        raise w.error(f"{key}.reaches", reaches, "a list of reach tables")
    return WorkerSpec(
        model=model,
        params=model_params(w, key, model, raw, base_dir),
        reaches=tuple(_reach(w, f"{key}.reaches[{i}]", r) for i, r in enumerate(reaches)),
    )


_FAULT_KEYS = (
    "kind",
    "sensors",
    "start_s",
    "end_s",
    "value",
    "hidden",
    "position",
    "size",
    "self_test",
)


def faults_from(w: Where, key: str, raw: Any) -> tuple[FaultSpec, ...]:
    """A list of fault tables as :class:`fenceless.cell.sensors.faults.FaultSpec` (one-line
    errors)."""
    if not isinstance(raw, list):
        raise w.error(key, raw, "a list of fault tables {kind, sensors, start_s, ...}")
    out = []
    for i, f in enumerate(raw):
        k = f"{key}[{i}]"
        if not isinstance(f, Mapping):
            raise w.error(k, f, "a table {kind, sensors, start_s, end_s, value}")
        unknown = sorted(set(f) - set(_FAULT_KEYS))
        if unknown:
            raise w.unknown(k, unknown, list(_FAULT_KEYS))
        sensors = f.get("sensors", ["*"])
        if isinstance(sensors, str):
            sensors = [sensors]
        if not (isinstance(sensors, list) and all(isinstance(x, str) for x in sensors)):
            raise w.error(f"{k}.sensors", sensors, "a sensor name, kind:<kind>, * or a list")
        args: dict[str, Any] = {
            "kind": text(w, f"{k}.kind", f.get("kind"), FAULT_KINDS),
            "sensors": tuple(sensors),
            "start_s": number(w, f"{k}.start_s", f.get("start_s", 0.0), nonneg=True),
        }
        if "end_s" in f:
            args["end_s"] = number(w, f"{k}.end_s", f["end_s"], positive=True)
        if "value" in f:
            args["value"] = number(w, f"{k}.value", f["value"], positive=True)
        for flag in ("hidden", "self_test"):
            if flag in f:
                if not isinstance(f[flag], bool):
                    raise w.error(f"{k}.{flag}", f[flag], "true or false")
                args[flag] = f[flag]
        for name in ("position", "size"):
            if name in f:
                args[name] = point(w, f"{k}.{name}", f[name], dims=3)
        try:
            out.append(FaultSpec(**args))
        except CellError as exc:
            raise w.error(k, dict(f), str(exc)) from None
    return tuple(out)


def _layout(w: Where, raw: Any, layouts: Mapping[str, Layout], cell: str) -> Layout:
    valid = f"one of cell {cell!r}'s layouts {sorted(layouts)} or a layout table"
    if isinstance(raw, str):
        if raw not in layouts:
            raise w.error("layout", raw, valid)
        return layouts[raw]
    if not isinstance(raw, Mapping):
        raise w.error("layout", raw, valid)
    unknown = sorted(set(raw) - set(_LAYOUT_KEYS))
    if unknown:
        raise w.unknown("layout", unknown, list(_LAYOUT_KEYS))
    base = layouts[text(w, "layout.base", raw.get("base", "default"), tuple(sorted(layouts)))]
    mounts = base.mounts
    extra = list(base.extra)  # the base's own explicit sensors (default: scanner_2)
    if "sensors" in raw:
        s = raw["sensors"]
        if not (isinstance(s, list) and all(isinstance(n, str) for n in s)):
            raise w.error("layout.sensors", s, "a list of mounted sensor names")
        extra = [m for m in base.extra if m.name in s]
        mounts = tuple(n for n in s if n not in {m.name for m in base.extra})
    for i, e in enumerate(raw.get("extra", [])):
        key = f"layout.extra[{i}]"
        if not isinstance(e, Mapping):
            raise w.error(key, e, "a table {name, kind, position, yaw_deg, pitch_deg}")
        unknown = sorted(set(e) - set(_EXTRA_KEYS))
        if unknown:
            raise w.unknown(key, unknown, list(_EXTRA_KEYS))
        settings = e.get("settings", {})
        if not isinstance(settings, Mapping):
            raise w.error(f"{key}.settings", settings, "a table of the kind's settings")
        pos = point(w, f"{key}.position", e.get("position"), dims=3)
        extra.append(
            SensorMount(
                name=text(w, f"{key}.name", e.get("name")),
                kind=text(w, f"{key}.kind", e.get("kind"), tuple(sorted(SENSOR_KINDS))),
                position_m=(pos[0], pos[1], pos[2]),
                yaw_deg=number(w, f"{key}.yaw_deg", e.get("yaw_deg", 0.0)),
                pitch_deg=number(w, f"{key}.pitch_deg", e.get("pitch_deg", 0.0)),
                settings=dict(settings),
            )
        )
    return Layout(name="custom", mounts=mounts, extra=tuple(extra))


def scenario_cell(
    raw: Mapping[str, Any], base_dir: Path | None, source: str, name: str
) -> CellSpec:
    """The cell a scenario names (its ``cell`` key: a built-in name or a file relative to the
    scenario file), or the default cell."""
    value = raw.get("cell")
    if value is None:
        return load_cell()
    w = Where(str(raw.get("name", name)), source)
    if not isinstance(value, str) or not value:
        raise w.error("cell", value, "a built-in cell name or a cell .toml file")
    from fenceless.cell.cellfile import BUILTIN_CELLS

    if value in BUILTIN_CELLS:
        return load_cell(value)
    p = Path(value)
    if base_dir is not None and not p.is_absolute():
        p = base_dir / p
    try:
        return load_cell(p)
    except CellError as exc:
        raise w.error("cell", value, f"a built-in cell or a cell file ({exc})") from None


def _for_cell(w: Where, raw: Mapping[str, Any], cell: CellSpec) -> dict[str, Any]:
    """``raw`` with the ``[cells.<cell>]`` section's replacements applied."""
    cells = raw.get("cells", {})
    if not isinstance(cells, Mapping) or not all(isinstance(v, Mapping) for v in cells.values()):
        raise w.error("cells", cells, "tables [cells.<cell name>]")
    out = {k: v for k, v in raw.items() if k not in ("cells", "cell")}
    section = cells.get(cell.name)
    if section is None:
        return out
    unknown = sorted(set(section) - set(_CELL_KEYS))
    if unknown:
        raise w.unknown(f"[cells.{cell.name}]", unknown, list(_CELL_KEYS))
    if "worker" in section or "workers" in section:
        out.pop("worker", None)
        out.pop("workers", None)
    out.update(section)
    return out


def scenario_from_mapping(
    name: str,
    raw: Mapping[str, Any],
    base_dir: Path | None = None,
    source: str = "built-in",
    cell: CellSpec | None = None,
) -> Scenario:
    """Validate a scenario mapping (a parsed TOML table) into a :class:`Scenario` in ``cell``
    (None: the cell the scenario names, else the default)."""
    w = Where(str(raw.get("name", name)), source)
    unknown = sorted(set(raw) - set(_TOP_KEYS))
    if unknown:
        raise w.unknown("the scenario", unknown, sorted(_TOP_KEYS))
    cell = cell if cell is not None else scenario_cell(raw, base_dir, source, name)
    raw = _for_cell(w, raw, cell)
    if ("worker" in raw) == ("workers" in raw):
        raise w.error("worker/workers", "(both or neither)", "a [worker] table or [[workers]]")
    workers: tuple[WorkerSpec, ...]
    if "worker" in raw:
        workers = (_worker(w, "worker", raw["worker"], base_dir),)
    else:
        items = raw["workers"]
        if not isinstance(items, list) or not items:
            raise w.error("workers", items, "a non-empty list of worker tables")
        workers = tuple(_worker(w, f"workers[{i}]", r, base_dir) for i, r in enumerate(items))
    kwargs: dict[str, Any] = {}
    for key in ("duration_s", "physics_hz", "safety_hz", "trace_hz", "program_speed"):
        if key in raw:
            kwargs[key] = number(w, key, raw[key])
    for key in ("description", "expect", "assumptions"):
        if key in raw:
            kwargs[key] = text(w, key, raw[key])
    kwargs.setdefault("program_speed", cell.program.speed)
    resets = raw.get("resets", [])
    if not isinstance(resets, list):
        raise w.error("resets", resets, "a list of times [s]")
    return Scenario(
        name=w.name,
        workers=workers,
        faults=faults_from(w, "faults", raw.get("faults", [])),
        layout=_layout(w, raw.get("layout", "default"), cell.layouts, cell.name),
        cell=cell,
        resets=tuple(
            sorted(number(w, f"resets[{i}]", r, nonneg=True) for i, r in enumerate(resets))
        ),
        source=source,
        **{"description": "", **kwargs},
    )


def _library() -> dict[str, tuple[dict[str, Any], str]]:
    out: dict[str, tuple[dict[str, Any], str]] = {}
    folder = resources.files("fenceless.experiments.scenarios") / "library"
    for entry in sorted(folder.iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            raw = tomllib.loads(entry.read_text(encoding="utf-8"))
            out[entry.name.removesuffix(".toml")] = (raw, str(entry))
    return out


_LIBRARY = _library()

BUILTIN: dict[str, dict[str, Any]] = {name: raw for name, (raw, _) in _LIBRARY.items()}
"""The built-in scenario library (``experiments/scenarios/library/*.toml``) as raw tables, by
name."""

DEFAULT_SET = tuple(BUILTIN)
"""The scenarios ``fenceless compare`` runs by default: the whole library."""


def load_scenario(name_or_path: str, cell: CellSpec | str | Path | None = None) -> Scenario:
    """A built-in scenario by name, or a scenario TOML file by path, in ``cell`` (a
    :class:`CellSpec`, a built-in cell's name or a cell file; None: the cell the scenario
    names, else the default ``scara``).

    Raises:
        ScenarioError: unknown name (with the valid choices), missing/malformed file, bad field.
        CellError: a bad cell (naming its file and field).
    """
    spec = cell if isinstance(cell, CellSpec) or cell is None else load_cell(cell)
    if name_or_path in _LIBRARY:
        raw, path = _LIBRARY[name_or_path]
        return scenario_from_mapping(name_or_path, raw, base_dir=Path(path).parent, cell=spec)
    p = Path(name_or_path)
    try:
        exists = p.exists()
    except (OSError, ValueError):  # a name too long for the file system, a NUL byte
        exists = False
    if p.suffix == ".toml" or exists:
        if not exists or not p.is_file():
            problem = "is a directory" if exists and p.is_dir() else "does not exist"
            raise ScenarioError(f"scenario file {str(p)!r} {problem}; expected a .toml file")
        try:
            raw = tomllib.loads(p.read_text(encoding="utf-8"))
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise ScenarioError(f"scenario file {str(p)!r} is not valid TOML: {exc}") from None
        except OSError as exc:
            raise ScenarioError(
                f"scenario file {str(p)!r} cannot be read: {exc.strerror or exc}"
            ) from None
        return scenario_from_mapping(p.stem, raw, base_dir=p.parent, source=str(p), cell=spec)
    raise ScenarioError(
        f"unknown scenario {name_or_path!r}; valid choices: {sorted(BUILTIN)} or a .toml file"
    )
