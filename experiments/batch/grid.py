"""The comparison grid: cells x scenarios x fault sets x safeguards (x sweep points) x seeds,
and episode identity.

An episode is (cell, scenario, fault set, safeguard, settings, seed), plus the batch-wide
duration and oracle flag; the scenario carries its cell (:attr:`Scenario.cell`: its positions
are that cell's). Its id is a stable, readable relative folder name, a pure function of that
identity::

    [cell-<cell>/]<scenario>/<safeguard>[__<key>=<value>...][/faults-<set>]/seed-<n>

e.g. ``default/predictive__alpha=1000.0/seed-2``, ``default/zones/faults-blind/seed-0`` or
``cell-kr6/default/ssm/seed-0``. The default cell (``scara``) adds nothing to the id or to the
identity, so batches made before cells existed resume unchanged; any other cell adds ``cell``
to the identity and its scenarios' definitions to ``grid.json`` (``cells``). The
fault-free set ``none`` (:data:`~fenceless.experiments.batch.faultsets.NO_FAULTS`, the only one
unless fault sets are given) adds nothing to the id or to the identity, so batches made before fault
sets existed resume unchanged; any other set adds ``fault_set`` and its ``faults`` to the identity,
so a set whose definition changed is refused on resume like any other change of the grid.

Nothing depends on the order in which episodes run: the episode runs
:func:`~fenceless.experiments.episode.episode.run_episode` with ``seed = n`` exactly, so ``fenceless
run --scenario
S --safeguard G --seed n --duration D`` reproduces it (a fault set: ``run_one(...,
fault_set=...)``), and every safeguard of a scenario faces the same worker motion and the same
sensor noise for a given seed (common random numbers: both streams are spawned from
``SeedSequence(n)`` alone; injected faults draw from a third stream).

A sweep (``--set predictive.alpha=10,100,1000``) multiplies the grid for that safeguard only:
the cartesian product of its swept keys, in the order given.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fenceless.experiments.batch.faultsets import NO_FAULTS, FaultSet, check_against_layouts
from fenceless.experiments.batch.settings import check_settings
from fenceless.experiments.episode.config import EpisodeConfig
from fenceless.experiments.errors import ScenarioError
from fenceless.experiments.scenarios.scenario import Scenario
from fenceless.safety.errors import SafetyError
from fenceless.safety.registry import SAFEGUARDS, safeguard_class

GRID_FORMAT = 1
"""Version of ``grid.json``'s layout."""

DEFAULT_SWEEP = "default"
"""The sweep label of an episode with the safeguard's default settings."""

_SAFE = re.compile(r"[A-Za-z0-9._+=-]+")


