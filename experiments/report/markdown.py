"""``DIR/report.md``: the comparison's tables and figures, made from the results table only.

Per scenario and safeguard (each sweep point its own row): productivity relative to nominal
(``productivity_ratio``: mean and 95 % Student-t interval over seeds; "n=1" with one seed),
contacts and moving contacts (sum, and number of episodes with any), minimum separation while
moving (min over seeds), time stopped and slowed (mean), protective stops (mean), failures and
an animation link (``<episode>/episode.gif`` of the first seed, when that file exists: made by
:mod:`fenceless.experiments.report.render`). Then an overall table with the safeguards as columns,
which episodes used the oracle ablation, and the failed episodes. Figures
(:mod:`fenceless.experiments.report.figures`) are PNGs in ``DIR/figures``; the one drawn from traces
says so in the report when the traces are missing.

With fault sets (:mod:`fenceless.experiments.batch.faultsets`) the tables above use the fault-free
episodes (fault set ``none``) only, and a section *Sensor faults* adds, per scenario, a table with
the fault
sets as rows and the safeguard variants as columns: moving contacts (sum over seeds), minimum
separation while moving (min) and productivity ratio (mean), every cell where a moving robot
touched the worker marked **HIT** (and ``no motion`` where the robot never moved near the
worker); a line lists the hits in words (speed at impact, whether the fault was ever detected),
and a second table gives the share of safety cycles stopped for a fault (``fault:*`` decision
reasons: the safeguard knew it could not see).

With several cells (``fenceless compare --cells``) the report has one part per cell, each with
its own overall table, scenario tables and figures (``figures/cell-<cell>_*.png``).

Statistics use the ``ok`` episodes only; failed ones are counted and listed. This module
assembles the markdown; the tables are :mod:`fenceless.experiments.report.tables` and
:mod:`fenceless.experiments.report.faults`.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from tabulate import tabulate

from fenceless.cell.cellfile import DEFAULT_CELL
from fenceless.experiments.atomic import atomic_write_text
from fenceless.experiments.batch.faultsets import NONE_NAME
from fenceless.experiments.batch.results import load_results
from fenceless.experiments.report.faults import fault_free, fault_section, has_faults, set_order
from fenceless.experiments.report.figures import draw_figures
from fenceless.experiments.report.pareto import pareto_points
from fenceless.experiments.report.tables import (
    SCENARIO_HEADERS,
    failed_text,
    ok_rows,
    oracle_text,
    overall_table,
    scenario_rows,
    variants_of,
)

REPORT_FILE = "report.md"


def cells_of(df: pd.DataFrame) -> list[str]:
    """The cells of a results table, in first-appearance order (``scara`` for a table made
    before cells existed)."""
    if "cell" not in df.columns:
        return [DEFAULT_CELL]
    return [str(c) for c in dict.fromkeys(df["cell"].fillna(DEFAULT_CELL))]


def cell_rows(df: pd.DataFrame, cell: str) -> pd.DataFrame:
    """The rows of ``cell``."""
    if "cell" not in df.columns:
        return df
    return df[df["cell"].fillna(DEFAULT_CELL) == cell]


def render(df: pd.DataFrame, out_dir: Path) -> str:
    """The report's markdown for the results ``df`` of batch folder ``out_dir``: one part per
    cell when the batch ran several (each with its overall table, scenario tables and
    figures)."""
    out_dir = Path(out_dir)
    all_df = df
    cells = cells_of(all_df)
    scenarios = list(dict.fromkeys(all_df["scenario"]))
    seeds = sorted({int(s) for s in all_df["seed"]})
    faulted = has_faults(all_df)
    n_sets = len(set_order(all_df))
    sets_text = f" × {n_sets} fault sets" if faulted else ""
    cells_text = f"{len(cells)} cells ({', '.join(cells)}) × " if len(cells) > 1 else ""
    lines = [
        "# fenceless compare: report",
        "",
        f"{len(all_df)} episodes: {cells_text}{len(scenarios)} scenarios{sets_text} × "
        f"{len(variants_of(all_df))} safeguard variants × {len(seeds)} seeds "
        f"({', '.join(map(str, seeds))}); {len(ok_rows(all_df))} ok, "
        f"{len(all_df) - len(ok_rows(all_df))} failed. Made from `results.parquet` "
        "only (`fenceless report DIR` regenerates it).",
        "",
        "Every safeguard of a scenario faced the same worker motion and sensor noise for a given "
        "seed (common random numbers), so differences between columns are the safeguards', "
        "not the draws'. Productivity ratio = productivity index / nominal (nobody in the cell); "
        "intervals are 95 % Student-t over seeds. Counts are `sum / episodes with any`.",
        "",
    ]
    if len(cells) == 1:
        lines += _body(all_df, out_dir, "", "")
    else:
        for cell in cells:
            lines += [f"# Cell `{cell}`", ""]
            lines += _body(cell_rows(all_df, cell), out_dir, f"cell-{cell}_", f" (cell `{cell}`)")
    lines += [
        "## Failed episodes",
        "",
        failed_text(all_df),
        "",
    ]
    return "\n".join(lines)


def _body(all_df: pd.DataFrame, out_dir: Path, prefix: str, where: str) -> list[str]:
    """One cell's part: overall table, scenario tables, figures, the fault section."""
    faulted = has_faults(all_df)
    df = fault_free(all_df) if faulted else all_df
    figures = draw_figures(df, out_dir, prefix)
    lines: list[str] = []
    if faulted:
        lines += [
            "The tables and figures before the section *Sensor faults* use the fault-free "
            f"episodes (fault set `{NONE_NAME}`) only"
            + ("." if not df.empty else f"; this batch has none (no set `{NONE_NAME}`)."),
            "",
        ]
    lines += [
        f"## Overall{where}",
        "",
        overall_table(df) if not df.empty else "No fault-free episode.",
        "",
        oracle_text(all_df),
        "",
    ]
    for sc in dict.fromkeys(df["scenario"]):
        lines += [f"## Scenario `{sc}`{where}", ""]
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
    lines += [f"## Productivity versus separation{where}", ""]
    lines += [
        f"![productivity ratio versus minimum separation while moving]({figures.tradeoff})"
        if figures.tradeoff
        else "No episode has both a productivity ratio and a finite minimum separation.",
        "",
        f"## Moving contacts{where}",
        "",
        f"![moving contacts per scenario and safeguard]({figures.heatmap})"
        if figures.heatmap
        else "No completed episode.",
        "",
    ]
    lines += pareto_section(df, figures.pareto)
    lines += fault_section(all_df)
    return lines


def pareto_section(df: pd.DataFrame, figure: str | None) -> list[str]:
    """The Pareto section: the figure and its points (productivity, margin, on the front)."""
    lines = ["## Productivity versus safety margin (Pareto front)", ""]
    if figure is None or df.empty:
        return [*lines, "No variant has both a productivity and a separation.", ""]
    points, skipped = pareto_points(df)
    rows = [
        [
            f"`{r.variant}`",
            f"{r.productivity:.3f}",
            f"{r.margin_m:.3f}",
            str(r.contacts_moving),
            "yes" if r.on_front else "",
        ]
        for r in points.itertuples()
    ]
    headers = ["variant", "productivity (library mean)", "worst min separation moving [m]"]
    headers += ["moving contacts", "on the front"]
    lines += [f"![productivity versus safety margin]({figure})", ""]
    lines += [tabulate(rows, headers, tablefmt="github", disable_numparse=True), ""]
    if skipped:
        names = ", ".join(f"`{v}`" for v in skipped)
        lines += [f"Not compared (did not run on every scenario): {names}.", ""]
    return lines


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
