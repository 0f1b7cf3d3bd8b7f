"""The manual (``docs/``): it builds with warnings as errors, its module map is the package on
disk, and its reference tables say what the code does (the commands' options, the scenarios,
``summary.json``'s keys, the fault kinds and sets, the bench's keys, the sensors, the kernels),
and every file path and ``fenceless.…`` name that the pages, the README and CONTRIBUTING mention
exists, so none of them can drift from the code.

The default run builds the pages with the API objects they document (``FENCELESS_DOCS_QUICK``:
7 s of CPU on this project's 2-core VM); the whole manual with an API page for every module takes
85-107 s of CPU there (about 50 s with Sphinx's ``dummy`` builder) and is ``slow``.
"""

from __future__ import annotations

import importlib
import math
import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import click
import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
DOCS = REPO / "docs"
PACKAGE = REPO / "fenceless"


# ------------------------------------------------------------------ reading the pages


def section(page: str, heading: str) -> str:
    """The text of ``docs/<page>`` from the line ``heading`` to the next heading of its level."""
    text = (DOCS / page).read_text(encoding="utf-8")
    start = text.index(heading + "\n")
    level = heading.split(" ", 1)[0]
    end = text.find("\n" + level + " ", start + len(heading))
    return text[start : end if end >= 0 else len(text)]


def table_rows(text: str) -> list[list[str]]:
    """The cells of every row of the first markdown table in ``text`` (header and rule left out;
    ``\\|`` is a pipe inside a cell)."""
    lines = text[text.index("\n|") + 1 :].splitlines()
    rows = []
    for line in lines[2:]:
        if not line.startswith("|"):
            break
        cells = re.split(r"(?<!\\)\|", line.strip()[1:-1])
        rows.append([c.strip().replace("\\|", "|") for c in cells])
    return rows


def code_names(cell: str) -> list[str]:
    """The inline code spans of a table cell, in order."""
    return re.findall(r"`([^`]+)`", cell)


def python_blocks(text: str) -> list[str]:
    """The fenced ``python`` blocks of a page, in order."""
    return re.findall(r"^```python\n(.*?)^```$", text, flags=re.S | re.M)


# ------------------------------------------------------------------ building


def build(src: Path, out: Path, *, quick: bool, extra_path: Path | None = None) -> str:
    """Build the manual in ``src`` as HTML into ``out`` with warnings as errors; its stderr."""
    env = {k: v for k, v in os.environ.items() if k != "FENCELESS_DOCS_QUICK"}
    if quick:
        env["FENCELESS_DOCS_QUICK"] = "1"
    if extra_path is not None:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(extra_path), env.get("PYTHONPATH")]))
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html"]
    proc = subprocess.run(
        [*cmd, str(src), str(out)], capture_output=True, text=True, env=env, timeout=900
    )
    assert proc.returncode == 0, proc.stderr[-4000:]
    return proc.stderr


def test_the_manual_builds_without_a_warning(tmp_path: Path) -> None:
    """Every page, with the API objects the pages document, builds with warnings as errors
    (broken links and anchors, and a page left out of every table of contents, included),
    writing nothing into ``docs/``."""
    before = sorted(p for p in DOCS.rglob("*") if "generated" not in p.parts)
    build(DOCS, tmp_path / "html", quick=True)
    pages = {p.stem for p in DOCS.glob("*.md")}
    assert len(pages) > 15
    assert pages <= {p.stem for p in (tmp_path / "html").glob("*.html")}
    assert sorted(p for p in DOCS.rglob("*") if "generated" not in p.parts) == before