def to_jsonable(value: Any) -> Any:
    """Plain JSON data from dataclasses, mappings, tuples and paths (tuples become lists)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: to_jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, tuple | list):
        return [to_jsonable(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)  # JSON has no inf/nan; "inf" keeps the identity comparable
    return value


def format_value(value: Any) -> str:
    """A setting value as text in ids and labels: ``none``, ``true``, ``0.1``, ``a+b``."""
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, tuple | list):
        return "+".join(format_value(v) for v in value) if value else "()"
    return str(value)


def known_safeguard(name: str, option: str = "") -> None:
    """Refuse a safeguard name that is neither registered nor an importable policy.

    Raises:
        ScenarioError: the registry's message (the valid choices, or why a policy cannot be
            imported), after ``option`` if given.
    """
    if name in SAFEGUARDS:
        return
    try:
        safeguard_class(name)
    except SafetyError as exc:
        raise ScenarioError(f"{option}{': ' if option else ''}{exc}") from None


def path_part(text: str) -> str:
    """``text`` as one folder-name component: kept when safe, else cleaned and hashed."""
    if _SAFE.fullmatch(text) and text not in (".", ".."):
        return text
    cleaned = re.sub(r"[^A-Za-z0-9._+=-]+", "_", text).strip("._") or "x"
    digest = hashlib.sha1(text.encode("utf-8")).hexdigest()[:8]
    return f"{cleaned}~{digest}"


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode of a grid.

    Attributes:
        scenario: the scenario (resolved: its worker, rates and default duration).
        safeguard: safeguard name (a key of ``fenceless.safety.registry.SAFEGUARDS``).
        seed: seed of every random draw (``SeedSequence(seed)``), >= 0.
        duration_s: episode length [s].
        settings: the safeguard settings that differ from its defaults, sorted by key.
        oracle: the oracle ablation (noise-free ground-truth segmentation).
        seed_index: position of ``seed`` in the grid's seed list (0 = the first seed, whose
            traces the report's figures use).
        fault_set: the sensor faults injected on top of the scenario's (default: none).
    """

    scenario: Scenario
    safeguard: str
    seed: int
    duration_s: float
    settings: tuple[tuple[str, Any], ...] = ()
    oracle: bool = False
    seed_index: int = 0
    fault_set: FaultSet = NO_FAULTS

    def __post_init__(self) -> None:
        known_safeguard(self.safeguard)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ScenarioError(f"seed = {self.seed!r}, expected an integer >= 0")
        if not (math.isfinite(self.duration_s) and self.duration_s > 0):
            raise ScenarioError(f"duration_s = {self.duration_s!r}, expected a number > 0 [s]")
        keys = [k for k, _ in self.settings]
        if keys != sorted(set(keys)):
            raise ScenarioError(f"settings keys {keys}, expected unique keys in sorted order")

    @property
    def settings_dict(self) -> dict[str, Any]:
        """The settings as keyword arguments of the safeguard's config."""
        return dict(self.settings)

    @property
    def sweep(self) -> str:
        """Readable label of the settings: ``alpha=10.0,hold_s=0.3``, or ``default``."""
        if not self.settings:
            return DEFAULT_SWEEP
        return ",".join(f"{k}={format_value(v)}" for k, v in self.settings)

    @property
    def variant(self) -> str:
        """The safeguard with its sweep point: ``predictive[alpha=10.0]``, or ``predictive``."""
        return self.safeguard if not self.settings else f"{self.safeguard}[{self.sweep}]"

    @property
    def cell(self) -> str:
        """The name of the episode's cell."""
        return self.scenario.cell.name

    @property
    def episode_id(self) -> str:
        """The folder relative to the batch's:
        ``[cell-<cell>/]<scenario>/<safeguard>[__k=v...][/faults-<set>]/seed-<n>`` (no
        ``cell-`` part for the default cell, no ``faults-`` part for the fault-free set
        ``none``)."""
        parts = [self.safeguard] + [f"{k}={format_value(v)}" for k, v in self.settings]
        head = f"{path_part(self.scenario.name)}/{path_part('__'.join(parts))}"
        if not self.scenario.cell.is_default:
            head = f"{path_part('cell-' + self.cell)}/{head}"
        if not self.fault_set.is_none:
            head += f"/{path_part('faults-' + self.fault_set.name)}"
        return f"{head}/seed-{self.seed}"

    def identity(self) -> dict[str, Any]:
        """What makes the episode (JSON): ``episode.json``'s identity and ``grid.json``'s entry."""
        return {
            "id": self.episode_id,
            "scenario": self.scenario.name,
            "safeguard": self.safeguard,
            "sweep": self.sweep,
            "variant": self.variant,
            "settings": to_jsonable(self.settings_dict),
            "seed": self.seed,
            "seed_index": self.seed_index,
            "duration_s": self.duration_s,
            "oracle": self.oracle,
            **self._fault_identity(),
            **self._cell_identity(),
        }

    def _cell_identity(self) -> dict[str, Any]:
        if self.scenario.cell.is_default:  # as before cells existed: old batches resume
            return {}
        return {"cell": self.cell}

    def _fault_identity(self) -> dict[str, Any]:
        if self.fault_set.is_none:  # as before fault sets existed: old batches resume
            return {}
        return {"fault_set": self.fault_set.name, "faults": to_jsonable(self.fault_set.faults)}

    def config(self, trace: bool) -> EpisodeConfig:
        """The :class:`EpisodeConfig` that runs this episode (``trace``: write ``trace.csv``)."""
        return EpisodeConfig(
            scenario=self.scenario,
            safeguard=self.safeguard,
            duration_s=self.duration_s,
            seed=self.seed,
            oracle=self.oracle,
            safeguard_settings=self.settings_dict,
            trace=trace,
            faults=self.fault_set.faults,
        )


Sweeps = Mapping[str, Sequence[tuple[str, Sequence[Any]]]]
"""Per safeguard, the swept keys in the order given, each with its values in the order given."""


