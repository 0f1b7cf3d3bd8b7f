"""The results table: one row per episode, ``DIR/results.parquet`` and ``DIR/results.csv``.

Columns, in this order:

- identity: ``episode_id``, ``scenario``, ``safeguard``, ``sweep`` (``alpha=10.0`` or
  ``default``), ``variant`` (``predictive[alpha=10.0]`` or the safeguard), ``seed``,
  ``seed_index`` (position in the seed list), ``duration_s``, ``status`` (``ok``/``failed``),
  ``error``, ``error_type``, ``fault_set`` (the injected fault set's name, ``none`` without
  faults: :mod:`fenceless.experiments.batch.faultsets`), ``cell`` (the cell's name, ``scara``
  for episodes of batches made before cells existed);
- ``setting.<key>``: the swept or set values of the episode's safeguard;
- every field of ``summary.json`` flattened with ``.`` (``safeguard_settings.alpha``,
  ``safeguard_settings.fields.protective_radius_m``, ``decision_reasons.slow_field``); lists
  and values that do not flatten (``contact_events``) are JSON strings.

Rows are in grid order, so the table is a pure function of the episodes' files: bit-identical
whatever ran them, apart from the wall-clock columns (:data:`TIMING_COLUMNS`). Both files are
written atomically (temporary file in the folder, then rename).

**Counts and types.** A ``decision_reasons.<reason>`` column counts safety cycles: an episode
that ran (``status`` ok) without that reason has 0 there, not NaN (a failed episode has NaN:
nothing was counted). A column's type does not depend on which values the batch happened to
produce: the columns that may hold None in every row (``error``, ``max_cost``, ...) have the
type :data:`DECLARED_TYPES` gives them, and any other column whose every value is None is
stored as text, never as parquet's ``null`` type.
"""

from __future__ import annotations

import io
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from fenceless.cell.cellfile import DEFAULT_CELL
from fenceless.experiments.atomic import atomic_write_bytes, atomic_write_text
from fenceless.experiments.batch.executors import SUMMARY_FILE
from fenceless.experiments.batch.faultsets import NONE_NAME
from fenceless.experiments.errors import ScenarioError

RESULTS_PARQUET = "results.parquet"
RESULTS_CSV = "results.csv"

IDENTITY_COLUMNS: tuple[str, ...] = (
    "episode_id",
    "scenario",
    "safeguard",
    "sweep",
    "variant",
    "seed",
    "seed_index",
    "duration_s",
    "status",
    "error",
    "error_type",
    "fault_set",
    "cell",
)

TIMING_COLUMNS: tuple[str, ...] = ("wall_time_s", "cost_per_step_us", "cost_per_step_cpu_us")
"""Timing columns (wall clock, CPU): the only ones that differ between two runs of the same
grid."""

DECLARED_TYPES: dict[str, str] = {
    "episode_id": "string",
    "scenario": "string",
    "safeguard": "string",
    "sweep": "string",
    "variant": "string",
    "status": "string",
    "error": "string",
    "error_type": "string",
    "fault_set": "string",
    "worker_csv": "string",
    "min_ssm_margin_m": "double",
    "max_cost": "double",
    "calibrated_attenuator_A": "double",
    "min_override_requested": "double",
    "wall_time_s": "double",
}
"""The type (parquet/Arrow ``string`` or ``double``) of the columns that can be None in every
row of a batch (a batch without failures, a safeguard without a cost, ...)."""

COUNT_PREFIXES: tuple[str, ...] = ("decision_reasons.",)
"""Columns of counts: 0 where an episode that ran had none."""

_IDENTITY_KEYS = {
    "id": "episode_id",
    "scenario": "scenario",
    "safeguard": "safeguard",
    "sweep": "sweep",
    "variant": "variant",
    "seed": "seed",
    "seed_index": "seed_index",
    "duration_s": "duration_s",
    "status": "status",
    "error": "error",
    "error_type": "error_type",
}


def episode_row(out_dir: Path, record: dict[str, Any]) -> dict[str, Any]:
    """One episode's row (nested; flattened by :func:`results_table`) from its record."""
    row: dict[str, Any] = {col: record.get(key) for key, col in _IDENTITY_KEYS.items()}
    row["fault_set"] = record.get("fault_set") or NONE_NAME  # absent for the fault-free set
    row["cell"] = record.get("cell") or DEFAULT_CELL  # absent for the default cell
    row["setting"] = dict(record.get("settings") or {})
    if record.get("status") == "ok":
        path = out_dir / record["id"] / SUMMARY_FILE
        summary = json.loads(path.read_text(encoding="utf-8"))
        for key in ("scenario", "safeguard", "seed", "duration_s", "cell"):
            summary.pop(key, None)  # the identity columns hold them
        row.update(summary)
    return row


