"""The report's PNG figures (matplotlib, Agg), from the results table and the saved traces.

(a) ``figures/timeline_<scenario>.png``: override and ground-truth separation over time for the
    first seed, one panel row per safeguard variant (contact steps in red); a variant whose
    trace is missing gets a panel saying so, and the report lists it.
(b) ``figures/productivity_vs_separation.png``: productivity ratio versus the minimum
    separation while moving, one point per episode, one colour per safeguard, one marker per
    scenario; a sweep is drawn as a curve through the per-value means (one curve per scenario
    and swept key, in sweep-value order).
(c) ``figures/moving_contacts.png``: scenario × safeguard-variant heatmap of moving contacts
    (sum over seeds), numbers in the cells.
(d) ``figures/pareto.png``: library productivity versus safety margin, one point per variant,
    the non-dominated front marked (:mod:`fenceless.experiments.report.pareto`).
"""

from __future__ import annotations

import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from fenceless.experiments.atomic import atomic_write_bytes
from fenceless.experiments.batch.grid import path_part
from fenceless.experiments.errors import ScenarioError
from fenceless.experiments.report.pareto import pareto_figure
from fenceless.experiments.report.plots import read_trace

FIGURES_DIR = "figures"
SEPARATION_CLIP_M = 3.0
MARKERS = "osD^vP*Xh<>"


@dataclass
class Figures:
    """Where the figures are, relative to the batch folder (None/absent: not drawn).

    Attributes:
        timelines: per scenario, figure (a).
        missing_traces: per scenario, the first-seed episodes whose trace is missing.
        tradeoff: figure (b).
        heatmap: figure (c).
        pareto: figure (d).
    """

    timelines: dict[str, str] = field(default_factory=dict)
    missing_traces: dict[str, list[str]] = field(default_factory=dict)
    tradeoff: str | None = None
    heatmap: str | None = None
    pareto: str | None = None


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, out_dir: Path, name: str) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    _plt().close(fig)
    rel = f"{FIGURES_DIR}/{name}"
    atomic_write_bytes(out_dir / rel, buf.getvalue())
    return rel


def _variants(df: pd.DataFrame) -> list[str]:
    return list(dict.fromkeys(df["variant"]))


def draw_figures(df: pd.DataFrame, out_dir: Path, prefix: str = "") -> Figures:
    """Draw (a), (b), (c) and (d) into ``out_dir/figures`` (file names start with ``prefix``,
    e.g. ``cell-kr6_`` for one cell's figures); returns where they are."""
    out = Figures()
    for sc in dict.fromkeys(df["scenario"]):
        rel, missing = timeline(df[df["scenario"] == sc], out_dir, str(sc), prefix)
        if rel is not None:
            out.timelines[str(sc)] = rel
        if missing:
            out.missing_traces[str(sc)] = missing
    out.tradeoff = tradeoff(df, out_dir, prefix)
    out.heatmap = heatmap(df, out_dir, prefix)
    out.pareto = pareto_figure(df, out_dir, FIGURES_DIR, prefix)
    return out


def timeline(
    df: pd.DataFrame, out_dir: Path, scenario: str, prefix: str = ""
) -> tuple[str | None, list[str]]:
    """Figure (a) for one scenario's rows; returns (path or None, episodes without a trace)."""
    variants = _variants(df)
    traces: dict[str, dict[str, np.ndarray] | None] = {}
    missing: list[str] = []
    for v in variants:
        first = df[df["variant"] == v].sort_values("seed_index").iloc[0]
        try:
            traces[v] = read_trace(out_dir / str(first["episode_id"]))
        except ScenarioError:
            traces[v] = None
            missing.append(str(first["episode_id"]))
    if all(tr is None for tr in traces.values()):
        return None, missing
    plt = _plt()
    fig, axes = plt.subplots(
        len(variants), 1, figsize=(10, 1.9 * len(variants) + 0.8), sharex=True, squeeze=False
    )
    for ax, v in zip(axes[:, 0], variants, strict=True):
        tr = traces[v]
        ax.set_title(v, fontsize=9, loc="left")
        if tr is None:
            ax.text(0.5, 0.5, "trace missing", ha="center", va="center", transform=ax.transAxes)
            ax.set_yticks([])
            continue
        t = tr["t"]
        ax.plot(t, tr["override"], color="tab:blue", lw=1.2, label="override s")
        ax.set_ylim(-0.05, 1.05)
        ax.set_ylabel("override [-]", color="tab:blue", fontsize=8)
        ax2 = ax.twinx()
        sep = np.minimum(tr["separation_m"], SEPARATION_CLIP_M)
        ax2.plot(t, sep, color="tab:purple", lw=1.0, label="separation")
        hit = tr["contact"] > 0
        if hit.any():
            ax2.scatter(t[hit], sep[hit], color="red", s=6, zorder=3, label="contact")
        ax2.set_ylim(-0.05, SEPARATION_CLIP_M + 0.1)
        handles = ax.get_legend_handles_labels()[0] + ax2.get_legend_handles_labels()[0]
        ax.legend(handles=handles, loc="lower left", fontsize=7, ncols=3)
        ax2.set_ylabel(f"separation [m] (≤ {SEPARATION_CLIP_M:g})", color="tab:purple", fontsize=8)
    axes[-1, 0].set_xlabel("t [s]")
    seed = df.sort_values("seed_index").iloc[0]["seed"]
    fig.suptitle(f"scenario {scenario}: override and separation (seed {seed})", fontsize=10)
    fig.tight_layout()
    return _save(fig, out_dir, f"{prefix}timeline_{path_part(scenario)}.png"), missing


