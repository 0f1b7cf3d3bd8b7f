"""``fenceless falsify``: search worker behaviours for the smallest margin a safeguard leaves.

A behaviour is a point of the unit box of :mod:`fenceless.experiments.falsify.space` (a walk through
turn points, dwells, an optional reach timed against the robot's cycle), replayed as a CSV track in
one episode of the scenario (default ``default``: its first worker is replaced by the track; the
same episode seed for every candidate, so sensor noise is common to all and the objective is a
deterministic function of the behaviour).

**Objective** (metres, minimised): the ground-truth margin ``min_separation_moving_m`` (the
smallest distance from the worker to a robot point moving faster than 0.01 m/s; 0 at a moving
contact), minus a bonus once it is 0 that ranks moving contacts by severity so the search goes on
past 0: ``CONTACT_TIME_WEIGHT`` times the summed duration of the moving contact events plus
``CONTACT_SPEED_WEIGHT`` times the largest speed of a touching robot point (both from the
summary's ``contact_events``). The reported ``margin_m`` is the plain margin of the best.

**Optimizer**: CMA-ES (``cma``, pycma: maintained by the method's author, pure Python on numpy,
ask/tell). The objective is a black box, non-smooth (contacts, stops) and of moderate
dimension (19 for two turn points) with interacting coordinates (timing against the robot's
cycle x position); CMA-ES adapts its search distribution to such problems with a few hundred
evaluations, keeps box bounds, and its ask/tell loop lets a whole generation be evaluated in
parallel before the optimizer is told (scipy's differential evolution needs a population of
5-15 x dimension per generation, and its initial population alone would take most of a
budget of a few hundred). Seeded: pycma draws from numpy's global generator, which is saved and
restored around every call so nothing else can disturb the sequence, and a generation is told
in candidate order whatever order the episodes finished in, so the result depends on
``seed`` and ``budget`` only, not on ``workers`` or Dask. A last, partial generation is
evaluated but not told (the budget is used exactly).

**Evaluation**: each candidate's track is written to ``DIR/.candidates/`` (so Dask workers on
this machine read it) and run through the batch executors of ``fenceless compare``
(:mod:`fenceless.experiments.batch.executors`: this process, local worker processes, or Dask).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from fenceless.cell.cellfile import CellSpec
from fenceless.cell.people.motion.track import TRACK_MAX_SPEED_MPS
from fenceless.experiments.atomic import atomic_write_text
from fenceless.experiments.batch.executors import (
    Outcome,
    Task,
    require_distributed,
    run_dask,
    run_in_process,
    run_pool,
)
from fenceless.experiments.batch.grid import EpisodeSpec, known_safeguard
from fenceless.experiments.episode import EpisodeConfig, run_episode
from fenceless.experiments.errors import ScenarioError
from fenceless.experiments.falsify.hazard_log import write_hazard_log
from fenceless.experiments.falsify.hazards import HazardArchive
from fenceless.experiments.falsify.methods import (
    CRITERIA,
    METHODS,
    Scored,
    first_failure,
    run_search,
)
from fenceless.experiments.falsify.space import (
    BehaviourSpace,
    BehaviourTrack,
    csv_heading_supported,
)
from fenceless.experiments.scenarios.scenario import MAX_DURATION_S, Scenario, load_scenario

CONTACT_TIME_WEIGHT = 0.1
"""Bonus per second of moving contact [m/s]."""

CONTACT_SPEED_WEIGHT = 0.1
"""Bonus per m/s of the fastest touching robot point [s]."""

FAILED_OBJECTIVE_M = 100.0
"""The objective of a candidate whose episode failed (worse than any margin)."""

BODY_LIMIT_KEY = "contacts_over_body_limit"
"""The summary's count of contacts over the body limit (``--criterion body_limit`` needs it)."""

BODY_SPEED_WEIGHT = 0.1
"""``body_limit``: the objective per m/s of the smallest reserve to a permissible speed [s]."""

