"""Where episodes run: in this process, in local worker processes, or on a Dask cluster.

Workers only compute: :func:`execute` runs one episode and returns its files' text (an
:class:`Outcome`); the batch process writes them (:mod:`fenceless.experiments.batch.runner`). Any
exception of an episode is caught in the worker and returned as a failed outcome. Local workers are
processes started with ``forkserver`` (pybullet and a plain fork do not mix); a pool that breaks
(a worker died in native code) is replaced and its tasks run again, and after two breaks in a
row tasks run one per pool so the episode that kills its worker is found and recorded as failed.
On Dask, tasks are submitted to the scheduler's workers, which must have the project installed
(they need no access to the batch folder).

**No orphans.** A local worker watches the batch process that started its pool
(:func:`die_with_parent`: a daemon thread blocked on a Linux pidfd of the batch process, or
polling it every :data:`WATCH_POLL_S` where pidfds are missing) and exits at once when it dies;
it also asks the kernel for SIGKILL when its own parent dies (``prctl(PR_SET_PDEATHSIG)``).
Watching the batch process itself is needed: a worker's parent is CPython's forkserver, and the
forkserver does not exit while any of its children lives (each child holds the forkserver's
"alive" pipe), so the parent-death signal alone never fires (measured: after a SIGKILL of a
``falsify`` the forkserver and both workers ran on, reparented to init). So a batch killed by
SIGKILL takes its workers with it instead of leaving them blocked on a pipe nobody reads. Any
exception in the batch process (Ctrl-C, a failed write, a broken pipe on stdout) shuts the pool
down without waiting.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import multiprocessing
import os
import signal
import sys
import tempfile
import time
import traceback
import uuid
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fenceless.experiments.batch.dask_address import check_scheduler_address
from fenceless.experiments.batch.grid import EpisodeSpec
from fenceless.experiments.errors import ScenarioError

SUMMARY_FILE = "summary.json"
TRACE_FILE = "trace.csv"

START_METHOD = "forkserver"
"""Start method of local worker processes (pybullet and a plain fork do not mix: forkserver forks
workers from a clean server process that has imported the project but connected no physics
client)."""

TASKS_PER_CHILD = 25
"""Local worker processes are replaced after about this many episodes each (bounds any
native-memory growth): a pool gets at most ``workers * TASKS_PER_CHILD`` episodes, then a fresh
pool takes the next ones. (Not ``ProcessPoolExecutor(max_tasks_per_child=...)``: in Python 3.11
to 3.13 a pool whose worker exits at that limit while tasks are queued never replaces it and the
batch hangs, CPython gh-115634.)"""


@dataclass(frozen=True)
class Task:
    """What a worker is sent: the episode and whether to record its trace."""

    spec: EpisodeSpec
    trace: bool


@dataclass(frozen=True)
class Outcome:
    """What a worker sends back.

    Attributes:
        episode_id: the episode's id.
        status: ``"ok"`` or ``"failed"``.
        summary_text: ``summary.json``'s text (ok only).
        trace_text: ``trace.csv``'s text (ok and traced only).
        error: the error's one-line message (failed only).
        error_type: the exception's class name (failed only).
        error_traceback: the full traceback text (failed only; kept in ``episode.json``).
    """

    episode_id: str
    status: str
    summary_text: str | None = None
    trace_text: str | None = None
    error: str | None = None
    error_type: str | None = None
    error_traceback: str | None = None


def one_line(exc: BaseException) -> str:
    """The first non-empty line of an exception's message (its type when it has none)."""
    for line in str(exc).splitlines():
        if line.strip():
            return line.strip()
    return type(exc).__name__


def failure(episode_id: str, exc: BaseException) -> Outcome:
    """The outcome of an episode that raised ``exc``."""
    return Outcome(
        episode_id,
        "failed",
        error=one_line(exc),
        error_type=type(exc).__name__,
        error_traceback="".join(traceback.format_exception(exc)),
    )


def execute(task: Task) -> Outcome:
    """Run one episode (in a worker) and return its files' text; any exception is recorded.

    pybullet's C-level prints are sent to /dev/null (:func:`fenceless.cell.sim.world.quiet_stdout`).
    """
    from fenceless.cell.sim.world import quiet_stdout
    from fenceless.experiments.episode.episode import run_episode

    spec = task.spec
    try:
        with (
            tempfile.TemporaryDirectory(prefix="fenceless-episode-") as tmp,
            quiet_stdout(),
        ):
            run_episode(spec.config(task.trace), Path(tmp))
            summary = (Path(tmp) / SUMMARY_FILE).read_text(encoding="utf-8")
            trace_path = Path(tmp) / TRACE_FILE
            trace = trace_path.read_text(encoding="utf-8") if task.trace else None
    except Exception as exc:  # recorded, never raised: the batch goes on
        return failure(spec.episode_id, exc)
    return Outcome(spec.episode_id, "ok", summary_text=summary, trace_text=trace)


