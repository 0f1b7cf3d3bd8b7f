"""A batch: the grid's episodes run (see :mod:`fenceless.experiments.batch.executors`), recorded,
resumed.

**On disk** (``DIR`` = the batch folder)::

    DIR/grid.json                       the grid (written first; a different grid is refused)
    DIR/<episode id>/summary.json       the episode's summary (atomic)
    DIR/<episode id>/trace.csv          its trace (first seed only, or every seed with --trace)
    DIR/<episode id>/episode.json       identity + status, written LAST: present = complete

**Who writes.** Workers (processes or Dask workers) only compute: an episode returns its summary
and trace as text, and the batch process alone writes them, each file atomically (temporary
file in the same folder, fsync, rename), ``episode.json`` last. So a batch killed at any moment
(SIGKILL) leaves every episode either complete (``episode.json`` present) or to be run again,
never a partial file taken as complete, and Dask workers need no access to ``DIR``.

**Resume.** Re-running with the same ``DIR`` skips every episode whose ``episode.json`` says
``ok`` (and whose ``summary.json`` reads back); it runs the rest, failed ones included (a
failure is usually an environment problem that was fixed; a deterministic one fails again).

**Failures.** Any exception of an episode is caught in the worker and recorded
(``status: "failed"``, the one-line message and the exception's type, the traceback in
``episode.json``); a worker process that dies in native code is found and recorded the same way
(:func:`~fenceless.experiments.batch.executors.run_pool`). The batch goes on either way.

**Determinism.** An episode is a pure function of its
:class:`~fenceless.experiments.batch.grid.EpisodeSpec` (its random draws come from
``SeedSequence(seed)`` alone); nothing is derived from the order in which episodes run or from which
worker runs them, so the results are bit-identical for any ``workers`` and on Dask (same platform
and library versions).
"""

from __future__ import annotations

import fcntl
import json
import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fenceless.experiments.atomic import atomic_write_text
from fenceless.experiments.batch.executors import (
    SUMMARY_FILE,
    TRACE_FILE,
    Outcome,
    Task,
    require_distributed,
    run_dask,
    run_in_process,
    run_pool,
)
from fenceless.experiments.batch.grid import EpisodeSpec, Grid, grid_difference
from fenceless.experiments.errors import ScenarioError

TRACE_POLICIES: tuple[str, ...] = ("first", "all", "none")
"""``first``: the traces of the grid's first seed (what the report's figures use); ``all``;
``none``."""

EPISODE_FILE = "episode.json"
GRID_FILE = "grid.json"


def wants_trace(spec: EpisodeSpec, policy: str) -> bool:
    """Whether ``policy`` records ``spec``'s trace (``first``: the grid's first seed only)."""
    if policy not in TRACE_POLICIES:
        raise ScenarioError(f"trace = {policy!r}, expected one of {list(TRACE_POLICIES)}")
    return policy == "all" or (policy == "first" and spec.seed_index == 0)


# --------------------------------------------------------------------------- the batch folder


@contextmanager
def batch_lock(out_dir: Path) -> Iterator[None]:
    """Hold ``DIR/.lock`` (one batch per folder at a time; released by the OS on any exit)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    with (out_dir / ".lock").open("a") as fh:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ScenarioError(
                f"--out {str(out_dir)!r}: another fenceless compare is running on this folder"
            ) from None
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def prepare(grid: Grid, out_dir: Path) -> None:
    """Write ``DIR/grid.json``, or check that the one there describes the same grid.

    Raises:
        ScenarioError: ``DIR`` holds a different grid (what differs; use another ``--out``).
    """
    new = grid.to_json()
    path = out_dir / GRID_FILE
    if path.exists():
        try:
            old = json.loads(path.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise ScenarioError(f"{str(path)!r} is not valid JSON: {exc}") from None
        if not isinstance(old, dict):
            raise ScenarioError(
                f"{str(path)!r} holds a JSON {type(old).__name__}, expected the grid object "
                "fenceless compare writes; use another --out"
            )
        diff = grid_difference(old, json.loads(json.dumps(new)))
        if diff is not None:
            raise ScenarioError(
                f"--out {str(out_dir)!r} holds a different grid ({diff}); expected the same "
                "scenarios, fault sets, safeguards, --set sweeps, seeds, duration and --oracle "
                "to resume, or use another --out"
            )
        return
    atomic_write_text(path, json.dumps(new, indent=2))


def read_record(out_dir: Path, spec: EpisodeSpec) -> dict[str, Any] | None:
    """The episode's ``episode.json`` when it is complete and matches ``spec``, else None."""
    folder = out_dir / spec.episode_id
    try:
        record = json.loads((folder / EPISODE_FILE).read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError, UnicodeDecodeError):
        return None
    if not isinstance(record, dict):
        return None
    identity = json.loads(json.dumps(spec.identity()))
    if any(record.get(k) != v for k, v in identity.items()):
        return None
    if record.get("status") == "ok":
        try:
            json.loads((folder / SUMMARY_FILE).read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError, UnicodeDecodeError):
            return None
    return record


