"""``fenceless bench``: what one control cycle costs, piece by piece (prints figures, asserts none).

Each piece is timed over many repetitions in the default cell with a worker standing in the arm's
sweep; the table gives the median and the 90th percentile in microseconds. The machine is noisy:
compare figures from one run, not across runs.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from functools import partial

import click
import numpy as np
from tabulate import tabulate

from cell import Cell
from cell.planned import PathView
from cell.timer import PathTimer
from safety.registry import make_safeguard, safeguard_names


def _time(fn: Callable[[], object], n: int) -> tuple[float, float]:
    samples = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t0)
    samples.sort()
    return 1e6 * statistics.median(samples), 1e6 * samples[int(0.9 * (len(samples) - 1))]


BENCH_CYCLE_S = 0.01
"""Safety-cycle period the benchmarked safeguards are built for (the scenarios' 100 Hz)."""


def bench_rows(n: int = 2000) -> list[tuple[str, float, float]]:
    """(piece, median µs, p90 µs) for every piece of the control cycle."""
    with Cell(rng=np.random.default_rng(0)) as cell:
        background = cell.record_background(n_sweeps=3)
        cell.place_worker(0, np.array([0.15, 0.62]))
        timer = PathTimer(cell.timer_config)
        tau = 0.8
        q, dq, _ = cell.path.sample(tau)
        cell.robot.set_joint_state(q, dq)
        cell.world.step()
        rows: list[tuple[str, float, float]] = []

        def add(name: str, fn: Callable[[], object], reps: int = n) -> None:
            rows.append((name, *_time(fn, reps)))

        add("physics step (stepSimulation)", cell.world.step)
        add("path timer step + path sample", lambda: (timer.step(), cell.path.sample(tau)))
        add("robot set_joint_state", lambda: cell.robot.set_joint_state(q, dq))
        add("tool speed (Pinocchio)", lambda: cell.tool_speed(q, dq))
        add("ground truth: contacts + separation", lambda: cell.truth.measure(0.0, q, dq, 0.0))
        add("robot state for safety (Pinocchio)", lambda: cell.robot_state(0.0, q, dq, 1.0))
        by_kind = {s.spec.kind: s for s in cell.sensors}
        for kind, sim in sorted(by_kind.items()):
            add(f"sensor update: {kind} ({sim.spec.n_rays} rays)", partial(sim.measure, 0.0), 300)
        readings = {s.name: s.measure(1.0) for s in cell.sensors}
        state = cell.robot_state(1.0, q, dq, 1.0)
        view = PathView(cell.geometry, tau, 1.0)
        context = cell.safeguard_context(background, cycle_time_s=BENCH_CYCLE_S)
        for name in safeguard_names():
            sg = make_safeguard(name, context)
            add(f"safeguard update: {name}", partial(sg.update, 1.0, readings, state, view), 500)
        return rows


@click.command("bench")
@click.option("--repeat", type=click.IntRange(min=10), default=2000, show_default=True)
def command(repeat: int) -> None:
    """Print the cost of each piece of one control cycle (median and p90, µs)."""
    from cell.world import quiet_stdout

    with quiet_stdout():
        rows = bench_rows(repeat)
    click.echo(tabulate(rows, headers=["piece", "median µs", "p90 µs"], floatfmt=".1f"))