KEEP_OUT_SCENARIO = "random_walk"
"""The scenario whose worker's ``keep_out`` discs are the fixtures' (single source of truth)."""


@dataclass(frozen=True)
class FalsifyConfig:
    """A search's settings.

    Attributes:
        safeguard: the safeguard under test.
        budget: episodes to evaluate, >= 1.
        max_speed_mps: the walking speed bound [m/s] (at most the CSV track bound, 3 m/s).
        duration_s: each episode's length [s].
        seed: the optimizer's seed and every episode's seed, >= 0.
        scenario: the scenario whose first worker the tracks replace.
        cell: the cell it runs in (a built-in name or a cell file; None: the scenario's).
        turns: turn points of a behaviour.
        popsize: candidates per generation (None: CMA-ES's default, 4 + 3 ln n).
        sigma0: CMA-ES's initial step size in the unit box.
        method: the search (:data:`~fenceless.experiments.falsify.methods.METHODS`).
        criterion: what a failure is (:data:`CRITERIA`).
        hazard_gifs: the first this many hazards of the log get a GIF (replayed with a trace).
        actions: the box gains a visit per turn point (:func:`stations`: reorder, repeat, skip).
    """

    safeguard: str
    budget: int
    max_speed_mps: float = 1.6
    duration_s: float = 12.0
    seed: int = 0
    scenario: str = "default"
    cell: str | None = None
    turns: int = 2
    popsize: int | None = None
    sigma0: float = 0.3
    method: str = "cmaes"
    criterion: str = "moving_contact"
    hazard_gifs: int = 3
    actions: bool = False

    def __post_init__(self) -> None:
        known_safeguard(self.safeguard, "--safeguard")
        for option, choice, valid in (
            ("method", self.method, METHODS),
            ("criterion", self.criterion, CRITERIA),
        ):
            if choice not in valid:
                raise ScenarioError(f"--{option} {choice!r}: expected one of {', '.join(valid)}")
        g = self.hazard_gifs
        if isinstance(g, bool) or not isinstance(g, int) or g < 0:
            raise ScenarioError(f"--hazard-gifs {g!r}: expected an integer >= 0")
        for name, value, low, high in (
            ("budget", self.budget, 1, 10**9),
            ("seed", self.seed, 0, 2**32 - 1),
        ):
            if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
                raise ScenarioError(f"--{name} {value!r}: expected an integer in [{low}, {high}]")
        v = self.max_speed_mps
        if not (math.isfinite(v) and 0.0 < v <= TRACK_MAX_SPEED_MPS):
            raise ScenarioError(
                f"--max-speed {v!r}: expected a speed in (0, {TRACK_MAX_SPEED_MPS:g}] m/s "
                "(the bound `fenceless run --worker-csv` replays)"
            )
        d = self.duration_s
        if not (math.isfinite(d) and 0.0 < d <= MAX_DURATION_S):
            raise ScenarioError(f"--duration {d!r}: expected seconds in (0, {MAX_DURATION_S:g}]")
        if isinstance(self.turns, bool) or not isinstance(self.turns, int) or self.turns < 1:
            raise ScenarioError(f"--turns {self.turns!r}: expected an integer >= 1")
        if self.popsize is not None and (not isinstance(self.popsize, int) or self.popsize < 2):
            raise ScenarioError(f"--popsize {self.popsize!r}: expected an integer >= 2")
        if not (math.isfinite(self.sigma0) and 0.0 < self.sigma0 <= 1.0):
            raise ScenarioError(f"sigma0 = {self.sigma0!r}: expected a step in (0, 1]")


