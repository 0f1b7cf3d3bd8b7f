"""The ``fenceless`` command line (click).

Bad input ends with a one-line error naming the option or file and what was expected, exit
status 2, no traceback.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path

import click

from safety.errors import FencelessError
from safety.registry import safeguard_names


class SafeguardChoice(click.Choice):
    """The registered safeguards, read when the command line is parsed (so a safeguard
    registered after import, e.g. by a plugin or a test, is a valid choice)."""

    name = "safeguard"

    def __init__(self) -> None:
        super().__init__(safeguard_names())

    @property  # type: ignore[override]
    def choices(self) -> list[str]:
        return safeguard_names()

    @choices.setter
    def choices(self, value: object) -> None:  # set once by click.Choice.__init__
        pass


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
def cli() -> None:
    """fenceless: a simulator and benchmark for safeguards in fenceless human-robot cells."""


@cli.command("run")
@click.option(
    "--scenario",
    default="default",
    show_default=True,
    help="Built-in scenario name or a scenario .toml file.",
)
@click.option(
    "--safeguard",
    type=SafeguardChoice(),
    default="none",
    show_default=True,
    help="Safeguard that sets the robot's speed override.",
)
@click.option(
    "--duration",
    type=click.FloatRange(min=0.0, min_open=True),
    default=None,
    help="Episode length [s] (default: the scenario's).",
)
@click.option("--seed", type=int, default=1, show_default=True, help="Seed of every random draw.")
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    default=None,
    help="Folder for summary.json and trace.csv (default runs/<scenario>-<safeguard>).",
)
@click.option(
    "--worker-csv",
    type=click.Path(path_type=Path),
    default=None,
    help="Replay a recorded worker track (CSV with header t,x,y) instead.",
)
@click.option(
    "--oracle",
    is_flag=True,
    help="Ablation: sensors see only the worker, noise-free (ground truth).",
)
@click.option(
    "--safety-rate-hz",
    type=click.FloatRange(min=0.0, min_open=True),
    default=None,
    help="Safety cycle rate [Hz] (default: the scenario's, 100 Hz; at most the physics rate).",
)
@click.option(
    "--monitor-only",
    is_flag=True,
    help="Shadow mode: run and record the safeguard but do not apply its override "
    "(summary gives max_cost = calibrated_attenuator_A for predictive).",
)
@click.option("--gui", is_flag=True, help="Show the episode in PyBullet's GUI (needs a display).")
@click.option("--no-trace", is_flag=True, help="Do not write trace.csv.")
@click.option(
    "--set",
    "settings",
    multiple=True,
    metavar="KEY=VALUE",
    help="Override a safeguard setting (repeatable), e.g. --set restart_delay_s=1.0",
)
def run_command(
    scenario: str,
    safeguard: str,
    duration: float | None,
    seed: int,
    out: Path | None,
    worker_csv: Path | None,
    oracle: bool,
    safety_rate_hz: float | None,
    monitor_only: bool,
    gui: bool,
    no_trace: bool,
    settings: tuple[str, ...],
) -> None:
    """Run one headless episode of the cell and write summary.json and trace.csv."""
    from cell.world import quiet_stdout
    from experiments.episode import SUMMARY_KEYS, EpisodeConfig, run_episode
    from experiments.scenarios import load_scenario

    sc = load_scenario(scenario)
    if safety_rate_hz is not None:
        try:
            sc = dataclasses.replace(sc, safety_hz=safety_rate_hz)
        except FencelessError as exc:
            raise click.BadParameter(str(exc), param_hint="'--safety-rate-hz'") from None
    if worker_csv is not None and not worker_csv.is_file():
        raise click.BadParameter(
            f"file {str(worker_csv)!r} does not exist", param_hint="'--worker-csv'"
        )
    cfg = EpisodeConfig(
        scenario=sc,
        safeguard=safeguard,
        duration_s=sc.duration_s if duration is None else duration,
        seed=seed,
        worker_csv=worker_csv,
        gui=gui,
        oracle=oracle,
        monitor_only=monitor_only,
        safeguard_settings=parse_settings(settings),
        trace=not no_trace,
    )
    out_dir = out if out is not None else Path("runs") / f"{sc.name}-{safeguard}"
    with quiet_stdout():
        summary = run_episode(cfg, out_dir)
    click.echo(json.dumps({k: summary[k] for k in SUMMARY_KEYS}, indent=2))
    click.echo(f"wrote {out_dir / 'summary.json'}", err=True)


def parse_settings(items: tuple[str, ...]) -> dict[str, object]:
    """``KEY=VALUE`` strings -> dict; values parsed as JSON when they are JSON, else strings."""
    out: dict[str, object] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise click.BadParameter(f"{item!r}: expected KEY=VALUE", param_hint="'--set'")
        try:
            out[key] = json.loads(value)
        except json.JSONDecodeError:
            out[key] = value
    return out


def _register() -> None:
    from experiments import bench_cli, compare_cli, coverage_cli, paper_case, plots, render

    commands = (
        paper_case.command,
        bench_cli.command,
        plots.command,
        render.command,
        compare_cli.compare_command,
        compare_cli.report_command,
        coverage_cli.command,
    )
    for command in commands:
        if command.name not in cli.commands:
            cli.add_command(command)


def main(argv: list[str] | None = None) -> int:
    """Entry point: run the CLI, turning usage and input errors into one line and exit 2."""
    _register()
    try:
        rv = cli.main(args=argv, prog_name="fenceless", standalone_mode=False)
    except click.exceptions.NoArgsIsHelpError as exc:  # pragma: no cover - click >= 8.2
        click.echo(exc.ctx.get_help() if exc.ctx else str(exc))
        return 0
    except click.UsageError as exc:
        click.echo(f"fenceless: error: {exc.format_message()}", err=True)
        return 2
    except FencelessError as exc:
        click.echo(f"fenceless: error: {exc}", err=True)
        return 2
    except click.exceptions.Abort:
        click.echo("fenceless: aborted", err=True)
        return 130
    return int(rv) if isinstance(rv, int) else 0


if __name__ == "__main__":
    sys.exit(main())
