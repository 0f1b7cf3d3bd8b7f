"""Plots made from saved results only (``summary.json`` + ``trace.csv`` of a run folder)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from fenceless.experiments.errors import ScenarioError


def read_trace(run_dir: Path) -> dict[str, np.ndarray]:
    """The columns of ``run_dir/trace.csv`` as float arrays (empty cells -> NaN).

    Raises:
        ScenarioError: the folder has no trace or the trace is malformed.
    """
    path = Path(run_dir) / "trace.csv"
    if not path.is_file():
        raise ScenarioError(f"{str(path)!r} does not exist; run `fenceless run` without --no-trace")
    try:
        with path.open(newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ScenarioError(
            f"{str(path)!r} is not a readable CSV text file ({exc}); expected the trace.csv "
            "written by fenceless run"
        ) from None
    if len(rows) < 2:
        raise ScenarioError(f"{str(path)!r} has no data rows")
    header, data = rows[0], rows[1:]
    try:
        arr = np.array([[float(v) if v != "" else np.nan for v in r] for r in data])
    except ValueError as exc:
        raise ScenarioError(f"{str(path)!r}: non-numeric cell ({exc})") from None
    if arr.ndim != 2 or arr.shape[1] != len(header):
        raise ScenarioError(f"{str(path)!r}: rows do not match the header's {len(header)} columns")
    return {name: arr[:, i] for i, name in enumerate(header)}


PLOT_COLUMNS = ("t", "override", "path_speed", "tool_speed", "separation_m", "contact")
"""The trace columns :func:`plot_episode` draws."""

_TITLE_KEYS = (
    "scenario",
    "safeguard",
    "seed",
    "productivity_index",
    "nominal_productivity_index",
    "contacts_moving",
)


def _title(run_dir: Path) -> str:
    """The figure's title from ``run_dir/summary.json`` (the folder's name when there is none).

    Raises:
        ScenarioError: the summary is not JSON, not an object, or lacks a key the title needs.
    """
    path = run_dir / "summary.json"
    if not path.is_file():
        return run_dir.name
    try:
        s = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:  # UnicodeDecodeError and JSONDecodeError included
        raise ScenarioError(f"{str(path)!r} is not readable JSON: {exc}") from None
    lacking = [k for k in _TITLE_KEYS if not isinstance(s, dict) or k not in s]
    if lacking:
        raise ScenarioError(
            f"{str(path)!r} lacks the keys {lacking}; expected a summary written by fenceless run"
        )
    try:
        return (
            f"{s['scenario']} / {s['safeguard']} (seed {s['seed']}): productivity "
            f"{float(s['productivity_index']):.3f} of "
            f"{float(s['nominal_productivity_index']):.3f}, "
            f"moving contacts {s['contacts_moving']}"
        )
    except (TypeError, ValueError) as exc:
        raise ScenarioError(f"{str(path)!r}: a summary value is not a number ({exc})") from None


def plot_episode(run_dir: Path, out: Path | None = None) -> Path:
    """Override, path speed, tool speed and separation over time for one run; returns the PNG.

    The figure reads only the run's saved files. Contact steps are marked in red.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run_dir = Path(run_dir)
    tr = read_trace(run_dir)
    missing = [c for c in PLOT_COLUMNS if c not in tr]
    if missing:
        raise ScenarioError(
            f"{str(run_dir / 'trace.csv')!r} lacks the columns {missing}; expected a trace "
            "written by fenceless run"
        )
    title = _title(run_dir)
    t = tr["t"]
    fig, axes = plt.subplots(3, 1, figsize=(10, 7), sharex=True)
    axes[0].plot(t, tr["override"], label="override s")
    axes[0].plot(t, tr["path_speed"], label="path speed τ̇", alpha=0.8)
    axes[0].set_ylabel("[-]")
    axes[0].set_ylim(-0.05, 1.05)
    axes[0].legend(loc="lower left")
    axes[1].plot(t, tr["tool_speed"], color="tab:green")
    axes[1].set_ylabel("tool speed [m/s]")
    axes[2].plot(t, np.minimum(tr["separation_m"], 3.0), color="tab:purple")
    hit = tr["contact"] > 0
    axes[2].scatter(t[hit], tr["separation_m"][hit], color="red", s=8, label="contact")
    axes[2].set_ylabel("separation [m] (≤ 3)")
    axes[2].set_xlabel("t [s]")
    if hit.any():
        axes[2].legend(loc="upper right")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    out = run_dir / "episode.png" if out is None else Path(out)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
