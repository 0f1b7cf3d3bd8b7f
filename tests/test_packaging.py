"""A plain (non-editable) install: the wheel carries the data files and an installed copy finds
them through importlib.resources, from any working directory.

The wheel is built from a copy of the source tree (so the checkout stays clean) with
``pip wheel --no-deps``: without build isolation when this environment has a setuptools that
builds wheels by itself (>= 70.1, in the ``test`` extra), so nothing is downloaded; else with
isolation (pip then fetches setuptools from its configured index). The install goes into a
fresh virtual environment without pip (the current pip installs into it, ``--no-index``) whose
dependencies come from this environment's site-packages through a ``.pth`` file.
"""

from __future__ import annotations

import os
import shutil
import site
import subprocess
import sys
import textwrap
import zipfile
from importlib import metadata
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

DATA_PATTERNS = (
    "urdf/*/*.urdf",
    "urdf/*/*.toml",
    "experiments/scenarios/library/*.toml",
    "experiments/scenarios/examples/*",
    "experiments/batch/fault_sets/*.toml",
)
"""The data files an installed copy needs, relative to the repository (= to ``fenceless/`` in
site-packages: the repository's top-level folders are the package's subpackages)."""


def _expected_data_files() -> list[str]:
    files = sorted(
        "fenceless/" + p.relative_to(REPO).as_posix()
        for pattern in DATA_PATTERNS
        for p in REPO.glob(pattern)
        if p.is_file() and "__pycache__" not in p.parts
    )
    assert any(f.endswith(".urdf") for f in files) and any("library/" in f for f in files)
    return files


def _source_tree(dest: Path) -> Path:
    """A copy of what the build reads: the top-level folders, the root package with its links to
    them, pyproject.toml and the README."""
    for top in ("cell", "safety", "experiments", "urdf", "fenceless"):
        shutil.copytree(
            REPO / top,
            dest / top,
            symlinks=True,
            ignore=shutil.ignore_patterns("__pycache__", "*.pyc"),
        )
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(REPO / name, dest / name)
    return dest