OnDone = Callable[[Task, Outcome], None]


def run_in_process(tasks: Sequence[Task], on_done: OnDone) -> None:
    """Run ``tasks`` one after the other in this process (``--workers 1``)."""
    for task in tasks:
        on_done(task, execute(task))


PR_SET_PDEATHSIG = 1
"""``prctl`` option: the signal the kernel sends a process when its parent dies (linux/prctl.h)."""


WATCH_POLL_S = 0.5
"""How often a worker looks for its batch process where no pidfd is available [s]."""


def die_with_parent(batch_pid: int | None = None) -> bool:
    """Exit when the batch process ``batch_pid`` dies, and ask the kernel to SIGKILL this
    process when its parent dies (Linux; elsewhere only the watch).

    Run in each local worker (the pool's initializer, ``initargs=(os.getpid(),)``). If the
    batch process or the parent died before the watch took effect, exit at once. Returns
    whether the parent-death request was made.
    """
    if batch_pid is not None:
        _watch(int(batch_pid))
    if not sys.platform.startswith("linux"):
        return False
    parent = os.getppid()
    libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
    if libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) != 0:
        return False
    if os.getppid() != parent:  # the parent died between getppid and prctl
        os._exit(1)
    return True


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _watch(pid: int) -> None:
    """A daemon thread that ends this process (``os._exit``) when process ``pid`` ends."""
    import threading

    try:
        fd = os.pidfd_open(pid)
    except (AttributeError, OSError):
        fd = None
    if fd is None and not _alive(pid):
        os._exit(1)

    def wait() -> None:
        if fd is not None:
            import select

            poller = select.poll()
            poller.register(fd, select.POLLIN)
            while not poller.poll():
                pass
        else:
            while _alive(pid):
                time.sleep(WATCH_POLL_S)
        os._exit(1)

    threading.Thread(target=wait, name="fenceless-watch-batch", daemon=True).start()


def _pool(workers: int) -> ProcessPoolExecutor:
    ctx = multiprocessing.get_context(START_METHOD)
    if START_METHOD == "forkserver":
        ctx.set_forkserver_preload(
            [
                "fenceless.experiments.batch.runner",
                "fenceless.experiments.episode.episode",
                "fenceless.cell.sim.world",
            ]
        )
    return ProcessPoolExecutor(
        max_workers=workers,
        mp_context=ctx,
        initializer=die_with_parent,
        initargs=(os.getpid(),),
    )


def run_pool(tasks: Sequence[Task], workers: int, on_done: OnDone) -> None:
    """Run ``tasks`` in ``workers`` processes, a fresh pool every ``workers * TASKS_PER_CHILD``
    tasks; after a pool breaks, retry, then isolate."""
    remaining = list(tasks)
    breaks = 0  # pools broken in a row: after two, tasks run one per pool to find the culprit
    stalled = 0  # rounds in a row that finished no task
    while remaining:
        isolate = breaks >= 2
        batch = remaining[:1] if isolate else remaining[: workers * TASKS_PER_CHILD]
        broke = False
        done: set[str] = set()
        pool = _pool(1 if isolate else min(workers, len(batch)))
        try:
            futures: dict[Future[Outcome], Task] = {}
            for t in batch:
                try:
                    futures[pool.submit(execute, t)] = t
                except BrokenProcessPool:  # a worker died while tasks were being submitted
                    broke = True
                    break
            for fut in as_completed(futures):
                task = futures[fut]
                try:
                    outcome = fut.result()
                except BrokenProcessPool as exc:
                    broke = True
                    if not isolate:
                        continue  # run again in a fresh pool
                    outcome = failure(
                        task.spec.episode_id,
                        RuntimeError(f"the worker process running it died ({one_line(exc)})"),
                    )
                on_done(task, outcome)
                done.add(task.spec.episode_id)
        except BaseException:  # Ctrl-C or a failed write: do not wait for running episodes
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown(wait=True)
        breaks = 0 if (isolate and broke) else breaks + broke
        stalled = 0 if done else stalled + 1
        remaining = [t for t in remaining if t.spec.episode_id not in done]
        if stalled >= 3:  # workers die before running anything: give up, recorded
            for t in remaining:
                dead = RuntimeError("local worker processes keep dying before running it")
                on_done(t, failure(t.spec.episode_id, dead))
            return


CONNECT_TIMEOUT_S = 10.0
"""How long to wait for a Dask scheduler to answer [s]."""

FIRST_WORKER_TIMEOUT_S = 30.0
"""How long to wait for a first Dask worker to connect [s]."""

