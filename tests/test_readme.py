"""The README is what a newcomer reads first: its two commands are the ones that work (and the
ones CI runs), its commands table names every command, its script runs as printed, its links
reach the manual's pages, and it stays short (the rest lives in ``docs/``, see
tests/test_docs.py)."""

from __future__ import annotations

import json
import re
import shlex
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
    """At most 200 lines of reading: what a newcomer does not need first goes to the manual.
    The worked example's two files (the ``xml`` and ``toml`` blocks a user copies, not reads)
    do not count."""
    text = readme()
    for block in byo_files().values():
        text = text.replace(block, "")
    n = len(text.splitlines())
    assert n <= MAX_LINES, f"README.md has {n} lines; move what is not first-need into docs/"


BYO = "## Bring your own robot"


def byo_files() -> dict[str, str]:
    """The worked example's files, by the name the README saves them as: the ``xml`` block
    (``my_arm.urdf``) and the ``toml`` block (``my_cell.toml``)."""
    text = section(BYO)
    blocks = {
        lang: re.findall(rf"^```{lang}\n(.*?)^```$", text, flags=re.S | re.M)
        for lang in ("xml", "toml")
    }
    assert [len(b) for b in blocks.values()] == [1, 1], "one xml and one toml block"
    for name in ("my_arm.urdf", "my_cell.toml"):
        assert f"`{name}`" in text, f"the README names {name}"
    return {"my_arm.urdf": blocks["xml"][0], "my_cell.toml": blocks["toml"][0]}


def byo_commands() -> list[list[str]]:
    """The worked example's ``console`` block: one command per line (``fenceless ...``)."""
    match = re.search(r"^```console\n(.*?)^```$", section(BYO), flags=re.S | re.M)
    assert match is not None
    lines = [shlex.split(line) for line in match.group(1).splitlines() if line.strip()]
    assert [line[:2] for line in lines] == [["fenceless", "run"], ["fenceless", "compare"]]
    return lines


def run_fenceless(args: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    """``fenceless ARGS`` (as ``python -m fenceless``) in ``cwd``; fails the test on rc != 0."""
    proc = subprocess.run(
        [sys.executable, "-m", "fenceless", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=1800,
    )
    assert proc.returncode == 0, (args, proc.stdout[-2000:], proc.stderr[-3000:])
    return proc


def write_byo(tmp_path: Path) -> None:
    for name, body in byo_files().items():
        (tmp_path / name).write_text(body, encoding="utf-8")


@pytest.mark.integration
def test_the_readme_own_robot_runs_an_ssm_episode_in_its_cell(tmp_path: Path) -> None:
    """The worked example's URDF and cell file, saved as printed, and its ``fenceless run``
    line verbatim: an episode of the user's arm in its cell (``summary.json`` names the cell
    ``my_arm``), whose robot moved (productivity > 0) and never touched the worker while
    moving under ssm."""
    write_byo(tmp_path)
    run_fenceless(byo_commands()[0][1:], tmp_path)
    summaries = list(tmp_path.rglob("summary.json"))
    assert len(summaries) == 1
    summary = json.loads(summaries[0].read_text())
    assert summary["cell"] == "my_arm" and summary["safeguard"] == "ssm"
    assert summary["productivity_index"] > 0.0
    assert summary["contacts_moving"] == 0


def check_byo_results(out: Path, safeguards: set[str]) -> None:
    """Both cells ran both scenarios under every safeguard asked, none failed, and in the empty
    scenario the user's arm kept its nominal productivity."""
    import pandas as pd

    df = pd.read_parquet(out / "results.parquet")
    assert set(df["cell"]) == {"my_arm", "scara"}
    assert set(df["scenario"]) == {"default", "empty"}
    assert set(df["safeguard"]) == safeguards
    assert len(df) == 2 * 2 * len(safeguards) and (df["status"] == "ok").all()
    empty = df[(df["cell"] == "my_arm") & (df["scenario"] == "empty")]
    ratios = empty["productivity_ratio"].tolist()
    assert len(ratios) == len(safeguards) and ratios == pytest.approx([1.0] * len(ratios))
    assert (df["nominal_productivity_index"] > 0.0).all()


@pytest.mark.integration
def test_the_readme_own_robot_compares_beside_the_scara_in_short(tmp_path: Path) -> None:
    """The worked example's ``fenceless compare`` line, short (4 s episodes, ssm and none,
    the README's line being the slow test below): both cells, both scenarios, none failed."""
    write_byo(tmp_path)
    args = [*byo_commands()[1][1:], "--duration", "4", "--safeguards", "none,ssm"]
    run_fenceless(args, tmp_path)
    check_byo_results(tmp_path / "runs" / "my_cell", {"none", "ssm"})


@pytest.mark.slow
@pytest.mark.integration
def test_the_readme_own_robot_compare_runs_verbatim(tmp_path: Path) -> None:
    """The worked example's ``fenceless compare`` line verbatim: every registered safeguard on
    ``default`` and ``empty`` in both cells, one seed, no failed episode."""
    from fenceless.safety.registry import safeguard_names

    write_byo(tmp_path)
    run_fenceless(byo_commands()[1][1:], tmp_path)
    check_byo_results(tmp_path / "runs" / "my_cell", set(safeguard_names()))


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
