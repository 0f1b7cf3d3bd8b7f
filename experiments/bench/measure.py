"""``fenceless bench``: what the simulator and each safeguard cost, measured in one run.

Prints figures and asserts none (speed goals are read, never tested). Everything is measured in
this process, one after the other, on the default scenario (``--scenario``):

* **evaluation latency** of every registered safeguard (median, p99, max over
  ``--evaluations`` calls of ``update``; the thread's CPU time per call, so what a free core
  gives, with the wall-time p99 beside it; and ``eval_p99_of_fastest_us``, the p99 over the
  recorded inputs of each input's fastest replay: on this shared machine the slowest 1 % of
  evaluations were different inputs in each pass (2 of 30 in common, measured), so the
  plain p99 is mostly the machine's interruptions and this one what the inputs cost) on
  inputs recorded from a real episode: the default scenario with the robot at full speed
  (safeguard ``none``) and every sensor simulated, so each safeguard sees the same readings,
  robot states and path views; the recording is replayed as often as needed, each pass with a
  fresh safeguard (built outside the timing). ``predictive`` is also timed at 50, 200 and 800
  horizon intervals (``prediction_step_s = horizon_s / n``);
* the **bare step**: the mean CPU time of the cell's stepping with no sensor simulated and no
  safeguard (robot, workers, ground truth), per physics step, in an episode under ``none``;
* the **full step**: the mean CPU time of one physics step of the closed loop under
  ``predictive`` (cell step, its sensors, the safeguard at its rate, the recorder, the trace),
  and its ratio to the bare step;
* the **real-time factor** of the default episode under every safeguard: simulated time over
  the episode's wall time (set-up included), and over its process CPU time;
* **batch throughput** with 1 and 2 local worker processes
  (``fenceless.experiments.batch.executors``), the same episodes each time, and the speedup;
* a **breakdown** of the closed-loop step under ``predictive`` by component, in µs per physics
  step: exclusive times of timed wrappers (:mod:`fenceless.experiments.bench.stopwatch`) in one
  instrumented episode; ``loop rest`` is what no wrapper covers (recorder, trace rows, the loop
  itself);
* the **cold start** (``cold_start_s``: :mod:`fenceless.experiments.bench.cold_start`), the
  **falsifier's evaluations per second** (``falsify_evals_per_s``:
  :mod:`fenceless.experiments.bench.falsify_rate`) and the step's **scaling** with 1-8 people
  and 8-32 sensors (``scaling_us``: :mod:`fenceless.experiments.bench.scaling`).

The machine is shared and noisy: compare figures from one run, not across runs.
"""

from __future__ import annotations

import dataclasses
import gc
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

import fenceless.cell.cell as cell_module
import fenceless.cell.people.steps as worker_steps_module
from fenceless.cell import Cell
from fenceless.experiments.bench.cold_start import COLD_SAFEGUARDS, cold_start
from fenceless.experiments.bench.falsify_rate import falsify_rate
from fenceless.experiments.bench.scaling import growth, scaling
from fenceless.experiments.bench.stopwatch import Stopwatch, wrap_all
from fenceless.experiments.episode import EpisodeConfig, run_episode
from fenceless.experiments.errors import ScenarioError
from fenceless.experiments.scenarios.scenario import load_scenario
from fenceless.safety.base import Observation, Safeguard, SafeguardContext
from fenceless.safety.registry import make_safeguard, safeguard_names

HORIZON_INTERVALS = (50, 200, 800)
"""Horizon sample counts at which ``predictive`` is timed (intervals over ``horizon_s``)."""

JSON_KEYS = (
    "eval_p99_us",
    "eval_median_us",
    "eval_p99_us_by_horizon",
    "bare_step_us",
    "full_step_us",
    "step_ratio",
    "real_time_factor",
    "episodes_per_s",
    "speedup_2",
    "breakdown_us",
    "cold_start_s",
    "falsify_evals_per_s",
    "scaling_us",
)
"""The keys of ``fenceless bench --json`` (the public interface; the JSON holds more)."""