@dataclass(frozen=True)
class Grid:
    """The batch: every combination of scenario, fault set, safeguard (sweep point) and seed.

    Attributes:
        scenarios: the scenarios, each in its cell (:attr:`Scenario.cell`); a name at most once
            per cell, a cell name for one cell file only.
        safeguards: safeguard names, unique.
        seeds: the seeds, unique integers >= 0.
        duration_s: episode length [s]; None = each scenario's own ``duration_s``.
        sweeps: per safeguard, ``(key, values)`` pairs (values already typed).
        oracle: run every episode with the oracle ablation.
        fault_sets: the fault sets, names unique (default: only ``none``, no fault); each
            scenario runs every set on every safeguard.
    """

    scenarios: tuple[Scenario, ...]
    safeguards: tuple[str, ...]
    seeds: tuple[int, ...]
    duration_s: float | None = None
    sweeps: Mapping[str, tuple[tuple[str, tuple[Any, ...]], ...]] = field(default_factory=dict)
    oracle: bool = False
    fault_sets: tuple[FaultSet, ...] = (NO_FAULTS,)

    def __post_init__(self) -> None:
        object.__setattr__(self, "scenarios", tuple(self.scenarios))
        object.__setattr__(self, "safeguards", tuple(self.safeguards))
        object.__setattr__(self, "seeds", tuple(self.seeds))
        object.__setattr__(self, "fault_sets", tuple(self.fault_sets))
        if not self.fault_sets:
            raise ScenarioError("no fault sets; expected at least one (the default: 'none')")
        for fs in self.fault_sets:
            if not isinstance(fs, FaultSet):
                raise ScenarioError(f"fault set {fs!r}: expected a FaultSet")
        _unique("fault set", [fs.name for fs in self.fault_sets])
        sweeps = {g: tuple((k, tuple(vs)) for k, vs in kv) for g, kv in self.sweeps.items()}
        object.__setattr__(self, "sweeps", sweeps)
        if not self.scenarios or not self.safeguards or not self.seeds:
            raise ScenarioError(
                f"empty grid: {len(self.scenarios)} scenarios, {len(self.safeguards)} "
                f"safeguards, {len(self.seeds)} seeds; expected at least one of each"
            )
        files: dict[str, str] = {}
        for sc in self.scenarios:
            cell = sc.cell
            if files.setdefault(cell.name, str(cell.source)) != str(cell.source):
                raise ScenarioError(
                    f"two cells are called {cell.name!r} ({files[cell.name]} and "
                    f"{cell.source}); expected each cell name once"
                )
        _unique("scenario", [_cell_scenario(s) for s in self.scenarios])
        _unique("safeguard", list(self.safeguards))
        _unique("seed", list(self.seeds))
        for g in self.safeguards:
            known_safeguard(g)
        for s in self.seeds:
            if isinstance(s, bool) or not isinstance(s, int) or s < 0:
                raise ScenarioError(f"seed {s!r}: expected an integer >= 0")
        d = self.duration_s
        if d is not None and not (math.isfinite(d) and d > 0):
            raise ScenarioError(f"duration_s = {d!r}, expected a number > 0 [s] or None")
        for sc in self.scenarios:  # the episode's own checks (duration), up front
            EpisodeConfig(scenario=sc, duration_s=sc.duration_s if d is None else float(d))
        for g, kv in sweeps.items():
            if g not in self.safeguards:
                raise ScenarioError(
                    f"--set {g}.{kv[0][0] if kv else '?'}: safeguard {g!r} is not in the grid's "
                    f"safeguards {list(self.safeguards)}"
                )
            _unique(f"--set key of {g}", [k for k, _ in kv])
            for k, vs in kv:
                if not vs:
                    raise ScenarioError(f"--set {g}.{k}: no values; expected V1,V2,...")
            for point in self.points(g):
                check_settings(g, dict(point))
        check_against_layouts(self.scenarios, self.fault_sets)

    @property
    def has_faults(self) -> bool:
        """True when a set other than the fault-free ``none`` is in the grid."""
        return any(not fs.is_none for fs in self.fault_sets)

    def points(self, safeguard: str) -> list[tuple[tuple[str, Any], ...]]:
        """The sweep points of ``safeguard`` (sorted settings tuples), in the order given."""
        kv = self.sweeps.get(safeguard, ())
        if not kv:
            return [()]
        keys = [k for k, _ in kv]
        combos = itertools.product(*[vs for _, vs in kv])
        return [tuple(sorted(zip(keys, combo, strict=True))) for combo in combos]

    @property
    def cells(self) -> tuple[str, ...]:
        """The cells' names, in the order of the scenarios."""
        return tuple(dict.fromkeys(sc.cell.name for sc in self.scenarios))

    def episodes(self) -> tuple[EpisodeSpec, ...]:
        """Every episode, in grid order (scenario (each in its cell), fault set, safeguard,
        sweep point, seed as given)."""
        out = []
        for sc in self.scenarios:
            duration = float(sc.duration_s if self.duration_s is None else self.duration_s)
            for fs in self.fault_sets:
                for g in self.safeguards:
                    for point in self.points(g):
                        for i, seed in enumerate(self.seeds):
                            out.append(
                                EpisodeSpec(sc, g, seed, duration, point, self.oracle, i, fs)
                            )
        return tuple(out)

    def to_json(self) -> dict[str, Any]:
        """``grid.json``'s contents: the inputs, each scenario's definition, every episode."""
        return {
            "format": GRID_FORMAT,
            "scenarios": {s.name: scenario_json(s) for s in self.scenarios if s.cell.is_default},
            **self._cells_json(),
            "safeguards": list(self.safeguards),
            "seeds": list(self.seeds),
            "duration_s": self.duration_s,
            "sweeps": {g: [[k, to_jsonable(vs)] for k, vs in kv] for g, kv in self.sweeps.items()},
            "oracle": self.oracle,
            **self._fault_sets_json(),
            "episodes": [e.identity() for e in self.episodes()],
        }

    def _cells_json(self) -> dict[str, Any]:
        other = [s for s in self.scenarios if not s.cell.is_default]
        if not other:  # grid.json as before cells existed
            return {}
        out: dict[str, Any] = {}
        for s in other:
            entry = out.setdefault(s.cell.name, {**s.cell.describe(), "scenarios": {}})
            entry["scenarios"][s.name] = scenario_json(s)
        return {"cells": out}

    def _fault_sets_json(self) -> dict[str, Any]:
        if not self.has_faults:  # grid.json as before fault sets existed
            return {}
        return {
            "fault_sets": {
                fs.name: {"description": fs.description, "faults": to_jsonable(fs.faults)}
                for fs in self.fault_sets
            }
        }


