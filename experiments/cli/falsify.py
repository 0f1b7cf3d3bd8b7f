"""``fenceless falsify``: the command; the search is :mod:`fenceless.experiments.falsify.search`.

Bad input (unknown safeguard, ``--budget 0``, a speed above the CSV bound, ``--workers`` with
``--scheduler``, ``--out`` a file) ends with one line ``fenceless: error: ...`` and exit
status 2 (:func:`fenceless.experiments.cli.main.main`).
"""

from __future__ import annotations

from pathlib import Path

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


@click.command("falsify")
@click.option(
    "--safeguard",
    type=SafeguardChoice(),
    required=True,
    help="The safeguard under test (or policy:package.module:name).",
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
@workers_option()
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS",
    callback=scheduler_address,
    help="Evaluate on a Dask cluster (e.g. tcp://host:8786) whose workers see --out.",
)
def falsify_command(
    safeguard: str,
    budget: int,
    out: Path,
    max_speed: float,
    duration: float,
    seed: int,
    scenario: str,
    cell: str | None,
    turns: int,
    popsize: int | None,
    workers: int | None,
    scheduler: str | None,
) -> None:
    """Search worker behaviours for the smallest margin SAFEGUARD leaves to a moving link."""
    from fenceless.experiments.falsify.search import FalsifyConfig, falsify

    prepare_out_dir(out)
    cfg = FalsifyConfig(
        safeguard=safeguard,
        budget=budget,
        max_speed_mps=max_speed,
        duration_s=duration,
        seed=seed,
        scenario=scenario,
        cell=cell,
        turns=turns,
        popsize=popsize,
    )

    def report(evals: int, margin: float) -> None:
        click.echo(f"{evals}/{budget} evaluations: worst margin {margin:.4f} m", err=True)

    data = falsify(cfg, out, workers=workers, scheduler=scheduler, on_generation=report)
    click.echo(
        f"{safeguard} at {max_speed:g} m/s: worst margin {data['margin_m']:.4f} m, "
        f"{data['contacts_moving']} moving contacts, {data['evaluations']} evaluations "
        f"({data['seconds_per_evaluation']:.2f} s each)"
    )
    click.echo(f"wrote {out / 'falsify.json'}, {out / 'worst_track.csv'}", err=True)