@dataclass(frozen=True)
class CandidateSpec(EpisodeSpec):
    """One candidate's episode: an :class:`EpisodeSpec` replaying a CSV track.

    Attributes:
        worker_csv: the candidate's track (an absolute path).
        max_track_speed_mps: the track's speed bound [m/s].
        label: the candidate's id within the search (``<generation>-<index>``).
    """

    worker_csv: Path | None = None
    max_track_speed_mps: float | None = None
    label: str = ""

    @property
    def episode_id(self) -> str:
        """``falsify/<label>``."""
        return f"falsify/{self.label}"

    def config(self, trace: bool) -> EpisodeConfig:
        """The grid episode's config, replaying ``worker_csv``."""
        return replace(
            super().config(trace),
            worker_csv=self.worker_csv,
            max_track_speed_mps=self.max_track_speed_mps,
        )


def objective(summary: dict[str, Any]) -> tuple[float, float]:
    """``(objective [m], margin [m])`` of an episode's summary (see the module's docstring)."""
    raw = summary.get("min_separation_moving_m")
    margin = 10.0 if raw is None else float(raw)
    moving = [e for e in summary.get("contact_events", []) if e.get("moving")]
    if not moving:
        return margin, margin
    duration = sum(float(e["t_end"]) - float(e["t_start"]) for e in moving)
    speed = max(float(e["max_link_speed_mps"]) for e in moving)
    return margin - CONTACT_TIME_WEIGHT * duration - CONTACT_SPEED_WEIGHT * speed, margin


def criterion_objective(criterion: str, summary: dict[str, Any]) -> tuple[float, float, bool]:
    """``(objective [m], margin [m], falsified)`` of an episode's summary under ``criterion``.

    ``moving_contact``: :func:`objective`; falsified at a moving contact. ``body_limit``: a
    failure is a contact over the body limit (the summary's ``contacts_over_body_limit`` > 0),
    ranked by :func:`objective` over the events that exceed it (all moving events if the events
    do not say which); below it the objective is the margin plus ``BODY_SPEED_WEIGHT`` times the
    smallest reserve ``permissible_speed_mps - relative_speed_mps`` of a contact event that
    reports both (0 if none does), so the search is drawn from a gentle touch to a harder one."""
    f, margin = objective(summary)
    if criterion == "moving_contact":
        return f, margin, any(e.get("moving") for e in summary.get("contact_events", []))
    events = summary.get("contact_events", [])
    if int(summary.get(BODY_LIMIT_KEY) or 0) > 0:
        over = [e for e in events if e.get("exceeds_body_limit")]
        ranked = objective({**summary, "contact_events": over})[0] if over else f
        return min(ranked, 0.0), margin, True
    reserves = [
        float(e["permissible_speed_mps"]) - float(e["relative_speed_mps"])
        for e in events
        if e.get("permissible_speed_mps") is not None and e.get("relative_speed_mps") is not None
    ]
    reserve = max(0.0, min(reserves)) if reserves else 0.0
    return margin + BODY_SPEED_WEIGHT * reserve, margin, False


def keep_out_discs(cell: CellSpec | None = None) -> tuple[tuple[float, float, float], ...]:
    """The fixtures' keep-out discs (x, y, radius) [m], from the ``random_walk`` scenario (in
    ``cell``: its ``[cells.<name>]`` positions)."""
    discs = load_scenario(KEEP_OUT_SCENARIO, cell).worker.params["keep_out"]
    return tuple((float(x), float(y), float(r)) for x, y, r in discs)


def stations(cell: CellSpec | None = None) -> tuple[tuple[str, float, float], ...]:
    """The worker's task stations (name, x, y) [m] for ``--actions``: ``feeder_1`` and
    ``feeder_2`` (the centres of the keep-out discs 2 and 3 of :func:`keep_out_discs`; a leg
    toward one stops at its rim), ``table`` (the mean of discs 4 and 5, the table's two discs)
    and ``aisle`` (the ``default`` scenario's worker start). Assumes the discs' order of the
    built-in cells' ``random_walk`` (pedestal, two feeders, the table's two discs)."""
    d = keep_out_discs(cell)
    if len(d) < 5:
        raise ScenarioError(
            f"--actions: the cell's random_walk keep_out has {len(d)} discs, expected 5 "
            "(pedestal, two feeders, the table's two discs)"
        )
    ax, ay = load_scenario("default", cell).worker.params["start"]
    table = ((d[3][0] + d[4][0]) / 2.0, (d[3][1] + d[4][1]) / 2.0)
    return (
        ("feeder_1", d[1][0], d[1][1]),
        ("feeder_2", d[2][0], d[2][1]),
        ("table", *table),
        ("aisle", float(ax), float(ay)),
    )


