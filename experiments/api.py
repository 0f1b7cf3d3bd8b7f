"""The Python API of comparisons, for users' scripts and pytest checks.

>>> from experiments import run_grid, load_results
>>> df = run_grid(["default"], ["ssm", "predictive"], seeds=3, duration_s=10.0,
...               sweeps={"predictive": {"alpha": [10.0, 100.0]}}, out_dir="runs/mine")
>>> df[df.safeguard == "ssm"].contacts_moving.sum()
>>> faults = run_grid(["default"], None, seeds=1, duration_s=12.0, fault_sets=["default"],
...                   out_dir="runs/faults")   # every built-in fault set on every safeguard

- :func:`run_one`: one episode, its summary (what ``fenceless run`` does).
- :func:`run_grid`: a batch (what ``fenceless compare`` does): resumes in ``out_dir``, writes
  ``results.parquet``/``results.csv``, the first seed's animations (``episode.gif``) and
  ``report.md``, returns the results table.
- :func:`load_results`: the results table of a batch folder.

Every episode runs with ``seed = n`` exactly, so a row of a grid and :func:`run_one` with the
same scenario, safeguard, settings, seed and duration give the same summary (apart from the
wall-clock fields ``wall_time_s`` and ``cost_per_step_us``).
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from fenceless.cell.cellfile import CellSpec, check_cell, load_cell
from fenceless.experiments.batch.faultsets import (
    FaultSet,
    check_against_layouts,
    resolve_fault_sets,
)
from fenceless.experiments.batch.grid import Grid
from fenceless.experiments.batch.results import load_results, results_table, write_results
from fenceless.experiments.batch.runner import BatchResult, run_batch
from fenceless.experiments.batch.settings import check_settings, check_value
from fenceless.experiments.errors import ScenarioError
from fenceless.experiments.report.markdown import write_report
from fenceless.experiments.scenarios.scenario import BUILTIN, Scenario, load_scenario
from fenceless.safety.registry import safeguard_names

__all__ = ["CompareResult", "build_grid", "compare", "load_results", "run_grid", "run_one"]


def _scenario(s: str | Scenario, cell: CellSpec | None = None) -> Scenario:
    """A scenario (loaded in ``cell`` when given; a :class:`Scenario` moved to it)."""
    if isinstance(s, Scenario):
        if cell is None or s.cell is cell:
            return s
        if s.source == "built-in":
            return load_scenario(s.name, cell)
        return load_scenario(s.source, cell)
    return load_scenario(str(s), cell)


def _cells(cells: Sequence[str | Path | CellSpec] | None) -> list[CellSpec] | None:
    if cells is None:
        return None
    out = [c if isinstance(c, CellSpec) else load_cell(c) for c in cells]
    if not out:
        raise ScenarioError("no cells given; expected at least one (e.g. scara)")
    for c in out:
        check_cell(c)  # a bad cell file fails now, not in every episode
    return out


def _seeds(seeds: int | Sequence[int]) -> tuple[int, ...]:
    if isinstance(seeds, bool):
        raise ScenarioError(f"seeds = {seeds!r}, expected a count N >= 1 or a list of seeds")
    if isinstance(seeds, int):
        if seeds < 1:
            raise ScenarioError(f"seeds = {seeds}, expected a count N >= 1 (seeds 0..N-1)")
        return tuple(range(seeds))
    return tuple(seeds)


def _check_people(scs: Sequence[Scenario], duration_s: float | None) -> None:
    """Overlapping starts and unreachable reaches fail now, not in every episode
    (:mod:`fenceless.experiments.episode.plausibility`; the workers of seed 0)."""
    import numpy as np

    from fenceless.experiments.episode.config import EpisodeConfig, episode_workers

    for sc in scs:
        cfg = EpisodeConfig(sc, "none", sc.duration_s if duration_s is None else duration_s)
        episode_workers(cfg, np.random.SeedSequence(0))


def build_grid(
    scenarios: Sequence[str | Scenario] | None = None,
    safeguards: Sequence[str] | None = None,
    seeds: int | Sequence[int] = 3,
    *,
    duration_s: float | None = None,
    sweeps: Mapping[str, Mapping[str, Sequence[Any]]] | None = None,
    oracle: bool = False,
    fault_sets: Sequence[FaultSet | str | Path] | None = None,
    cells: Sequence[str | Path | CellSpec] | None = None,
) -> Grid:
    """The grid of a comparison (validated: unknown names, bad settings are refused).

    Args:
        scenarios: built-in names, TOML paths or :class:`Scenario` objects (None: every
            built-in scenario).
        cells: built-in cell names, cell files or :class:`CellSpec` objects: every scenario
            runs in each, in their positions (its ``[cells.<name>]`` section; None: each
            scenario in its own cell, by default ``scara``).
        safeguards: safeguard names (None: every registered safeguard).
        seeds: N (seeds 0..N-1) or the seeds.
        duration_s: episode length [s] (None: each scenario's).
        sweeps: per safeguard, per setting, the values to sweep (text is parsed by the field's
            type, like ``--set``), e.g. ``{"predictive": {"alpha": [10.0, 100.0]}}``.
        oracle: the oracle ablation for every episode.
        fault_sets: :class:`~fenceless.experiments.batch.faultsets.FaultSet` objects, fault-set
            files and ``"default"`` (the built-in file), in order; each multiplies the grid (None:
            only the fault-free set ``none``). A file without a set ``none`` runs no fault-free
            episode.

    Raises:
        ScenarioError: anything invalid, in one line.
    """
    names = list(BUILTIN) if scenarios is None else list(scenarios)
    chosen = _cells(cells)
    if chosen is None:
        scs = tuple(_scenario(s) for s in names)
        for cell in {id(sc.cell): sc.cell for sc in scs}.values():
            check_cell(cell)  # a bad cell file fails now, not in every episode
    else:
        scs = tuple(_scenario(s, c) for c in chosen for s in names)
    _check_people(scs, duration_s)
    gs = tuple(safeguard_names() if safeguards is None else safeguards)
    typed: dict[str, tuple[tuple[str, tuple[Any, ...]], ...]] = {}
    for g, kv in (sweeps or {}).items():
        typed[g] = tuple((k, tuple(check_value(g, k, v) for v in vs)) for k, vs in kv.items())
    return Grid(scs, gs, _seeds(seeds), duration_s, typed, oracle, resolve_fault_sets(fault_sets))


def run_one(
    scenario: str | Scenario,
    safeguard: str,
    seed: int = 0,
    duration_s: float | None = None,
    settings: Mapping[str, Any] | None = None,
    out_dir: str | Path | None = None,
    *,
    oracle: bool = False,
    fault_set: FaultSet | None = None,
    cell: str | Path | CellSpec | None = None,
) -> dict[str, Any]:
    """Run one episode and return its summary (the contents of ``summary.json``).

    Args:
        scenario: a built-in name, a TOML path or a :class:`Scenario`.
        cell: the cell to run it in (a built-in name, a cell file or a :class:`CellSpec`;
            None: the scenario's).
        safeguard: a registered safeguard name.
        seed: seed of every random draw (``SeedSequence(seed)``).
        duration_s: episode length [s] (None: the scenario's).
        settings: safeguard settings (values or text, checked against the config's types).
        out_dir: write ``summary.json`` and ``trace.csv`` there (None: write nothing).
        oracle: the oracle ablation.
        fault_set: sensor faults injected on top of the scenario's (None: none).

    Raises:
        ScenarioError: bad arguments (one line); errors of the episode itself propagate.
    """
    from fenceless.cell.sim.world import quiet_stdout
    from fenceless.experiments.episode import EpisodeConfig, run_episode

    chosen = _cells(None if cell is None else [cell])
    sc = _scenario(scenario, None if chosen is None else chosen[0])
    typed = {k: check_value(safeguard, k, v) for k, v in (settings or {}).items()}
    check_settings(safeguard, typed)
    if fault_set is not None:
        check_against_layouts([sc], [fault_set])
    cfg = EpisodeConfig(
        scenario=sc,
        safeguard=safeguard,
        duration_s=sc.duration_s if duration_s is None else float(duration_s),
        seed=seed,
        oracle=oracle,
        safeguard_settings=typed,
        trace=out_dir is not None,
        faults=() if fault_set is None else fault_set.faults,
    )
    with quiet_stdout():
        summary = run_episode(cfg, None if out_dir is None else Path(out_dir))
    return dict(json.loads(json.dumps(summary)))  # exactly what summary.json holds


@dataclass(frozen=True)
class CompareResult:
    """A finished comparison: what ran, the results table, where the report is.

    Attributes:
        batch: what the batch did.
        table: the results table.
        report: ``report.md``'s path.
        rendered: the episodes whose ``episode.gif`` was made by this call.
        render_failed: episode id -> the one-line error of a GIF that could not be made.
        render_time_s: wall-clock time spent on the GIFs [s].
    """

    batch: BatchResult
    table: pd.DataFrame
    report: Path
    rendered: tuple[str, ...] = ()
    render_failed: dict[str, str] = field(default_factory=dict)
    render_time_s: float = 0.0


def render_first_seeds(
    out_dir: str | Path,
    records: Sequence[Mapping[str, Any]],
    workers: int | None = None,
    log: Callable[[str], Any] | None = None,
) -> tuple[tuple[str, ...], dict[str, str]]:
    """Make ``episode.gif`` for every completed first-seed episode of a batch that has a trace
    and no up-to-date GIF (:func:`fenceless.experiments.report.render.stale`), in up to ``workers``
    local
    processes (None: the number of cores); ``log`` is told how many before they are made.

    Returns:
        the episodes rendered and, per failed one, its one-line error.
    """
    from fenceless.experiments.report.render import render_folders, stale

    out = Path(out_dir)
    ids = [
        str(r["id"])
        for r in records
        if r.get("status") == "ok" and r.get("seed_index") == 0 and stale(out / str(r["id"]))
    ]
    if ids and log is not None:
        log(f"animating {len(ids)} first-seed episode(s) ...")
    n = (os.cpu_count() or 1) if workers is None else workers
    failed = render_folders([out / i for i in ids], n)
    errors = {i: failed[out / i] for i in ids if out / i in failed}
    return tuple(i for i in ids if i not in errors), errors


def compare(
    grid: Grid,
    out_dir: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    trace: str = "first",
    progress: bool = False,
    render: bool = True,
) -> CompareResult:
    """Run ``grid`` into ``out_dir`` (resuming), then write the results table and the report.

    ``progress`` shows a tqdm bar on stderr (when it is a terminal) and prints each failure.
    ``render`` makes the first seed's animations (``<episode>/episode.gif``, linked by the
    report) from the traces, in local processes (``workers``; all cores with a scheduler); a GIF
    that fails is reported in the result, not raised.
    """
    out = Path(out_dir)
    bar: Any = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(desc="episodes", unit="ep", file=sys.stderr, disable=None, dynamic_ncols=True)

    def start(done: int, total: int) -> None:
        if bar is not None:
            bar.reset(total=total)
            bar.update(done)

    def ended(record: dict[str, Any]) -> None:
        if bar is None:
            return
        bar.update(1)
        if record["status"] != "ok":
            bar.write(
                f"failed: {record['id']}: {record['error_type']}: {record['error']}",
                file=sys.stderr,
            )

    try:
        batch = run_batch(
            grid,
            out,
            workers=workers,
            scheduler=scheduler,
            trace=trace,
            progress=start,
            on_episode=ended,
        )
    finally:
        if bar is not None:
            bar.close()
    table = results_table(out, batch.records)
    write_results(out, table)
    rendered: tuple[str, ...] = ()
    render_failed: dict[str, str] = {}
    t0 = time.perf_counter()
    if render:  # after the results are safe, before the report that links the GIFs

        def log(text: str) -> None:
            print(text, file=sys.stderr)

        rendered, render_failed = render_first_seeds(
            out, batch.records, workers if scheduler is None else None, log if progress else None
        )
        if progress:
            for i, error in render_failed.items():
                log(f"animation failed: {i}: {error}")
    render_time = time.perf_counter() - t0
    report = write_report(out, table)
    return CompareResult(batch, table, report, rendered, render_failed, render_time)


def run_grid(
    scenarios: Sequence[str | Scenario] | None,
    safeguards: Sequence[str] | None,
    seeds: int | Sequence[int],
    *,
    duration_s: float | None = None,
    sweeps: Mapping[str, Mapping[str, Sequence[Any]]] | None = None,
    out_dir: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    trace: str = "first",
    oracle: bool = False,
    render: bool = True,
    fault_sets: Sequence[FaultSet | str | Path] | None = None,
    cells: Sequence[str | Path | CellSpec] | None = None,
) -> pd.DataFrame:
    """Run scenarios x fault sets x safeguards (x sweeps) x seeds and return the results table.

    Completed episodes already in ``out_dir`` are kept (resume); ``out_dir`` gets the episodes'
    folders, ``grid.json``, ``results.parquet``, ``results.csv`` and ``report.md``. Arguments as
    :func:`build_grid`, plus ``workers`` (local processes, None = ``os.cpu_count()``),
    ``scheduler`` (a Dask scheduler address instead; needs ``fenceless[dask]``) and ``trace``
    (``"first"``: traces of the first seed, ``"all"``, ``"none"``) and ``render`` (the first
    seed's animations, ``<episode>/episode.gif``, from their traces) and ``fault_sets`` and
    ``cells`` (as :func:`build_grid`; the report then gains the fault tables, or one part per
    cell).

    Returns:
        one row per episode (see :mod:`fenceless.experiments.batch.results`); ``status`` says
        ok/failed.
    """
    grid = build_grid(
        scenarios,
        safeguards,
        seeds,
        duration_s=duration_s,
        sweeps=sweeps,
        oracle=oracle,
        fault_sets=fault_sets,
        cells=cells,
    )
    return compare(
        grid, out_dir, workers=workers, scheduler=scheduler, trace=trace, render=render
    ).table