def write_outcome(out_dir: Path, spec: EpisodeSpec, outcome: Outcome) -> dict[str, Any]:
    """Write an episode's files atomically, ``episode.json`` last; returns that record."""
    folder = out_dir / spec.episode_id
    folder.mkdir(parents=True, exist_ok=True)
    for stale in folder.glob(".*.tmp"):  # left by a batch killed mid-write
        stale.unlink(missing_ok=True)
    (folder / EPISODE_FILE).unlink(missing_ok=True)
    files = []
    if outcome.status == "ok":
        if outcome.trace_text is not None:
            atomic_write_text(folder / TRACE_FILE, outcome.trace_text)
            files.append(TRACE_FILE)
        assert outcome.summary_text is not None
        atomic_write_text(folder / SUMMARY_FILE, outcome.summary_text)
        files.append(SUMMARY_FILE)
    else:
        (folder / SUMMARY_FILE).unlink(missing_ok=True)
    record = {
        **spec.identity(),
        "status": outcome.status,
        "error": outcome.error,
        "error_type": outcome.error_type,
        "error_traceback": outcome.error_traceback,
        "files": files,
    }
    atomic_write_text(folder / EPISODE_FILE, json.dumps(record, indent=2))
    return record


# --------------------------------------------------------------------------- the batch


@dataclass(frozen=True)
class BatchResult:
    """What a batch did.

    Attributes:
        records: every episode's ``episode.json`` contents, in grid order.
        ran: episodes run by this call.
        resumed: episodes already complete, skipped.
        wall_time_s: this call's wall-clock time [s].
    """

    records: tuple[dict[str, Any], ...]
    ran: int
    resumed: int
    wall_time_s: float

    @property
    def failed(self) -> list[dict[str, Any]]:
        """The failed episodes' records."""
        return [r for r in self.records if r.get("status") != "ok"]


def run_batch(
    grid: Grid,
    out_dir: Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    trace: str = "first",
    progress: Callable[[int, int], Any] | None = None,
    on_episode: Callable[[dict[str, Any]], Any] | None = None,
) -> BatchResult:
    """Run every episode of ``grid`` not yet complete in ``out_dir``.

    Args:
        grid: the grid.
        out_dir: the batch folder (created).
        workers: local processes (None = ``os.cpu_count()``; 1 = in this process).
        scheduler: a Dask scheduler address: run there instead (needs ``distributed``).
        trace: ``"first"`` (the first seed's traces), ``"all"`` or ``"none"``.
        progress: called once with (0, total to run) before running (a progress bar's start).
        on_episode: called with each written record as its episode ends.

    Raises:
        ScenarioError: bad arguments, a different grid in ``out_dir``, the folder in use, an
            unreachable or unusable scheduler.
    """
    if workers is not None and (isinstance(workers, bool) or workers < 1):
        raise ScenarioError(f"workers = {workers!r}, expected an integer >= 1")
    if workers is not None and scheduler is not None:
        raise ScenarioError("--workers and --scheduler exclude each other; give one")
    if trace not in TRACE_POLICIES:
        raise ScenarioError(f"trace = {trace!r}, expected one of {list(TRACE_POLICIES)}")
    if scheduler is not None:
        require_distributed(scheduler)
    t0 = time.perf_counter()
    out_dir = Path(out_dir)
    specs = grid.episodes()
    with batch_lock(out_dir):
        prepare(grid, out_dir)
        records: dict[str, dict[str, Any]] = {}
        pending = []
        for spec in specs:
            rec = read_record(out_dir, spec)
            if rec is not None and rec.get("status") == "ok":
                records[spec.episode_id] = rec
            else:
                pending.append(Task(spec, wants_trace(spec, trace)))
        resumed = len(records)
        if progress is not None:
            progress(resumed, len(specs))

        def on_done(task: Task, outcome: Outcome) -> None:
            rec = write_outcome(out_dir, task.spec, outcome)
            records[task.spec.episode_id] = rec
            if on_episode is not None:
                on_episode(rec)

        if pending:
            if scheduler is not None:
                run_dask(pending, scheduler, on_done)
            else:
                n = (os.cpu_count() or 1) if workers is None else workers
                if n == 1 or len(pending) == 1:
                    run_in_process(pending, on_done)
                else:
                    run_pool(pending, n, on_done)
    return BatchResult(
        records=tuple(records[s.episode_id] for s in specs),
        ran=len(pending),
        resumed=resumed,
        wall_time_s=time.perf_counter() - t0,
    )
