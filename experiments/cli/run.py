"""``fenceless run``: one headless episode (``summary.json``, ``trace.csv``)."""

from __future__ import annotations

import dataclasses
import json
import os
import sys
from pathlib import Path

import click

from fenceless.experiments.cli.options import (
    FiniteFloat,
    SafeguardChoice,
    cell_option,
    duration_option,
    prepare_out_dir,
    remove_empty,
    scenario_option,
    seed_option,
)
from fenceless.experiments.errors import ScenarioError
from fenceless.safety.errors import FencelessError


def has_display() -> bool:
    """Whether PyBullet's GUI can open a window: on Linux an X or Wayland display is named in
    the environment (a named display that cannot be reached still fails in PyBullet, rc 1);
    elsewhere assumed."""
    if not sys.platform.startswith("linux"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


@click.command("run")
@scenario_option()
@cell_option()
@click.option(
    "--safeguard",
    type=SafeguardChoice(),
    default="none",
    show_default=True,
    help="Safeguard that sets the robot's speed override, or a policy "
    "policy:package.module:name (a callable observation -> override).",
)
@duration_option()
@seed_option()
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
    "--max-track-speed",
    type=FiniteFloat("m/s"),
    default=None,
    help="Speed bound between the rows of --worker-csv [m/s] (default 3.0: a person); "
    "raise it for stress tests.",
)
@click.option(
    "--oracle",
    is_flag=True,
    help="Ablation: sensors see only the worker, noise-free (ground truth).",
)
@click.option(
    "--safety-rate-hz",
    type=FiniteFloat("Hz"),
    default=None,
    help="Safety cycle rate [Hz] (default: the scenario's, 100 Hz; a divisor of the physics rate).",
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
    help="Override a safeguard setting (repeatable; parsed by the setting's type; dotted keys "
    "reach a layer: predictive.alpha=10), e.g. --set restart_delay_s=1.0",
)
def run_command(
    scenario: str,
    cell: str | None,
    safeguard: str,
    duration: float | None,
    seed: int,
    out: Path | None,
    worker_csv: Path | None,
    max_track_speed: float | None,
    oracle: bool,
    safety_rate_hz: float | None,
    monitor_only: bool,
    gui: bool,
    no_trace: bool,
    settings: tuple[str, ...],
) -> None:
    """Run one headless episode of the cell and write summary.json and trace.csv."""
    from fenceless.cell.sim.world import quiet_stdout
    from fenceless.experiments.batch.grid import path_part
    from fenceless.experiments.batch.settings import parse_settings
    from fenceless.experiments.episode import SUMMARY_KEYS, EpisodeConfig, run_episode
    from fenceless.experiments.scenarios.scenario import load_scenario

    if gui and not has_display():
        raise click.BadParameter(
            "no display (DISPLAY and WAYLAND_DISPLAY are unset); expected a desktop session, "
            "or run without --gui and watch the run with `fenceless render RUN_DIR`",
            param_hint="'--gui'",
        )
    sc = load_scenario(scenario, cell)
    if safety_rate_hz is not None:
        try:
            sc = dataclasses.replace(sc, safety_hz=safety_rate_hz)
        except FencelessError as exc:
            raise click.BadParameter(str(exc), param_hint="'--safety-rate-hz'") from None
    if worker_csv is not None and not worker_csv.is_file():
        problem = "is a directory" if worker_csv.is_dir() else "does not exist"
        raise click.BadParameter(
            f"{str(worker_csv)!r} {problem}; expected a CSV file with header t,x,y",
            param_hint="'--worker-csv'",
        )
    if max_track_speed is not None and worker_csv is None:
        raise click.BadParameter(
            "only applies to a replayed track; expected --worker-csv FILE with it",
            param_hint="'--max-track-speed'",
        )
    typed = parse_settings(safeguard, settings)
    try:
        cfg = EpisodeConfig(
            scenario=sc,
            safeguard=safeguard,
            duration_s=sc.duration_s if duration is None else duration,
            seed=seed,
            worker_csv=worker_csv,
            gui=gui,
            oracle=oracle,
            monitor_only=monitor_only,
            safeguard_settings=typed,
            trace=not no_trace,
            max_track_speed_mps=max_track_speed,
        )
    except FencelessError as exc:
        if duration is not None and str(exc).startswith("duration_s"):
            raise click.BadParameter(str(exc), param_hint="'--duration'") from None
        raise
    default = (
        f"{sc.name}-{safeguard}"
        if sc.cell.is_default
        else (f"{sc.cell.name}-{sc.name}-{safeguard}")
    )
    out_dir = out if out is not None else Path("runs") / path_part(default)
    created = prepare_out_dir(out_dir)
    try:
        with quiet_stdout():
            summary = run_episode(cfg, out_dir)
    except OSError as exc:
        remove_empty(created)
        raise ScenarioError(f"episode not completed: {exc}") from None
    except BaseException:
        remove_empty(created)
        raise
    click.echo(json.dumps({k: summary[k] for k in SUMMARY_KEYS}, indent=2))
    click.echo(f"wrote {out_dir / 'summary.json'}", err=True)