def radius_scale(cell: CellSpec) -> float:
    """How much larger the cell's hazard envelope is than the default cell's (1 for it)."""
    if cell.is_default:
        return 1.0
    from fenceless.cell.cellfile import load_cell
    from fenceless.cell.robot.kinematics import Kinematics

    def envelope(c: CellSpec) -> float:
        return Kinematics(c.robot, base=c.base_transform()).envelope_radius()

    return envelope(cell) / envelope(load_cell())


def evaluate(
    specs: list[CandidateSpec], workers: int | None, scheduler: str | None
) -> list[Outcome]:
    """Run the candidates' episodes on the executors; outcomes in ``specs`` order."""
    tasks = [Task(s, False) for s in specs]
    done: dict[str, Outcome] = {}

    def on_done(task: Task, outcome: Outcome) -> None:
        done[task.spec.episode_id] = outcome

    n = (os.cpu_count() or 1) if workers is None else workers
    if scheduler is not None:
        run_dask(tasks, scheduler, on_done)
    elif n == 1 or len(tasks) == 1:
        run_in_process(tasks, on_done)
    else:
        run_pool(tasks, n, on_done)
    return [done[s.episode_id] for s in specs]


def falsify(
    cfg: FalsifyConfig,
    out_dir: Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    on_generation: Callable[[int, float], Any] | None = None,
) -> dict[str, Any]:
    """Search, then write ``DIR/worst_track.csv``, ``DIR/falsify.json``, ``DIR/progress.png``,
    the worst episode (replayed from the CSV) in ``DIR/worst/`` and the hazard log
    ``DIR/hazards.json`` (:mod:`~fenceless.experiments.falsify.hazard_log`); returns
    ``falsify.json``'s data.

    Args:
        cfg: the search.
        out_dir: the output folder (created).
        workers: local processes (None: the number of cores; 1: in this process).
        scheduler: a Dask scheduler address instead.
        on_generation: called with (evaluations so far, best margin so far) after a generation.

    Raises:
        ScenarioError: bad arguments, an unusable scheduler, a criterion the cell's ground truth
            does not report, or every evaluation failed.
    """
    if workers is not None and (isinstance(workers, bool) or workers < 1):
        raise ScenarioError(f"--workers {workers!r}: expected an integer >= 1")
    if workers is not None and scheduler is not None:
        raise ScenarioError("--workers and --scheduler exclude each other; give one")
    if scheduler is not None:
        require_distributed(scheduler)
    out_dir = Path(out_dir).resolve()
    if out_dir.exists() and not out_dir.is_dir():
        raise ScenarioError(f"--out {str(out_dir)!r} is a file; expected a folder")
    t0 = time.perf_counter()
    scenario = load_scenario(cfg.scenario, cfg.cell)
    probe = probe_summary(scenario)
    check_criterion(cfg.criterion, probe)
    cycle = float(probe["path_cycle_s"])
    space = BehaviourSpace(
        cfg.max_speed_mps,
        cfg.duration_s,
        cycle,
        keep_out_discs(scenario.cell),
        cfg.turns,
        radius_scale=radius_scale(scenario.cell),
        heading=csv_heading_supported(),
        stations=stations(scenario.cell) if cfg.actions else (),
    )
    cand_dir = out_dir / ".candidates"
    shutil.rmtree(cand_dir, ignore_errors=True)
    cand_dir.mkdir(parents=True)
    archive = HazardArchive(cycle)
    best: dict[str, Any] = {"objective": math.inf}
    progress: list[list[float]] = []
    margins: list[float | None] = []
    failures: list[str] = []

    def score(population: list[np.ndarray]) -> list[Scored]:
        nonlocal best
        generation = len(margins) // max(1, len(population)) if margins else 0
        tracks: list[BehaviourTrack] = []
        specs: list[CandidateSpec] = []
        for i, x in enumerate(population):
            track = space.track(space.decode(x))
            path = cand_dir / f"{len(margins) + i:05d}.csv"
            track.to_csv(path)
            tracks.append(track)
            specs.append(_spec(cfg, scenario, path, f"{generation:04d}-{i:03d}"))
        out: list[Scored] = []
        for x, track, outcome in zip(
            population, tracks, evaluate(specs, workers, scheduler), strict=True
        ):
            if outcome.status != "ok" or outcome.summary_text is None:
                failures.append(outcome.error or "failed")
                margins.append(None)
                out.append(Scored(FAILED_OBJECTIVE_M, None, False))
            else:
                summary = json.loads(outcome.summary_text)
                f, margin, falsified = criterion_objective(cfg.criterion, summary)
                margins.append(margin)
                status = archive.add(
                    summary, f, margin, len(margins), track.t, track.xy, (x, track)
                )
                out.append(Scored(f, margin, falsified, status))
                if f < best["objective"]:
                    best = {"objective": f, "margin": margin, "x": x, "track": track}
                    best["summary"] = summary
            if "margin" in best:
                progress.append([len(margins), best["margin"], best["objective"]])
        if failures and len(failures) == len(margins):
            raise ScenarioError(f"every evaluation failed; the first: {failures[0]}")
        for spec in specs:
            assert spec.worker_csv is not None
            spec.worker_csv.unlink(missing_ok=True)
        return out

    def report(evals: int) -> None:
        if on_generation is not None and "margin" in best:
            on_generation(evals, best["margin"])

    try:
        scores = run_search(
            cfg.method,
            space.n,
            cfg.budget,
            cfg.seed,
            score,
            popsize=cfg.popsize,
            sigma0=cfg.sigma0,
            on_generation=report,
        )
    finally:
        shutil.rmtree(cand_dir, ignore_errors=True)
    search_s = time.perf_counter() - t0
    data = _write(cfg, out_dir, space, best, progress, margins, failures, search_s, cycle)
    data["first_failure_evaluation"] = first_failure(scores)
    hazards = write_hazard_log(
        archive, out_dir, lambda path, label: _spec(cfg, scenario, path, label), cfg.hazard_gifs
    )
    data["hazard_kinds"] = len(hazards["hazards"])
    atomic_write_text(out_dir / "falsify.json", json.dumps(data, indent=2))
    return data


