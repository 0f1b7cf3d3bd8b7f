"""Replay of a recorded worker track (``csv``): a ``t,x,y`` CSV file, linear interpolation."""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from fenceless.cell.errors import CellError
from fenceless.cell.people.motion.base import (
    BuildContext,
    Param,
    PiecewiseLinear,
    TrackedMotion,
    as_path,
    frozen_array,
    register_motion,
)
from fenceless.cell.people.reach import Reach

CSV_HEADER = ("t", "x", "y")
"""The leading columns of a worker track CSV file."""

REACH_COLUMNS = ("reach_x", "reach_y", "reach_z", "reach_side")
"""Optional columns of a worker track CSV file (a reach target per row, and the arm)."""

HEADING_COLUMN = "heading_deg"
"""Optional column of a worker track CSV file: where the body faces from this row on [°]
(yaw about world z, 0 = facing +x; empty: toward the velocity). The body turns toward it at
the bounded yaw rate (:mod:`fenceless.cell.people.heading`): a side-step or a step back
while facing the machine."""

TRACK_BOUND_M = 10.0
"""Largest ``|x|`` and ``|y|`` of a track [m] (the cell is 8 x 8 m; its sensors reach 7 m)."""

TRACK_MAX_SPEED_MPS = 3.0
"""Largest speed between two track rows [m/s]: a person running (ISO 13855 assumes 1.6 m/s
walking and 2.0 m/s for a hand); faster tracks are refused unless the bound is lifted."""


