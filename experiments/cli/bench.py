"""``fenceless bench [--quick] [--json] [--out FILE]``: the tables of
:mod:`fenceless.experiments.bench.measure`.

The table shows each figure next to the project's target (issue "Performance"); the JSON has
the keys of :data:`fenceless.experiments.bench.measure.JSON_KEYS` and more. pybullet's C-level
prints are kept off stdout while measuring, so ``--json`` output is parseable.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import click
from tabulate import tabulate

from fenceless.experiments.atomic import atomic_write_text
from fenceless.experiments.bench.measure import HORIZON_INTERVALS, QUICK, BenchConfig, run_bench
from fenceless.experiments.cli.options import (
    cell_option,
    duration_option,
    prepare_out_file,
    scenario_option,
    seed_option,
)

EVAL_P99_TARGETS_US = {"predictive": 30.0, "ssm": 15.0, "zones": 15.0}
TARGETS: dict[str, Any] = {
    "eval_p99_us": EVAL_P99_TARGETS_US,
    "real_time_factor": 50.0,
    "step_ratio": 3.0,
    "speedup_2": 1.7,
    "cold_start_ratio": 2.0,
}
"""The targets of issue 20 ("Performance": predictive's p99 at its default 101 samples; the
cold start's first run over a warm one)."""


def tables(result: dict[str, Any]) -> str:
    """The human-readable report of one bench result."""
    lat = []
    for name, p99 in result["eval_p99_us"].items():
        target = EVAL_P99_TARGETS_US.get(name)
        lat.append(
            [
                name,
                result["eval_median_us"][name],
                p99,
                result["eval_p99_of_fastest_us"][name],
                result["eval_max_us"][name],
                "" if target is None else f"p99 <= {target:g}",
            ]
        )
    for n, row in result["eval_by_horizon"].items():
        lat.append(
            [
                f"predictive, {n} intervals ({row['prediction_samples']} samples)",
                row["median_us"],
                row["p99_us"],
                row["p99_of_fastest_us"],
                row["max_us"],
                "",
            ]
        )
    steps = _step_rows(result)
    rtf = [
        [
            name,
            value,
            result["real_time_factor_cpu"][name],
            result["episode_step_us"][name],
            f">= {TARGETS['real_time_factor']:g}",
        ]
        for name, value in result["real_time_factor"].items()
    ]
    b = result["batch"]
    batch = [
        ["1 process", result["episodes_per_s"]["1"], ""],
        ["2 processes", result["episodes_per_s"]["2"], ""],
        ["speedup", result["speedup_2"], ">= 1.7 (two free cores)"],
    ]
    parts = sorted(
        ((k, v) for k, v in result["breakdown_us"].items() if k != "total"),
        key=lambda kv: -kv[1],
    )
    parts.append(("total", result["breakdown_us"]["total"]))
    inp = result["inputs"]
    out = [
        f"safeguard evaluation [µs], {inp['evaluations']} evaluations on "
        f"{inp['recorded_cycles']} cycles recorded from {inp['scenario']!r} "
        f"({inp['duration_s']:g} s, seed {inp['seed']})",
        tabulate(
            lat,
            headers=["safeguard", "median", "p99", "p99 of fastest", "max", "target"],
            floatfmt=".1f",
        ),
        "",
        "cell step [µs per physics step]",
        tabulate(steps, headers=["", "µs", "target"], floatfmt=".2f"),
        "",
        f"real-time factor, {inp['scenario']!r} episode of {inp['duration_s']:g} s",
        tabulate(
            rtf,
            headers=["safeguard", "wall", "CPU", "loop µs/step", "target"],
            floatfmt=".2f",
        ),
        "",
        f"batch throughput: {b['episodes']} episodes of {b['episode_duration_s']:g} s "
        f"under {result['full_step_safeguard']!r} [episodes/s]",
        tabulate(batch, headers=["", "episodes/s", "target"], floatfmt=".3f"),
        "",
        f"breakdown of the {result['full_step_safeguard']!r} closed loop [µs per physics step]",
        tabulate(parts, headers=["component", "µs"], floatfmt=".2f"),
        *_wait_tables(result),
    ]
    return "\n".join(out)


def _wait_tables(result: dict[str, Any]) -> list[str]:
    """The cold start, the falsifier's rate and the scaling tables."""
    cold = [
        [name, row["first_s"], row["warm_s"], row["ratio"], f"<= {TARGETS['cold_start_ratio']:g}"]
        for name, row in result["cold_start_s"].items()
    ]
    f = result["falsify"]
    scaled = [
        [family, n, us, us / next(iter(rows.values()))]
        for family, rows in result["scaling_us"].items()
        for n, us in rows.items()
    ]
    return [
        "",
        "cold start: `fenceless run` with numba's cache empty, then warm [s]",
        tabulate(cold, headers=["safeguard", "first", "warm", "ratio", "target"], floatfmt=".2f"),
        "",
        f"falsifier: {f['evaluations']} evaluations of {f['episode_duration_s']:g} s episodes "
        f"on {f['workers']} processes in {f['search_wall_time_s']:.1f} s: "
        f"{result['falsify_evals_per_s']:.2f} evaluations/s",
        "",
        "scaling: µs per physics step (predictive, every sensor simulated)",
        tabulate(scaled, headers=["", "count", "µs", "over the first"], floatfmt=".2f"),
    ]


def _step_rows(result: dict[str, Any]) -> list[list[Any]]:
    """The cell step table's rows: bare and full step, their ratio, and a second cell's."""
    steps = [
        ["bare step (robot, workers, ground truth)", result["bare_step_us"], ""],
        [f"full step ({result['full_step_safeguard']})", result["full_step_us"], ""],
        ["ratio full / bare", result["step_ratio"], "<= 3"],
    ]
    cells = result.get("cell_step_us", {})
    if len(cells) > 1:  # a non-default cell beside the default, measured in this run
        this = result["inputs"]["cell"]
        for name, row in cells.items():
            steps.append([f"cell {name}: bare step", row["bare_step_us"], ""])
            steps.append([f"cell {name}: full step", row["full_step_us"], ""])
        other = next(n for n in cells if n != this)
        ratio = cells[this]["full_step_us"] / cells[other]["full_step_us"]
        steps.append([f"full step {this} / {other}", ratio, "<= 3"])
    return steps


@click.command("bench")
@click.option("--quick", is_flag=True, help="A small but real run of every measurement (CI).")
@click.option("--json", "as_json", is_flag=True, help="Print the JSON instead of the tables.")
@click.option(
    "--out",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Also write the JSON to this file (atomically).",
)
@scenario_option("Scenario name or TOML.")
@cell_option()
@duration_option("Episode length [s] (default 30, --quick 3).")
@click.option(
    "--evaluations",
    type=click.IntRange(min=1),
    help="Evaluations per latency figure (default 10000, --quick 300).",
)
@seed_option()
def bench_command(
    quick: bool,
    as_json: bool,
    out: Path | None,
    scenario: str,
    cell: str | None,
    duration: float | None,
    evaluations: int | None,
    seed: int,
) -> None:
    """Measure safeguard latency, step cost, real-time factor, batch speedup and breakdown."""
    from fenceless.cell.sim.world import quiet_stdout

    if out is not None:
        prepare_out_file(out)
    base = QUICK if quick else BenchConfig()
    cfg = dataclasses.replace(
        base,
        scenario=scenario,
        duration_s=duration if duration is not None else base.duration_s,
        evaluations=evaluations if evaluations is not None else base.evaluations,
        seed=seed,
        cell=cell,
    )
    from fenceless.experiments.scenarios.scenario import load_scenario

    load_scenario(scenario, cell)  # a bad scenario or cell: the one line, before any work

    def say(msg: str) -> None:
        click.echo(f"bench: {msg}", err=True)

    with quiet_stdout():
        result = run_bench(cfg, progress=say)
    text = json.dumps(result, indent=2)
    if out is not None:
        atomic_write_text(out, text + "\n")
    click.echo(text if as_json else tables(result))


__all__ = ["HORIZON_INTERVALS", "bench_command", "tables"]
