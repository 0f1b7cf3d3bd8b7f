"""A cell is data: the cell file (TOML) that names a robot URDF, its base pose and tool frame,
a program, a fixtures URDF and the named sensor layouts.

Public API: :func:`~fenceless.cell.cellfile.load.load_cell` (a built-in name or a file ->
:class:`~fenceless.cell.cellfile.spec.CellSpec`), :data:`~fenceless.cell.cellfile.load.
BUILTIN_CELLS` (``scara``, the default, and ``kr6``), :func:`~fenceless.cell.cellfile.load.
cell_names`, :func:`~fenceless.cell.cellfile.program.cell_program` (the program's joint
waypoints), :func:`~fenceless.cell.cellfile.program.check_cell` (read and check everything a
cell file names), :class:`~fenceless.cell.cellfile.spec.CellFileError` (a bad cell file, naming the
file and the field) and :data:`~fenceless.cell.cellfile.spec.DEFAULT_CELL`.
"""

from fenceless.cell.cellfile.load import BUILTIN_CELLS, cell_names, load_cell
from fenceless.cell.cellfile.program import CellProgram, cell_program, check_cell
from fenceless.cell.cellfile.spec import DEFAULT_CELL, CellFileError, CellSpec

__all__ = [
    "BUILTIN_CELLS",
    "DEFAULT_CELL",
    "CellFileError",
    "CellProgram",
    "CellSpec",
    "cell_names",
    "cell_program",
    "check_cell",
    "load_cell",
]
