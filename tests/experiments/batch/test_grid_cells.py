"""The cell as a grid axis (``fenceless compare --cells``): the default cell adds nothing to
episode ids, identities or grid.json (old batches resume); another cell prefixes its ids, names
itself and gets a results column and a report part; and ``--cell`` on the commands."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from fenceless.cell.cellfile import load_cell
from fenceless.experiments.api import build_grid
from fenceless.experiments.cli.main import main
from fenceless.experiments.errors import ScenarioError


def _own_cell(tmp_path: Path, name: str = "mine", base: str = "[0.0, 0.0, 0.0]") -> Path:
    """The scara cell as a file of one's own: the shipped URDFs by their shipped names."""
    text = (
        load_cell("scara").source.read_text()
        .replace('"scara_rh6fhd.urdf"', '"scara/scara_rh6fhd.urdf"')
        .replace('"cell_fixtures.urdf"', '"scara/cell_fixtures.urdf"')
        .replace('name = "scara"', f'name = "{name}"')
        .replace("base_xyz_m = [0.0, 0.0, 0.0]", f"base_xyz_m = {base}")
    )  # fmt: skip
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return path


def test_the_default_cell_adds_nothing_to_ids_identities_or_grid_json() -> None:
    """A grid run in ``scara`` by ``--cells scara`` equals the grid of before cells existed:
    the same episode ids, identities and grid.json (so an old batch resumes)."""
    old = build_grid(["default", "empty"], ["none", "ssm"], 2)
    new = build_grid(["default", "empty"], ["none", "ssm"], 2, cells=["scara"])
    assert [e.episode_id for e in old.episodes()] == [e.episode_id for e in new.episodes()]
    assert old.to_json() == new.to_json()
    assert "cells" not in new.to_json()
    assert all("cell" not in e.identity() for e in new.episodes())
    assert old.episodes()[0].episode_id == "default/none/seed-0"


def test_another_cell_prefixes_its_ids_and_names_itself(tmp_path: Path) -> None:
    """Every scenario runs in every cell; the other cell's episodes live under
    ``cell-<name>/``, their identity names the cell, grid.json lists its scenarios."""
    grid = build_grid(["empty"], ["none"], 1, cells=["scara", str(_own_cell(tmp_path))])
    ids = [e.episode_id for e in grid.episodes()]
    assert ids == ["empty/none/seed-0", "cell-mine/empty/none/seed-0"]
    assert grid.episodes()[1].identity()["cell"] == "mine"
    data = grid.to_json()
    assert list(data["scenarios"]) == ["empty"]
    assert data["cells"]["mine"]["source"].endswith("mine.toml")
    assert list(data["cells"]["mine"]["scenarios"]) == ["empty"]
    assert grid.cells == ("scara", "mine")


def test_two_cell_files_with_one_name_are_refused(tmp_path: Path) -> None:
    """Two different files both called ``mine`` cannot share a grid (their folders would)."""
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    a, b = _own_cell(tmp_path / "a"), _own_cell(tmp_path / "b")
    with pytest.raises(ScenarioError, match="two cells are called 'mine'"):
        build_grid(["empty"], ["none"], 1, cells=[str(a), str(b)])


@pytest.mark.integration
def test_compare_over_two_cells_gives_a_cell_column_and_a_report_part_each(
    tmp_path: Path, capsys
) -> None:
    """``fenceless compare --cells scara,FILE``: results have a ``cell`` column, each summary
    names its cell, the report and the printed table have one overall table per cell."""
    own = _own_cell(tmp_path, base="[0.2, 0.0, 0.0]")
    out = tmp_path / "batch"
    argv = ["compare", "--cells", f"scara,{own}", "--scenarios", "empty", "--safeguards",
            "none,zones", "--seeds", "1", "--duration", "0.2", "--no-render", "--workers", "1",
            "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "cell scara:" in printed and "cell mine:" in printed
    df = pd.read_parquet(out / "results.parquet")
    assert list(df["cell"]) == ["scara", "scara", "mine", "mine"]
    summary = json.loads((out / "cell-mine/empty/zones/seed-0/summary.json").read_text())
    assert summary["cell"] == "mine" and summary["cell_source"] == str(own.resolve())
    # the moved base moves the zones' fields with it
    fields = summary["safeguard_settings"]["fields"]
    assert fields["axis_xy_m"] == pytest.approx([0.2, 0.0])
    report = (out / "report.md").read_text()
    for cell in ("scara", "mine"):
        assert f"# Cell `{cell}`" in report and f"## Overall (cell `{cell}`)" in report


def test_a_bad_cell_on_the_command_line_is_one_line_and_exit_2(tmp_path: Path, capsys) -> None:
    """``--cell`` with an unknown name, or a cell file with an unknown key, ends in one line
    naming it, exit 2, nothing run."""
    bad = _own_cell(tmp_path, "bad")
    bad.write_text(bad.read_text().replace("[program]", "[program]\nhurry = true"))
    for value, needle in (("kr7", "unknown cell 'kr7'"), (str(bad), "unknown fields ['hurry']")):
        out = tmp_path / "o"
        assert main(["run", "--cell", value, "--duration", "0.01", "--out", str(out)]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("fenceless: error:") and "\n" not in err and needle in err
        assert not out.exists()
    assert main(["compare", "--cells", "scara,kr7", "--out", str(tmp_path / "c")]) == 2
    assert "unknown cell 'kr7'" in capsys.readouterr().err


@pytest.mark.integration
def test_run_in_the_kr6_cell_names_it_in_the_summary(tmp_path: Path, capsys) -> None:
    """``fenceless run --cell kr6``: the KR 6's joints in the trace, its cell in summary.json."""
    out = tmp_path / "run"
    assert main(["run", "--cell", "kr6", "--duration", "0.05", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["cell"] == "kr6" and summary["cell_source"] == "built-in"
    header = (out / "trace.csv").read_text().splitlines()[0]
    assert "q_joint_a6" in header
    assert '"cell": "kr6"' in capsys.readouterr().out
