"""The Python API of comparisons, for users' scripts and pytest checks.

>>> from experiments import run_grid, load_results
>>> df = run_grid(["default"], ["ssm", "predictive"], seeds=3, duration_s=10.0,
...               sweeps={"predictive": {"alpha": [10.0, 100.0]}}, out_dir="runs/mine")
>>> df[df.safeguard == "ssm"].contacts_moving.sum()

- :func:`run_one`: one episode, its summary (what ``fenceless run`` does).
- :func:`run_grid`: a batch (what ``fenceless compare`` does): resumes in ``out_dir``, writes
  ``results.parquet``/``results.csv`` and ``report.md``, returns the results table.
- :func:`load_results`: the results table of a batch folder.

Every episode runs with ``seed = n`` exactly, so a row of a grid and :func:`run_one` with the
same scenario, safeguard, settings, seed and duration give the same summary (apart from the
wall-clock fields ``wall_time_s`` and ``cost_per_step_us``).
"""

from __future__ import annotations

import json
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from experiments.errors import ScenarioError
from experiments.grid import Grid
from experiments.report import write_report
from experiments.results import load_results, results_table, write_results
from experiments.runner import BatchResult, run_batch
from experiments.scenarios import BUILTIN, Scenario, load_scenario
from experiments.settings import check_settings, check_value
from safety.registry import safeguard_names

__all__ = ["CompareResult", "build_grid", "compare", "load_results", "run_grid", "run_one"]


def _scenario(s: str | Scenario) -> Scenario:
    return s if isinstance(s, Scenario) else load_scenario(str(s))


def _seeds(seeds: int | Sequence[int]) -> tuple[int, ...]:
    if isinstance(seeds, bool):
        raise ScenarioError(f"seeds = {seeds!r}, expected a count N >= 1 or a list of seeds")
    if isinstance(seeds, int):
        if seeds < 1:
            raise ScenarioError(f"seeds = {seeds}, expected a count N >= 1 (seeds 0..N-1)")
        return tuple(range(seeds))
    return tuple(seeds)


def build_grid(
    scenarios: Sequence[str | Scenario] | None = None,
    safeguards: Sequence[str] | None = None,
    seeds: int | Sequence[int] = 3,
    *,
    duration_s: float | None = None,
    sweeps: Mapping[str, Mapping[str, Sequence[Any]]] | None = None,
    oracle: bool = False,
) -> Grid:
    """The grid of a comparison (validated: unknown names, bad settings are refused).

    Args:
        scenarios: built-in names, TOML paths or :class:`Scenario` objects (None: every
            built-in scenario).
        safeguards: safeguard names (None: every registered safeguard).
        seeds: N (seeds 0..N-1) or the seeds.
        duration_s: episode length [s] (None: each scenario's).
        sweeps: per safeguard, per setting, the values to sweep (text is parsed by the field's
            type, like ``--set``), e.g. ``{"predictive": {"alpha": [10.0, 100.0]}}``.
        oracle: the oracle ablation for every episode.

    Raises:
        ScenarioError: anything invalid, in one line.
    """
    scs = tuple(_scenario(s) for s in (list(BUILTIN) if scenarios is None else scenarios))
    gs = tuple(safeguard_names() if safeguards is None else safeguards)
    typed: dict[str, tuple[tuple[str, tuple[Any, ...]], ...]] = {}
    for g, kv in (sweeps or {}).items():
        typed[g] = tuple((k, tuple(check_value(g, k, v) for v in vs)) for k, vs in kv.items())
    return Grid(scs, gs, _seeds(seeds), duration_s, typed, oracle)


def run_one(
    scenario: str | Scenario,
    safeguard: str,
    seed: int = 0,
    duration_s: float | None = None,
    settings: Mapping[str, Any] | None = None,
    out_dir: str | Path | None = None,
    *,
    oracle: bool = False,
) -> dict[str, Any]:
    """Run one episode and return its summary (the contents of ``summary.json``).

    Args:
        scenario: a built-in name, a TOML path or a :class:`Scenario`.
        safeguard: a registered safeguard name.
        seed: seed of every random draw (``SeedSequence(seed)``).
        duration_s: episode length [s] (None: the scenario's).
        settings: safeguard settings (values or text, checked against the config's types).
        out_dir: write ``summary.json`` and ``trace.csv`` there (None: write nothing).
        oracle: the oracle ablation.

    Raises:
        ScenarioError: bad arguments (one line); errors of the episode itself propagate.
    """
    from cell.world import quiet_stdout
    from experiments.episode import EpisodeConfig, run_episode

    sc = _scenario(scenario)
    typed = {k: check_value(safeguard, k, v) for k, v in (settings or {}).items()}
    check_settings(safeguard, typed)
    cfg = EpisodeConfig(
        scenario=sc,
        safeguard=safeguard,
        duration_s=sc.duration_s if duration_s is None else float(duration_s),
        seed=seed,
        oracle=oracle,
        safeguard_settings=typed,
        trace=out_dir is not None,
    )
    with quiet_stdout():
        summary = run_episode(cfg, None if out_dir is None else Path(out_dir))
    return dict(json.loads(json.dumps(summary)))  # exactly what summary.json holds


@dataclass(frozen=True)
class CompareResult:
    """A finished comparison: what ran, the results table, where the report is."""

    batch: BatchResult
    table: pd.DataFrame
    report: Path


def compare(
    grid: Grid,
    out_dir: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    trace: str = "first",
    progress: bool = False,
) -> CompareResult:
    """Run ``grid`` into ``out_dir`` (resuming), then write the results table and the report.

    ``progress`` shows a tqdm bar on stderr (when it is a terminal) and prints each failure.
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
    report = write_report(out, table)
    return CompareResult(batch, table, report)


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
) -> pd.DataFrame:
    """Run scenarios x safeguards (x sweeps) x seeds and return the results table.

    Completed episodes already in ``out_dir`` are kept (resume); ``out_dir`` gets the episodes'
    folders, ``grid.json``, ``results.parquet``, ``results.csv`` and ``report.md``. Arguments as
    :func:`build_grid`, plus ``workers`` (local processes, None = ``os.cpu_count()``),
    ``scheduler`` (a Dask scheduler address instead; needs ``fenceless[dask]``) and ``trace``
    (``"first"``: traces of the first seed, ``"all"``, ``"none"``).

    Returns:
        one row per episode (see :mod:`experiments.results`); ``status`` says ok/failed.
    """
    grid = build_grid(
        scenarios, safeguards, seeds, duration_s=duration_s, sweeps=sweeps, oracle=oracle
    )
    return compare(grid, out_dir, workers=workers, scheduler=scheduler, trace=trace).table
