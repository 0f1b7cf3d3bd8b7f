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

With fault sets (:mod:`experiments.faultsets`) the tables above use the fault-free episodes
(fault set ``none``) only, and a section *Sensor faults* adds, per scenario, a table with the fault
sets as rows and the safeguard variants as columns: moving contacts (sum over seeds), minimum
separation while moving (min) and productivity ratio (mean), every cell where a moving robot
touched the worker marked **HIT** (and ``no motion`` where the robot never moved near the
worker); a line lists the hits in words (speed at impact, whether the fault was ever detected),
and a second table gives the share of safety cycles stopped for a fault (``fault:*`` decision
reasons: the safeguard knew it could not see).

Statistics use the ``ok`` episodes only; failed ones are counted and listed.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats
from tabulate import tabulate

from experiments.atomic import atomic_write_text
from experiments.faultsets import NONE_NAME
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


# --------------------------------------------------------------------------- sensor faults

FAULT_REASON_PREFIX = "decision_reasons.fault:"
HIT = "**HIT**"
NO_MOTION_M = 10.0
"""The ground truth's distance cap [m] (``cell.ground_truth.GroundTruth.max_distance``): a
minimum separation while moving this large means no moving robot part came near the worker."""


def fault_sets_of(df: pd.DataFrame) -> pd.Series:
    """Each row's fault set (``none`` where the column is absent or empty: older batches)."""
    if "fault_set" not in df.columns:
        return pd.Series([NONE_NAME] * len(df), index=df.index, dtype=object)
    return df["fault_set"].fillna(NONE_NAME).astype(str)


def fault_free(df: pd.DataFrame) -> pd.DataFrame:
    """The rows of the fault-free set ``none``."""
    return df[fault_sets_of(df) == NONE_NAME]


def has_faults(df: pd.DataFrame) -> bool:
    """True when any episode ran with a fault set other than ``none``."""
    return bool((fault_sets_of(df) != NONE_NAME).any())


def _sum(values: Iterable[Any]) -> float:
    x = _num(values)
    x = x[np.isfinite(x)]
    return float(x.sum()) if x.size else math.nan


def _fault_stop_share(ok: pd.DataFrame) -> tuple[float, str | None]:
    """Share of safety cycles with a ``fault:*`` reason and the most frequent such reason."""
    reasons = [c for c in ok.columns if c.startswith("decision_reasons.")]
    if ok.empty or not reasons:
        return math.nan, None
    counts = {c: _sum(ok[c]) for c in reasons}
    total = sum(v for v in counts.values() if math.isfinite(v))
    faults = {c: v for c, v in counts.items() if c.startswith(FAULT_REASON_PREFIX) and v > 0}
    if total <= 0:
        return math.nan, None
    if not faults:
        return 0.0, None
    top = max(faults, key=lambda c: faults[c])
    return sum(faults.values()) / total, top.removeprefix("decision_reasons.")


def _reads_no_sensor(group: pd.DataFrame) -> bool:
    """True when the variant's episodes simulated no sensor (``none``: the unprotected robot)."""
    col = _col(group, "sensors_simulated")
    values = [v for v in col if isinstance(v, str)]
    return bool(values) and all(v.strip() == "[]" for v in values)


def _separation_text(value: float) -> str:
    return "no motion" if value >= NO_MOTION_M else _fmt(value)


def fault_cell(group: pd.DataFrame) -> str:
    """``moving contacts · min separation moving [m] · productivity ratio``, **HIT** marked
    (``no motion``: the robot never moved near the worker)."""
    ok = _ok(group)
    n_failed = len(group) - len(ok)
    if ok.empty:
        return f"**{n_failed} failed**" if n_failed else "—"
    moving = _sum(_col(ok, "contacts_moving"))
    sep = _separation_text(_min(_col(ok, "min_separation_moving_m")))
    ratio = _fmt(_mean(_col(ok, "productivity_ratio")))
    if math.isnan(moving):
        count = "—"
    elif moving > 0:
        count = f"⚠ {HIT} {int(moving)}"
    else:
        count = "0"
    text = f"{count} · {sep} · {ratio}"
    return text + (f" · **{n_failed} failed**" if n_failed else "")


def _share_cell(group: pd.DataFrame) -> str:
    share, top = _fault_stop_share(_ok(group))
    if math.isnan(share):
        return "—"
    if share == 0.0:
        return "0 %"
    return f"{100.0 * share:.0f} % ({top})"


def _set_order(df: pd.DataFrame) -> list[str]:
    return list(dict.fromkeys(fault_sets_of(df)))


def fault_table(df: pd.DataFrame, scenario: str, fmt: str = "github") -> str:
    """Fault sets (rows) × safeguard variants (columns) of ``scenario``: :func:`fault_cell`."""
    sub = df[df["scenario"] == scenario]
    sets = fault_sets_of(sub)
    variants = _variants(sub)
    rows = [
        [f"`{fs}`"] + [fault_cell(sub[(sets == fs) & (sub["variant"] == v)]) for v in variants]
        for fs in _set_order(sub)
    ]
    return tabulate(rows, headers=["fault set", *variants], tablefmt=fmt, disable_numparse=True)