def test_a_broken_link_or_docstring_fails_the_build(tmp_path: Path) -> None:
    """The build's configuration turns a link to a missing page or section and a docstring that
    is not valid reStructuredText into errors (so the build test above can fail)."""
    (tmp_path / "mod").mkdir()
    (tmp_path / "mod" / "bad_doc.py").write_text(
        'def f():\n    """A |substitution| that is not defined."""\n', encoding="utf-8"
    )
    cases = {
        "page": "[a page](missing.md)\n",
        "anchor": "[a section](index.md#no-such-section)\n",
        "docstring": "```{eval-rst}\n.. autofunction:: bad_doc.f\n```\n",
    }
    for name, body in cases.items():
        src = tmp_path / name
        src.mkdir()
        shutil.copy2(DOCS / "conf.py", src / "conf.py")
        (src / "index.md").write_text(f"# Index\n\n{body}", encoding="utf-8")
        with pytest.raises(AssertionError, match=r"WARNING|ERROR"):
            build(src, tmp_path / f"out-{name}", quick=True, extra_path=tmp_path / "mod")


def _public_modules() -> set[str]:
    """Every module of the package by dotted name, leaving out ``_private`` ones."""
    names = set()
    for path, _ in _modules_on_disk().values():
        rel = path.relative_to(PACKAGE).with_suffix("")
        parts = ("fenceless", *(rel.parts[:-1] if rel.name == "__init__" else rel.parts))
        if not any(p.startswith("_") for p in parts):
            names.add(".".join(parts))
    return names


@pytest.mark.slow
def test_the_whole_manual_with_an_api_page_per_module_builds_without_a_warning(
    tmp_path: Path,
) -> None:
    """With the API reference generated from every module's docstrings (a copy of ``docs/``, so
    the generated pages stay out of the tree): no warning, and one page per public module."""
    src = tmp_path / "docs"
    shutil.copytree(DOCS, src, ignore=shutil.ignore_patterns("generated", "_build"))
    build(src, tmp_path / "html", quick=False)
    pages = {p.stem for p in (src / "api" / "generated").glob("*.rst")}
    assert pages == _public_modules()


# ------------------------------------------------------------------ the module map


def _modules_on_disk() -> dict[str, tuple[Path, str]]:
    """{map entry: (path under fenceless/, real repository path)} for every module of the
    package, through its links (``cell/robot/path.py``; a package as its folder, ``cell/robot/``;
    the root package's own files under ``fenceless/``)."""
    out: dict[str, tuple[Path, str]] = {}
    for dirpath, dirnames, filenames in os.walk(PACKAGE, followlinks=True):
        dirnames[:] = sorted(d for d in dirnames if d != "__pycache__")
        folder = Path(dirpath)
        if not (folder / "__init__.py").is_file():
            continue
        rel = folder.relative_to(PACKAGE)
        base = "fenceless/" if rel == Path(".") else rel.as_posix() + "/"
        for name in filenames:
            if name.endswith(".py"):
                entry = base if name == "__init__.py" else base + name
                out[entry] = (folder / name, entry)
    return out


def module_map() -> list[tuple[str, str]]:
    """(module, what it holds) for every row of the map's tables in ``docs/architecture.md``."""
    text = section("architecture.md", "## The module map")
    rows = []
    for table in text.split("\n### ")[1:]:
        for cells in table_rows(table):
            names = code_names(cells[0])
            assert len(names) == 1, cells
            rows.append((names[0], cells[1]))
    return rows


def test_the_module_map_lists_every_module_on_disk_once_and_nothing_else() -> None:
    """Every module of ``fenceless`` (followed through the links to ``cell/``, ``safety/``,
    ``experiments/``, ``urdf/``) has one line in the map, with a description, and every line
    names a module that exists."""
    rows = module_map()
    listed = [name for name, _ in rows]
    on_disk = set(_modules_on_disk())
    assert len(on_disk) > 100
    assert sorted(on_disk - set(listed)) == [], "modules missing from docs/architecture.md"
    assert sorted(set(listed) - on_disk) == [], "docs/architecture.md lists modules not on disk"
    assert len(listed) == len(set(listed)), "a module listed twice"
    assert all(len(what.split()) >= 3 for _, what in rows), [
        r for r in rows if len(r[1].split()) < 3
    ]


