"""Replay of a recorded worker track (``csv``): a ``t,x,y`` CSV file, linear interpolation."""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cell.errors import CellError
from cell.motion.base import (
    BuildContext,
    Param,
    PiecewiseLinear,
    TrackedMotion,
    as_path,
    frozen_array,
    register_motion,
)

CSV_HEADER = ("t", "x", "y")
"""The exact header of a worker track CSV file."""


@register_motion("csv", {"path": Param("path")})
@dataclass(frozen=True, eq=False)
class CsvTrack(TrackedMotion):
    """Replay of a recorded worker track (linear interpolation, held still outside its span).

    Attributes:
        t: sample times [s], shape (n,), n >= 2, strictly increasing.
        xy: floor positions of the body axis, world frame [m], shape (n, 2).
        source: where the track came from (a file name, for messages).

    Before ``t[0]`` the worker stands at ``xy[0]`` and after ``t[-1]`` at ``xy[-1]``, with zero
    velocity; in between the velocity is the slope of the current sample interval.
    """

    t: np.ndarray
    xy: np.ndarray
    source: str = "<array>"
    _track: PiecewiseLinear = field(init=False, repr=False)

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float)
        xy = np.asarray(self.xy, dtype=float)
        if t.ndim != 1 or t.shape[0] < 2:
            raise CellError(
                f"worker track {self.source}: t has shape {t.shape}, expected (n,) with n >= 2"
            )
        if xy.shape != (t.shape[0], 2):
            raise CellError(
                f"worker track {self.source}: xy has shape {xy.shape}, expected ({t.shape[0]}, 2)"
            )
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(xy))):
            raise CellError(f"worker track {self.source}: t and xy must be finite numbers")
        bad = np.flatnonzero(np.diff(t) <= 0.0)
        if bad.size:
            i = int(bad[0])
            raise CellError(
                f"worker track {self.source}: t[{i + 1}]={t[i + 1]} after t[{i}]={t[i]}; "
                "expected strictly increasing times"
            )
        object.__setattr__(self, "t", frozen_array(t))
        object.__setattr__(self, "xy", frozen_array(xy))
        object.__setattr__(self, "_track", PiecewiseLinear(t, xy))

    @classmethod
    def from_csv(cls, path: str | Path) -> CsvTrack:
        """Read a track from a CSV file with the header exactly ``t,x,y``.

        Columns: ``t`` in seconds, ``x`` and ``y`` in metres in the world frame (the worker's
        vertical body axis on the floor). Blank lines are ignored; spaces around cells are
        stripped.

        Raises:
            CellError: missing or unreadable file, wrong header, a row without exactly three
                cells, a non-numeric, NaN or infinite cell, fewer than two rows, or times that do
                not strictly increase; the message names the file, the line and column, and what
                was expected.
        """
        p = Path(path)
        name = str(p)
        if not p.is_file():
            raise CellError(
                f"worker track CSV {name!r} does not exist (expected a file with header t,x,y)"
            )
        try:
            text = p.read_text(encoding="utf-8-sig")
        except (OSError, UnicodeDecodeError) as exc:
            raise CellError(
                f"worker track CSV {name!r} cannot be read as UTF-8 text: {exc}"
            ) from None
        rows = [
            (lineno, [cell.strip() for cell in row])
            for lineno, row in enumerate(csv.reader(text.splitlines()), start=1)
            if row and any(cell.strip() for cell in row)
        ]
        if not rows:
            raise CellError(f"worker track CSV {name!r} is empty: expected the header t,x,y")
        header_line, header = rows[0]
        if tuple(header) != CSV_HEADER:
            raise CellError(
                f"worker track CSV {name!r} line {header_line}: header is {','.join(header)!r}, "
                f"expected exactly {','.join(CSV_HEADER)!r}"
            )
        data = np.empty((len(rows) - 1, 3))
        for i, (lineno, row) in enumerate(rows[1:]):
            if len(row) != 3:
                raise CellError(
                    f"worker track CSV {name!r} line {lineno}: {len(row)} cells "
                    f"({','.join(row)!r}), expected 3 (t,x,y)"
                )
            for j, cell in enumerate(row):
                unit = "seconds" if j == 0 else "metres"
                try:
                    value = float(cell)
                except ValueError:
                    raise CellError(
                        f"worker track CSV {name!r} line {lineno} column {CSV_HEADER[j]!r}: "
                        f"{cell!r} is not a number, expected a finite number in {unit}"
                    ) from None
                if not math.isfinite(value):
                    raise CellError(
                        f"worker track CSV {name!r} line {lineno} column {CSV_HEADER[j]!r}: "
                        f"{cell!r}, expected a finite number in {unit}"
                    )
                data[i, j] = value
        if data.shape[0] < 2:
            raise CellError(
                f"worker track CSV {name!r}: {data.shape[0]} data row(s), expected at least 2"
            )
        for i in range(1, data.shape[0]):
            if not data[i, 0] > data[i - 1, 0]:
                raise CellError(
                    f"worker track CSV {name!r} line {rows[i + 1][0]} column 't': "
                    f"t={data[i, 0]!r} after t={data[i - 1, 0]!r} on line {rows[i][0]}, "
                    "expected strictly increasing times"
                )
        return cls(data[:, 0], data[:, 1:], source=name)

    @classmethod
    def from_params(cls, p: Mapping[str, Any], context: BuildContext) -> CsvTrack:
        """From a scenario's ``path`` (already resolved against the scenario file's folder)."""
        return cls.from_csv(as_path(p["path"]))

    def to_csv(self, path: str | Path) -> None:
        """Write the track as a ``t,x,y`` CSV file (full float precision, round-trips)."""
        with Path(path).open("w", newline="", encoding="utf-8") as fh:
            writer = csv.writer(fh)
            writer.writerow(CSV_HEADER)
            for ti, (x, y) in zip(self.t, self.xy, strict=True):
                writer.writerow([repr(float(ti)), repr(float(x)), repr(float(y))])

    @property
    def end_time(self) -> float:
        """Last recorded time [s]."""
        return float(self.t[-1])
