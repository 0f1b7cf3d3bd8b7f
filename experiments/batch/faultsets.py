"""Fault sets: named groups of injected sensor faults, run across every safeguard of a grid.

A fault set is a name and a tuple of :class:`fenceless.cell.sensors.faults.FaultSpec`. ``fenceless
compare --faults FILE`` (repeatable; ``default`` = the built-in file :data:`DEFAULT_FILE`, shipped
in ``experiments/batch/fault_sets/``) multiplies the grid by the sets of the file. A fault-set file
is TOML::

    [[sets]]
    name = "stuck_far"                      # letters, digits, _ . + - (unique in the grid)
    description = "..."                     # optional
    faults = [                              # the fault tables of a scenario's ``faults``
      { kind = "stuck", sensors = ["scanner_0", "us_4"], start_s = 4.0, value = 5.0 },
    ]

Fault tables are read by :func:`fenceless.experiments.scenarios.scenario.faults_from` (``kind``,
``sensors``, ``start_s``, ``end_s``, ``value``, ``hidden``, ``position``, ``size``,
``self_test``; see
:mod:`fenceless.cell.sensors.faults`) and the set's faults are injected on top of the scenario's
own. The name ``none`` is reserved for the empty set (:data:`NO_FAULTS`): its episodes keep the ids
of a grid without fault sets, so a batch run before fault sets existed resumes. Every error is one
line naming the file, the set, the field and what was expected. Sensor names are checked against
each scenario's layout when the grid is built (:func:`check_against_layouts`).
"""

from __future__ import annotations

import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from fenceless.cell.errors import CellError
from fenceless.cell.sensors.faults import FaultInjector, FaultSpec
from fenceless.experiments.errors import ScenarioError
from fenceless.experiments.scenarios.fields import Where, text
from fenceless.experiments.scenarios.scenario import Scenario, faults_from

NONE_NAME = "none"
"""The name of the empty fault set (the fault-free episodes)."""

DEFAULT_SOURCE = "default"
"""``--faults default``: the built-in fault-set file."""

DEFAULT_FILE = "default.toml"
"""The built-in fault-set file, in the package folder ``experiments/batch/fault_sets``."""

_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]*")
_FILE_KEYS = ("description", "sets")
_SET_KEYS = ("name", "description", "faults")


@dataclass(frozen=True)
class FaultSet:
    """A named group of sensor faults injected together into an episode.

    Attributes:
        name: the set's name (letters, digits, ``_ . + -``; ``none`` only for the empty set).
        faults: the faults (:class:`fenceless.cell.sensors.faults.FaultSpec`), on top of the
        scenario's own.
        description: what the set stands for (not part of the episode's identity).
        source: the file it was read from (``built-in`` for :data:`NO_FAULTS` and code).
    """

    name: str
    faults: tuple[FaultSpec, ...] = ()
    description: str = ""
    source: str = "built-in"

    def __post_init__(self) -> None:
        object.__setattr__(self, "faults", tuple(self.faults))
        if not (isinstance(self.name, str) and _NAME.fullmatch(self.name)):
            raise ScenarioError(
                f"fault set name {self.name!r}, expected letters, digits and _ . + - "
                "(starting with a letter or digit)"
            )
        if not all(isinstance(f, FaultSpec) for f in self.faults):
            raise ScenarioError(f"fault set {self.name!r}: faults must be FaultSpec objects")
        if self.name == NONE_NAME and self.faults:
            raise ScenarioError(
                f"fault set {self.name!r} ({self.source}) has {len(self.faults)} faults; the name "
                f"{NONE_NAME!r} is reserved for the set without faults, expected another name"
            )

    @property
    def is_none(self) -> bool:
        """True for the fault-free set ``none`` (its episodes have the ids of a plain grid)."""
        return self.name == NONE_NAME


NO_FAULTS = FaultSet(NONE_NAME, (), "No injected fault.")
"""The empty fault set: a grid's only set unless fault sets are given."""


def _file_error(source: str, detail: str) -> ScenarioError:
    return ScenarioError(f"fault-set file {source!r}: {detail}")


