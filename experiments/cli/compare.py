"""``fenceless compare``: run a grid of episodes, write the results and the report.

Bad input (unknown scenario or safeguard, bad ``--seeds``, bad ``--set``, a bad ``--faults``
file, ``--workers 0``, a different grid in ``--out``) ends with one line
``fenceless: error: ...`` and exit status 2 (:func:`fenceless.experiments.cli.main.main`). A batch
in which some episodes failed exits with status 1 after writing everything (the failures are in the
tables).
"""

from __future__ import annotations

import re
from pathlib import Path

import click

from fenceless.experiments.cli.options import (
    duration_option,
    prepare_out_dir,
    scheduler_option,
    workers_option,
)
from fenceless.experiments.errors import ScenarioError

_COUNT = re.compile(r"\d+")


def parse_seeds(text: str) -> tuple[int, ...]:
    """``N`` -> seeds 0..N-1 (N >= 1); ``3,7,11`` -> those seeds (integers >= 0, each once).

    Raises:
        ScenarioError: anything else.
    """
    s = text.strip()
    expected = "expected a count N >= 1 (seeds 0..N-1) or a list of seeds like 3,7,11"
    if _COUNT.fullmatch(s):
        n = int(s)
        if n < 1:
            raise ScenarioError(f"--seeds {text!r}: {expected}")
        return tuple(range(n))
    parts = [p.strip() for p in s.split(",")]
    if len(parts) > 1 and parts[-1] == "":  # "7," is the single seed 7
        parts = parts[:-1]
    if "," not in s or not all(_COUNT.fullmatch(p) for p in parts):
        raise ScenarioError(f"--seeds {text!r}: {expected}")
    seeds = tuple(int(p) for p in parts)
    if len(set(seeds)) != len(seeds):
        raise ScenarioError(f"--seeds {text!r}: a seed is given twice; expected each once")
    return seeds


def _names(option: str, text: str | None) -> list[str] | None:
    if text is None:
        return None
    names = [p.strip() for p in text.split(",")]
    if not all(names):
        raise ScenarioError(f"{option} {text!r}: empty name; expected NAME,NAME,...")
    return names


@click.command("compare")
@click.option(
    "--scenarios",
    default=None,
    metavar="NAMES",
    help="Comma-separated built-in scenario names or .toml files (default: every built-in).",
)
@click.option(
    "--cells",
    default=None,
    metavar="NAMES",
    help="Comma-separated built-in cells (scara, kr6) or cell .toml files: every scenario runs "
    "in each (a grid axis; default: each scenario's own cell, scara).",
)
@click.option(
    "--safeguards",
    default=None,
    metavar="NAMES",
    help="Comma-separated safeguards (default: every registered safeguard); a policy is "
    "policy:package.module:name.",
)
@click.option(
    "--seeds",
    default="3",
    show_default=True,
    help="N (seeds 0..N-1) or a list 3,7,11 (a single seed: 7,).",
)
@duration_option("Episode length [s] (default: each scenario's).")
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    default=Path("runs/compare"),
    show_default=True,
    help="Batch folder (re-running with the same folder resumes).",
)
@workers_option()
@scheduler_option()
@click.option(
    "--set",
    "sets",
    multiple=True,
    metavar="SAFEGUARD.KEY=V1,V2,...",
    help="Sweep a setting of one safeguard (repeatable; multiplies that safeguard's episodes), "
    "e.g. --set predictive.alpha=10,100,1000",
)
@click.option(
    "--faults",
    "faults",
    multiple=True,
    metavar="FILE|default",
    help="Run every fault set of a fault-set TOML file ([[sets]] with name and faults) on every "
    "safeguard (repeatable; 'default' = the built-in sets: none, dropout, noise, stuck_far, "
    "frozen, frozen_early, blind, latency, latency_hidden, dies, occluder). The report gains "
    "a fault set x safeguard table.",
)
@click.option("--trace", is_flag=True, help="Write every episode's trace (default: first seed).")
@click.option("--oracle", is_flag=True, help="Ablation: sensors see only the worker, noise-free.")
@click.option(
    "--render/--no-render",
    default=True,
    show_default=True,
    help="Animate each first-seed episode from its trace (<episode>/episode.gif, linked by the "
    "report).",
)
def compare_command(
    scenarios: str | None,
    cells: str | None,
    safeguards: str | None,
    seeds: str,
    duration: float | None,
    out: Path,
    workers: int | None,
    scheduler: str | None,
    sets: tuple[str, ...],
    faults: tuple[str, ...],
    trace: bool,
    oracle: bool,
    render: bool,
) -> int:
    """Run cells x scenarios x safeguards x seeds; write results.parquet/.csv and report.md."""
    from fenceless.experiments.api import build_grid, compare
    from fenceless.experiments.batch.results import RESULTS_CSV, RESULTS_PARQUET
    from fenceless.experiments.batch.settings import parse_set_option
    from fenceless.experiments.report.faults import (
        fault_free,
        fault_hits_text,
        fault_table,
        has_faults,
    )
    from fenceless.experiments.report.markdown import cell_rows, cells_of
    from fenceless.experiments.report.tables import overall_table

    sweeps: dict[str, dict[str, list[object]]] = {}
    for item in sets:
        g, key, values = parse_set_option(item)
        if key in sweeps.setdefault(g, {}):
            raise ScenarioError(f"--set {g}.{key} given twice; expected each setting once")
        sweeps[g][key] = values
    grid = build_grid(
        _names("--scenarios", scenarios),
        _names("--safeguards", safeguards),
        parse_seeds(seeds),
        duration_s=duration,
        sweeps=sweeps,
        oracle=oracle,
        fault_sets=list(faults) if faults else None,
        cells=_names("--cells", cells),
    )
    prepare_out_dir(out)
    result = compare(
        grid,
        out,
        workers=workers,
        scheduler=scheduler,
        trace="all" if trace else "first",
        progress=True,
        render=render,
    )
    batch = result.batch
    n_failed = len(batch.failed)
    table = result.table
    clean = fault_free(table)
    names = cells_of(table)
    for cell in names:
        rows = cell_rows(clean, cell)
        if rows.empty:
            continue
        if len(names) > 1:
            click.echo(f"cell {cell}:")
        click.echo(overall_table(rows))
        click.echo("")
    if has_faults(table):
        for sc in dict.fromkeys(table["scenario"]):
            click.echo(f"sensor faults, scenario {sc} (moving contacts · min separation moving "
                       "[m] · productivity ratio):")  # fmt: skip
            click.echo(fault_table(table, str(sc)))
            click.echo(fault_hits_text(table, str(sc)))
            click.echo("")
    click.echo(
        f"{len(batch.records)} episodes: {batch.ran} run now, {batch.resumed} resumed, "
        f"{n_failed} failed ({batch.wall_time_s:.1f} s)"
    )
    if render:
        n_bad = len(result.render_failed)
        click.echo(
            f"animations: {len(result.rendered)} made ({result.render_time_s:.1f} s)"
            + (f", {n_bad} failed (listed above)" if n_bad else "")
        )
    click.echo(f"results: {out / RESULTS_PARQUET}, {out / RESULTS_CSV}")
    click.echo(f"report: {result.report}")
    return 1 if n_failed else 0