FULL_STEP_SAFEGUARD = "predictive"
"""The safeguard of the full closed-loop step and of the breakdown."""


@dataclass(frozen=True)
class BenchConfig:
    """What the bench runs.

    Attributes:
        scenario: the scenario (a library name or a TOML file).
        duration_s: length of every episode but the batch's [s].
        evaluations: evaluations per safeguard latency figure (>= 1).
        batch_episodes: episodes of the throughput batch (>= 2).
        batch_duration_s: length of each batch episode [s].
        seed: seed of the episodes (the batch uses seed, seed + 1, ...).
        cell: the cell (a built-in name or a cell file); None: the scenario's own. A cell
            other than the default also gets the default cell's step costs beside its own
            (``cell_step_us``), measured in the same run.
        cold_start_duration_s: the ``fenceless run --duration`` of the cold-start runs [s].
        cold_safeguards: the safeguards whose cold start is timed.
        falsify_budget: evaluations of the timed falsifier search (>= 1).
        falsify_duration_s: its episodes' length [s].
        scaling_duration_s: the length of each scaling episode [s].
    """

    scenario: str = "default"
    duration_s: float = 30.0
    evaluations: int = 10_000
    batch_episodes: int = 4
    batch_duration_s: float = 10.0
    seed: int = 1
    cell: str | None = None
    cold_start_duration_s: float = 3.0
    cold_safeguards: tuple[str, ...] = COLD_SAFEGUARDS
    falsify_budget: int = 24
    falsify_duration_s: float = 12.0
    scaling_duration_s: float = 10.0

    def __post_init__(self) -> None:
        for name in (
            "duration_s",
            "batch_duration_s",
            "cold_start_duration_s",
            "falsify_duration_s",
            "scaling_duration_s",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ScenarioError(f"bench {name} = {v!r}, expected a number > 0")
        if self.evaluations < 1:
            raise ScenarioError(f"bench evaluations = {self.evaluations}, expected >= 1")
        if self.batch_episodes < 2:
            raise ScenarioError(f"bench batch_episodes = {self.batch_episodes}, expected >= 2")
        if self.falsify_budget < 1:
            raise ScenarioError(f"bench falsify_budget = {self.falsify_budget}, expected >= 1")


QUICK = BenchConfig(
    duration_s=3.0,
    evaluations=300,
    batch_episodes=2,
    batch_duration_s=1.0,
    cold_start_duration_s=1.0,
    cold_safeguards=("none",),
    falsify_budget=2,
    falsify_duration_s=3.0,
    scaling_duration_s=1.0,
)
"""``--quick``: a small but real version of every measurement (CI checks that it works)."""

Inputs = list[Observation]


def _episode(cfg: BenchConfig, safeguard: str, **kw: Any) -> EpisodeConfig:
    return EpisodeConfig(
        scenario=load_scenario(cfg.scenario, cfg.cell),
        safeguard=safeguard,
        duration_s=cfg.duration_s,
        seed=cfg.seed,
        **kw,
    )


def record_inputs(cfg: BenchConfig) -> tuple[SafeguardContext, Inputs]:
    """The safeguard context and every ``update``'s arguments of an episode under ``none``
    (robot at full speed) with all sensors simulated."""
    inputs: Inputs = []
    got: dict[str, Any] = {}

    def instrument(cell: Cell, safeguard: Safeguard[Any]) -> None:
        got["context"] = safeguard.context
        original = safeguard.update

        def recording(observation: Observation) -> Any:
            inputs.append(observation)
            return original(observation)

        safeguard.update = recording  # type: ignore[method-assign]

    run_episode(_episode(cfg, "none", trace=False, all_sensors=True), instrument=instrument)
    return got["context"], inputs


def bare_step_us(cfg: BenchConfig) -> float:
    """Mean CPU time of the cell's stepping per physics step [µs] with no sensor simulated
    (episode under ``none``: robot, workers, ground truth)."""
    sw = Stopwatch(time.thread_time)
    steps: list[int] = []

    def instrument(cell: Cell, safeguard: Safeguard[Any]) -> None:
        cell.use_sensors(())
        sw.wrap("advance", cell, "advance")

    with sw.active():
        summary = run_episode(_episode(cfg, "none", trace=False), instrument=instrument)
    steps.append(int(summary["steps"]))
    return 1e6 * sw.seconds["advance"] / steps[0]


def eval_latency(
    context: SafeguardContext,
    inputs: Inputs,
    name: str,
    evaluations: int,
    settings: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Latency of ``update`` [µs] over ``evaluations`` calls replaying ``inputs``: the
    thread's CPU time per call (what it costs on a free core; the figures quoted) and the
    wall time (which adds whatever else the machine does)."""
    cpu = np.empty(evaluations)
    wall = np.empty(evaluations)
    which = np.empty(evaluations, dtype=np.int64)  # the replayed input of each evaluation
    k = 0
    sg = make_safeguard(name, context, **dict(settings or {}))
    derived = sg.settings().get("derived", {})
    clock = time.perf_counter_ns
    cpu_clock = time.thread_time_ns
    while k < evaluations:
        sg = make_safeguard(name, context, **dict(settings or {}))
        gc.collect()
        for j, observation in enumerate(inputs):
            if k == evaluations:
                break
            w0 = clock()
            c0 = cpu_clock()
            sg.update(observation)
            cpu[k] = cpu_clock() - c0
            wall[k] = clock() - w0
            which[k] = j
            k += 1
    cpu_us = cpu / 1e3
    wall_us = wall / 1e3
    # Each input's fastest replay: what the input costs with the machine's interruptions
    # (which strike different evaluations in each pass) taken out.
    fastest = np.full(len(inputs), np.inf)
    np.minimum.at(fastest, which, cpu_us)
    fastest = fastest[np.isfinite(fastest)]
    return {
        "median_us": float(np.median(cpu_us)),
        "p99_us": float(np.percentile(cpu_us, 99)),
        "max_us": float(cpu_us.max()),
        "wall_median_us": float(np.median(wall_us)),
        "wall_p99_us": float(np.percentile(wall_us, 99)),
        "p99_of_fastest_us": float(np.percentile(fastest, 99)),
        "passes": evaluations / len(inputs),
        "evaluations": evaluations,
        "prediction_samples": derived.get("prediction_samples")
        if isinstance(derived, dict)
        else None,
    }


def real_time_factors(cfg: BenchConfig) -> dict[str, dict[str, float]]:
    """Per safeguard: the default episode's real-time factor (wall, CPU) and loop cost/step."""
    out: dict[str, dict[str, float]] = {}
    for name in safeguard_names():
        cpu0 = time.process_time()
        summary = run_episode(_episode(cfg, name))
        cpu = time.process_time() - cpu0
        out[name] = {
            "real_time_factor": summary["duration_s"] / summary["wall_time_s"],
            "real_time_factor_cpu": summary["duration_s"] / cpu,
            "wall_time_s": summary["wall_time_s"],
            "step_us": summary["cost_per_step_cpu_us"],
            "step_wall_us": summary["cost_per_step_us"],
        }
    return out


def _breakdown_targets(cell: Cell, sg: Safeguard[Any]) -> list[tuple[str, object, str]]:
    targets: list[tuple[str, object, str]] = [
        ("cell step (rest)", cell, "advance"),
        ("path timer", cell.timer, "step"),
        ("path sample", cell.path, "sample_many"),
        ("worker motion", worker_steps_module, "motion_states"),
        ("exact distances", cell.separation, "exact_distances"),
        ("ground truth (no query)", cell.truth, "skip"),
        ("ground truth (no query)", cell.truth, "threshold"),
        ("tool speed (table)", cell.path_kinematics, "tool_speed"),
        ("broad phase", cell.separation, "lower_bounds"),
        ("ground truth queries", cell.truth, "measure"),
        ("simulator sync (resets, collision detection)", cell.separation, "sync"),
        ("sensors", cell_module, "sense_many"),
        ("sensor faults", cell.faults, "apply"),
        ("observe (rest)", cell, "observe"),
        ("robot state (Pinocchio)", cell, "robot_state"),
        ("trace kinematics", cell.kinematics, "tool_position"),
        ("trace kinematics", cell, "hand_positions"),
        ("safeguard: perception (filter)", sg, "update"),
        ("safeguard: decide (rest)", sg, "decide"),
        ("safeguard: localization", sg, "_locate"),
        ("safeguard: localization", sg, "_partial_distance"),
        ("safeguard: tracking and prediction", getattr(sg, "tracker", None), "add"),
        ("safeguard: tracking and prediction", getattr(sg, "tracker", None), "predict"),
        ("safeguard: planned path", sg, "_planned"),
        ("safeguard: horizon check", getattr(sg, "horizon", None), "first_overlap"),
        ("safeguard: presence", getattr(sg, "presence", None), "update"),
    ]
    for body in cell.bodies:
        targets.append(("worker heading", body, "next_heading"))
    return targets


def breakdown(
    cfg: BenchConfig,
    safeguard: str = FULL_STEP_SAFEGUARD,
    clock: Callable[[], float] = time.perf_counter,
) -> dict[str, float]:
    """µs per physics step by component of the closed loop under ``safeguard`` (one
    instrumented episode; ``loop rest`` = the loop's time no wrapper covers)."""
    sw = Stopwatch(clock)

    def instrument(cell: Cell, sg: Safeguard[Any]) -> None:
        wrap_all(sw, _breakdown_targets(cell, sg))

    with sw.active():
        summary = run_episode(_episode(cfg, safeguard), instrument=instrument)
    n = summary["steps"]
    out = {label: 1e6 * s / n for label, s in sw.seconds.items() if sw.calls[label]}
    cpu = clock in (time.thread_time, time.process_time)
    total = float(summary["cost_per_step_cpu_us" if cpu else "cost_per_step_us"])
    out["loop rest (recorder, trace rows, loop)"] = max(0.0, total - sum(out.values()))
    out["total"] = total
    return out


def batch_throughput(cfg: BenchConfig) -> dict[str, Any]:
    """Episodes per second of one batch with 1 and with 2 local worker processes."""
    from fenceless.experiments.batch.executors import Task, run_pool
    from fenceless.experiments.batch.grid import EpisodeSpec

    sc = load_scenario(cfg.scenario, cfg.cell)
    tasks = [
        Task(EpisodeSpec(sc, FULL_STEP_SAFEGUARD, cfg.seed + k, cfg.batch_duration_s), False)
        for k in range(cfg.batch_episodes)
    ]
    out: dict[str, Any] = {"episodes": len(tasks), "episode_duration_s": cfg.batch_duration_s}
    failed: list[str] = []

    def on_done(task: Task, outcome: Any) -> None:
        if outcome.status != "ok":
            failed.append(f"{task.spec.episode_id}: {outcome.error}")

    per_s: dict[str, float] = {}
    for workers in (1, 2):
        t0 = time.perf_counter()
        run_pool(tasks, workers, on_done)
        per_s[str(workers)] = len(tasks) / (time.perf_counter() - t0)
    if failed:
        raise ScenarioError(f"bench batch episode failed: {failed[0]}")
    out["episodes_per_s"] = per_s
    out["speedup_2"] = per_s["2"] / per_s["1"]
    return out


Progress = Callable[[str], None]


def run_bench(cfg: BenchConfig, progress: Progress | None = None) -> dict[str, Any]:
    """Every measurement of the module docstring, as the ``--json`` mapping."""
    say = progress or (lambda _msg: None)
    say("recording safeguard inputs")
    context, inputs = record_inputs(cfg)
    latency: dict[str, dict[str, Any]] = {}
    for name in safeguard_names():
        say(f"timing {name}")
        latency[name] = eval_latency(context, inputs, name, cfg.evaluations)
    by_horizon: dict[str, dict[str, Any]] = {}
    for n in HORIZON_INTERVALS:
        say(f"timing predictive at {n} horizon intervals")
        by_horizon[str(n)] = eval_latency(
            context,
            inputs,
            "predictive",
            cfg.evaluations,
            {"prediction_step_s": 2.0 / n, "horizon_s": 2.0},
        )
    say("bare step")
    bare = bare_step_us(cfg)
    say("real-time factors")
    rtf = real_time_factors(cfg)
    full = rtf[FULL_STEP_SAFEGUARD]["step_us"] if FULL_STEP_SAFEGUARD in rtf else math.nan
    say("breakdown")
    parts = breakdown(cfg)
    say("batch throughput")
    batch = batch_throughput(cfg)
    waits = _waits(cfg, say)
    cell = load_scenario(cfg.scenario, cfg.cell).cell
    cells = {cell.name: {"bare_step_us": bare, "full_step_us": full}}
    if not cell.is_default:
        say("the default cell's steps, for comparison")
        default = dataclasses.replace(cfg, cell=None)
        d_full = run_episode(_episode(default, FULL_STEP_SAFEGUARD))["cost_per_step_cpu_us"]
        name = load_scenario(cfg.scenario).cell.name
        cells[name] = {"bare_step_us": bare_step_us(default), "full_step_us": d_full}
    return {
        "eval_p99_us": {k: v["p99_us"] for k, v in latency.items()},
        "eval_median_us": {k: v["median_us"] for k, v in latency.items()},
        "eval_p99_us_by_horizon": {k: v["p99_us"] for k, v in by_horizon.items()},
        "bare_step_us": bare,
        "full_step_us": full,
        "step_ratio": full / bare,
        "real_time_factor": {k: v["real_time_factor"] for k, v in rtf.items()},
        "episodes_per_s": batch["episodes_per_s"],
        "speedup_2": batch["speedup_2"],
        "breakdown_us": parts,
        "eval_max_us": {k: v["max_us"] for k, v in latency.items()},
        "eval_wall_p99_us": {k: v["wall_p99_us"] for k, v in latency.items()},
        "eval_p99_of_fastest_us": {k: v["p99_of_fastest_us"] for k, v in latency.items()},
        "eval_by_horizon": by_horizon,
        "real_time_factor_cpu": {k: v["real_time_factor_cpu"] for k, v in rtf.items()},
        "episode_step_us": {k: v["step_us"] for k, v in rtf.items()},
        "cell_step_us": cells,
        "inputs": {
            "scenario": cfg.scenario,
            "cell": cell.name,
            "recorded_cycles": len(inputs),
            "evaluations": cfg.evaluations,
            "duration_s": cfg.duration_s,
            "seed": cfg.seed,
        },
        "batch": batch,
        "full_step_safeguard": FULL_STEP_SAFEGUARD,
        **waits,
    }


def _waits(cfg: BenchConfig, say: Progress) -> dict[str, Any]:
    """What a user waits for and how the step grows: the cold start, the falsifier's rate and
    the scaling episodes (:mod:`~fenceless.experiments.bench.cold_start`,
    :mod:`~fenceless.experiments.bench.falsify_rate`,
    :mod:`~fenceless.experiments.bench.scaling`)."""
    say("scaling with workers and sensors")
    sc = load_scenario(cfg.scenario, cfg.cell)
    scaled = scaling(sc, cfg.scaling_duration_s, cfg.seed)
    say("falsifier evaluations per second")
    rate = falsify_rate(
        cfg.scenario, cfg.cell, cfg.falsify_budget, cfg.falsify_duration_s, cfg.seed
    )
    say("cold start (numba's cache empty, then warm)")
    cold = cold_start(
        cfg.scenario, cfg.cell, cfg.cold_start_duration_s, cfg.seed, cfg.cold_safeguards
    )
    return {
        "cold_start_s": cold,
        "falsify_evals_per_s": rate["evals_per_s"],
        "scaling_us": scaled,
        "scaling_growth": {k: growth(v) for k, v in scaled.items()},
        "falsify": rate,
    }