def test_the_module_map_parser_reads_packages_root_files_and_linked_rooms() -> None:
    """The map's conventions: a package is its folder with a slash, the root package's files
    are under ``fenceless/``, a linked room's files under the room's own folder."""
    on_disk = _modules_on_disk()
    assert {"fenceless/", "fenceless/__main__.py", "cell/", "cell/robot/path.py"} <= set(on_disk)
    path, _ = on_disk["cell/robot/path.py"]
    assert path.resolve() == (REPO / "cell" / "robot" / "path.py").resolve()


def test_the_kernels_page_names_every_kernel_module_on_disk() -> None:
    """docs/kernels.md names every compiled-kernel module (``*kernels.py``) by its path, and
    every kernel module path it names exists."""
    text = (DOCS / "kernels.md").read_text(encoding="utf-8")
    named = set(re.findall(r"`((?:cell|safety|experiments)/[\w/]*kernels\.py)`", text))
    on_disk = {e for e in _modules_on_disk() if e.endswith("kernels.py")}
    assert len(on_disk) >= 10
    assert named == on_disk


# ------------------------------------------------------------------ paths named in the text

_REPO_PATH = re.compile(
    r"`((?:cell|safety|experiments|urdf|tests|tools|docs|fenceless|\.ci)/[\w./-]*)`"
)


def named_paths(text: str) -> set[str]:
    """The repository paths a text names in inline code (``cell/robot/path.py``), leaving out
    patterns (``<scenario>``, ``*.toml``, ``…``)."""
    return {p for p in _REPO_PATH.findall(text) if not any(c in p for c in "<*…")}


def test_every_file_the_manual_the_readme_and_contributing_name_exists() -> None:
    """Every repository path named in ``docs/*.md``, ``README.md`` and ``CONTRIBUTING.md`` exists
    (a moved module, test or data file shows up here)."""
    pages = [REPO / "README.md", REPO / "CONTRIBUTING.md", *sorted(DOCS.glob("*.md"))]
    missing = {
        (page.name, path)
        for page in pages
        for path in named_paths(page.read_text(encoding="utf-8"))
        if not (REPO / path).exists()
    }
    assert sorted(missing) == []
    assert named_paths("`cell/robot/path.py` `experiments/scenarios/library/*.toml` `x/y.py`") == {
        "cell/robot/path.py"
    }


NOT_OBJECTS = {"fenceless.safeguards": "the entry-point group of installed safeguards"}


def _resolves(dotted: str) -> bool:
    """Whether ``dotted`` is a module of ours or an attribute reached from one."""
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        try:
            for attr in parts[i:]:
                obj = getattr(obj, attr)
        except AttributeError:
            return False
        return True
    return False


def test_every_dotted_name_the_manual_the_readme_and_contributing_name_exists() -> None:
    """Every ``fenceless.…`` name in inline code of the pages is a module or an object of the
    package (a renamed function or a moved class shows up here)."""
    pages = [REPO / "README.md", REPO / "CONTRIBUTING.md", *sorted(DOCS.glob("*.md"))]
    names = {
        (page.name, name)
        for page in pages
        for name in re.findall(r"`(fenceless(?:\.\w+)+)", page.read_text(encoding="utf-8"))
    }
    assert len(names) > 30
    assert sorted((p, n) for p, n in names if n not in NOT_OBJECTS and not _resolves(n)) == []
    assert not _resolves("fenceless.cell.robot.no_such_thing")


# ------------------------------------------------------------------ the reference tables


def test_the_commands_page_names_every_option_of_every_command() -> None:
    """docs/commands.md has one row per command of ``fenceless``, and each row (with the
    "More run options" section for ``run``) names exactly the options the command has."""
    from fenceless.experiments.cli.main import cli

    ctx = click.Context(cli)
    rows = table_rows(section("commands.md", "## Every command and its options"))
    documented = {}
    for cells in rows:
        spans = code_names(cells[0] + " " + cells[1])
        name = spans[0].split()[1]
        # An option of another command mentioned in passing (`fenceless run --worker-csv`).
        other = re.compile(rf"fenceless (?!{re.escape(name)}\b)[\w-]+")
        own = [s for s in spans if not other.match(s)]
        documented[name] = set(re.findall(r"--[a-z][a-z0-9-]*", " ".join(own)))
    documented["run"] |= set(
        re.findall(r"--[a-z][a-z0-9-]*", section("commands.md", "## More `run` options"))
    )
    assert sorted(documented) == sorted(cli.list_commands(ctx))
    for name, options in documented.items():
        command = cli.get_command(ctx, name)
        assert command is not None
        actual = {o for p in command.params for o in (*p.opts, *p.secondary_opts)}
        actual = {o for o in actual if o.startswith("--")}
        assert options == actual, (name, sorted(options ^ actual))


