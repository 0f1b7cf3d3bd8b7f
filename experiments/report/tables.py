"""The report's tables (:mod:`fenceless.experiments.report.markdown`): per scenario
(:func:`scenario_rows`) and overall (:func:`overall_table`), the oracle and failure notes, and the
cell statistics they and the fault tables (:mod:`fenceless.experiments.report.faults`) share:
:func:`mean_interval` (mean and 95 % Student-t interval over seeds), counts, minima and means over
the ``ok`` episodes.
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

from fenceless.experiments.report.render import ANIMATION_FILE

CONFIDENCE = 0.95


def ok_rows(df: pd.DataFrame) -> pd.DataFrame:
    return df[df["status"] == "ok"]


def variants_of(df: pd.DataFrame) -> list[str]:
    """Variants in first-appearance (grid) order."""
    return list(dict.fromkeys(df["variant"]))


def numeric(values: Iterable[Any]) -> np.ndarray:
    return np.asarray(pd.to_numeric(pd.Series(list(values)), errors="coerce"), dtype=float)


def mean_interval(values: Iterable[Any]) -> tuple[float, float, float, int]:
    """Mean, lower and upper bound of the 95 % Student-t interval, and n (NaNs dropped).

    With n = 1 the bounds are NaN; with n = 0 everything is NaN.
    """
    x = numeric(values)
    x = x[np.isfinite(x)]
    n = int(x.size)
    if n == 0:
        return math.nan, math.nan, math.nan, 0
    m = float(x.mean())
    if n == 1:
        return m, math.nan, math.nan, 1
    half = float(stats.t.ppf(0.5 + CONFIDENCE / 2, n - 1) * x.std(ddof=1) / math.sqrt(n))
    return m, m - half, m + half, n


def fmt_number(v: float, digits: int = 3) -> str:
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
    x = numeric(values)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return "—"
    return f"{int(x.sum())} / {int((x > 0).sum())}"


def min_of(values: Iterable[Any]) -> float:
    x = numeric(values)
    x = x[~np.isnan(x)]
    return float(x.min()) if x.size else math.nan


def mean_of(values: Iterable[Any]) -> float:
    x = numeric(values)
    x = x[np.isfinite(x)]
    return float(x.mean()) if x.size else math.nan


def column(df: pd.DataFrame, name: str) -> pd.Series:
    return df[name] if name in df.columns else pd.Series([math.nan] * len(df), index=df.index)


def sum_of(values: Iterable[Any]) -> float:
    x = numeric(values)
    x = x[np.isfinite(x)]
    return float(x.sum()) if x.size else math.nan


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
    "contacts over body limit (sum / episodes)",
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
    for variant in variants_of(sub):
        group = sub[sub["variant"] == variant]
        ok = ok_rows(group)
        n_failed = len(group) - len(ok)
        rows.append(
            [
                variant,
                str(len(ok)),
                _ratio_cell(column(ok, "productivity_ratio")),
                _count_cell(column(ok, "contacts")),
                _count_cell(column(ok, "contacts_moving")),
                _count_cell(column(ok, "contacts_over_body_limit")),
                fmt_number(min_of(column(ok, "min_separation_moving_m"))),
                fmt_number(mean_of(column(ok, "time_stopped_s")), 2),
                fmt_number(mean_of(column(ok, "time_slowed_s")), 2),
                fmt_number(mean_of(column(ok, "protective_stops")), 1),
                f"**{n_failed}**" if n_failed else "0",
                _animation(out_dir, group),
            ]
        )
    return rows


def overall_table(df: pd.DataFrame, fmt: str = "github") -> str:
    """Safeguards as columns: mean productivity ratio over the scenarios (each scenario's mean
    over seeds, averaged), total moving contacts, episodes with a moving contact, contacts over
    the ISO/TS 15066 body limit (``contacts_over_body_limit``; "—" for results before it), the worst
    minimum separation while moving [m], and failed episodes."""
    variants = variants_of(df)
    metrics: list[list[str]] = [
        ["mean productivity ratio"],
        ["moving contacts (total)"],
        ["episodes with a moving contact"],
        ["contacts over the body limit (total)"],
        ["worst min separation moving [m]"],
        ["episodes ok / failed"],
    ]
    for variant in variants:
        group = df[df["variant"] == variant]
        ok = ok_rows(group)
        per_scenario = [mean_of(column(g, "productivity_ratio")) for _, g in ok.groupby("scenario")]
        moving = numeric(column(ok, "contacts_moving"))
        moving = moving[np.isfinite(moving)]
        metrics[0].append(fmt_number(mean_of(per_scenario)))
        metrics[1].append(str(int(moving.sum())) if moving.size else "—")
        metrics[2].append(str(int((moving > 0).sum())) if moving.size else "—")
        over = numeric(column(ok, "contacts_over_body_limit"))
        over = over[np.isfinite(over)]
        metrics[3].append(str(int(over.sum())) if over.size else "—")
        metrics[4].append(fmt_number(min_of(column(ok, "min_separation_moving_m"))))
        n_failed = len(group) - len(ok)
        metrics[5].append(f"{len(ok)} / {n_failed}" + (" ⚠" if n_failed else ""))
    return tabulate(metrics, headers=["", *variants], tablefmt=fmt, disable_numparse=True)


def oracle_text(df: pd.DataFrame) -> str:
    used = df[column(df, "oracle").astype("boolean").fillna(False).astype(bool)]
    if used.empty:
        return "No episode used the oracle ablation (`--oracle`): sensors were realistic."
    if len(used) == len(ok_rows(df)):
        return (
            f"**All {len(used)} completed episodes used the oracle ablation (`--oracle`)**: "
            "sensors saw only the worker, noise-free."
        )
    ids = ", ".join(f"`{i}`" for i in used["episode_id"])
    return f"Episodes run with the oracle ablation (`--oracle`): {ids}."


def failed_text(df: pd.DataFrame) -> str:
    failed = df[df["status"] != "ok"]
    if failed.empty:
        return "None."
    rows = [[f"`{r.episode_id}`", str(r.error_type), str(r.error)] for r in failed.itertuples()]
    return tabulate(rows, headers=["episode", "error type", "error"], tablefmt="github")