def fault_sets_from_mapping(raw: Mapping[str, Any], source: str) -> tuple[FaultSet, ...]:
    """The fault sets of a parsed fault-set file (``source`` names it in messages).

    Raises:
        ScenarioError: one line naming the file, the set, the field and what was expected.
    """
    unknown = sorted(set(raw) - set(_FILE_KEYS))
    if unknown:
        raise _file_error(
            source, f"unknown fields {unknown}; valid fields: {list(_FILE_KEYS)} ([[sets]] tables)"
        )
    sets = raw.get("sets")
    if not isinstance(sets, list) or not sets:
        raise _file_error(
            source,
            f"sets = {sets!r}, expected [[sets]] tables, each with a name and faults = [...]",
        )
    out: list[FaultSet] = []
    seen: dict[str, int] = {}
    for i, item in enumerate(sets):
        if not isinstance(item, Mapping):
            raise _file_error(source, f"sets[{i}] = {item!r}, expected a table {{name, faults}}")
        name = item.get("name")
        if not (isinstance(name, str) and _NAME.fullmatch(name)):
            raise _file_error(
                source,
                f"sets[{i}].name = {name if name is not None else '(missing)'!r}, expected a "
                "name of letters, digits and _ . + - (starting with a letter or digit)",
            )
        w = Where(name, source, what="fault set")
        unknown = sorted(set(item) - set(_SET_KEYS))
        if unknown:
            raise w.unknown("the set", unknown, list(_SET_KEYS))
        if name in seen:
            raise w.error("name", name, f"a name not used before (sets[{seen[name]}] has it)")
        seen[name] = i
        if "faults" not in item:
            raise w.error("faults", "(missing)", "a list of fault tables (empty for no fault)")
        faults = faults_from(w, "faults", item["faults"])
        description = text(w, "description", item.get("description", ""))
        if name == NONE_NAME and faults:
            raise w.error(
                "faults",
                f"{len(faults)} faults",
                f"no faults: the name {NONE_NAME!r} is reserved for the fault-free set",
            )
        out.append(FaultSet(name, faults, description, source))
    return tuple(out)


def _default_text() -> tuple[str, str]:
    entry = resources.files("fenceless.experiments.batch") / "fault_sets" / DEFAULT_FILE
    return entry.read_text(encoding="utf-8"), str(entry)


def load_fault_sets(source: str | Path) -> tuple[FaultSet, ...]:
    """The fault sets of a file, or of the built-in file for ``"default"``.

    Raises:
        ScenarioError: a missing or malformed file, a bad set (one line naming the file).
    """
    if str(source) == DEFAULT_SOURCE:
        body, where = _default_text()
    else:
        p = Path(source)
        where = str(p)
        if not p.is_file():
            raise _file_error(
                where, f"does not exist; expected a TOML file of [[sets]] or {DEFAULT_SOURCE!r}"
            )
        try:
            body = p.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise _file_error(where, f"cannot be read: {exc}") from None
    try:
        raw = tomllib.loads(body)
    except tomllib.TOMLDecodeError as exc:
        raise _file_error(where, f"is not valid TOML: {exc}") from None
    return fault_sets_from_mapping(raw, where)


def default_fault_sets() -> tuple[FaultSet, ...]:
    """The built-in fault sets (``--faults default``)."""
    return load_fault_sets(DEFAULT_SOURCE)


def resolve_fault_sets(
    items: Sequence[FaultSet | str | Path] | None,
) -> tuple[FaultSet, ...]:
    """Fault sets from sets, files and ``"default"``, in the order given (None: ``none`` only).

    The same name twice is kept once when both definitions agree (``none`` in two files), and
    refused when they differ.

    Raises:
        ScenarioError: a bad file, or one name with two definitions.
    """
    if items is None:
        return (NO_FAULTS,)
    if isinstance(items, str | Path | FaultSet):
        items = [items]
    out: dict[str, FaultSet] = {}
    for item in items:
        sets = (item,) if isinstance(item, FaultSet) else load_fault_sets(item)
        for fs in sets:
            old = out.get(fs.name)
            if old is None:
                out[fs.name] = fs
            elif old.faults != fs.faults:
                raise ScenarioError(
                    f"fault set {fs.name!r} is defined twice, differently ({old.source} and "
                    f"{fs.source}); expected each name once"
                )
    if not out:
        raise ScenarioError("no fault sets given; expected at least one (e.g. 'default')")
    return tuple(out.values())


def check_against_layouts(scenarios: Sequence[Scenario], fault_sets: Sequence[FaultSet]) -> None:
    """Refuse a fault whose sensors are not in a scenario's layout (before any episode runs).

    Raises:
        ScenarioError: one line naming the set, its file, the scenario and the valid sensors.
    """
    named = [fs for fs in fault_sets if any(f.kind != "occluder" for f in fs.faults)]
    if not named:
        return
    for sc in scenarios:
        try:
            specs = sc.layout.sensors(sc.cell.frames)
        except CellError as exc:
            raise ScenarioError(f"scenario {sc.name!r} ({sc.source}): layout: {exc}") from None
        for fs in named:
            try:
                FaultInjector(fs.faults, specs, np.random.default_rng(0))
            except CellError as exc:
                raise ScenarioError(
                    f"fault set {fs.name!r} ({fs.source}): in scenario {sc.name!r}: {exc}"
                ) from None