def results_table(out_dir: Path, records: Sequence[dict[str, Any]]) -> pd.DataFrame:
    """The table of ``records`` (``episode.json`` contents, in grid order) and their summaries."""
    rows = [episode_row(Path(out_dir), r) for r in records]
    df = pd.json_normalize(rows, sep=".")
    for col in IDENTITY_COLUMNS:
        if col not in df.columns:
            df[col] = None
    rest = [c for c in df.columns if c not in IDENTITY_COLUMNS]
    df = df[list(IDENTITY_COLUMNS) + rest]
    return _counted(_declared(_storable(df)))


def _declared(df: pd.DataFrame) -> pd.DataFrame:
    """The :data:`DECLARED_TYPES` ``double`` columns as float64 (None -> NaN)."""
    for col, kind in DECLARED_TYPES.items():
        if kind == "double" and col in df.columns and df[col].dtype != "float64":
            df[col] = pd.to_numeric(df[col], errors="raise").astype("float64")
    return df


def _counted(df: pd.DataFrame) -> pd.DataFrame:
    """The count columns with 0 in every row of an episode that ran and lacked the reason."""
    ran = (df["status"] == "ok").to_numpy()
    for col in df.columns:
        if col.startswith(COUNT_PREFIXES):
            values = pd.to_numeric(df[col], errors="raise").astype("float64")
            df[col] = values.mask(ran & values.isna().to_numpy(), 0.0)
    return df


def arrow_table(df: pd.DataFrame):  # -> pyarrow.Table
    """``df`` as an Arrow table in which no column has the ``null`` type: an all-None column
    gets its :data:`DECLARED_TYPES` type, text when it has none."""
    import pyarrow as pa

    table = pa.Table.from_pandas(df, preserve_index=False)
    types = {"string": pa.string(), "double": pa.float64()}
    fields = [
        pa.field(f.name, types[DECLARED_TYPES.get(f.name, "string")])
        if pa.types.is_null(f.type)
        else f
        for f in table.schema
    ]
    return table.cast(pa.schema(fields, metadata=table.schema.metadata))


def _storable(df: pd.DataFrame) -> pd.DataFrame:
    """Lists and dicts as JSON strings; object columns of mixed kinds as JSON strings."""
    out = df.copy()
    for col in out.columns:
        if out[col].dtype != object:
            continue
        values = [v for v in out[col] if not _missing(v)]
        if any(isinstance(v, list | dict | tuple) for v in values):
            out[col] = [None if _missing(v) else json.dumps(_plain(v)) for v in out[col]]
            continue
        kinds = {_kind(v) for v in values}
        if kinds == {"number"}:
            out[col] = pd.to_numeric(out[col], errors="raise").astype(float)
        elif len(kinds) > 1:
            out[col] = [None if _missing(v) else json.dumps(_plain(v)) for v in out[col]]
        else:  # one kind (str, bool): missing is None, as parquet gives it back
            out[col] = pd.Series([None if _missing(v) else v for v in out[col]], dtype=object)
    return out


def _missing(v: Any) -> bool:
    return v is None or (isinstance(v, float) and math.isnan(v))


def _kind(v: Any) -> str:
    if isinstance(v, bool):
        return "bool"
    if isinstance(v, int | float):
        return "number"
    return type(v).__name__


def _plain(v: Any) -> Any:
    if isinstance(v, tuple | list):
        return [_plain(x) for x in v]
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    return v


def write_results(out_dir: Path, df: pd.DataFrame) -> tuple[Path, Path]:
    """Write ``results.parquet`` and ``results.csv`` atomically; returns their paths."""
    out_dir = Path(out_dir)
    import pyarrow.parquet as pq

    buf = io.BytesIO()
    pq.write_table(arrow_table(df), buf)
    parquet = out_dir / RESULTS_PARQUET
    atomic_write_bytes(parquet, buf.getvalue())
    csv = out_dir / RESULTS_CSV
    atomic_write_text(csv, df.to_csv(index=False, lineterminator="\n"))
    return parquet, csv


def load_results(out_dir: str | Path) -> pd.DataFrame:
    """The results table of a batch folder (``results.parquet``; one row per episode).

    Raises:
        ScenarioError: the folder has no results table (run ``fenceless compare`` first).
    """
    path = Path(out_dir) / RESULTS_PARQUET
    if not path.is_file():
        raise ScenarioError(
            f"{str(path)!r} does not exist; expected a batch folder written by fenceless compare"
        )
    try:
        return pd.read_parquet(path)
    except Exception as exc:  # pyarrow raises several types for a damaged file
        raise ScenarioError(f"{str(path)!r} is not a readable parquet file: {exc}") from None


def comparable(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` without the wall-clock columns (for comparing two runs of the same grid)."""
    return df.drop(columns=[c for c in TIMING_COLUMNS if c in df.columns])
