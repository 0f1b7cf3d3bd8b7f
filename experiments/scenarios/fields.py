"""Checks of scenario fields: one message style (scenario, field, value, what was expected).

Used by :mod:`fenceless.experiments.scenarios.scenario` to turn a parsed TOML table into validated
values; every function raises :class:`~fenceless.experiments.errors.ScenarioError` naming the
scenario (and its file), the field, the bad value and what was expected.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from fenceless.cell.people.motion import MOTION_MODELS, Param
from fenceless.cell.people.motion.track import TRACK_BOUND_M
from fenceless.experiments.errors import ScenarioError

POSITION_BOUND_M = TRACK_BOUND_M
"""Largest ``|coordinate|`` of a scenario position [m] (a worker's point, a reach target, a sensor
mount): the cell's surroundings, as for a CSV track."""


class Where:
    """The scenario (or other named table) a value belongs to, for messages:
    ``scenario 'name' (source)``; ``what`` replaces ``scenario`` (e.g. ``fault set``)."""

    def __init__(self, name: str, source: str, what: str = "scenario") -> None:
        self.name = name
        self.source = source
        self.what = what

    @property
    def where(self) -> str:
        """``scenario 'name'``, with ``(source)`` unless it is built in."""
        where = f"{self.what} {self.name!r}"
        if self.source != "built-in":
            where += f" ({self.source})"
        return where

    def error(self, key: str, value: object, expected: str) -> ScenarioError:
        """A one-line error about field ``key``."""
        return ScenarioError(f"{self.where}: {key} = {value!r}, expected {expected}")

    def unknown(self, table: str, keys: list[str], valid: list[str]) -> ScenarioError:
        """An error about unknown keys of ``table``."""
        return ScenarioError(
            f"{self.where}: unknown fields {keys} in {table}; valid fields: {valid}"
        )


def number(w: Where, key: str, v: Any, *, positive: bool = False, nonneg: bool = False) -> float:
    """A finite number (optionally > 0 or >= 0)."""
    ok = not isinstance(v, bool) and isinstance(v, int | float) and math.isfinite(v)
    if ok and positive and not v > 0:
        ok = False
    if ok and nonneg and not v >= 0:
        ok = False
    if not ok:
        kind = "a finite number" + (" > 0" if positive else " >= 0" if nonneg else "")
        raise w.error(key, v, kind)
    return float(v)


def point(w: Where, key: str, v: Any, dims: int = 2) -> tuple[float, ...]:
    """``[x, y]`` (or ``[x, y, z]``) in metres, each within ``POSITION_BOUND_M`` of the origin."""
    if not (isinstance(v, list | tuple) and len(v) == dims):
        raise w.error(key, v, f"[{', '.join('xyz'[:dims])}] in metres")
    out = tuple(number(w, key, x) for x in v)
    if any(abs(x) > POSITION_BOUND_M for x in out):
        raise w.error(
            key, v, f"coordinates within +-{POSITION_BOUND_M:g} m of the world origin (the cell)"
        )
    return out


def text(w: Where, key: str, v: Any, choices: tuple[str, ...] | None = None) -> str:
    """A string (one of ``choices`` if given)."""
    if not isinstance(v, str) or (choices is not None and v not in choices):
        raise w.error(key, v, f"one of {list(choices)}" if choices else "a string")
    return v


def model_params(
    w: Where, prefix: str, model: str, raw: Mapping[str, Any], base_dir: Path | None
) -> dict[str, Any]:
    """The parameters of motion model ``model`` from ``raw`` (its registered :class:`Param` list).

    Raises:
        ScenarioError: a required parameter missing or a value of the wrong kind.
    """
    out: dict[str, Any] = {}
    for key, param in MOTION_MODELS[model].params.items():
        full = f"{prefix}.{key}"
        if key not in raw:
            if param.required:
                raise w.error(full, "(missing)", f"a value: model {model!r} requires it")
            out[key] = param.default
            continue
        out[key] = _param(w, full, param, raw[key], base_dir)
    return out


def _param(w: Where, full: str, param: Param, v: Any, base_dir: Path | None) -> Any:
    kind = param.kind
    if kind == "float":
        return number(w, full, v)
    if kind == "xy":
        return point(w, full, v)
    if kind == "xy_list":
        if not (isinstance(v, list) and len(v) >= 2):
            raise w.error(full, v, "a list of >= 2 points [x, y]")
        return tuple(point(w, f"{full}[{i}]", p) for i, p in enumerate(v))
    if kind == "float_list":
        if not isinstance(v, list):
            raise w.error(full, v, "a list of numbers")
        return tuple(number(w, f"{full}[{i}]", x) for i, x in enumerate(v))
    if kind == "disc_list":
        if not isinstance(v, list) or not all(isinstance(d, list) and len(d) == 3 for d in v):
            raise w.error(full, v, "a list of discs [x, y, radius]")
        return tuple(tuple(number(w, f"{full}[{i}]", x) for x in d) for i, d in enumerate(v))
    if kind == "int":
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise w.error(full, v, "an integer >= 1")
        return v
    if kind == "path":
        if not isinstance(v, str) or not v:
            raise w.error(full, v, "a file path (relative to the scenario file)")
        p = Path(v)
        if base_dir is not None and not p.is_absolute():
            p = base_dir / p
        return p
    raise AssertionError(f"unhandled parameter kind {kind!r}")  # Param validates kinds