@register_motion("csv", {"path": Param("path")})
@dataclass(frozen=True, eq=False)
class CsvTrack(TrackedMotion):
    """Replay of a recorded worker track (linear interpolation, held still outside its span).

    Attributes:
        t: sample times [s], shape (n,), n >= 2, strictly increasing.
        xy: floor positions of the body axis, world frame [m], shape (n, 2).
        source: where the track came from (a file name, for messages).
        reaches: reaches read from the file's reach columns.
        heading_deg: per sample, where the body faces from that sample on [°] (NaN: toward
            the velocity), shape (n,); None: no heading column.

    Before ``t[0]`` the worker stands at ``xy[0]`` and after ``t[-1]`` at ``xy[-1]``, with zero
    velocity; in between the velocity is the slope of the current sample interval.
    """

    t: np.ndarray
    xy: np.ndarray
    source: str = "<array>"
    reaches: tuple[Reach, ...] = ()
    heading_deg: np.ndarray | None = None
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
        if self.heading_deg is not None:
            h = np.asarray(self.heading_deg, dtype=float)
            if h.shape != t.shape or np.any(np.isinf(h)):
                raise CellError(
                    f"worker track {self.source}: heading_deg has shape {h.shape}, expected "
                    f"{t.shape} of finite angles [°] or NaN"
                )
            object.__setattr__(self, "heading_deg", frozen_array(h))

    def facings(self, ts: np.ndarray) -> np.ndarray:
        """Where the body faces at times ``ts`` [s] [rad], NaN where the track gives no
        heading: the value of the last sample at or before each time (the first before
        ``t[0]``)."""
        ts = np.asarray(ts, dtype=float)
        if self.heading_deg is None:
            return np.full(ts.shape, np.nan)
        i = np.clip(np.searchsorted(self.t, ts, side="right") - 1, 0, len(self.t) - 1)
        return np.radians(self.heading_deg[i])

    @classmethod
    def from_csv(cls, path: str | Path, max_speed_mps: float | None = None) -> CsvTrack:
        """Read a track from a CSV file whose header starts ``t,x,y``.

        Columns: ``t`` in seconds, ``x`` and ``y`` in metres in the world frame (the worker's
        vertical body axis on the floor); optionally ``reach_x,reach_y,reach_z`` (a fingertip
        target in the world [m], all three or none; empty cells = no reach), ``reach_side``
        (``left`` or ``right``, default ``right``) and ``heading_deg`` (where the body faces
        from that row on [°]; empty = toward the velocity; :data:`HEADING_COLUMN`). Rows with
        the same reach target in a row make one reach
        (:class:`fenceless.cell.people.reach.Reach` at the ISO 13855 hand speed) from the first
        row's time to the last's. Blank lines are ignored; spaces around cells are
        stripped.

        Plausibility: positions within ``TRACK_BOUND_M`` of the world origin, and no faster
        than ``max_speed_mps`` between rows (default ``TRACK_MAX_SPEED_MPS``; a larger value
        lifts the bound for stress tests).

        Raises:
            CellError: missing or unreadable file, wrong header, a row with the wrong number of
                cells, a non-numeric, NaN or infinite cell, fewer than two rows, times that do
                not strictly increase, a position out of bounds or a jump faster than the
                bound; the message names the file, the line and column, and what was expected.
        """
        p = Path(path)
        name = str(p)
        vmax = TRACK_MAX_SPEED_MPS if max_speed_mps is None else float(max_speed_mps)
        if not (math.isfinite(vmax) and vmax > 0.0):
            raise CellError(f"max_speed_mps={max_speed_mps!r}, expected a speed > 0 [m/s]")
        rows = _csv_rows(p)
        header, has_target = _csv_header(name, rows[0])
        col = {c: k for k, c in enumerate(header)}
        data = np.empty((len(rows) - 1, 3))
        heading = np.full(len(rows) - 1, np.nan)
        targets: list[tuple[float, float, float, str] | None] = []
        for i, (lineno, row) in enumerate(rows[1:]):
            if len(row) != len(header):
                raise CellError(
                    f"worker track CSV {name!r} line {lineno}: {len(row)} cells "
                    f"({','.join(row)!r}), expected {len(header)} ({','.join(header)})"
                )
            for j, cname in enumerate(CSV_HEADER):
                unit = "seconds" if j == 0 else "metres"
                data[i, j] = _number(name, lineno, cname, row[j], unit)
            targets.append(_reach_target(name, lineno, row, col, all(has_target)))
            if HEADING_COLUMN in col and row[col[HEADING_COLUMN]]:
                heading[i] = _number(name, lineno, HEADING_COLUMN, row[col[HEADING_COLUMN]], "°")
        if data.shape[0] < 2:
            raise CellError(
                f"worker track CSV {name!r}: {data.shape[0]} data row(s), expected at least 2"
            )
        _check_track(name, rows, data, vmax)
        track = cls(
            data[:, 0],
            data[:, 1:],
            source=name,
            heading_deg=heading[: data.shape[0]] if HEADING_COLUMN in col else None,
        )
        object.__setattr__(track, "reaches", _reaches(data[:, 0], targets))
        return track

    @classmethod
    def from_params(cls, p: Mapping[str, Any], context: BuildContext) -> CsvTrack:
        """From a scenario's ``path`` (already resolved against the scenario file's folder)."""
        return cls.from_csv(as_path(p["path"]))

    def to_csv(self, path: str | Path) -> None:
        """Write the track as a ``t,x,y`` CSV file, with its ``heading_deg`` column if it has
        one (full float precision, round-trips; reaches are not written)."""
        h = self.heading_deg
        with Path(path).open("w", newline="", encoding="utf-8") as fh:
            writer = csv.writer(fh)
            writer.writerow(CSV_HEADER if h is None else (*CSV_HEADER, HEADING_COLUMN))
            for i, (ti, (x, y)) in enumerate(zip(self.t, self.xy, strict=True)):
                row = [repr(float(ti)), repr(float(x)), repr(float(y))]
                if h is not None:
                    row.append("" if math.isnan(h[i]) else repr(float(h[i])))
                writer.writerow(row)

    @property
    def end_time(self) -> float:
        """Last recorded time [s]."""
        return float(self.t[-1])


def _number(name: str, lineno: int, column: str, cell: str, unit: str) -> float:
    try:
        value = float(cell)
    except ValueError:
        raise CellError(
            f"worker track CSV {name!r} line {lineno} column {column!r}: {cell!r} is not a "
            f"number, expected a finite number in {unit}"
        ) from None
    if not math.isfinite(value):
        raise CellError(
            f"worker track CSV {name!r} line {lineno} column {column!r}: {cell!r}, expected a "
            f"finite number in {unit}"
        )
    return value


