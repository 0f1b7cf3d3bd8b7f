"""Scenarios: the cell layout is fixed by the URDFs; a scenario says what the worker does.

A scenario is a plain mapping (a built-in below, or a TOML file given by path) validated into a
frozen :class:`Scenario`. The worker's fields are checked against the parameters its motion
model registers (:mod:`cell.motion`). Errors name the scenario, the field, the value and what
was expected.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cell.motion import MOTION_MODELS
from experiments.errors import ScenarioError


@dataclass(frozen=True)
class WorkerSpec:
    """What the worker does.

    Attributes:
        model: a registered motion model (``cell.motion.MOTION_MODELS``).
        params: the model's parameters (SI units; positions [m] in the world frame).
    """

    model: str
    params: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Scenario:
    """One scenario.

    Attributes:
        name: scenario name.
        description: one sentence.
        worker: the worker's motion.
        duration_s: default episode length [s].
        physics_hz: physics rate [Hz].
        safety_hz: safety cycle rate [Hz] (at most the physics rate).
        trace_hz: trace sampling rate [Hz].
        expect: documented expectation (e.g. "contact under none"), informative only.
        source: where the scenario came from ("built-in" or the TOML file's path).
    """

    name: str
    description: str
    worker: WorkerSpec
    duration_s: float = 30.0
    physics_hz: float = 1000.0
    safety_hz: float = 100.0
    trace_hz: float = 50.0
    expect: str = ""
    source: str = "built-in"

    def __post_init__(self) -> None:
        for key in ("duration_s", "physics_hz", "safety_hz", "trace_hz"):
            v = getattr(self, key)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ScenarioError(f"scenario {self.name!r}: {key} = {v!r}, expected a number > 0")
        if self.safety_hz > self.physics_hz:
            raise ScenarioError(
                f"scenario {self.name!r}: safety_hz = {self.safety_hz} exceeds physics_hz = "
                f"{self.physics_hz}; expected safety_hz <= physics_hz"
            )


BUILTIN: dict[str, dict[str, Any]] = {
    "default": {
        "description": "A worker walks from the aisle to the left feeder, into the arm's sweep, "
        "waits, walks back, and repeats.",
        "expect": "contact under none; no moving contact under zones, ssm, predictive",
        "worker": {
            "model": "approach_retreat",
            "start": [1.0, 2.6],
            "target": [0.15, 0.62],
            "speed": 1.0,
            "dwell_s": 4.0,
            "start_time": 2.0,
            "repeat": 4,
            "rest_s": 1.0,
        },
    },
    "outside": {
        "description": "A worker walks back and forth along the aisle, always outside the "
        "robot's envelope and outside the protective fields.",
        "expect": "override stays 1 for ssm and predictive; no contact under any safeguard",
        "worker": {
            "model": "waypoints",
            "points": [[-2.6, 3.3], [2.0, 3.3], [-2.6, 3.3]],
            "speeds": [1.2, 1.2],
            "start_time": 0.0,
        },
    },
    "crossing_far": {
        "description": "A worker crosses behind the robot, through the zones' protective field "
        "but far from the arm, which works on the table side.",
        "expect": "zones stops; predictive does not stop (predicted paths do not meet)",
        "worker": {
            "model": "crossing",
            "start": [-1.25, -2.6],
            "end": [-1.25, 2.6],
            "speed": 1.0,
            "start_time": 2.0,
        },
    },
    "random_walk": {
        "description": "A worker wanders at random around the cell (seeded).",
        "expect": "a mixed benchmark case",
        "worker": {
            "model": "random_walk",
            "start": [-1.5, 0.0],
            "bounds_min": [-2.5, -2.5],
            "bounds_max": [1.5, 2.5],
            "max_speed": 1.6,
            "speed_std": 0.8,
            # The walker cannot walk through the fixtures: discs around the pedestal (with its
            # scanners), the two feeders and the table, grown by the body's half-width.
            "keep_out": [
                [0.0, 0.0, 0.55],
                [0.05, 0.48, 0.3],
                [0.05, -0.48, 0.3],
                [0.55, 0.25, 0.5],
                [0.55, -0.25, 0.5],
            ],
        },
    },
    "empty": {
        "description": "Nobody in the cell.",
        "expect": "productivity equals nominal under every safeguard",
        "worker": {"model": "absent"},
    },
}


def _as_float(name: str, key: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise ScenarioError(f"scenario {name!r}: {key} = {v!r}, expected a finite number")
    return float(v)


def _as_xy(name: str, key: str, v: Any) -> tuple[float, float]:
    if not (isinstance(v, list | tuple) and len(v) == 2):
        raise ScenarioError(f"scenario {name!r}: {key} = {v!r}, expected [x, y] in metres")
    return (_as_float(name, key, v[0]), _as_float(name, key, v[1]))


def _check_worker(name: str, raw: Any, base_dir: Path | None) -> WorkerSpec:
    if not isinstance(raw, Mapping):
        raise ScenarioError(f"scenario {name!r}: worker = {raw!r}, expected a table")
    model = raw.get("model")
    if model not in MOTION_MODELS:
        raise ScenarioError(
            f"scenario {name!r}: worker.model = {model!r}, expected one of {sorted(MOTION_MODELS)}"
        )
    fields = MOTION_MODELS[model].params
    unknown = sorted(set(raw) - set(fields) - {"model"})
    if unknown:
        raise ScenarioError(
            f"scenario {name!r}: unknown worker fields {unknown} for model {model!r}; "
            f"valid fields: {sorted(fields)}"
        )
    params: dict[str, Any] = {}
    for key, param in fields.items():
        full = f"worker.{key}"
        kind = param.kind
        if key not in raw:
            if not param.required:
                params[key] = param.default
                continue
            raise ScenarioError(f"scenario {name!r}: missing field {full} for model {model!r}")
        v = raw[key]
        if kind == "float":
            params[key] = _as_float(name, full, v)
        elif kind == "xy":
            params[key] = _as_xy(name, full, v)
        elif kind == "xy_list":
            if not (isinstance(v, list) and len(v) >= 2):
                raise ScenarioError(f"scenario {name!r}: {full} = {v!r}, expected >= 2 [x, y]")
            params[key] = tuple(_as_xy(name, f"{full}[{i}]", p) for i, p in enumerate(v))
        elif kind == "float_list":
            if not isinstance(v, list):
                raise ScenarioError(f"scenario {name!r}: {full} = {v!r}, expected a list")
            params[key] = tuple(_as_float(name, f"{full}[{i}]", x) for i, x in enumerate(v))
        elif kind == "disc_list":
            if not isinstance(v, list) or not all(isinstance(d, list) and len(d) == 3 for d in v):
                raise ScenarioError(
                    f"scenario {name!r}: {full} = {v!r}, expected a list of [x, y, radius]"
                )
            params[key] = tuple(
                tuple(_as_float(name, f"{full}[{i}]", x) for x in d) for i, d in enumerate(v)
            )
        elif kind == "int":
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ScenarioError(f"scenario {name!r}: {full} = {v!r}, expected an integer >= 1")
            params[key] = v
        elif kind == "path":
            p = Path(str(v))
            if base_dir is not None and not p.is_absolute():
                p = base_dir / p
            params[key] = p
    return WorkerSpec(model=model, params=params)


def scenario_from_mapping(
    name: str, raw: Mapping[str, Any], base_dir: Path | None = None, source: str = "built-in"
) -> Scenario:
    """Validate a scenario mapping (built-in or parsed TOML) into a :class:`Scenario`."""
    allowed = {
        "name",
        "description",
        "worker",
        "duration_s",
        "physics_hz",
        "safety_hz",
        "trace_hz",
        "expect",
    }
    unknown = sorted(set(raw) - allowed)
    if unknown:
        raise ScenarioError(
            f"scenario {name!r}: unknown fields {unknown}; valid fields: {sorted(allowed)}"
        )
    if "worker" not in raw:
        raise ScenarioError(f"scenario {name!r}: missing table [worker]")
    kwargs: dict[str, Any] = {}
    for key in ("duration_s", "physics_hz", "safety_hz", "trace_hz"):
        if key in raw:
            kwargs[key] = _as_float(name, key, raw[key])
    return Scenario(
        name=str(raw.get("name", name)),
        description=str(raw.get("description", "")),
        worker=_check_worker(name, raw["worker"], base_dir),
        expect=str(raw.get("expect", "")),
        source=source,
        **kwargs,
    )


def load_scenario(name_or_path: str) -> Scenario:
    """A built-in scenario by name, or a scenario TOML file by path.

    Raises:
        ScenarioError: unknown name (with the valid choices), missing/malformed file, bad field.
    """
    if name_or_path in BUILTIN:
        return scenario_from_mapping(name_or_path, BUILTIN[name_or_path])
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists():
        if not p.is_file():
            raise ScenarioError(f"scenario file {str(p)!r} does not exist")
        try:
            raw = tomllib.loads(p.read_text())
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise ScenarioError(f"scenario file {str(p)!r} is not valid TOML: {exc}") from None
        return scenario_from_mapping(
            str(raw.get("name", p.stem)), raw, base_dir=p.parent, source=str(p)
        )
    raise ScenarioError(
        f"unknown scenario {name_or_path!r}; valid choices: {sorted(BUILTIN)} or a .toml file"
    )