NO_WORKERS_TIMEOUT_S = 60.0
"""A batch on Dask gives up when the scheduler has had no worker for this long [s]: every
worker died or left, and the unfinished episodes would wait forever (the finished ones are
kept, so the same command resumes)."""

POLL_S = 0.2
"""How often a batch on Dask looks for finished episodes and for workers [s]."""


def require_distributed(address: str) -> None:
    """Check the address's form (:func:`check_scheduler_address`), then raise the one-line error
    telling the user to install the extra when Dask is missing."""
    check_scheduler_address(address)
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise ScenarioError(
            f"--scheduler {address}: Dask distributed is not installed; install the optional "
            "extra: pip install 'fenceless[dask]'"
        ) from None


def _connect(address: str):  # -> distributed.Client
    """A client of the scheduler at ``address``, in bounded time, or a one-line error.

    A peer that speaks another protocol (an HTTP server) makes Dask read a frame length from
    its reply, e.g. 3 EiB from ``HTTP/1.0``: the MemoryError, like every other failure to
    connect, becomes the one line.
    """
    import dask.config
    from distributed import Client

    timeout = f"{CONNECT_TIMEOUT_S:g}s"
    try:
        with dask.config.set(
            {"distributed.comm.timeouts.connect": timeout, "distributed.comm.retry.count": 0}
        ):
            return Client(address, timeout=timeout, set_as_default=False)
    except Exception as exc:  # OSError, TimeoutError, MemoryError, CommClosedError, ...
        raise ScenarioError(
            f"--scheduler {address}: cannot connect to a Dask scheduler within "
            f"{CONNECT_TIMEOUT_S:g} s ({type(exc).__name__}: {one_line(exc)}); expected the "
            "address of a running dask scheduler"
        ) from None


def run_dask(
    tasks: Sequence[Task],
    address: str,
    on_done: OnDone,
    no_workers_timeout_s: float | None = None,
) -> None:
    """Run ``tasks`` on the Dask cluster whose scheduler is at ``address``.

    Args:
        no_workers_timeout_s: give up after this long without any worker [s] (default
            :data:`NO_WORKERS_TIMEOUT_S`).

    Raises:
        ScenarioError: Dask missing, a malformed address, the scheduler unreachable or not a
            Dask scheduler, no worker, a worker that cannot import the project, or no worker
            left for ``no_workers_timeout_s`` (the episodes done so far were passed to
            ``on_done``).
    """
    require_distributed(address)
    limit_s = NO_WORKERS_TIMEOUT_S if no_workers_timeout_s is None else no_workers_timeout_s
    client = _connect(address)
    with client:
        try:
            client.wait_for_workers(1, timeout=FIRST_WORKER_TIMEOUT_S)
        except TimeoutError:
            raise ScenarioError(
                f"--scheduler {address}: no Dask worker connected within "
                f"{FIRST_WORKER_TIMEOUT_S:g} s"
            ) from None
        try:
            client.run(_probe)
        except Exception as exc:
            raise ScenarioError(
                f"--scheduler {address}: a Dask worker cannot import fenceless ({one_line(exc)}); "
                "install the project in the workers' environment"
            ) from None
        token = uuid.uuid4().hex[:8]  # keys must be unique per submission, not per result
        futures = {
            client.submit(execute, t, key=f"fenceless-{token}-{t.spec.episode_id}", pure=False): t
            for t in tasks
        }
        try:
            _collect(client, futures, address, on_done, limit_s)
        finally:
            client.cancel([f for f in futures if not f.done()])


def _collect(
    client: Any, futures: dict[Any, Task], address: str, on_done: OnDone, limit_s: float
) -> None:
    """Pass each finished future's outcome to ``on_done``; raise when no worker is left for
    ``limit_s`` [s]."""
    pending = dict(futures)
    alone_since: float | None = None
    while pending:
        finished = [f for f in pending if f.done()]
        for fut in finished:
            task = pending.pop(fut)
            try:
                outcome = fut.result()
            except Exception as exc:  # e.g. KilledWorker: the batch goes on
                outcome = failure(task.spec.episode_id, exc)
            on_done(task, outcome)
        if not pending:
            return
        if finished or client.nthreads():
            alone_since = None
        else:
            now = time.monotonic()
            alone_since = now if alone_since is None else alone_since
            if now - alone_since >= limit_s:
                done = len(futures) - len(pending)
                raise ScenarioError(
                    f"--scheduler {address}: no Dask worker left for {limit_s:g} s with "
                    f"{len(pending)} episodes unfinished; the {done} finished are kept: run the "
                    "same command again (with workers) to resume"
                )
        time.sleep(POLL_S)


def _probe() -> str:
    """Runs on each Dask worker: the project imports there."""
    import fenceless.experiments.episode.episode as episode

    return episode.__name__
