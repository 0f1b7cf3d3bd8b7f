"""The README's sensor table says where each sensor of the default cell is and where it looks:
it is read back and compared with the fixtures URDF the cell builds from, so the two cannot
drift apart."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
SECTION = "### Sensors and what each covers"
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


def readme_sensors() -> dict[str, tuple[np.ndarray, float]]:
    """{sensor name: (position xy [m], boresight heading [deg])} from the README's table."""
    text = README.read_text(encoding="utf-8")
    table = text[text.index(SECTION) :].split("\n\n", 2)[1]
    out: dict[str, tuple[np.ndarray, float]] = {}
    for row in table.splitlines()[2:]:
        cells = [c.strip() for c in row.strip().strip("|").split("|")]
        names = re.findall(r"`((?:us|scanner)_\d+)`", cells[0])
        where = cells[1]
        positions = _POSITION.findall(where)
        looks = _LOOKING.findall(where)
        assert names and positions and looks, f"README sensor row not understood: {row!r}"
        for k, name in enumerate(names):
            x, y = positions[k] if len(positions) > 1 else positions[0]
            look = looks[k] if len(looks) > 1 else looks[0]
            out[name] = (np.array([_value(x, k), _value(y, k)]), _heading_deg(look))
    return out


def test_readme_parser_reads_signs_axes_and_shared_directions() -> None:
    """The parser's conventions: ± gives + then −, ∓ the reverse; +x is 0°, −y is −90°."""
    assert _value("±0.3", 0) == 0.3 and _value("±0.3", 1) == -0.3
    assert _value("∓0.3", 0) == -0.3 and _value("−1.8", 1) == -1.8
    assert _heading_deg("+x") == 0.0 and _heading_deg("−y") == -90.0
    assert _heading_deg("−135°") == -135.0


def test_the_readme_sensor_table_matches_the_fixtures_urdf(cell) -> None:
    """Every sensor of the default cell is in the README's table, at its URDF mount position
    (1 cm, the table's precision) looking along its URDF boresight (1 degree)."""
    table = readme_sensors()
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
