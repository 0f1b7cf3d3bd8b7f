"""``fenceless plot RUN_DIR``: a run's override, speeds and separation over time (PNG)."""

from __future__ import annotations

from pathlib import Path

import click

from fenceless.experiments.cli.options import prepare_out_file


@click.command("plot")
@click.argument("run_dir", type=click.Path(file_okay=False, path_type=Path))
@click.option(
    "--out",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="PNG file (default RUN_DIR/episode.png).",
)
def plot_command(run_dir: Path, out: Path | None) -> None:
    """Plot one run (override, speeds, separation) from its saved trace.csv."""
    from fenceless.experiments.report.plots import plot_episode

    prepare_out_file(
        run_dir / "episode.png" if out is None else out, "RUN_DIR" if out is None else "--out"
    )
    click.echo(str(plot_episode(run_dir, out)))
