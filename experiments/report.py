"""``DIR/report.md``: the comparison's tables and figures, made from the results table only.

Per scenario and safeguard (each sweep point its own row): productivity relative to nominal
(``productivity_ratio``: mean and 95 % Student-t interval over seeds; "n=1" with one seed),
contacts and moving contacts (sum, and number of episodes with any), minimum separation while
moving (min over seeds), time stopped and slowed (mean), protective stops (mean), failures and
an animation link (``<episode>/episode.gif`` of the first seed, when that file exists: made by
:mod:`experiments.render`). Then an overall table with the safeguards as columns, which episodes
used the oracle ablation, and the failed episodes. Figures (:mod:`experiments.report_figures`)
are PNGs in ``DIR/figures``; the one drawn from traces says so in the report when the traces are
missing.

Statistics use the ``ok`` episodes only; failed ones are counted and listed.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats
from tabulate import tabulate

from experiments.atomic import atomic_write_text
from experiments.render import ANIMATION_FILE
from experiments.report_figures import draw_figures
from experiments.results import load_results

REPORT_FILE = "report.md"
CONFIDENCE = 0.95


def _ok(df: pd.DataFrame) -> pd.DataFrame:
    return df[df["status"] == "ok"]


def _variants(df: pd.DataFrame) -> list[str]:
    """Variants in first-appearance (grid) order."""
    return list(dict.fromkeys(df["variant"]))


def _num(values: Iterable[Any]) -> np.ndarray:
    return np.asarray(pd.to_numeric(pd.Series(list(values)), errors="coerce"), dtype=float)


def mean_interval(values: Iterable[Any]) -> tuple[float, float, float, int]:
    """Mean, lower and upper bound of the 95 % Student-t interval, and n (NaNs dropped).

    With n = 1 the bounds are NaN; with n = 0 everything is NaN.
    """
    x = _num(values)
    x = x[np.isfinite(x)]
    n = int(x.size)
    if n == 0:
        return math.nan, math.nan, math.nan, 0
    m = float(x.mean())
    if n == 1:
        return m, math.nan, math.nan, 1
    half = float(stats.t.ppf(0.5 + CONFIDENCE / 2, n - 1) * x.std(ddof=1) / math.sqrt(n))
    return m, m - half, m + half, n


def _fmt(v: float, digits: int = 3) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "—"
    if isinstance(v, float) and math.isinf(v):
        return "∞"
    return f"{v:.{digits}f}"


def _ratio_cell(values: Iterable[Any]) -> str:
    m, lo, hi, n = mean_interval(values)
    if n == 0:
        return "—"
    if n == 1:
        return f"{m:.3f} (n=1)"
    return f"{m:.3f} [{lo:.3f}, {hi:.3f}]"


def _count_cell(values: Iterable[Any]) -> str:
    x = _num(values)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return "—"
    return f"{int(x.sum())} / {int((x > 0).sum())}"


def _min(values: Iterable[Any]) -> float:
    x = _num(values)
    x = x[~np.isnan(x)]
    return float(x.min()) if x.size else math.nan


def _mean(values: Iterable[Any]) -> float:
    x = _num(values)
    x = x[np.isfinite(x)]
    return float(x.mean()) if x.size else math.nan


def _col(df: pd.DataFrame, name: str) -> pd.Series:
    return df[name] if name in df.columns else pd.Series([math.nan] * len(df), index=df.index)


def _animation(out_dir: Path, group: pd.DataFrame) -> str:
    first = group.sort_values("seed_index").iloc[0]
    path = out_dir / str(first["episode_id"]) / ANIMATION_FILE
    if path.is_file():
        return f"[gif]({first['episode_id']}/{ANIMATION_FILE})"
    return "—"


SCENARIO_HEADERS = [
    "safeguard",
    "n",
    "productivity ratio: mean [95 % CI]",
    "contacts (sum / episodes)",
    "moving contacts (sum / episodes)",
    "min separation moving [m]",
    "time stopped [s]",
    "time slowed [s]",
    "protective stops",
    "failed",
    "animation",
]


def scenario_rows(df: pd.DataFrame, scenario: str, out_dir: Path) -> list[list[str]]:
    """One row per safeguard variant of ``scenario`` (columns: :data:`SCENARIO_HEADERS`)."""
    rows = []
    sub = df[df["scenario"] == scenario]
    for variant in _variants(sub):
        group = sub[sub["variant"] == variant]
        ok = _ok(group)
        n_failed = len(group) - len(ok)
        rows.append(
            [
                variant,
                str(len(ok)),
                _ratio_cell(_col(ok, "productivity_ratio")),
                _count_cell(_col(ok, "contacts")),
                _count_cell(_col(ok, "contacts_moving")),
                _fmt(_min(_col(ok, "min_separation_moving_m"))),
                _fmt(_mean(_col(ok, "time_stopped_s")), 2),
                _fmt(_mean(_col(ok, "time_slowed_s")), 2),
                _fmt(_mean(_col(ok, "protective_stops")), 1),
                f"**{n_failed}**" if n_failed else "0",
                _animation(out_dir, group),
            ]
        )
    return rows


def overall_table(df: pd.DataFrame, fmt: str = "github") -> str:
    """Safeguards as columns: mean productivity ratio over the scenarios (each scenario's mean
    over seeds, averaged), total moving contacts, episodes with a moving contact, the worst
    minimum separation while moving [m], and failed episodes."""
    variants = _variants(df)
    metrics: list[list[str]] = [
        ["mean productivity ratio"],
        ["moving contacts (total)"],
        ["episodes with a moving contact"],
        ["worst min separation moving [m]"],
        ["episodes ok / failed"],
    ]
    for variant in variants:
        group = df[df["variant"] == variant]
        ok = _ok(group)
        per_scenario = [_mean(_col(g, "productivity_ratio")) for _, g in ok.groupby("scenario")]
        moving = _num(_col(ok, "contacts_moving"))
        moving = moving[np.isfinite(moving)]
        metrics[0].append(_fmt(_mean(per_scenario)))
        metrics[1].append(str(int(moving.sum())) if moving.size else "—")
        metrics[2].append(str(int((moving > 0).sum())) if moving.size else "—")
        metrics[3].append(_fmt(_min(_col(ok, "min_separation_moving_m"))))
        n_failed = len(group) - len(ok)
        metrics[4].append(f"{len(ok)} / {n_failed}" + (" ⚠" if n_failed else ""))
    return tabulate(metrics, headers=["", *variants], tablefmt=fmt, disable_numparse=True)


def _oracle_text(df: pd.DataFrame) -> str:
    used = df[_col(df, "oracle").astype("boolean").fillna(False).astype(bool)]
    if used.empty:
        return "No episode used the oracle ablation (`--oracle`): sensors were realistic."
    if len(used) == len(_ok(df)):
        return (
            f"**All {len(used)} completed episodes used the oracle ablation (`--oracle`)**: "
            "sensors saw only the worker, noise-free."
        )
    ids = ", ".join(f"`{i}`" for i in used["episode_id"])
    return f"Episodes run with the oracle ablation (`--oracle`): {ids}."


def _failed_text(df: pd.DataFrame) -> str:
    failed = df[df["status"] != "ok"]
    if failed.empty:
        return "None."
    rows = [[f"`{r.episode_id}`", str(r.error_type), str(r.error)] for r in failed.itertuples()]
    return tabulate(rows, headers=["episode", "error type", "error"], tablefmt="github")


def render(df: pd.DataFrame, out_dir: Path) -> str:
    """The report's markdown for the results ``df`` of batch folder ``out_dir``."""
    out_dir = Path(out_dir)
    figures = draw_figures(df, out_dir)
    scenarios = list(dict.fromkeys(df["scenario"]))
    seeds = sorted({int(s) for s in df["seed"]})
    lines = [
        "# fenceless compare: report",
        "",
        f"{len(df)} episodes: {len(scenarios)} scenarios × {len(_variants(df))} safeguard "
        f"variants × {len(seeds)} seeds ({', '.join(map(str, seeds))}); "
        f"{len(_ok(df))} ok, {len(df) - len(_ok(df))} failed. Made from `results.parquet` "
        "only (`fenceless report DIR` regenerates it).",
        "",
        "Every safeguard of a scenario faced the same worker motion and sensor noise for a given "
        "seed (common random numbers), so differences between columns are the safeguards', "
        "not the draws'. Productivity ratio = productivity index / nominal (nobody in the cell); "
        "intervals are 95 % Student-t over seeds. Counts are `sum / episodes with any`.",
        "",
        "## Overall",
        "",
        overall_table(df),
        "",
        _oracle_text(df),
        "",
    ]
    for sc in scenarios:
        lines += [f"## Scenario `{sc}`", ""]
        lines += [
            tabulate(
                scenario_rows(df, sc, out_dir),
                SCENARIO_HEADERS,
                tablefmt="github",
                disable_numparse=True,
            )
        ]
        lines += [""]
        fig = figures.timelines.get(sc)
        if fig is not None:
            lines += [f"![override and separation, {sc}]({fig})", ""]
        missing = figures.missing_traces.get(sc, [])
        if missing:
            ids = ", ".join(f"`{m}`" for m in missing)
            lines += [f"Traces missing (not drawn in the timeline figure): {ids}.", ""]
    lines += ["## Productivity versus separation", ""]
    lines += [
        f"![productivity ratio versus minimum separation while moving]({figures.tradeoff})"
        if figures.tradeoff
        else "No episode has both a productivity ratio and a finite minimum separation.",
        "",
        "## Moving contacts",
        "",
        f"![moving contacts per scenario and safeguard]({figures.heatmap})"
        if figures.heatmap
        else "No completed episode.",
        "",
        "## Failed episodes",
        "",
        _failed_text(df),
        "",
    ]
    return "\n".join(lines)


def write_report(out_dir: str | Path, df: pd.DataFrame | None = None) -> Path:
    """Write ``DIR/report.md`` (and ``DIR/figures/*.png``) from the results table.

    Args:
        out_dir: the batch folder.
        df: its results table; None = read ``DIR/results.parquet``.

    Returns:
        the report's path.
    """
    out_dir = Path(out_dir)
    table = load_results(out_dir) if df is None else df
    path = out_dir / REPORT_FILE
    atomic_write_text(path, render(table, out_dir))
    return path