def fault_stop_table(df: pd.DataFrame, scenario: str, fmt: str = "github") -> str:
    """Fault sets × variants of ``scenario``: share of safety cycles stopped for a fault."""
    sub = df[df["scenario"] == scenario]
    sets = fault_sets_of(sub)
    variants = _variants(sub)
    rows = [
        [f"`{fs}`"] + [_share_cell(sub[(sets == fs) & (sub["variant"] == v)]) for v in variants]
        for fs in _set_order(sub)
    ]
    return tabulate(rows, headers=["fault set", *variants], tablefmt=fmt, disable_numparse=True)


def _impact_speed(ok: pd.DataFrame) -> tuple[float, float]:
    """Highest robot speed at a moving contact [m/s] (``max_link_speed_mps`` of the contact
    events) and the robot's top speed on its path [m/s] (``stopping.max_point_speed_mps``)."""
    speeds = []
    for raw in _col(ok, "contact_events"):
        try:
            events = json.loads(raw) if isinstance(raw, str) else []
        except ValueError:
            continue
        speeds += [
            float(e["max_link_speed_mps"])
            for e in events
            if isinstance(e, dict) and e.get("moving") and e.get("max_link_speed_mps") is not None
        ]
    top = _num(_col(ok, "stopping.max_point_speed_mps"))
    top = top[np.isfinite(top)]
    return (max(speeds) if speeds else math.nan), (float(top.max()) if top.size else math.nan)


def fault_hits(df: pd.DataFrame, scenario: str) -> list[dict[str, Any]]:
    """Every (fault set other than ``none``, variant) of ``scenario`` in which a moving robot
    touched the worker: moving contacts, min separation moving, the robot's speed at impact and
    its top speed, share of fault stops, whether the variant also hit without faults and
    whether it reads any sensor."""
    sub = df[df["scenario"] == scenario]
    sets = fault_sets_of(sub)
    out = []
    for fs in _set_order(sub):
        if fs == NONE_NAME:
            continue
        for v in _variants(sub):
            group = sub[(sets == fs) & (sub["variant"] == v)]
            ok = _ok(group)
            moving = _sum(_col(ok, "contacts_moving"))
            if not (moving > 0):
                continue
            base = _ok(sub[(sets == NONE_NAME) & (sub["variant"] == v)])
            base_moving = _sum(_col(base, "contacts_moving"))
            speed, top = _impact_speed(ok)
            out.append(
                {
                    "fault_set": fs,
                    "variant": v,
                    "contacts_moving": int(moving),
                    "min_separation_moving_m": _min(_col(ok, "min_separation_moving_m")),
                    "impact_speed_mps": speed,
                    "top_speed_mps": top,
                    "fault_stop_share": _fault_stop_share(ok)[0],
                    "also_without_faults": None if base.empty else bool(base_moving > 0),
                    "reads_no_sensor": _reads_no_sensor(group),
                }
            )
    return out


def fault_hits_text(df: pd.DataFrame, scenario: str) -> str:
    """The hits of :func:`fault_hits` in words (one paragraph)."""
    hits = fault_hits(df, scenario)
    sensing = [h for h in hits if not h["reads_no_sensor"]]
    blind = sorted({h["variant"] for h in hits if h["reads_no_sensor"]})
    parts = []
    for h in sensing:
        share = h["fault_stop_share"]
        detected = (
            "the fault was never detected"
            if share == 0.0
            else "detection unknown"
            if math.isnan(share)
            else f"stopped for a detected fault in {100.0 * share:.0f} % of its cycles"
        )
        extra = "; it hits without faults too" if h["also_without_faults"] else ""
        n = h["contacts_moving"]
        speed, top = h["impact_speed_mps"], h["top_speed_mps"]
        at = ""
        if math.isfinite(speed):
            at = f" at up to {speed:.2f} m/s"
            if math.isfinite(top) and top > 0:
                at += f" ({100.0 * speed / top:.0f} % of the robot's top speed)"
        parts.append(
            f"`{h['variant']}` under `{h['fault_set']}` ({n} moving contact{'s' if n != 1 else ''}"
            f"{at}; {detected}{extra})"
        )
    if parts:
        text = "⚠ **A moving robot touched the worker under sensor faults:** " + "; ".join(parts)
        text += "."
    else:
        text = (
            "No safeguard that reads sensors let a moving robot touch the worker under any "
            "fault set."
        )
    for v in blind:
        n = len({h["fault_set"] for h in hits if h["variant"] == v})
        text += (
            f" (`{v}` reads no sensor: the unprotected reference, hit under {n} fault "
            f"set{'s' if n != 1 else ''}.)"
        )
    return text


