"""No process of ours outlives a killed batch: after SIGKILL of ``fenceless compare`` its local
workers (children of CPython's forkserver, not of the batch process) exit too."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = [
    pytest.mark.integration,
    pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc"),
]


def _holders(path: Path) -> set[int]:
    """Pids of the processes that hold ``path`` open (our batch and every process it started
    inherit its stderr)."""
    out: set[int] = set()
    target = str(path.resolve())
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            fds = os.listdir(f"/proc/{pid}/fd")
            if any(os.readlink(f"/proc/{pid}/fd/{fd}") == target for fd in fds):
                out.add(int(pid))
        except OSError:
            continue
    return out


def _wait_for(cond, timeout_s: float) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.2)
    return cond()


def test_a_sigkilled_compare_leaves_no_worker_process_alive(tmp_path: Path) -> None:
    """SIGKILL the batch once its two workers run episodes: within 10 s no process started by
    it is left (before the fix the forkserver and both workers ran on, reparented to init)."""
    log = tmp_path / "stderr.log"
    cmd = [sys.executable, "-m", "fenceless", "compare", "--scenarios", "default",
           "--safeguards", "none", "--seeds", "4", "--duration", "20", "--workers", "2",
           "--no-render", "--out", str(tmp_path / "batch")]  # fmt: skip
    with log.open("wb") as err:
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err)
    try:
        # the batch, the forkserver and two workers hold the log
        assert _wait_for(lambda: len(_holders(log) - {proc.pid}) >= 3, 120.0), _holders(log)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
        assert _wait_for(lambda: not _holders(log), 10.0), (
            f"still alive after the batch was killed: {sorted(_holders(log))}"
        )
    finally:
        for pid in _holders(log):
            os.kill(pid, signal.SIGKILL)
        if proc.poll() is None:
            proc.kill()