def _setuptools_builds_wheels() -> bool:
    try:
        version = metadata.version("setuptools")
    except metadata.PackageNotFoundError:
        return False
    parts = [int(x) if x.isdigit() else 0 for x in version.split(".")[:2]]
    return tuple(parts) >= (70, 1)


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The project's wheel, built from a copy of the source tree."""
    src = _source_tree(tmp_path_factory.mktemp("src"))
    out = tmp_path_factory.mktemp("wheel")
    cmd = [sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w", str(out), str(src)]
    if _setuptools_builds_wheels():
        cmd.insert(5, "--no-build-isolation")
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    (whl,) = out.glob("fenceless-*.whl")
    return whl


def test_the_wheel_contains_every_data_file(wheel: Path):
    """Every URDF, the joint-limits sidecar, the scenario library and the examples are in the
    wheel, at the paths importlib.resources looks them up by."""
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
    missing = [f for f in _expected_data_files() if f not in names]
    assert not missing, f"not in {wheel.name}: {missing}"
    assert "fenceless/urdf/scara/scara_rh6fhd.joint_limits.toml" in names
    assert {
        "fenceless/experiments/scenarios/examples/late_visitor.toml",
        "fenceless/experiments/scenarios/examples/track.csv",
    } <= names


def test_the_wheel_installs_only_the_fenceless_package(wheel: Path):
    """Nothing but ``fenceless`` (and its metadata) at the top level of site-packages: a user's
    own ``experiments/`` or ``cell/`` folder cannot shadow ours."""
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
    tops = {n.split("/")[0] for n in names}
    assert {t for t in tops if not t.endswith((".dist-info", ".data"))} == {"fenceless"}
    assert any(n.startswith("fenceless/cell/robot/") for n in names)
    assert any(n.startswith("fenceless/urdf/") and n.endswith(".urdf") for n in names)


def test_the_wheel_holds_every_module_of_the_source_tree(wheel: Path):
    """Every ``.py`` file under cell/, safety/, experiments/ and fenceless/ is in the wheel (a
    folder without ``__init__.py`` is left out by package discovery and its imports fail only
    in a non-editable install)."""
    root = Path(__file__).resolve().parents[1]
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
    want = []
    for top in ("cell", "safety", "experiments"):
        want += [f"fenceless/{p.relative_to(root)}" for p in (root / top).rglob("*.py")]
    want += [str(p.relative_to(root)) for p in (root / "fenceless").glob("*.py")]
    want += [str(p.relative_to(root)) for p in (root / "fenceless" / "gym").rglob("*.py")]
    missing = sorted(w for w in want if w not in names and "__pycache__" not in w)
    assert len(want) > 150 and not missing, missing


CHECK = textwrap.dedent(
    """
    import json, sys
    from importlib import resources
    from pathlib import Path
    import fenceless
    import fenceless.cell, fenceless.experiments, fenceless.safety, fenceless.urdf
    from fenceless.cell.robot.urdf import read_robot_spec
    from fenceless.cell.assets import FIXTURES_URDF, ROBOT_URDF, WORKER_URDF, asset_path
    from fenceless.experiments.scenarios.scenario import BUILTIN, load_scenario
    paths = {n: str(asset_path(n)) for n in (ROBOT_URDF, FIXTURES_URDF, WORKER_URDF,
                                              "scara/scara_rh6fhd.joint_limits.toml")}
    spec = read_robot_spec(asset_path(ROBOT_URDF))
    examples = resources.files("fenceless.experiments.scenarios") / "examples"
    example = load_scenario(str(examples / "late_visitor.toml"))
    mods = (fenceless, fenceless.cell, fenceless.experiments, fenceless.safety, fenceless.urdf)
    print(json.dumps({
        "version": fenceless.__version__,
        "packages": [m.__file__ for m in mods],
        "assets": paths,
        "acceleration_limits": spec.max_acceleration is not None,
        "library": sorted(BUILTIN),
        "example": example.name,
        "examples": sorted(e.name for e in examples.iterdir()),
    }))
    """
)


@pytest.fixture(scope="module")
def installed(wheel: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh venv with the wheel installed (no pip in it, no index used); the dependencies
    come from this environment's site-packages."""
    venv = tmp_path_factory.mktemp("venv") / "env"
    subprocess.run(
        [sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120
    )
    python = venv / "bin" / "python"
    purelib = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    ).stdout.strip()
    deps = [p for p in site.getsitepackages() if Path(p).is_dir()]
    # addsitedir also runs the .pth files there (cmeel's, for pinocchio); the wheel's copy in
    # this venv's own site-packages comes first on sys.path.
    calls = "; ".join(f"site.addsitedir({p!r})" for p in deps)
    (Path(purelib) / "00_fenceless_test_deps.pth").write_text(f"import site; {calls}\n")
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "--python",
            str(python),
            "install",
            "--no-deps",
            "--no-index",
            "--quiet",
            str(wheel),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return venv


def _env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env["PYTHONNOUSERSITE"] = "1"
    return env


def test_an_installed_copy_finds_its_data_and_runs_from_another_folder(
    installed: Path, tmp_path: Path
):
    """From the installed copy (not the checkout): the assets, the library and the examples are
    found, and a 0.5 s ``fenceless run`` works from an unrelated working directory."""
    import json

    cwd = tmp_path / "elsewhere"
    cwd.mkdir()
    proc = subprocess.run(
        [str(installed / "bin" / "python"), "-c", CHECK],
        cwd=cwd,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    found = json.loads(proc.stdout.strip().splitlines()[-1])
    site_dir = str(installed)
    for path in [*found["packages"], *found["assets"].values()]:
        assert path.startswith(site_dir), f"{path} is not from the installed copy"
        assert not path.startswith(str(REPO))
    assert found["acceleration_limits"]
    assert found["version"] == metadata.version("fenceless")
    assert {"default", "empty", "two_workers"} <= set(found["library"])
    assert found["example"] == "late_visitor"
    assert {"late_visitor.toml", "track.csv"} <= set(found["examples"])

    out = tmp_path / "run"
    proc = subprocess.run(
        [
            str(installed / "bin" / "fenceless"),
            "run",
            "--scenario",
            "default",
            "--safeguard",
            "zones",
            "--duration",
            "0.5",
            "--out",
            str(out),
        ],
        cwd=cwd,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["duration_s"] == 0.5 and summary["safeguard"] == "zones"
    assert json.loads(proc.stdout)["scenario"] == "default"
