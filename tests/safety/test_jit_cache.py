"""The compiled kernels' cache folder (fenceless.safety.jit.use_user_cache): keyed by the
module's place in the package, not by where it is installed; NUMBA_CACHE_DIR still wins."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from fenceless.safety import jit

pytestmark = pytest.mark.skipif(not jit.enabled(), reason="the kernels are switched off")

# A child that imports one small kernel module, calls a kernel and reports numba's cache
# statistics for it and where numba looked.
CHILD = """
import json, numpy as np
from fenceless.safety import robot_kernels as k
k.all_finite(np.zeros((2, 2)))
d = k.robot_values_ok
print(json.dumps({"hits": sum(d.stats.cache_hits.values()),
                  "misses": sum(d.stats.cache_misses.values()),
                  "path": d._cache._cache_path}))
"""


def _child(env: dict[str, str]) -> dict:
    base = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "FENCELESS_NO_JIT")}
    out = subprocess.run(
        [sys.executable, "-c", CHILD], env={**base, **env}, capture_output=True, text=True,
        timeout=600, check=True,
    )  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_the_folder_is_the_modules_place_in_the_package() -> None:
    """fenceless.cell.sensors.beam_kernels -> cell/sensors; another package's module -> None."""
    assert jit.package_folder("fenceless.cell.sensors.beam_kernels") == "cell/sensors"
    assert jit.package_folder("fenceless.robot_kernels") == "."
    assert jit.package_folder("numpy.linalg") is None
    assert jit.package_folder("") is None


def test_a_kernel_compiled_once_is_loaded_by_the_next_process(tmp_path: Path) -> None:
    """First process: compiled and written under the user folder, by package path; second
    process: loaded from there (a cache hit, no compilation)."""
    env = {"FENCELESS_CACHE_DIR": str(tmp_path)}
    first = _child(env)
    assert first["hits"] == 0
    assert Path(first["path"]).is_relative_to(tmp_path)
    assert first["path"].endswith(os.path.join("", "safety"))
    second = _child(env)
    assert second["hits"] >= 1 and second["path"] == first["path"]


def test_numba_cache_dir_still_takes_precedence(tmp_path: Path) -> None:
    """With NUMBA_CACHE_DIR set, the kernels go there and the user folder stays empty."""
    user, numba_dir = tmp_path / "user", tmp_path / "numba"
    got = _child({"FENCELESS_CACHE_DIR": str(user), "NUMBA_CACHE_DIR": str(numba_dir)})
    assert Path(got["path"]).is_relative_to(numba_dir)
    assert not user.exists() or not any(user.rglob("*.nbi"))


def test_the_cache_path_does_not_depend_on_where_the_file_is(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Two copies of a module's file in different install folders get one cache folder."""
    from numba.core import caching

    jit.use_user_cache()
    (locator,) = [
        c for c in caching.CacheImpl._locator_classes if c.__name__ == "PackageCacheLocator"
    ]

    def f() -> None: ...

    f.__module__ = "fenceless.cell.sensors.beam_kernels"
    paths = []
    for root in ("venv_a", "venv_b"):
        src = tmp_path / root / "fenceless" / "cell" / "sensors" / "beam_kernels.py"
        src.parent.mkdir(parents=True)
        src.write_text("x = 1\n")
        monkeypatch.setenv("FENCELESS_CACHE_DIR", str(tmp_path / "cache"))
        loc = locator.from_function(f, str(src))
        assert loc is not None
        paths.append(loc.get_cache_path())
    assert paths[0] == paths[1]
    assert paths[0].endswith(os.path.join("cell", "sensors"))
