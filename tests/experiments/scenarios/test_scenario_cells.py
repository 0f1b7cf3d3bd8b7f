"""Scenarios in cells: a scenario names its cell, carries per-cell positions ([cells.<name>]),
takes its layouts and program speed from the cell, and the built-in cell's scenarios stay
exactly what they were."""

from __future__ import annotations

from pathlib import Path

import pytest

from fenceless.cell.cellfile import load_cell
from fenceless.experiments.batch.grid import scenario_json
from fenceless.experiments.errors import ScenarioError
from fenceless.experiments.scenarios.scenario import (
    BUILTIN,
    load_scenario,
    scenario_from_mapping,
)

WORKER = {"model": "waypoints", "points": [[1.0, 2.0], [0.5, 1.0]], "speeds": [1.0]}


@pytest.mark.parametrize("name", sorted(BUILTIN))
def test_a_library_scenario_in_the_scara_cell_is_what_it_was(name: str) -> None:
    """The [cells.kr6] sections change nothing of a library scenario in the default cell: its
    definition equals the scenario read without them (grid.json, resumed batches, the golden
    set)."""
    raw = {k: v for k, v in BUILTIN[name].items() if k != "cells"}
    plain = scenario_from_mapping(name, raw)
    assert scenario_json(load_scenario(name)) == scenario_json(plain)
    assert load_scenario(name).cell.is_default


@pytest.mark.parametrize("name", sorted(set(BUILTIN) - {"empty"}))
def test_every_library_scenario_has_its_own_positions_in_the_kr6_cell(name: str) -> None:
    """Each library scenario with a worker gives the kr6 cell its own worker positions (the
    kr6 cell is larger: its feeders, table and sensors stand farther out)."""
    scara, kr6 = load_scenario(name), load_scenario(name, "kr6")
    assert kr6.cell.name == "kr6" and kr6.layout is kr6.cell.layouts[kr6.layout.name]
    assert [w.params for w in kr6.workers] != [w.params for w in scara.workers]


def test_a_cells_section_replaces_the_workers_and_what_it_names() -> None:
    """[cells.kr6] replaces the worker, the resets and the expectation in that cell only."""
    raw = {
        "worker": WORKER,
        "resets": [1.0],
        "expect": "a",
        "cells": {"kr6": {"workers": [dict(WORKER, speeds=[0.5])], "resets": [2.0]}},
    }
    kr6 = scenario_from_mapping("s", raw, cell=load_cell("kr6"))
    scara = scenario_from_mapping("s", raw)
    assert kr6.resets == (2.0,) and scara.resets == (1.0,)
    assert kr6.workers[0].params["speeds"] == (0.5,)
    assert scara.workers[0].params["speeds"] == (1.0,)
    assert kr6.expect == scara.expect == "a"


def test_an_unknown_key_in_a_cells_section_is_refused() -> None:
    """A [cells.<name>] section may replace only what varies with the cell."""
    raw = {"worker": WORKER, "cells": {"kr6": {"physics_hz": 500.0}}}
    with pytest.raises(ScenarioError, match=r"unknown fields \['physics_hz'\] in \[cells.kr6\]"):
        scenario_from_mapping("s", raw, cell=load_cell("kr6"))


def test_a_scenario_names_its_cell_by_name_or_by_a_file_beside_it(tmp_path: Path) -> None:
    """``cell = "kr6"`` or a cell file relative to the scenario file is where it runs unless
    the caller chooses; a name that is neither is refused naming the field."""
    cell_file = tmp_path / "cells" / "mine.toml"
    cell_file.parent.mkdir()
    cell_file.write_text(
        load_cell("scara").source.read_text()
        .replace('"scara_rh6fhd.urdf"', '"scara/scara_rh6fhd.urdf"')
        .replace('"cell_fixtures.urdf"', '"scara/cell_fixtures.urdf"')
        .replace('name = "scara"', 'name = "mine"')
    )  # fmt: skip
    sc = tmp_path / "s.toml"
    sc.write_text('cell = "cells/mine.toml"\n[worker]\nmodel = "absent"\n')
    assert load_scenario(str(sc)).cell.name == "mine"
    assert load_scenario(str(sc), "kr6").cell.name == "kr6"
    sc.write_text('cell = "kr6"\n[worker]\nmodel = "absent"\n')
    assert load_scenario(str(sc)).cell.name == "kr6"
    sc.write_text('cell = "kr7"\n[worker]\nmodel = "absent"\n')
    with pytest.raises(ScenarioError, match=r"cell = 'kr7', expected a built-in cell"):
        load_scenario(str(sc))


def test_layouts_and_the_program_speed_come_from_the_cell() -> None:
    """A named layout is the cell's own; an unknown one lists the cell's layouts; the
    program speed defaults to the cell's [program] speed."""
    sc = load_scenario("default", "kr6")
    assert sc.layout is load_cell("kr6").layouts["default"]
    assert sc.program_speed == load_cell("kr6").program.speed == 0.5
    raw = {"worker": WORKER, "layout": "ring"}
    with pytest.raises(ScenarioError, match=r"one of cell 'kr6'.s layouts \['default'"):
        scenario_from_mapping("s", raw, cell=load_cell("kr6"))
