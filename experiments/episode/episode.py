"""One headless episode you step: the control cycle of the design, scored by ground truth.

:class:`Episode` owns everything an episode sets up (the seeds, the cell, the empty-cell
background, the safeguard and its context, the sensors it reads, the recorder and the trace):

* :meth:`Episode.reset` builds it for a seed and runs the first safety cycle (the robot starts
  at full speed: nothing has been decided yet), returning the first
  :class:`~fenceless.safety.base.Observation`;
* :meth:`Episode.step` is one safety cycle: the safeguard's :class:`Decision` on the newest
  observation (or an override you pass, e.g. a Gymnasium policy's action), then the cell
  advanced to the next safety cycle with that override held (every physics step in between is
  scored; a trace row is written at the trace rate);
* :meth:`Episode.summary` and :meth:`Episode.write` give the results (``summary.json``,
  ``trace.csv``, written atomically); :meth:`Episode.close` releases the world (a context
  manager).

:func:`run_episode` runs one to its end. ::

    with Episode(EpisodeConfig(load_scenario("reach_in"), safeguard="ssm")) as ep:
        ep.reset()
        while not ep.done:
            s = ep.step()
            print(f"{s.step.t:5.2f} s  override {s.override:.2f}  sep {s.step.separation_m:.2f} m")
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Self

import numpy as np

from fenceless.cell.cell import Cell
from fenceless.cell.config import CellConfig
from fenceless.cell.errors import CellError
from fenceless.cell.outputs import Chunk, StepResult
from fenceless.experiments.atomic import atomic_write_text
from fenceless.experiments.episode.config import EpisodeConfig, episode_workers
from fenceless.experiments.episode.recorder import Recorder
from fenceless.experiments.episode.summary import episode_summary
from fenceless.experiments.episode.trace import TraceWriter
from fenceless.safety.base import Observation, Safeguard
from fenceless.safety.decision import Decision
from fenceless.safety.registry import make_safeguard

Instrument = Callable[[Cell, Safeguard[Any]], None]
"""Called once the cell and the safeguard are built, before the first step (benchmarks wrap
their methods with timers or recorders; the episode is otherwise unchanged)."""

EXTERNAL_REASON = "external"
"""The decision reason of an override passed to :meth:`Episode.step` (not the safeguard's)."""


@dataclass(frozen=True)
class EpisodeStep:
    """What one safety cycle of an episode did.

    Attributes:
        observation: what a safeguard may see after the cycle (the next decision's input).
        decision: the decision in force during the cycle (the safeguard's, or
            ``Decision(override, "external")`` for an override passed to :meth:`Episode.step`).
        override: the override applied during the cycle (1 in shadow mode).
        step: the cell's last physics step of the cycle (ground truth: ``separation_m``,
            ``in_contact``, ...).
        done: the episode's duration is reached (further steps are refused).
        tool_path_m: the tool's path length during the cycle, ∫ tool speed dt [m] (twice the
            cycle's share of the productivity index, eq 16).
    """

    observation: Observation
    decision: Decision
    override: float
    step: StepResult
    done: bool
    tool_path_m: float = 0.0


@dataclass
class _Pending:
    """The last chunk of a cycle, recorded once the next override is known (the recorder and
    the trace row count the override in force after a step)."""

    chunk: Chunk
    before: float
    traced: bool


class Episode:
    """One episode of ``config``, stepped one safety cycle at a time (see the module docstring).

    Args:
        config: the episode.
        instrument: see :data:`Instrument` (``fenceless bench``).
    """

    def __init__(self, config: EpisodeConfig, instrument: Instrument | None = None) -> None:
        self.config = config
        self.instrument = instrument
        sc = config.scenario
        self.dt = 1.0 / sc.physics_hz
        self.n_steps = round(config.duration_s * sc.physics_hz)
        self.safety_every = max(1, round(sc.physics_hz / sc.safety_hz))
        self.trace_every = max(1, round(sc.physics_hz / sc.trace_hz))
        self._cell: Cell | None = None
        self._safeguard: Safeguard[Any] | None = None
        self._k = 0
        self.seed = config.seed
        self.cycle_tool_path_m = 0.0
        """∫ tool speed dt over the last cycle run [m] (:attr:`EpisodeStep.tool_path_m`)."""

    # ------------------------------------------------------------------ the parts

    @property
    def cell(self) -> Cell:
        """The cell (after :meth:`reset`)."""
        if self._cell is None:
            raise CellError("the episode has not been reset: call reset() first")
        return self._cell

    @property
    def safeguard(self) -> Safeguard[Any]:
        """The safeguard (after :meth:`reset`)."""
        if self._safeguard is None:
            raise CellError("the episode has not been reset: call reset() first")
        return self._safeguard

    @property
    def done(self) -> bool:
        """Whether the episode's duration is reached."""
        return self._k >= self.n_steps

    @property
    def t(self) -> float:
        """Simulated time [s]."""
        return self._k * self.dt

    # ------------------------------------------------------------------ lifetime

    def reset(self, seed: int | None = None) -> Observation:
        """Build the episode for ``seed`` (default: the config's) and run its first safety
        cycle at full speed; return the first observation.

        Every random draw comes from ``SeedSequence(seed).spawn(3)``: the workers, the sensor
        noise, the injected faults. The same seed gives the same episode, bit for bit.
        """
        self.close()
        cfg, sc = self.config, self.config.scenario
        self.seed = cfg.seed if seed is None else int(seed)
        self._wall0 = time.perf_counter()
        cell = episode_cell(cfg, self.seed)
        self._cell = cell
        try:
            context = cell.safeguard_context(
                cell.record_background(), cycle_time_s=self.safety_every * self.dt
            )
            safeguard = make_safeguard(cfg.safeguard, context, **cfg.safeguard_settings)
            self._safeguard = safeguard
            cell.use_sensors(None if cfg.all_sensors else safeguard.sensor_names())
            self.recorder = Recorder(self.dt, monitor_only=cfg.monitor_only)
            self.trace = TraceWriter(
                cell.spec.joint_names, [s.name for s in cell.active_sensors], len(cell.people)
            )
            if self.instrument is not None:
                self.instrument(cell, safeguard)
        except BaseException:
            self.close()
            raise
        self._resets = list(sc.resets)
        self._k = 0
        self._step_time = self._loop_cpu = 0.0
        self._wall_start = time.perf_counter()
        self._pending: _Pending | None = None
        self._decision = Decision(1.0, "start")
        self._override = 1.0
        self._observation = self._run_cycle()
        return self._observation

    def step(self, override: float | None = None) -> EpisodeStep:
        """One safety cycle: decide (the safeguard on the newest observation, or ``override``
        in [0, 1] if given: cleaned fail-safe, NaN gives 0), then advance the cell to the next
        safety cycle with that override held.

        Raises:
            CellError: before :meth:`reset` or after the episode is done.
        """
        if self._cell is None or self.done:
            raise CellError(
                "the episode is done: reset() to run it again"
                if self._cell is not None
                else "the episode has not been reset: call reset() first"
            )
        cpu0, t0 = time.thread_time(), time.perf_counter()
        applied = self._decide(override)
        self._step_time += time.perf_counter() - t0
        self._loop_cpu += time.thread_time() - cpu0
        decision = self._decision
        self._observation = self._run_cycle()
        return EpisodeStep(
            observation=self._observation,
            decision=decision,
            override=applied,
            step=self.cell.last_step,
            done=self.done,
            tool_path_m=self.cycle_tool_path_m,
        )

    def close(self) -> None:
        """Release the world (safe to call twice)."""
        if self._cell is not None:
            self._cell.close()
            self._cell = None
            self._safeguard = None

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ results

    def summary(self) -> dict[str, Any]:
        """The summary (the contents of ``summary.json``) of the steps run so far."""
        cell = self.cell
        summary = episode_summary(
            self.config,
            self.seed,
            cell,
            self.recorder,
            self.safeguard.settings(),
            self._k,
            self.dt,
            self._step_time,
        )
        summary["cost_per_step_cpu_us"] = round(1e6 * self._loop_cpu / max(self._k, 1), 3)
        summary["wall_time_s"] = round(time.perf_counter() - self._wall0, 3)
        return summary

    def write(self, out_dir: Path, summary: dict[str, Any] | None = None) -> dict[str, Any]:
        """Write ``summary.json`` (and ``trace.csv`` if the config traces) into ``out_dir``
        atomically; return the summary written."""
        summary = self.summary() if summary is None else summary
        out = Path(out_dir)
        if self.config.trace:
            atomic_write_text(out / "trace.csv", self.trace.text())
        atomic_write_text(out / "summary.json", json.dumps(summary, indent=2, sort_keys=False))
        return summary

    # ------------------------------------------------------------------ the loop

    def _decide(self, override: float | None) -> float:
        """The override of the next cycle; the pending chunk recorded under it."""
        if override is None:
            decision = self.safeguard.update(self._observation)
        else:
            decision = Decision(override, EXTERNAL_REASON)
        self._decision = decision
        applied = self.recorder.decision(decision)
        self._flush(applied)
        self._override = applied
        return applied

    def _flush(self, after: float) -> None:
        """Record the pending chunk (``after``: the override in force after its last step)."""
        p = self._pending
        if p is None:
            return
        self._pending = None
        self.recorder.record_chunk(p.chunk.tool_speeds, p.chunk.path_speeds, p.before, after)
        if p.traced:
            self._trace_row(p.chunk.last, after)

    def _trace_row(self, step: StepResult, override: float) -> None:
        cell = self.cell
        tool = cell.kinematics.tool_position(step.q)
        self.trace.row(step, tool, override, cell.latest, cell.hand_positions())

    def _run_cycle(self) -> Observation:
        """Advance chunk by chunk to the next safety cycle or the end (the override is constant
        in between: one chunk per trace row, one step at a time with the GUI); the last chunk
        stays pending until the next decision. At the end, the closing decision (the
        safeguard's, when the last step is a safety cycle) records it."""
        cfg, cell = self.config, self.cell
        cpu0 = time.thread_time()
        override = self._override
        self.cycle_tool_path_m = 0.0
        while True:
            ts = time.perf_counter()
            k = self._k
            nxt = min(self.n_steps, (k // self.safety_every + 1) * self.safety_every)
            if cfg.trace:
                nxt = min(nxt, (k // self.trace_every + 1) * self.trace_every)
            if cfg.gui:
                nxt = k + 1
            traced = cfg.trace and nxt % self.trace_every == 0
            chunk = cell.advance(override, nxt - k, exact_last=traced)
            self.cycle_tool_path_m += float(np.sum(chunk.tool_speeds)) * self.dt
            self._k = nxt
            step = chunk.last
            while self._resets and self._resets[0] <= step.t + 1e-12:
                self.safeguard.reset(self._resets.pop(0))
            cycle = nxt % self.safety_every == 0
            if cycle or nxt == self.n_steps:
                self._pending = _Pending(chunk, override, traced)
            else:
                self.recorder.record_chunk(chunk.tool_speeds, chunk.path_speeds, override, override)
            self._step_time += time.perf_counter() - ts
            if cfg.gui:  # a person watches: pace the episode at real time
                time.sleep(max(0.0, (self._wall_start + step.t) - time.perf_counter()))
            if traced and self._pending is None:
                self._trace_row(step, override)
            if cycle or nxt == self.n_steps:
                break
        observation = cell.observe()
        if self.done:
            ts = time.perf_counter()
            if cycle:
                self._observation = observation
                self._decide(None)
            else:
                self._flush(override)
            self._step_time += time.perf_counter() - ts
        self._loop_cpu += time.thread_time() - cpu0
        return observation


def episode_cell(config: EpisodeConfig, seed: int) -> Cell:
    """The cell of an episode of ``config`` with ``seed``, as :meth:`Episode.reset` builds it
    (before the background is recorded): every random draw from ``SeedSequence(seed).spawn(3)``
    (the workers, the sensor noise, the injected faults)."""
    sc = config.scenario
    # A third stream for injected faults leaves the first two (and so the workers and the
    # sensor noise) as they are without faults.
    worker_seq, sensor_seq, fault_seq = np.random.SeedSequence(seed).spawn(3)
    workers = episode_workers(config, worker_seq)
    cell_config = CellConfig(
        time_step_s=1.0 / sc.physics_hz,
        gui=config.gui,
        oracle=config.oracle,
        layout=sc.layout,
        velocity_scale=sc.program_speed,
        cell=sc.cell,
    )
    return Cell(
        cell_config,
        workers=workers,
        rng=np.random.default_rng(sensor_seq),
        faults=(*sc.faults, *config.faults),
        fault_rng=np.random.default_rng(fault_seq),
    )


def build_episode(config: EpisodeConfig, instrument: Instrument | None = None) -> Episode:
    """An :class:`Episode` of ``config``, not yet reset."""
    return Episode(config, instrument)


def run_episode(
    cfg: EpisodeConfig, out_dir: Path | None = None, instrument: Instrument | None = None
) -> dict[str, Any]:
    """Run one episode to its end; write ``summary.json`` and ``trace.csv`` into ``out_dir``.

    Args:
        cfg: the episode.
        out_dir: where to write the files (None: nowhere).
        instrument: see :data:`Instrument` (``fenceless bench``).

    Returns:
        the summary (the contents of ``summary.json``).
    """
    with Episode(cfg, instrument) as ep:
        ep.reset()
        while not ep.done:
            ep.step()
        summary = ep.summary()
        if out_dir is not None:
            ep.write(Path(out_dir), summary)
    return summary