def probe_summary(scenario: Scenario) -> dict[str, Any]:
    """The summary of a one-step episode of ``scenario`` under ``none`` (its cycle, its keys)."""
    from fenceless.cell.sim.world import quiet_stdout

    cfg = EpisodeConfig(scenario, "none", 1.0 / scenario.physics_hz, trace=False)
    with quiet_stdout():
        return dict(run_episode(cfg))


def robot_cycle_s(scenario: Scenario) -> float:
    """The robot's nominal cycle in ``scenario`` [s] (from a one-step episode)."""
    return float(probe_summary(scenario)["path_cycle_s"])


def check_criterion(criterion: str, summary: dict[str, Any]) -> None:
    """Refuse ``body_limit`` when the cell's ground truth does not report body limits.

    Raises:
        ScenarioError: ``summary`` (a probe episode's) has no ``contacts_over_body_limit``.
    """
    if criterion == "body_limit" and BODY_LIMIT_KEY not in summary:
        raise ScenarioError(
            f"--criterion body_limit: the cell's ground truth does not report body limits "
            f"(no {BODY_LIMIT_KEY!r} in the episode summary); expected --criterion moving_contact"
        )


def _spec(cfg: FalsifyConfig, scenario: Scenario, path: Path, label: str) -> CandidateSpec:
    return CandidateSpec(
        scenario=scenario,
        safeguard=cfg.safeguard,
        seed=cfg.seed,
        duration_s=float(cfg.duration_s),
        worker_csv=path,
        max_track_speed_mps=cfg.max_speed_mps,
        label=label,
    )


