"""The README is what a newcomer reads first: its two commands are the ones that work (and the
ones CI runs), its commands table names every command, its script runs as printed, its links
reach the manual's pages, and it stays short (the rest lives in ``docs/``, see
tests/test_docs.py)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import click
import pytest

REPO = Path(__file__).resolve().parents[1]
README = REPO / "README.md"
MAX_LINES = 200
"""About two minutes of reading; what does not fit belongs in the manual (``docs/``)."""


def readme() -> str:
    return README.read_text(encoding="utf-8")


def section(heading: str) -> str:
    """The README's text from the line ``heading`` to the next ``## `` heading."""
    text = readme()
    start = text.index(heading + "\n")
    end = text.find("\n## ", start + len(heading))
    return text[start : end if end >= 0 else len(text)]


def test_the_readme_opens_with_the_two_commands_and_ci_runs_the_second() -> None:
    """The first block is the two commands; CI's script ends with the second one verbatim, and
    the first one's ``fenceless compare`` options are ones the command accepts."""
    first_block = readme().split("```", 2)[1].strip().splitlines()
    assert first_block == [
        "pip install -e . && fenceless compare --seeds 3 --out runs/compare",
        'pip install -e ".[test]" && pytest',
    ]
    ci = (REPO / ".ci" / "run").read_text(encoding="utf-8").strip().splitlines()
    assert ci[-1] == first_block[1]
    from fenceless.experiments.cli.main import cli

    args = first_block[0].split("fenceless ", 1)[1].split()
    command = cli.get_command(click.Context(cli), args[0])
    assert command is not None
    ctx = command.make_context(args[0], args[1:])  # parses and checks, runs nothing
    assert ctx.params["seeds"] is not None and str(ctx.params["out"]) == "runs/compare"


def test_the_readme_commands_table_has_one_line_per_command() -> None:
    """One table row per command of ``fenceless``, each a single line, in any order."""
    from fenceless.experiments.cli.main import cli

    rows = [line for line in section("## Commands").splitlines() if line.startswith("| `fenceless")]
    named = [re.match(r"\| `fenceless ([\w-]+)", r).group(1) for r in rows]  # type: ignore[union-attr]
    assert sorted(named) == sorted(cli.list_commands(click.Context(cli)))
    assert all(len(r) <= 140 for r in rows), "one short line each; options go to docs/commands.md"


def test_the_readme_links_reach_every_page_of_the_manual() -> None:
    """Every ``docs/`` link of the README names a page (and section) that exists, and every
    page of the manual but the index and the API reference is linked."""
    links = re.findall(r"\]\((docs/[^)#\s]+)(?:#([^)\s]+))?\)", readme())
    assert links
    for page, anchor in links:
        path = REPO / page
        assert path.is_file(), page
        if anchor:
            headings = re.findall(r"^#+ (.+)$", path.read_text(encoding="utf-8"), flags=re.M)
            slugs = {re.sub(r"[^\w\- ]", "", h).strip().lower().replace(" ", "-") for h in headings}
            assert anchor in slugs, (page, anchor)
    pages = {p.name for p in (REPO / "docs").glob("*.md")} - {"index.md", "api.md"}
    assert pages <= {Path(p).name for p, _ in links}


def test_the_readme_reads_in_two_minutes() -> None:
    """At most 200 lines: what a newcomer does not need first goes to the manual."""
    n = len(readme().splitlines())
    assert n <= MAX_LINES, f"README.md has {n} lines; move what is not first-need into docs/"


def readme_script() -> str:
    """The first ``python`` block after the heading "Step an episode yourself"."""
    text = section("## Step an episode yourself")
    match = re.search(r"^```python\n(.*?)^```$", text, flags=re.S | re.M)
    assert match is not None
    return match.group(1)


@pytest.mark.integration
def test_the_readme_script_steps_an_episode_printing_each_cycle(tmp_path: Path) -> None:
    """The README's script runs verbatim from another folder and prints one line per safety
    cycle of 10 ms to the end of the 3 s (``reset`` runs the first): the time, an override in
    [0, 1], a separation >= 0 and a reason; ssm reacts to the reaching worker (the override
    is not constant)."""
    proc = subprocess.run(
        [sys.executable, "-c", readme_script()],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    pattern = re.compile(r"^\s*([\d.]+) s  override ([\d.]+)  separation ([\d.]+) m  (\S+)$")
    lines = proc.stdout.splitlines()
    parsed = [pattern.match(line) for line in lines]
    assert all(parsed), [line for line, m in zip(lines, parsed, strict=True) if not m][:3]
    times = [float(m.group(1)) for m in parsed if m]
    overrides = [float(m.group(2)) for m in parsed if m]
    assert times == pytest.approx([0.01 * k for k in range(2, 301)])
    assert all(0.0 <= s <= 1.0 for s in overrides) and min(overrides) < max(overrides)
    assert all(float(m.group(3)) >= 0.0 for m in parsed if m)


@pytest.mark.integration
def test_the_readme_gymnasium_block_runs_verbatim(tmp_path: Path) -> None:
    """The README's ``gymnasium.make`` block (the ``python`` block that imports fenceless.gym)
    runs from another folder: it builds the env, resets and steps it."""
    pytest.importorskip("gymnasium")
    blocks = re.findall(r"^```python\n(.*?)^```$", readme(), flags=re.S | re.M)
    gym = [b for b in blocks if "fenceless.gym" in b]
    assert len(gym) == 1 and len(gym[0].strip().splitlines()) <= 5
    script = gym[0] + "\nassert env.observation_space.contains(obs) and 0 <= reward\nenv.close()\n"
    proc = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, cwd=tmp_path, timeout=600
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