def test_the_scenario_table_lists_the_library_with_each_duration() -> None:
    """docs/scenarios.md's table of the built-in library has one row per library file, with
    the duration that file gives."""
    from fenceless.experiments.scenarios.scenario import load_scenario

    rows = table_rows(section("scenarios.md", "## The built-in library"))
    table = {code_names(c[0])[0]: float(c[1]) for c in rows}
    library = REPO / "experiments" / "scenarios" / "library"
    assert sorted(table) == sorted(p.stem for p in library.glob("*.toml"))
    for name, duration_s in table.items():
        assert load_scenario(name).duration_s == duration_s, name


@pytest.mark.integration
def test_the_summary_table_lists_every_key_of_a_real_summary(tmp_path: Path) -> None:
    """docs/outputs.md's ``summary.json`` table names exactly the keys of a real summary, and
    marks with ★ exactly the public ones (``SUMMARY_KEYS``)."""
    from fenceless.experiments.episode import SUMMARY_KEYS, EpisodeConfig, run_episode
    from fenceless.experiments.scenarios.scenario import load_scenario

    summary = run_episode(
        EpisodeConfig(load_scenario("empty"), safeguard="none", duration_s=0.05, trace=False)
    )
    documented, starred = set(), set()
    for cells in table_rows(section("outputs.md", "## `summary.json`")):
        for key in re.findall(r"`(\w+)`(★?)", cells[0]):
            documented.add(key[0])
            if key[1]:
                starred.add(key[0])
    assert sorted(documented ^ set(summary)) == []
    assert starred == set(SUMMARY_KEYS)


def test_the_fault_tables_are_the_fault_kinds_and_the_built_in_sets() -> None:
    """docs/faults.md lists ``FAULT_KINDS`` in order and the sets of the built-in fault-set
    file in order."""
    from fenceless.cell.sensors.faults import FAULT_KINDS

    kinds = [code_names(c[0])[0] for c in table_rows(section("faults.md", "## The kinds"))]
    assert kinds == list(FAULT_KINDS)
    rows = table_rows(section("faults.md", "## The built-in sets (`--faults default`)"))
    default = REPO / "experiments" / "batch" / "fault_sets" / "default.toml"
    sets = tomllib.loads(default.read_text(encoding="utf-8"))["sets"]
    assert [code_names(c[0])[0] for c in rows] == [s["name"] for s in sets]


def test_the_bench_table_opens_with_the_public_json_keys() -> None:
    """docs/performance.md's table of ``fenceless bench --json`` starts with ``JSON_KEYS``, in
    their order."""
    from fenceless.experiments.bench.measure import JSON_KEYS

    rows = table_rows(section("performance.md", "## `fenceless bench --json`"))
    keys = [code_names(c[0])[0] for c in rows[: len(JSON_KEYS)]]
    assert keys == list(JSON_KEYS)


# ------------------------------------------------------------------ the sensor table

_NUMBER = r"[+\-−±∓]?\d+(?:\.\d+)?"
_POSITION = re.compile(rf"\(\s*({_NUMBER})\s*,\s*({_NUMBER})\s*\)")
_LOOKING = re.compile(r"looking\s+([+\-−]?(?:x|y|\d+(?:\.\d+)?°))")
_AXES = {"+x": 0.0, "-x": 180.0, "+y": 90.0, "-y": -90.0}


def _value(text: str, k: int) -> float:
    """A number of the table for the k-th sensor of its row (± is +, - for sensors 0, 1)."""
    text = text.replace("−", "-")
    if text[0] in "±∓":
        upper = (text[0] == "±") == (k == 0)
        return (1.0 if upper else -1.0) * float(text[1:])
    return float(text)