def _fault_text(raw: Any) -> str:
    """A fault set's faults (the summary's JSON ``faults`` list, minus the scenario's) in
    words: ``stuck scanner_0,us_4 = 5.0 from 4.0 s``."""
    try:
        faults = json.loads(raw) if isinstance(raw, str) else list(raw or [])
    except (TypeError, ValueError):
        return "?"
    words = []
    for f in faults:
        if not isinstance(f, dict):
            continue
        kind = str(f.get("kind"))
        what = (
            f"box {f.get('size')} m at {f.get('position')}"
            if kind == "occluder"
            else ",".join(map(str, f.get("sensors", ["*"])))
        )
        value = f" = {f['value']:g}" if isinstance(f.get("value"), int | float) else ""
        hidden = " (hidden)" if f.get("hidden") else ""
        when = f"from {float(f.get('start_s', 0.0)):g} s"
        if isinstance(f.get("end_s"), int | float):
            when += f" to {float(f['end_s']):g} s"
        words.append(f"{kind} {what}{value}{hidden} {when}")
    return "; ".join(words) if words else "no fault"


def _fault_legend(df: pd.DataFrame, scenario: str) -> list[str]:
    sub = df[df["scenario"] == scenario]
    sets = fault_sets_of(sub)
    lines = []
    for fs in _set_order(sub):
        rows = sub[sets == fs]
        raw = next((v for v in _col(rows, "faults") if isinstance(v, str | list)), None)
        lines.append(f"- `{fs}`: {_fault_text(raw) if fs != NONE_NAME else 'no fault'}")
    return lines


def fault_section(df: pd.DataFrame) -> list[str]:
    """The report's *Sensor faults* section (empty when only ``none`` ran)."""
    if not has_faults(df):
        return []
    lines = [
        "## Sensor faults",
        "",
        "Each fault set was injected into every safeguard's sensors (`fenceless compare "
        "--faults`). A cell reads `moving contacts (sum over seeds) · min separation while "
        "moving [m] (min) · productivity ratio (mean)`; "
        f"⚠ {HIT} marks every cell in which a **moving** robot touched the worker; `no motion`: "
        "the robot never moved near the worker. The second table gives the share of safety "
        "cycles in which the safeguard stopped for a fault (`fault:*` reasons: a sensor failed "
        "its checks -- `nan`, `stale`, `missing`, `contour`, ... -- or, `lost_track`, a worker "
        "seen near the robot vanished from every sensor): the safeguard knew it could not see. "
        "Frozen readings (`stuck` without a value) and hidden latency are not detectable by "
        "design.",
        "",
    ]
    for sc in dict.fromkeys(df["scenario"]):
        lines += [f"### Faults in scenario `{sc}`", ""]
        lines += [fault_table(df, str(sc)), ""]
        lines += [fault_hits_text(df, str(sc)), ""]
        lines += ["Safety cycles stopped for a fault (`fault:*` reasons):", ""]
        lines += [fault_stop_table(df, str(sc)), ""]
        lines += ["Faults injected per set (with the scenario's own, if any):", ""]
        lines += [*_fault_legend(df, str(sc)), ""]
    return lines


def render(df: pd.DataFrame, out_dir: Path) -> str:
    """The report's markdown for the results ``df`` of batch folder ``out_dir``."""
    out_dir = Path(out_dir)
    faulted = has_faults(df)
    all_df = df
    df = fault_free(df) if faulted else df
    figures = draw_figures(df, out_dir)
    scenarios = list(dict.fromkeys(all_df["scenario"]))
    seeds = sorted({int(s) for s in all_df["seed"]})
    n_sets = len(_set_order(all_df))
    sets_text = f" × {n_sets} fault sets" if faulted else ""
    lines = [
        "# fenceless compare: report",
        "",
        f"{len(all_df)} episodes: {len(scenarios)} scenarios{sets_text} × "
        f"{len(_variants(all_df))} safeguard variants × {len(seeds)} seeds "
        f"({', '.join(map(str, seeds))}); {len(_ok(all_df))} ok, "
        f"{len(all_df) - len(_ok(all_df))} failed. Made from `results.parquet` "
        "only (`fenceless report DIR` regenerates it).",
        "",
        "Every safeguard of a scenario faced the same worker motion and sensor noise for a given "
        "seed (common random numbers), so differences between columns are the safeguards', "
        "not the draws'. Productivity ratio = productivity index / nominal (nobody in the cell); "
        "intervals are 95 % Student-t over seeds. Counts are `sum / episodes with any`.",
        "",
    ]
    if faulted:
        lines += [
            "The tables and figures before the section *Sensor faults* use the fault-free "
            f"episodes (fault set `{NONE_NAME}`) only"
            + ("." if not df.empty else f"; this batch has none (no set `{NONE_NAME}`)."),
            "",
        ]
    lines += [
        "## Overall",
        "",
        overall_table(df) if not df.empty else "No fault-free episode.",
        "",
        _oracle_text(all_df),
        "",
    ]
    for sc in dict.fromkeys(df["scenario"]):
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
    ]
    lines += fault_section(all_df)
    lines += [
        "## Failed episodes",
        "",
        _failed_text(all_df),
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
