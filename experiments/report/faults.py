"""The report's *Sensor faults* section (:mod:`fenceless.experiments.report.markdown`): per
scenario, fault sets (rows) × safeguard variants (columns) with every cell where a moving robot
touched the worker marked **HIT** (:func:`fault_table`), the hits in words
(:func:`fault_hits_text`), the share of safety cycles stopped for a fault (:func:`fault_stop_table`)
and each set's faults.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
import pandas as pd
from tabulate import tabulate

from fenceless.experiments.batch.faultsets import NONE_NAME
from fenceless.experiments.report.tables import (
    column,
    fmt_number,
    mean_of,
    min_of,
    numeric,
    ok_rows,
    sum_of,
    variants_of,
)

FAULT_REASON_PREFIX = "decision_reasons.fault:"
HIT = "**HIT**"
NO_MOTION_M = 10.0
"""The ground truth's distance cap [m]
(``fenceless.cell.truth.ground_truth.GroundTruth.max_distance``): a minimum separation while moving
this large means no moving robot part came near the worker."""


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


def _fault_stop_share(ok: pd.DataFrame) -> tuple[float, str | None]:
    """Share of safety cycles with a ``fault:*`` reason and the most frequent such reason."""
    reasons = [c for c in ok.columns if c.startswith("decision_reasons.")]
    if ok.empty or not reasons:
        return math.nan, None
    counts = {c: sum_of(ok[c]) for c in reasons}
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
    col = column(group, "sensors_simulated")
    values = [v for v in col if isinstance(v, str)]
    return bool(values) and all(v.strip() == "[]" for v in values)


def _separation_text(value: float) -> str:
    return "no motion" if value >= NO_MOTION_M else fmt_number(value)


def fault_cell(group: pd.DataFrame) -> str:
    """``moving contacts · min separation moving [m] · productivity ratio``, **HIT** marked
    (``no motion``: the robot never moved near the worker)."""
    ok = ok_rows(group)
    n_failed = len(group) - len(ok)
    if ok.empty:
        return f"**{n_failed} failed**" if n_failed else "—"
    moving = sum_of(column(ok, "contacts_moving"))
    sep = _separation_text(min_of(column(ok, "min_separation_moving_m")))
    ratio = fmt_number(mean_of(column(ok, "productivity_ratio")))
    if math.isnan(moving):
        count = "—"
    elif moving > 0:
        count = f"⚠ {HIT} {int(moving)}"
    else:
        count = "0"
    text = f"{count} · {sep} · {ratio}"
    return text + (f" · **{n_failed} failed**" if n_failed else "")


def _share_cell(group: pd.DataFrame) -> str:
    share, top = _fault_stop_share(ok_rows(group))
    if math.isnan(share):
        return "—"
    if share == 0.0:
        return "0 %"
    return f"{100.0 * share:.0f} % ({top})"


def set_order(df: pd.DataFrame) -> list[str]:
    return list(dict.fromkeys(fault_sets_of(df)))


def fault_table(df: pd.DataFrame, scenario: str, fmt: str = "github") -> str:
    """Fault sets (rows) × safeguard variants (columns) of ``scenario``: :func:`fault_cell`."""
    sub = df[df["scenario"] == scenario]
    sets = fault_sets_of(sub)
    variants = variants_of(sub)
    rows = [
        [f"`{fs}`"] + [fault_cell(sub[(sets == fs) & (sub["variant"] == v)]) for v in variants]
        for fs in set_order(sub)
    ]
    return tabulate(rows, headers=["fault set", *variants], tablefmt=fmt, disable_numparse=True)


def fault_stop_table(df: pd.DataFrame, scenario: str, fmt: str = "github") -> str:
    """Fault sets × variants of ``scenario``: share of safety cycles stopped for a fault."""
    sub = df[df["scenario"] == scenario]
    sets = fault_sets_of(sub)
    variants = variants_of(sub)
    rows = [
        [f"`{fs}`"] + [_share_cell(sub[(sets == fs) & (sub["variant"] == v)]) for v in variants]
        for fs in set_order(sub)
    ]
    return tabulate(rows, headers=["fault set", *variants], tablefmt=fmt, disable_numparse=True)


def _impact_speed(ok: pd.DataFrame) -> tuple[float, float]:
    """Highest robot speed at a moving contact [m/s] (``max_link_speed_mps`` of the contact
    events) and the robot's top speed on its path [m/s] (``stopping.max_point_speed_mps``)."""
    speeds = []
    for raw in column(ok, "contact_events"):
        try:
            events = json.loads(raw) if isinstance(raw, str) else []
        except ValueError:
            continue
        speeds += [
            float(e["max_link_speed_mps"])
            for e in events
            if isinstance(e, dict) and e.get("moving") and e.get("max_link_speed_mps") is not None
        ]
    top = numeric(column(ok, "stopping.max_point_speed_mps"))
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
    for fs in set_order(sub):
        if fs == NONE_NAME:
            continue
        for v in variants_of(sub):
            group = sub[(sets == fs) & (sub["variant"] == v)]
            ok = ok_rows(group)
            moving = sum_of(column(ok, "contacts_moving"))
            if not (moving > 0):
                continue
            base = ok_rows(sub[(sets == NONE_NAME) & (sub["variant"] == v)])
            base_moving = sum_of(column(base, "contacts_moving"))
            speed, top = _impact_speed(ok)
            out.append(
                {
                    "fault_set": fs,
                    "variant": v,
                    "contacts_moving": int(moving),
                    "min_separation_moving_m": min_of(column(ok, "min_separation_moving_m")),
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
    for fs in set_order(sub):
        rows = sub[sets == fs]
        raw = next((v for v in column(rows, "faults") if isinstance(v, str | list)), None)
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
        "its checks -- `nan`, `stale`, `missing`, `contour`, `sensor_self_test`, ... -- or, "
        "`lost_track`, a worker seen near the robot vanished from every sensor): the safeguard "
        "knew it could not see. The safety-rated sensors (the scanners) report their own frozen "
        "or stuck measurement within their response time (`fault:sensor_self_test`) unless the "
        "fault says `self_test = false`; frozen readings of unrated sensors (the rangers) and "
        "hidden latency are not detectable by design.",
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
