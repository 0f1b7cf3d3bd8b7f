"""The switch between the compiled kernels (numba) and their numpy references.

The hot geometry has two implementations with the same results:

* the **reference**: readable, vectorised numpy (:mod:`fenceless.cell.sensors.beam_geometry`,
  :mod:`fenceless.safety.method.collision.horizon` and
  :mod:`~fenceless.safety.method.collision.swept`,
  :func:`fenceless.safety.geometry.segment_distances`), the documented and tested algorithm;
* the **kernels**: the same arithmetic as scalar loops compiled by numba
  (:mod:`fenceless.safety.method.collision.kernels`, :mod:`fenceless.safety.geometry_kernels`; the
  cell's :mod:`fenceless.cell.sensors.beam_kernels`), the fast path.
  numpy calls cost 0.3-1 µs each and these functions make hundreds per call; the kernels make
  none.

The public functions validate their inputs in Python and then call the kernel when
:func:`enabled`, else the reference. The kernels are used unless the environment variable
``FENCELESS_NO_JIT`` is set to a non-empty value other than ``0`` when this module is first
imported, or numba cannot be imported (then the reference runs, with one warning). At run time
:func:`set_enabled` and :func:`reference` switch (for tests and comparisons).

Start-up: a kernel module is imported, and its kernels compiled or loaded from numba's on-disk
cache (``cache=True``: ``NUMBA_CACHE_DIR`` if set, else the user cache folder that a reinstall
keeps, :func:`use_user_cache`, else ``__pycache__`` next to the module), at the
first call that needs it;
a client that must not pay it in its first control cycle imports its kernel module when it is
built (the predictive safeguard, its horizon check, the analytic sensors). This module imports
none of its clients.
"""

from __future__ import annotations

import importlib.util
import os
import sys
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Literal, TypedDict


class NjitOptions(TypedDict):
    """The ``numba.njit`` options of the safety library's kernel modules."""

    cache: bool
    fastmath: bool
    error_model: Literal["python", "numpy"]
    nogil: bool


NJIT_OPTIONS: NjitOptions = {
    "cache": True,
    "fastmath": False,
    "error_model": "numpy",
    "nogil": True,
}
"""On-disk cache, IEEE arithmetic (no fast-math: the kernels match their references bit for
bit), numpy's error model, no GIL."""

ENV_VAR = "FENCELESS_NO_JIT"
"""Set to a non-empty value other than ``0`` to run the numpy references instead of the kernels."""


def _initial() -> bool:
    if os.environ.get(ENV_VAR, "") not in ("", "0"):
        return False
    if importlib.util.find_spec("numba") is None:
        warnings.warn(
            "numba is not installed: fenceless runs its numpy reference geometry (slower)",
            RuntimeWarning,
            stacklevel=3,
        )
        return False
    return True


_NUMBA = importlib.util.find_spec("numba") is not None
ENABLED = _initial()
"""Whether the public functions call the kernels (read it through :func:`enabled`)."""


def enabled() -> bool:
    """Whether the compiled kernels run (else the numpy references)."""
    return ENABLED


def set_enabled(flag: bool) -> None:
    """Run the kernels (``True``, needs numba) or the numpy references (``False``)."""
    global ENABLED
    if flag and not _NUMBA:
        raise RuntimeError("the compiled kernels need numba (pip install numba)")
    ENABLED = bool(flag)


@contextmanager
def reference() -> Iterator[None]:
    """Within the block, the numpy references run (the previous setting is restored after)."""
    before = ENABLED
    set_enabled(False)
    try:
        yield
    finally:
        set_enabled(before)


CACHE_ENV = "FENCELESS_CACHE_DIR"
"""Environment variable naming the compiled kernels' cache folder (default: the user cache)."""


def cache_root() -> Path:
    """Where this package keeps its compiled kernels for this numba and Python:
    ``$FENCELESS_CACHE_DIR``, else ``$XDG_CACHE_HOME/fenceless/numba`` (default
    ``~/.cache/fenceless/numba``), then ``numba-<version>-<python cache tag>``."""
    import numba

    base = os.environ.get(CACHE_ENV)
    if not base:
        xdg = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
        base = str(Path(xdg) / "fenceless" / "numba")
    return Path(base) / f"numba-{numba.__version__}-{sys.implementation.cache_tag}"


def package_folder(module: str) -> str | None:
    """The folder inside the package of the module named ``module``
    (``fenceless.cell.sensors.beam_kernels`` -> ``cell/sensors``), or None for a module of
    another package."""
    parts = module.split(".")
    if len(parts) < 2 or parts[0] != "fenceless":
        return None
    return "/".join(parts[1:-1]) or "."


def use_user_cache() -> None:
    """Keep this package's compiled kernels in :func:`cache_root`, by each module's folder in
    the package rather than where it is installed, so a new virtual environment or a
    reinstall of the same sources loads what an earlier install compiled (measured for issue
    20: the first ``fenceless run --duration 3`` of a fresh venv took 17.5 s against 4.0 s
    warm under ``none``, 27.4 s against 4.2 s under ``predictive``).

    What keeps it correct is numba's own check, unchanged: an entry is used only if the hash
    of its source file's contents matches (numba >= 0.61 stamps sources by content), for the
    same signature and CPU (its index key holds the target machine); the house rule that no
    compiled helper is imported from another file makes a file's own hash enough.
    ``NUMBA_CACHE_DIR``, when set, still wins (numba's ``UserProvidedCacheLocator`` is asked
    first: ``fenceless bench`` times the cold start with an empty one); where the folder cannot
    be written, numba's own locators follow (``__pycache__``, then its user-wide cache).

    Built on numba's cache locator interface (``numba.core.caching._CacheLocator``, the
    extension point its ``NUMBA_CACHE_LOCATOR_CLASSES`` setting names); every kernel module
    calls this before its kernels (:func:`compiled` does it for its clients). Idempotent;
    nothing without numba or with the kernels off.
    """
    if not ENABLED:
        return
    from numba.core import caching

    classes: list[Any] = caching.CacheImpl._locator_classes
    if any(getattr(c, "__name__", "") == "PackageCacheLocator" for c in classes):
        return

    class PackageCacheLocator(caching._SourceFileBackedLocatorMixin, caching._CacheLocator):
        """This package's kernels in :func:`cache_root`, by module folder (numba's own source
        stamp, a content hash, and disambiguator, the function's first line)."""

        def __init__(self, py_func: Any, py_file: str, folder: str) -> None:
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            self._cache_path = str(cache_root() / folder)

        def get_cache_path(self) -> str:
            return self._cache_path

        @classmethod
        def from_function(cls, py_func: Any, py_file: str) -> Any:
            folder = package_folder(str(getattr(py_func, "__module__", "") or ""))
            if folder is None or not os.path.exists(py_file):
                return None
            self = cls(py_func, py_file, folder)
            try:
                self.ensure_cache_path()
            except OSError:
                return None  # not writable: numba's own locators follow
            return self

    at = 1 if classes and classes[0] is caching.UserProvidedCacheLocator else 0
    classes.insert(at, PackageCacheLocator)


def compiled(fn: Callable[..., Any]) -> Callable[..., Any]:
    """``fn`` compiled by numba (``cache=True``, ``nogil=True``) if the kernels were on when the
    calling module was imported, else ``fn`` itself: the same code, interpreted (slower, same
    results). For modules whose kernels are plain scalar Python with no separate reference."""
    if not ENABLED:
        return fn
    from numba import njit

    use_user_cache()

    return njit(cache=True, nogil=True)(fn)
