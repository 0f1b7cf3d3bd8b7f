"""One episode's settings (:class:`EpisodeConfig`) and the people in it
(:func:`episode_workers`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from fenceless.cell.errors import CellError
from fenceless.cell.people.motion import BuildContext, CsvTrack, WorkerMotion, build_motion
from fenceless.cell.people.reach import Reach, ReachSchedule
from fenceless.cell.people.worker import Worker
from fenceless.cell.sensors.faults import FaultSpec
from fenceless.experiments.episode.plausibility import check_people
from fenceless.experiments.errors import ScenarioError
from fenceless.experiments.scenarios.scenario import MAX_DURATION_S, Scenario, WorkerSpec
from fenceless.safety.errors import SafetyError
from fenceless.safety.registry import POLICY_PREFIX, SAFEGUARDS, safeguard_class


@dataclass(frozen=True)
class EpisodeConfig:
    """One episode's settings.

    Attributes:
        scenario: the scenario.
        safeguard: safeguard name (a key of ``fenceless.safety.registry.SAFEGUARDS``, or a
            policy ``policy:package.module:name``: :mod:`fenceless.safety.policy`).
        duration_s: episode length [s].
        seed: seed of every random draw (worker, sensors).
        worker_csv: replay this ``t,x,y`` track instead of the scenario's worker.
        gui: show PyBullet's GUI (needs a display).
        oracle: ablation: sensors see only the worker, noise-free (ground-truth segmentation).
        monitor_only: the safeguard runs and is recorded but its override is not applied (the
            robot runs at full speed): shadow mode, and the way to calibrate ``predictive``'s
            attenuator (A = max C over the run, the paper's rule).
        safeguard_settings: overrides of the safeguard config's defaults.
        trace: write the trace file.
        max_track_speed_mps: the speed bound of a CSV track [m/s] (None: the default,
            ``fenceless.cell.people.motion.track.TRACK_MAX_SPEED_MPS``).
        all_sensors: simulate every sensor of the layout (for a full trace); by default only
            the sensors the safeguard reads are simulated (the others change nothing).
        faults: sensor faults injected on top of the scenario's
            (:mod:`fenceless.cell.sensors.faults`).
    """

    scenario: Scenario
    safeguard: str = "none"
    duration_s: float = 30.0
    seed: int = 1
    worker_csv: Path | None = None
    gui: bool = False
    oracle: bool = False
    monitor_only: bool = False
    safeguard_settings: dict[str, Any] = field(default_factory=dict)
    trace: bool = True
    max_track_speed_mps: float | None = None
    all_sensors: bool = False
    faults: tuple[FaultSpec, ...] = ()

    def __post_init__(self) -> None:
        if self.safeguard not in SAFEGUARDS:
            if not str(self.safeguard).startswith(POLICY_PREFIX):
                raise ScenarioError(
                    f"unknown safeguard {self.safeguard!r}; valid choices: {sorted(SAFEGUARDS)} "
                    f"or '{POLICY_PREFIX}package.module:name'"
                )
            try:
                safeguard_class(self.safeguard)
            except SafetyError as exc:
                raise ScenarioError(str(exc)) from None
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ScenarioError(f"seed = {self.seed!r}, expected an integer >= 0")
        if not (math.isfinite(self.duration_s) and self.duration_s > 0):
            raise ScenarioError(f"duration_s = {self.duration_s}, expected a number > 0")
        if self.duration_s > MAX_DURATION_S:
            raise ScenarioError(
                f"duration_s = {self.duration_s}, expected at most {MAX_DURATION_S:g} s"
            )
        if self.duration_s < 1.0 / self.scenario.physics_hz:
            raise ScenarioError(
                f"duration_s = {self.duration_s}, expected at least one physics step "
                f"({1.0 / self.scenario.physics_hz:g} s)"
            )


def _reaches(spec: WorkerSpec) -> list[Reach]:
    return [
        Reach(r.side, np.array(r.target), r.start_s, r.end_s, r.hand_speed_mps)
        for r in spec.reaches
    ]


def episode_workers(cfg: EpisodeConfig, seq: np.random.SeedSequence) -> list[Worker]:
    """The people in the cell: the scenario's workers (each drawing from its own child of
    ``seq``), the first replaced by the CSV track when one is given.

    Raises:
        ScenarioError: a worker's parameters are invalid, two workers start overlapping, or a
            reach's target is out of the arm's reach (the message names the scenario;
            :mod:`fenceless.experiments.episode.plausibility`).
        CellError: the CSV track is invalid (the message names the file, line and column).
    """
    sc = cfg.scenario
    children = seq.spawn(len(sc.workers))
    out: list[Worker] = []
    checked: list[WorkerMotion | None] = []
    for k, (spec, child) in enumerate(zip(sc.workers, children, strict=True)):
        reaches = _reaches(spec)
        motion: WorkerMotion
        if k == 0 and cfg.worker_csv is not None:
            track = CsvTrack.from_csv(cfg.worker_csv, max_speed_mps=cfg.max_track_speed_mps)
            motion, reaches = track, [*reaches, *track.reaches]
            checked.append(None)
        else:
            rng = np.random.default_rng(child)
            try:
                motion = build_motion(spec.model, spec.params, BuildContext(rng, cfg.duration_s))
            except CellError as exc:
                raise ScenarioError(
                    f"scenario {sc.name!r} ({sc.source}): worker {k}: {exc}"
                ) from None
            checked.append(motion)
        out.append(Worker(motion, ReachSchedule(tuple(reaches))))
    check_people(sc, checked)
    return out