def _setting_value(raw: Any) -> Any:
    """A ``setting.*`` cell back to a comparable value (JSON strings decoded)."""
    if isinstance(raw, str):
        try:
            return json.loads(raw)
        except json.JSONDecodeError:
            return raw
    return raw


def _sort_key(v: Any) -> tuple[int, float, str]:
    if isinstance(v, bool) or not isinstance(v, int | float):
        return (1, 0.0, str(v))
    return (0, float(v), "")


def _is_missing(v: Any) -> bool:
    return v is None or (isinstance(v, float) and math.isnan(v))


def tradeoff(df: pd.DataFrame, out_dir: Path, prefix: str = "") -> str | None:
    """Figure (b); None when no episode has both values."""
    ok = df[df["status"] == "ok"]
    if ok.empty or "productivity_ratio" not in ok or "min_separation_moving_m" not in ok:
        return None
    x_all = pd.to_numeric(ok["min_separation_moving_m"], errors="coerce")
    y_all = pd.to_numeric(ok["productivity_ratio"], errors="coerce")
    finite = np.isfinite(x_all) & np.isfinite(y_all)
    if not finite.any():
        return None
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 5.5))
    safeguards = list(dict.fromkeys(ok["safeguard"]))
    scenarios = list(dict.fromkeys(ok["scenario"]))
    colour = {g: f"C{i % 10}" for i, g in enumerate(safeguards)}
    marker = {s: MARKERS[i % len(MARKERS)] for i, s in enumerate(scenarios)}
    pts = ok[finite].assign(_x=x_all[finite], _y=y_all[finite])
    for (g, sc), grp in pts.groupby(["safeguard", "scenario"], sort=False):
        ax.scatter(grp["_x"], grp["_y"], color=colour[g], marker=marker[sc], s=28, alpha=0.8)
    setting_cols = [c for c in ok.columns if c.startswith("setting.")]
    for g, grp in pts.groupby("safeguard", sort=False):
        for col in setting_cols:
            vals = [_setting_value(v) for v in grp[col]]
            distinct = {json.dumps(v) for v in vals if not _is_missing(v)}
            if len(distinct) < 2:
                continue
            others = [c for c in setting_cols if c != col]
            keyed = grp.assign(_v=vals, _o=[json.dumps(list(r)) for r in grp[others].values])
            for (_sc, _o), curve in keyed.groupby(["scenario", "_o"], sort=False):
                by_value: dict[str, list[Any]] = {}
                for v, x, y in zip(curve["_v"], curve["_x"], curve["_y"], strict=True):
                    by_value.setdefault(json.dumps(v), [v, [], []])
                    by_value[json.dumps(v)][1].append(x)
                    by_value[json.dumps(v)][2].append(y)
                line = sorted(by_value.values(), key=lambda e: _sort_key(e[0]))
                if len(line) < 2:
                    continue
                xs = [float(np.mean(e[1])) for e in line]
                ys = [float(np.mean(e[2])) for e in line]
                ax.plot(xs, ys, color=colour[g], lw=1.0, alpha=0.7)
                key = col.removeprefix("setting.")
                label = f"{key}: {line[0][0]} → {line[-1][0]}"
                ax.annotate(label, (xs[-1], ys[-1]), xytext=(4, -10), textcoords="offset points",
                            fontsize=7, color=colour[g])  # fmt: skip
    for g in safeguards:
        ax.scatter([], [], color=colour[g], marker="o", label=g)
    for sc in scenarios:
        ax.scatter([], [], color="grey", marker=marker[sc], label=f"scenario {sc}")
    ax.legend(fontsize=8, loc="best")
    ax.set_xlabel("minimum separation while moving [m]")
    ax.set_ylabel("productivity ratio [-]")
    ax.set_title("productivity versus separation (one point per episode)", fontsize=10)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, out_dir, f"{prefix}productivity_vs_separation.png")


def heatmap(df: pd.DataFrame, out_dir: Path, prefix: str = "") -> str | None:
    """Figure (c); None when no episode completed."""
    ok = df[df["status"] == "ok"]
    if ok.empty or "contacts_moving" not in ok:
        return None
    scenarios = list(dict.fromkeys(df["scenario"]))
    variants = _variants(df)
    grid = np.full((len(scenarios), len(variants)), np.nan)
    for i, sc in enumerate(scenarios):
        for j, v in enumerate(variants):
            cell = ok[(ok["scenario"] == sc) & (ok["variant"] == v)]["contacts_moving"]
            vals = pd.to_numeric(cell, errors="coerce").dropna()
            if len(vals):
                grid[i, j] = float(vals.sum())
    plt = _plt()
    fig, ax = plt.subplots(
        figsize=(1.4 * len(variants) + 2.5, 0.6 * len(scenarios) + 1.8), squeeze=True
    )
    shown = np.ma.masked_invalid(grid)
    vmax = max(1.0, float(np.nanmax(grid)) if np.isfinite(grid).any() else 1.0)
    im = ax.imshow(shown, cmap="Reds", vmin=0.0, vmax=vmax, aspect="auto")
    for i in range(len(scenarios)):
        for j in range(len(variants)):
            v = grid[i, j]
            text = "n/a" if math.isnan(v) else f"{int(v)}"
            dark = not math.isnan(v) and v > 0.6 * vmax
            ax.text(j, i, text, ha="center", va="center", color="white" if dark else "black")
    ax.set_xticks(range(len(variants)), variants, rotation=30, ha="right", fontsize=8)
    ax.set_yticks(range(len(scenarios)), scenarios, fontsize=8)
    ax.set_title("moving contacts (sum over seeds)", fontsize=10)
    fig.colorbar(im, ax=ax, fraction=0.05)
    fig.tight_layout()
    return _save(fig, out_dir, f"{prefix}moving_contacts.png")
