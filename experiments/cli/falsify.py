"""``fenceless falsify``: the command; the search is :mod:`fenceless.experiments.falsify.search`.

With ``--repeats K`` it is the falsification benchmark
(:mod:`fenceless.experiments.falsify.benchmark`): K searches per ``--safeguard`` and ``--method``
(both may then be given several times), ``DIR/benchmark.json`` and a table on stdout.

Bad input (unknown safeguard, method or criterion, ``--budget 0``, a speed above the CSV bound,
``--workers`` with ``--scheduler``, ``--out`` a file, several safeguards or methods without
``--repeats``, ``--criterion body_limit`` in a cell whose ground truth has no body limits) ends
with one line ``fenceless: error: ...`` and exit
status 2 (:func:`fenceless.experiments.cli.main.main`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from fenceless.cell.people.motion.track import TRACK_MAX_SPEED_MPS
from fenceless.experiments.cli.options import (
    SafeguardChoice,
    cell_option,
    duration_option,
    prepare_out_dir,
    scenario_option,
    scheduler_address,
    seed_option,
    workers_option,
)
from fenceless.experiments.falsify.methods import CRITERIA, METHODS

if TYPE_CHECKING:
    from fenceless.experiments.falsify.search import FalsifyConfig


@click.command("falsify")
@click.option(
    "--safeguard",
    type=SafeguardChoice(),
    required=True,
    multiple=True,
    help="The safeguard under test (or policy:package.module:name); with --repeats, repeatable.",
)
@click.option("--budget", type=click.IntRange(min=1), required=True, help="Episodes to evaluate.")
@click.option(
    "--out",
    type=click.Path(path_type=Path),
    required=True,
    help="Folder for worst_track.csv, falsify.json, progress.png and worst/.",
)
@click.option(
    "--max-speed",
    type=click.FloatRange(min=0.0, max=TRACK_MAX_SPEED_MPS, min_open=True),
    default=1.6,
    show_default=True,
    help="The worker's walking speed bound [m/s] (ISO 13855: 1.6 walking, 2.0 fast).",
)
@duration_option("Episode length [s].", default=12.0)
@seed_option(0, "Seed of the optimizer and of every episode.")
@scenario_option("Scenario (name or .toml) whose first worker the searched track replaces.")
@cell_option()
@click.option(
    "--turns", type=click.IntRange(min=1), default=2, show_default=True, help="Turn points."
)
@click.option(
    "--popsize",
    type=click.IntRange(min=2),
    default=None,
    help="Candidates per generation (default: CMA-ES's, 4 + 3 ln n).",
)
@click.option(
    "--method",
    type=click.Choice(METHODS),
    multiple=True,
    help="Search: cmaes (default), cmame (rewards new hazard kinds) or random; with --repeats, "
    "repeatable.",
)
@click.option(
    "--criterion",
    type=click.Choice(CRITERIA),
    default="moving_contact",
    show_default=True,
    help="A failure: any moving contact, or a contact over ISO/TS 15066's body limit.",
)
@click.option(
    "--actions",
    is_flag=True,
    help="Search the task too: each turn point may be a visit to a feeder, the table or the "
    "aisle, or skipped.",
)
@click.option(
    "--repeats",
    type=click.IntRange(min=1),
    default=None,
    help="Benchmark: this many searches (seeds SEED..SEED+K-1) per safeguard and method.",
)
@click.option(
    "--hazard-gifs",
    type=click.IntRange(min=0),
    default=None,
    help="GIFs for the first N hazards of the log [default: 3; 0 with --repeats].",
)
@workers_option()
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS",
    callback=scheduler_address,
    help="Evaluate on a Dask cluster (e.g. tcp://host:8786) whose workers see --out.",
)
def falsify_command(
    safeguard: tuple[str, ...],
    budget: int,
    out: Path,
    max_speed: float,
    duration: float,
    seed: int,
    scenario: str,
    cell: str | None,
    turns: int,
    popsize: int | None,
    method: tuple[str, ...],
    criterion: str,
    actions: bool,
    repeats: int | None,
    hazard_gifs: int | None,
    workers: int | None,
    scheduler: str | None,
) -> None:
    """Search worker behaviours for the smallest margin SAFEGUARD leaves to a moving link."""
    from fenceless.experiments.falsify.search import FalsifyConfig, falsify

    methods = method or ("cmaes",)
    if repeats is None:
        for name, values in (("--safeguard", safeguard), ("--method", methods)):
            if len(values) > 1:
                raise click.UsageError(
                    f"{name} given {len(values)} times ({', '.join(values)}); expected one "
                    "without --repeats"
                )
    prepare_out_dir(out)
    cfg = FalsifyConfig(
        safeguard=safeguard[0],
        budget=budget,
        max_speed_mps=max_speed,
        duration_s=duration,
        seed=seed,
        scenario=scenario,
        cell=cell,
        turns=turns,
        popsize=popsize,
        method=methods[0],
        criterion=criterion,
        actions=actions,
        hazard_gifs=(0 if repeats else 3) if hazard_gifs is None else hazard_gifs,
    )
    if repeats is not None:
        _benchmark(cfg, safeguard, methods, repeats, out, workers, scheduler)
        return

    def report(evals: int, margin: float) -> None:
        click.echo(f"{evals}/{budget} evaluations: worst margin {margin:.4f} m", err=True)

    data = falsify(cfg, out, workers=workers, scheduler=scheduler, on_generation=report)
    click.echo(
        f"{safeguard[0]} at {max_speed:g} m/s: worst margin {data['margin_m']:.4f} m, "
        f"{data['contacts_moving']} moving contacts, {data['evaluations']} evaluations "
        f"({data['seconds_per_evaluation']:.2f} s each)"
    )
    click.echo(f"{data['hazard_kinds']} distinct hazards (kinds: region x robot link x phase)")
    click.echo(
        f"wrote {out / 'falsify.json'}, {out / 'worst_track.csv'}, {out / 'hazards.json'}",
        err=True,
    )


def _benchmark(
    cfg: FalsifyConfig,
    safeguards: tuple[str, ...],
    methods: tuple[str, ...],
    repeats: int,
    out: Path,
    workers: int | None,
    scheduler: str | None,
) -> None:
    """``--repeats``: the benchmark's searches, ``benchmark.json`` and the table."""
    from fenceless.experiments.falsify.benchmark import run_benchmark, table

    def report(safeguard: str, method: str, seed: int, data: dict[str, Any]) -> None:
        click.echo(
            f"{safeguard} {method} seed {seed}: worst margin {data['margin_m']:.4f} m, first "
            f"failure at evaluation {data['first_failure_evaluation']}, "
            f"{data['hazard_kinds']} hazard kinds",
            err=True,
        )

    data = run_benchmark(
        cfg, safeguards, methods, repeats, out, workers=workers, scheduler=scheduler, on_run=report
    )
    click.echo(table(data["rows"]))
    click.echo(f"wrote {out / 'benchmark.json'}", err=True)