def scenario_json(sc: Scenario) -> dict[str, Any]:
    """A scenario's definition as plain JSON (``grid.json``), its cell left out (the grid
    names it)."""
    return {
        f.name: to_jsonable(getattr(sc, f.name)) for f in dataclasses.fields(sc) if f.name != "cell"
    }


def _cell_scenario(sc: Scenario) -> str:
    return sc.name if sc.cell.is_default else f"{sc.name} (cell {sc.cell.name})"


def _unique(what: str, items: list[Any]) -> None:
    seen: set[Any] = set()
    for x in items:
        if x in seen:
            raise ScenarioError(f"{what} {x!r} given twice; expected each once")
        seen.add(x)


def grid_difference(old: Mapping[str, Any], new: Mapping[str, Any]) -> str | None:
    """None when two ``grid.json`` contents describe the same episodes, else what differs.

    The order of scenarios, safeguards and sweep values does not matter (it only orders the
    tables); the seeds' order does (``seed_index`` picks the traced first seed).
    """
    if old.get("format") != new.get("format"):
        return f"grid format {old.get('format')!r} vs {new.get('format')!r}"
    old_sc, new_sc = old.get("scenarios", {}), new.get("scenarios", {})
    for name in sorted(set(old_sc) & set(new_sc)):
        if _norm(old_sc[name]) != _norm(new_sc[name]):
            return f"scenario {name!r} is defined differently"
    old_cells, new_cells = old.get("cells", {}), new.get("cells", {})
    for cell in sorted(set(old_cells) & set(new_cells)):
        o, n = old_cells[cell], new_cells[cell]
        if o.get("source") != n.get("source"):
            return f"cell {cell!r} comes from {o.get('source')!r} vs {n.get('source')!r}"
        for name in sorted(set(o["scenarios"]) & set(n["scenarios"])):
            if _norm(o["scenarios"][name]) != _norm(n["scenarios"][name]):
                return f"scenario {name!r} in cell {cell!r} is defined differently"
    old_fs, new_fs = old.get("fault_sets", {}), new.get("fault_sets", {})
    for name in sorted(set(old_fs) & set(new_fs)):
        if _norm(old_fs[name].get("faults")) != _norm(new_fs[name].get("faults")):
            return f"fault set {name!r} is defined differently"
    old_eps = {e["id"]: e for e in old.get("episodes", [])}
    new_eps = {e["id"]: e for e in new.get("episodes", [])}
    added = sorted(set(new_eps) - set(old_eps))
    if added:
        return f"{len(added)} new episodes, e.g. {added[0]}"
    removed = sorted(set(old_eps) - set(new_eps))
    if removed:
        return f"{len(removed)} episodes fewer, e.g. {removed[0]}"
    for eid in sorted(new_eps):
        o, n = old_eps[eid], new_eps[eid]
        for key in sorted(set(o) | set(n)):
            if _norm(o.get(key)) != _norm(n.get(key)):
                return f"episode {eid}: {key} {o.get(key)!r} vs {n.get(key)!r}"
    return None


def _norm(x: Any) -> str:
    return json.dumps(x, sort_keys=True)