def _reach_target(
    name: str, lineno: int, row: list[str], col: dict[str, int], has_target: bool
) -> tuple[float, float, float, str] | None:
    """The row's reach target and arm, or None (no reach on this row)."""
    if not has_target:
        return None
    cells = [row[col[c]] for c in REACH_COLUMNS[:3]]
    if not any(cells):
        return None
    if not all(cells):
        raise CellError(
            f"worker track CSV {name!r} line {lineno}: reach cells {cells}, expected all three "
            "numbers or all empty"
        )
    x, y, z = (
        _number(name, lineno, c, v, "metres") for c, v in zip(REACH_COLUMNS[:3], cells, strict=True)
    )
    side = row[col["reach_side"]] if "reach_side" in col else ""
    side = side or "right"
    if side not in ("left", "right"):
        raise CellError(
            f"worker track CSV {name!r} line {lineno} column 'reach_side': {side!r}, expected "
            "left or right"
        )
    return x, y, z, side


def _reaches(
    t: np.ndarray, targets: list[tuple[float, float, float, str] | None]
) -> tuple[Reach, ...]:
    """Runs of equal consecutive targets as reaches (start at the run's first time, end at its
    last)."""
    out: list[Reach] = []
    start = 0
    for i in range(1, len(targets) + 1):
        if i < len(targets) and targets[i] == targets[start]:
            continue
        target = targets[start]
        if target is not None:
            x, y, z, side = target
            out.append(Reach(side, np.array([x, y, z]), float(t[start]), float(t[i - 1])))
        start = i
    return tuple(out)


def _csv_rows(p: Path) -> list[tuple[int, list[str]]]:
    """The non-blank rows of track CSV ``p`` with their line numbers, cells stripped."""
    name = str(p)
    if not p.is_file():
        problem = "is a directory" if p.is_dir() else "does not exist"
        raise CellError(f"worker track CSV {name!r} {problem} (expected a file with header t,x,y)")
    try:
        text = p.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise CellError(f"worker track CSV {name!r} cannot be read as UTF-8 text: {exc}") from None
    rows = [
        (lineno, [cell.strip() for cell in row])
        for lineno, row in enumerate(csv.reader(text.splitlines()), start=1)
        if row and any(cell.strip() for cell in row)
    ]
    if not rows:
        raise CellError(f"worker track CSV {name!r} is empty: expected the header t,x,y")
    return rows


def _csv_header(name: str, first: tuple[int, list[str]]) -> tuple[list[str], list[bool]]:
    """The header row checked: ``t,x,y`` then known optional columns; which of the reach
    target's columns it has."""
    header_line, header = first
    extra = header[3:]
    if (
        tuple(header[:3]) != CSV_HEADER
        or len(set(extra)) != len(extra)
        or any(c not in (*REACH_COLUMNS, HEADING_COLUMN) for c in extra)
    ):
        raise CellError(
            f"worker track CSV {name!r} line {header_line}: header is {','.join(header)!r}, "
            f"expected {','.join(CSV_HEADER)!r} then optional columns from "
            f"{','.join((*REACH_COLUMNS, HEADING_COLUMN))}"
        )
    has_target = [c in extra for c in REACH_COLUMNS[:3]]
    if any(has_target) and not all(has_target):
        raise CellError(
            f"worker track CSV {name!r} line {header_line}: reach columns {extra}, expected "
            "all of reach_x,reach_y,reach_z or none"
        )
    return header, has_target


def _check_track(
    name: str, rows: list[tuple[int, list[str]]], data: np.ndarray, vmax: float
) -> None:
    """Positions within bounds, strictly increasing times, no jump faster than ``vmax``."""
    for i in range(data.shape[0]):
        x, y = float(data[i, 1]), float(data[i, 2])
        if max(abs(x), abs(y)) > TRACK_BOUND_M:
            raise CellError(
                f"worker track CSV {name!r} line {rows[i + 1][0]}: position ({x}, {y}) m, "
                f"expected |x|, |y| <= {TRACK_BOUND_M} m (the cell's surroundings)"
            )
    for i in range(1, data.shape[0]):
        t0, t1 = float(data[i - 1, 0]), float(data[i, 0])
        if not t1 > t0:
            raise CellError(
                f"worker track CSV {name!r} line {rows[i + 1][0]} column 't': "
                f"t={t1} after t={t0} on line {rows[i][0]}, "
                "expected strictly increasing times"
            )
        speed = float(np.hypot(*(data[i, 1:] - data[i - 1, 1:]))) / (t1 - t0)
        if speed > vmax * (1.0 + 1e-9):
            raise CellError(
                f"worker track CSV {name!r} line {rows[i + 1][0]}: {speed:.3g} m/s from the "
                f"previous row, expected at most {vmax:g} m/s (a person; lift the bound "
                "with --max-track-speed for stress tests)"
            )
