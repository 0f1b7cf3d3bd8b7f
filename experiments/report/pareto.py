"""The Pareto picture: library productivity versus safety margin, one point per safeguard variant.

From the results table only (:func:`pareto_points`): per safeguard variant (each swept setting
its own point), the library's mean productivity ratio (each scenario's mean over seeds, averaged
over the scenarios: the overall table's first row) and its safety margin, the worst
``min_separation_moving_m`` over every fault-free episode of the library (0 when a moving robot
touched someone), with the moving contacts summed. A variant is on the **front** when no other
variant is at least as productive and at least as far from people with one of the two strictly
better (:func:`pareto_front`). ``figures/pareto.png`` (:func:`pareto_figure`) draws the points,
the front as a step line through its points, and labels every point; a variant with moving
contacts is marked with a red ring and its count.

Only variants that ran on every scenario of the table are compared (a variant with fewer
scenarios would average over an easier library); the others are listed in ``skipped``.
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from fenceless.experiments.atomic import atomic_write_bytes

PARETO_FILE = "pareto.png"
COLUMNS = ("variant", "safeguard", "productivity", "margin_m", "contacts_moving", "on_front")


def pareto_points(df: pd.DataFrame) -> tuple[pd.DataFrame, list[str]]:
    """One row per variant that ran on every scenario: ``variant``, ``safeguard``,
    ``productivity`` (library mean), ``margin_m`` (worst minimum separation while moving [m]),
    ``contacts_moving`` (sum), ``on_front``; and the variants skipped (missing scenarios)."""
    ok = df[df["status"] == "ok"]
    scenarios = set(df["scenario"])
    rows: list[dict[str, Any]] = []
    skipped: list[str] = []
    for variant in dict.fromkeys(df["variant"]):
        group = ok[ok["variant"] == variant]
        if set(group["scenario"]) != scenarios:
            skipped.append(str(variant))
            continue
        ratio = pd.to_numeric(group["productivity_ratio"], errors="coerce")
        per_scenario = ratio.groupby(group["scenario"]).mean()
        sep = pd.to_numeric(group["min_separation_moving_m"], errors="coerce").dropna()
        moving = pd.to_numeric(group["contacts_moving"], errors="coerce").fillna(0)
        rows.append(
            {
                "variant": str(variant),
                "safeguard": str(group["safeguard"].iloc[0]),
                "productivity": float(per_scenario.mean()),
                "margin_m": float(sep.min()) if sep.size else math.nan,
                "contacts_moving": int(moving.sum()),
            }
        )
    points = pd.DataFrame(rows, columns=list(COLUMNS[:-1])).astype(
        {"productivity": float, "margin_m": float, "contacts_moving": int}
    )  # typed when empty too (every variant skipped)
    points["on_front"] = pareto_front(points["productivity"], points["margin_m"])
    return points, skipped


def pareto_front(productivity: Any, margin: Any) -> np.ndarray:
    """Mask of the non-dominated points when both values are to be maximised: a point is
    dominated when another is >= in both and > in one. NaN values are never on the front."""
    y = np.asarray(productivity, dtype=float)
    x = np.asarray(margin, dtype=float)
    finite = np.isfinite(x) & np.isfinite(y)
    out = np.zeros(x.shape, dtype=bool)
    for i in np.flatnonzero(finite):
        others = finite.copy()
        others[i] = False
        dominated = others & (x >= x[i]) & (y >= y[i]) & ((x > x[i]) | (y > y[i]))
        out[i] = not dominated.any()
    return out


def pareto_figure(
    df: pd.DataFrame, out_dir: Path, subdir: str = "figures", prefix: str = ""
) -> str | None:
    """Draw ``out_dir/<subdir>/<prefix>pareto.png`` from the results table; its path relative
    to ``out_dir``, or None when no variant has both values."""
    points, skipped = pareto_points(df)
    points = points[np.isfinite(points["margin_m"]) & np.isfinite(points["productivity"])]
    if points.empty:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5.5))
    safeguards = list(dict.fromkeys(points["safeguard"]))
    colour = {g: f"C{i % 10}" for i, g in enumerate(safeguards)}
    front = points[points["on_front"]].sort_values("margin_m")
    if len(front) > 1:
        ax.step(front["margin_m"], front["productivity"], where="post", color="black", lw=1.0,
                alpha=0.6, zorder=1, label="non-dominated front")  # fmt: skip
    for row in points.itertuples():
        ax.scatter(row.margin_m, row.productivity, s=70 if row.on_front else 40,
                   color=colour[row.safeguard], edgecolor="black" if row.on_front else "none",
                   zorder=3)  # fmt: skip
        label = row.variant + (" ★" if row.on_front else "")
        if row.contacts_moving:
            ax.scatter(row.margin_m, row.productivity, s=220, facecolor="none",
                       edgecolor="red", lw=1.5, zorder=2)  # fmt: skip
            label += f" ({row.contacts_moving} moving contacts)"
        ax.annotate(label, (row.margin_m, row.productivity), xytext=(6, 4),
                    textcoords="offset points", fontsize=7.5)  # fmt: skip
    for g in safeguards:
        ax.scatter([], [], color=colour[g], label=g)
    ax.set_xlabel("safety margin: worst minimum separation while moving over the library [m]")
    ax.set_ylabel("library mean productivity ratio [-]")
    title = "productivity versus safety margin (★: on the non-dominated front)"
    if skipped:
        title += f"\n(not every scenario: {', '.join(skipped)})"
    ax.set_title(title, fontsize=10)
    span = float(points["margin_m"].max()) - min(0.0, float(points["margin_m"].min()))
    ax.set_xlim(min(-0.05, float(points["margin_m"].min()) - 0.05),
                float(points["margin_m"].max()) + max(0.5, 0.45 * span))  # fmt: skip
    ax.set_ylim(-0.02, 1.05)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    rel = f"{subdir}/{prefix}{PARETO_FILE}" if subdir else f"{prefix}{PARETO_FILE}"
    atomic_write_bytes(Path(out_dir) / rel, buf.getvalue())
    return rel
