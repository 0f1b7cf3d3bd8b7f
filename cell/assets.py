"""The cell's data files (URDFs), shipped inside the package and found with importlib.resources.

A plain ``pip install .`` installs them as package data of ``cell`` (``cell/assets/*.urdf``), so
an installed copy finds them exactly as a checkout does.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from cell.errors import CellError

ROBOT_URDF = "scara_rh6fhd.urdf"
FIXTURES_URDF = "cell_fixtures.urdf"
WORKER_URDF = "worker.urdf"


def asset_path(name: str) -> Path:
    """The path of the shipped data file ``name`` (e.g. ``"scara_rh6fhd.urdf"``).

    Raises:
        CellError: no such file in the package.
    """
    p = Path(str(resources.files("cell") / "assets" / name))
    if not p.is_file():
        raise CellError(f"cell asset {name!r} is not installed (looked for {str(p)!r})")
    return p
