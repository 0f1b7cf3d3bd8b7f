"""The package's architecture, read from the source: rooms that import only downward, no import
circle (a package's ``__init__`` counted as what importing it runs), no room of more than 15
modules, numba only in kernel modules, and no compiled helper imported across files."""

from __future__ import annotations

import ast
import os
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "fenceless"
MAX_MODULES_PER_FOLDER = 15


def _modules() -> dict[str, Path]:
    """Every module of the package by dotted name (the links to the top-level folders
    followed)."""
    out: dict[str, Path] = {}
    for folder, dirs, files in os.walk(PACKAGE, followlinks=True):
        dirs[:] = [d for d in dirs if d != "__pycache__"]
        for name in files:
            if name.endswith(".py"):
                path = Path(folder) / name
                parts = ["fenceless", *path.relative_to(PACKAGE).with_suffix("").parts]
                if parts[-1] == "__init__":
                    parts = parts[:-1]
                out[".".join(parts)] = path
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> set[str]:
    """The dotted names a module imports (absolute, with relative imports resolved)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join([*parent, base] if base else parent)
            found.add(base)
            found.update(f"{base}.{a.name}" for a in node.names)
    return found


def _graph() -> dict[str, set[str]]:
    """Module -> the package modules importing it runs: each imported module and every package
    ``__init__`` on its way that is not already initialised (an ancestor of the importer)."""
    graph: dict[str, set[str]] = {}
    for name, path in MODULES.items():
        parts = name.split(".")
        depth = len(parts) + (1 if path.name == "__init__.py" else 0)
        ancestors = {".".join(parts[:i]) for i in range(1, depth)}
        edges: set[str] = set()
        for target in _imports(name, path):
            while target and target not in MODULES:
                target = target.rpartition(".")[0]
            if not target or target == name or target in ancestors:
                continue  # a package being initialised is no new import
            edges.add(target)
            tparts = target.split(".")
            for i in range(1, len(tparts)):
                pkg = ".".join(tparts[:i])
                if pkg in MODULES and pkg not in ancestors and pkg != name:
                    edges.add(pkg)
        graph[name] = edges
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    counter = 0
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))
    return out


def test_the_cycle_finder_finds_a_circle_through_a_package_init() -> None:
    """The checker itself: a circle closed only by a package's ``__init__`` is found."""
    graph = {"p": {"p.a"}, "p.a": {"q.b"}, "q": set(), "q.b": {"p"}}
    assert _cycles(graph) == [["p", "p.a", "q.b"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_circle_anywhere_in_the_package() -> None:
    """Importing any module never comes back to a module still being imported."""
    assert len(MODULES) > 100
    assert _cycles(_graph()) == []


@pytest.mark.parametrize(
    ("room", "forbidden"),
    [
        (
            "fenceless.safety",
            ("fenceless.cell", "fenceless.experiments", "fenceless.gym", "pybullet", "gymnasium"),
        ),
        ("fenceless.cell", ("fenceless.experiments", "fenceless.gym", "gymnasium")),
        ("fenceless.experiments", ("fenceless.gym", "gymnasium")),
        ("fenceless.urdf", ("fenceless.cell", "fenceless.safety", "fenceless.experiments")),
    ],
)
def test_a_room_imports_only_the_rooms_below_it(room: str, forbidden: tuple[str, ...]) -> None:
    """safety (pure numpy/scipy) imports neither the cell, the experiments, the Gymnasium
    environment nor pybullet; the cell never imports the experiments; nothing below
    ``fenceless.gym`` imports it or Gymnasium (an optional extra); the URDF data package imports
    nothing of ours."""
    bad = [
        (name, target)
        for name, path in MODULES.items()
        if name == room or name.startswith(room + ".")
        for target in _imports(name, path)
        if any(target == f or target.startswith(f + ".") for f in forbidden)
    ]
    assert bad == []


def test_no_package_folder_holds_more_than_fifteen_modules() -> None:
    """Rooms by concept: at most 15 modules directly in any package folder."""
    counts: dict[Path, int] = {}
    for path in MODULES.values():
        if path.name != "__init__.py":
            counts[path.parent] = counts.get(path.parent, 0) + 1
    assert max(counts.values()) <= MAX_MODULES_PER_FOLDER, {
        str(p): n for p, n in counts.items() if n > MAX_MODULES_PER_FOLDER
    }


def test_numba_is_imported_only_by_kernel_modules_and_the_switch() -> None:
    """numba appears only in ``*_kernels.py`` / ``kernels.py`` modules and ``safety.jit``."""
    users = {
        name
        for name, path in MODULES.items()
        if any(t == "numba" or t.startswith("numba.") for t in _imports(name, path))
    }
    switch = {"fenceless.safety.jit"}
    assert users and all(n.endswith(("kernels", "_kernels")) or n in switch for n in users), sorted(
        users
    )


def test_every_module_that_compiles_kernels_keeps_them_in_the_user_cache() -> None:
    """A module that hands functions to numba itself (``numba.njit``) calls
    ``jit.use_user_cache()`` before them, so its kernels survive a reinstall
    (:func:`fenceless.safety.jit.use_user_cache`); ``jit.compiled`` does it for the others."""
    missing = []
    for name, path in MODULES.items():
        text = path.read_text(encoding="utf-8")
        if name == "fenceless.safety.jit" or "numba.njit(" not in text:
            continue
        call = text.find("jit.use_user_cache()")
        if call < 0 or call > text.find("@numba.njit("):
            missing.append(name)
    assert missing == []


def test_no_kernel_module_imports_another_kernel_modules_functions() -> None:
    """numba's cache checks a kernel against its own file only: a kernel module imports no
    function of another kernel module (its compiled helpers live in its own file; constants,
    upper-case names, may be shared)."""
    kernels = {n for n in MODULES if n.rpartition(".")[2].endswith("kernels")}
    crossing = set()
    for n in kernels:
        for node in ast.walk(ast.parse(MODULES[n].read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module in kernels:
                crossing |= {(n, a.name) for a in node.names if not a.name.isupper()}
            elif isinstance(node, ast.Import):
                crossing |= {(n, a.name) for a in node.names if a.name in kernels}
    assert len(kernels) >= 10 and crossing == set()


def test_the_user_api_and_the_cli_import_without_the_simulator() -> None:
    """``import fenceless`` (the user API, lazily), the command line and the settings parser
    load neither pybullet, numba, scipy nor pinocchio (a bad command line is refused fast)."""
    import subprocess
    import sys

    code = (
        "import sys, fenceless, fenceless.experiments.cli.main, "
        "fenceless.experiments.batch.settings, fenceless.cell.errors; "
        "print(sorted(m for m in ('pybullet', 'numba', 'scipy', 'pinocchio') if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    ).stdout
    assert out.strip().splitlines()[-1] == "[]"


@pytest.mark.parametrize(
    "package", sorted(n for n, p in MODULES.items() if p.name == "__init__.py")
)
def test_every_name_a_package_exports_resolves(package: str) -> None:
    """Each name in a package's ``__all__`` is importable from it (the lazy exports point at
    the modules that define them)."""
    import importlib

    module = importlib.import_module(package)
    missing = [n for n in getattr(module, "__all__", ()) if not hasattr(module, n)]
    assert missing == []
