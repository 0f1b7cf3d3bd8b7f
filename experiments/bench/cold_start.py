"""The first run's wait (``cold_start_s``): ``fenceless run`` with numba's cache empty, then warm.

numba compiles a kernel the first time it is needed and keeps it in its on-disk cache
(:mod:`fenceless.safety.jit`), so the first run after a fresh install pays every compilation
it needs. For each safeguard of :data:`COLD_SAFEGUARDS` the bench starts ``python -m fenceless
run --duration D --safeguard S`` twice in new processes with ``NUMBA_CACHE_DIR`` set to a new
empty folder: the first run compiles into it (cold), the second loads from it (warm); both wall
times, from process start to exit, and their ratio are reported.

What this leaves out of a real fresh install: pip's own byte-compilation (done at install, not
at the first run) and a cold file cache for the package's files (the bench's processes read
files this machine has read before). The closing note of issue 20 gives a fresh venv's figure
beside it.

Each child asks the kernel to kill it if the bench dies (``PR_SET_PDEATHSIG``).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

COLD_SAFEGUARDS = ("none", "predictive")
"""The safeguards whose first run is timed (the issue's two)."""

CHILD_TIMEOUT_S = 900.0
"""A child run taking longer than this is killed and the bench fails [s]."""


def _child_setup() -> None:
    from fenceless.experiments.batch.executors import die_with_parent

    die_with_parent()


def timed_run(args: Sequence[str], cache_dir: str) -> float:
    """Wall time [s] of ``python -m fenceless ARGS`` with numba's cache in ``cache_dir``."""
    from fenceless.experiments.errors import ScenarioError

    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    env.pop("FENCELESS_NO_JIT", None)
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "fenceless", *args],
        env=env,
        capture_output=True,
        text=True,
        timeout=CHILD_TIMEOUT_S,
        preexec_fn=_child_setup,
        check=False,
    )
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or ["(no output)"])[-1]
        raise ScenarioError(f"bench cold start: `fenceless {' '.join(args)}` failed: {last}")
    return wall


def cold_start(
    scenario: str,
    cell: str | None,
    duration_s: float,
    seed: int,
    safeguards: Sequence[str] = COLD_SAFEGUARDS,
) -> dict[str, dict[str, Any]]:
    """Per safeguard: ``first_s`` (empty cache), ``warm_s`` (the same cache, filled) and
    ``ratio``."""
    out: dict[str, dict[str, Any]] = {}
    for name in safeguards:
        with (
            tempfile.TemporaryDirectory(prefix="fenceless-numba-") as cache,
            tempfile.TemporaryDirectory(prefix="fenceless-cold-") as runs,
        ):
            args = ["run", "--scenario", scenario, "--safeguard", name, "--seed", str(seed)]
            args += ["--duration", f"{duration_s:g}"]
            if cell is not None:
                args += ["--cell", cell]
            first = timed_run([*args, "--out", str(Path(runs) / "first")], cache)
            warm = timed_run([*args, "--out", str(Path(runs) / "warm")], cache)
        out[name] = {"first_s": first, "warm_s": warm, "ratio": first / warm}
    return out