def _heading_deg(text: str) -> float:
    text = text.replace("−", "-")
    if text.lstrip("+-") in ("x", "y"):
        return _AXES[text if text[0] in "+-" else "+" + text]
    return float(text.rstrip("°"))


def table_sensors() -> dict[str, tuple[np.ndarray, float]]:
    """{sensor name: (position xy [m], boresight heading [deg])} from docs/cell.md's table."""
    out: dict[str, tuple[np.ndarray, float]] = {}
    for cells in table_rows(section("cell.md", "## Sensors and what each covers")):
        names = re.findall(r"`((?:us|scanner)_\d+)`", cells[0])
        positions = _POSITION.findall(cells[1])
        looks = _LOOKING.findall(cells[1])
        assert names and positions and looks, f"sensor row not understood: {cells!r}"
        for k, name in enumerate(names):
            x, y = positions[k] if len(positions) > 1 else positions[0]
            look = looks[k] if len(looks) > 1 else looks[0]
            out[name] = (np.array([_value(x, k), _value(y, k)]), _heading_deg(look))
    return out


def test_the_sensor_table_parser_reads_signs_axes_and_shared_directions() -> None:
    """The parser's conventions: ± gives + then −, ∓ the reverse; +x is 0°, −y is −90°."""
    assert _value("±0.3", 0) == 0.3 and _value("±0.3", 1) == -0.3
    assert _value("∓0.3", 0) == -0.3 and _value("−1.8", 1) == -1.8
    assert _heading_deg("+x") == 0.0 and _heading_deg("−y") == -90.0
    assert _heading_deg("−135°") == -135.0


def test_the_sensor_table_matches_the_fixtures_urdf(cell) -> None:
    """Every sensor of the default cell is in docs/cell.md's table, at its URDF mount position
    (1 cm, the table's precision) looking along its URDF boresight (1 degree)."""
    table = table_sensors()
    specs = {s.name: s for s in cell.sensor_specs}
    assert sorted(table) == sorted(specs)
    for name, (xy, heading_deg) in table.items():
        spec = specs[name]
        assert spec.position_in_world[:2] == pytest.approx(xy, abs=0.01), name
        assert spec.R_world_sensor is not None
        boresight = spec.R_world_sensor[:, 0]
        actual = math.degrees(math.atan2(boresight[1], boresight[0]))
        diff = (actual - heading_deg + 180.0) % 360.0 - 180.0
        assert abs(diff) < 1.0, (name, actual, heading_deg)


# ------------------------------------------------------------------ the Python API page


def test_the_python_api_pages_user_check_is_the_one_the_suite_runs() -> None:
    """The pytest check shown on docs/python_api.md is, line for line, the test in
    tests/experiments/batch/test_compare.py (less its docstring): the suite runs what it shows."""
    (check,) = [b for b in python_blocks((DOCS / "python_api.md").read_text()) if "def test_" in b]
    name = re.search(r"def (test_\w+)", check)
    assert name is not None
    source = (REPO / "tests" / "experiments" / "batch" / "test_compare.py").read_text(
        encoding="utf-8"
    )
    body = re.search(rf"^def {name.group(1)}\(.*?(?=^\S)", source, flags=re.S | re.M)
    assert body is not None, name.group(1)
    shown = check.split(f"def {name.group(1)}", 1)[1]
    in_suite = re.sub(r'\n    """.*?"""', "", body.group(0), flags=re.S).split(
        f"def {name.group(1)}", 1
    )[1]
    assert shown.strip() == in_suite.strip()


@pytest.mark.integration
def test_the_python_api_pages_episode_script_runs(tmp_path: Path) -> None:
    """The stepping script of docs/python_api.md runs as shown and prints a separation [m]."""
    (script,) = [b for b in python_blocks((DOCS / "python_api.md").read_text()) if "Episode(" in b]
    proc = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, cwd=tmp_path, timeout=600
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert float(proc.stdout.strip().splitlines()[-1]) >= 0.0