def _write(
    cfg: FalsifyConfig,
    out_dir: Path,
    space: BehaviourSpace,
    best: dict[str, Any],
    progress: list[list[float]],
    margins: list[float | None],
    failures: list[str],
    search_s: float,
    cycle: float,
) -> dict[str, Any]:
    """Write the results (the worst episode replayed from the written CSV)."""
    from fenceless.cell.sim.world import quiet_stdout

    csv_path = out_dir / "worst_track.csv"
    best["track"].to_csv(csv_path)
    behaviour = space.decode(np.clip(best["x"], 0.0, 1.0))
    spec = _spec(cfg, load_scenario(cfg.scenario, cfg.cell), csv_path, "worst")
    with quiet_stdout():
        replay = run_episode(spec.config(trace=True), out_dir / "worst")
    summary = best["summary"]
    track: BehaviourTrack = best["track"]
    data = {
        "safeguard": cfg.safeguard,
        "scenario": cfg.scenario,
        "cell": spec.scenario.cell.name,
        "max_speed_mps": cfg.max_speed_mps,
        "duration_s": cfg.duration_s,
        "seed": cfg.seed,
        "budget": cfg.budget,
        "evaluations": len(margins),
        "failed_evaluations": len(failures),
        "first_failure": failures[0] if failures else None,
        "margin_m": best["margin"],
        "objective_m": best["objective"],
        "contacts_moving": summary["contacts_moving"],
        "contacts": summary["contacts"],
        "min_separation_m": summary["min_separation_m"],
        "productivity_ratio": summary.get("productivity_ratio"),
        "contact_events": summary.get("contact_events", []),
        "replay_margin_m": replay["min_separation_moving_m"],
        "replay_matches": replay["min_separation_moving_m"] == summary["min_separation_moving_m"]
        and replay["contacts_moving"] == summary["contacts_moving"],
        "progress": [[int(e), m] for e, m, _ in progress],
        "progress_objective": [[int(e), f] for e, _, f in progress],
        "evaluation_margins_m": margins,
        "best_parameters": behaviour.parameters,
        "best_unit_vector": [float(v) for v in np.clip(best["x"], 0.0, 1.0)],
        "best_visits": list(behaviour.visits),
        "track_max_speed_mps": track.max_speed_mps(),
        "track_min_clearance_m": track.min_clearance_m(np.array(space.keep_out)),
        "reach_s": list(track.reach_s) if track.reach_s else None,
        "path_cycle_s": cycle,
        "turns": cfg.turns,
        "popsize": cfg.popsize,
        "optimizer": _optimizer(cfg),
        "method": cfg.method,
        "criterion": cfg.criterion,
        "objective": (
            f"min_separation_moving_m - {CONTACT_TIME_WEIGHT} m/s x moving contact time - "
            f"{CONTACT_SPEED_WEIGHT} s x fastest touching robot point"
        ),
        "search_wall_time_s": round(search_s, 3),
        "seconds_per_evaluation": round(search_s / max(1, len(margins)), 3),
    }
    atomic_write_text(out_dir / "falsify.json", json.dumps(data, indent=2))
    from fenceless.experiments.falsify.progress import plot_progress

    plot_progress(data, out_dir / "progress.png")
    return data


def _optimizer(cfg: FalsifyConfig) -> str:
    """The optimizer's description for ``falsify.json``."""
    if cfg.method == "random":
        return f"uniform random sampling of the box (numpy default_rng({cfg.seed}))"
    import cma

    kind = "CMA-ES" if cfg.method == "cmaes" else "CMA-ME (CMA-ES ranked by archive improvement)"
    return f"{kind} (cma {cma.__version__}), sigma0={cfg.sigma0}"
