"""``fenceless render RUN_DIR``: a run's top-view animation (GIF) from its saved files."""

from __future__ import annotations

from pathlib import Path

import click

from fenceless.experiments.cli.options import prepare_out_file
from fenceless.experiments.report.render import DEFAULT_EVERY, DEFAULT_FPS


@click.command("render")
@click.argument("run_dir", type=click.Path(path_type=Path))
@click.option(
    "--out",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="GIF file (default RUN_DIR/episode.gif).",
)
@click.option(
    "--fps",
    type=click.IntRange(min=1),
    default=DEFAULT_FPS,
    show_default=True,
    help="Frames per second.",
)
@click.option(
    "--every",
    type=click.IntRange(min=1),
    default=DEFAULT_EVERY,
    show_default=True,
    help="One frame per K trace rows (the trace is at 50 Hz).",
)
def render_command(run_dir: Path, out: Path | None, fps: int, every: int) -> None:
    """Animate one run (top view, GIF) from its saved trace.csv and summary.json."""
    from fenceless.experiments.report.render import render_episode

    if run_dir.is_dir():
        prepare_out_file(
            run_dir / "episode.gif" if out is None else out, "RUN_DIR" if out is None else "--out"
        )
    click.echo(str(render_episode(run_dir, out, fps=fps, every=every)))
