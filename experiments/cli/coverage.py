"""``fenceless coverage``: map what a safeguard's sensors see (a PNG, a JSON, a short table).

Bad input (unknown safeguard, scenario or layout; a grid step outside [0.01, 0.5] m; a heading
count outside [1, 36]) ends with one line ``fenceless: error: ...`` and exit status 2
(:func:`fenceless.experiments.cli.main.main`).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import click
from tabulate import tabulate

from fenceless.cell.sensors.layout import LAYOUTS
from fenceless.experiments.atomic import atomic_write_text
from fenceless.experiments.cli.options import cell_option, prepare_out_dir
from fenceless.experiments.errors import ScenarioError
from fenceless.safety.registry import safeguard_names

QUICK_STEP_M = 0.1
QUICK_HEADINGS = 2


def _table(s: dict[str, Any]) -> str:
    """The summary's headline figures as a short text table."""
    region = s["region"]
    standable = region["standable_area_m2"]
    rows = [
        [label, s["area_m2"][key], 100.0 * s["area_m2"][key] / standable if standable else 0.0]
        for label, key in (("0 (blind)", "0"), ("1", "1"), ("≥ 2", "2+"))
    ]
    rows.append(["body does not fit", region["not_standable_area_m2"], None])
    lines = [
        f"coverage of {s['safeguard']!r} ({s['layout']} layout; sensors: "
        f"{', '.join(s['sensors']) or 'none'}), {s['grid_step_m']} m grid, "
        f"{s['headings']} headings; region r = {region['radius_m']:.2f} m around J1",
        tabulate(rows, headers=["seen by", "area m²", "% of standable"], floatfmt=".2f"),
    ]
    if s["sensors"]:
        per = [[n, a["every_heading"], a["some_heading"]] for n, a in s["sensor_area_m2"].items()]
        lines.append(
            tabulate(
                per, headers=["sensor", "sees m² (every heading)", "(some heading)"], floatfmt=".2f"
            )
        )
    regions = [
        [
            r["area_m2"],
            f"({r['centroid_m'][0]:+.2f}, {r['centroid_m'][1]:+.2f})",
            r["nearest_to_axis_m"],
        ]
        for r in s["blind_regions"][:8]
    ]
    if regions:
        lines.append(
            tabulate(
                regions,
                headers=["blind region m²", "centroid [m]", "nearest to J1 [m]"],
                floatfmt=".2f",
            )
        )
    if s["note"]:
        lines.append(s["note"])
    lines.append(f"{s['placements']} placements sensed in {s['runtime_s']:.1f} s")
    return "\n\n".join(lines)


@click.command("coverage")
@click.option(
    "--safeguard",
    default="zones",
    show_default=True,
    help=f"The safeguard whose sensors to map ({', '.join(safeguard_names())}).",
)
@click.option(
    "--scenario",
    default=None,
    help="Built-in scenario name or .toml file whose sensor layout to use (default: the "
    "default layout).",
)
@click.option(
    "--layout",
    default=None,
    help="A named sensor layout of the cell instead of a scenario's (the built-in cells: "
    f"{', '.join(sorted(LAYOUTS))}).",
)
@cell_option()
@click.option("--step", type=float, default=None, help="Grid step [m] (default 0.05; quick 0.1).")
@click.option("--headings", type=int, default=None, help="Body headings per cell (default 4).")
@click.option("--quick", is_flag=True, help="A coarse map: 0.1 m grid, 2 headings.")
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    default=None,
    help="Folder for coverage_<safeguard>.png and .json (default runs/coverage-<layout>).",
)
def coverage_command(
    safeguard: str,
    scenario: str | None,
    layout: str | None,
    cell: str | None,
    step: float | None,
    headings: int | None,
    quick: bool,
    out: Path | None,
) -> None:
    """Map which of a safeguard's sensors see a worker standing at each floor cell."""
    from fenceless.cell.sim.world import quiet_stdout
    from fenceless.experiments.coverage.maps import (
        CoverageConfig,
        compute_coverage,
        coverage_summary,
    )
    from fenceless.experiments.coverage.plot import plot_coverage
    from fenceless.experiments.scenarios.scenario import load_scenario

    if scenario is not None and layout is not None:
        raise ScenarioError("give --scenario or --layout, not both")
    sc = load_scenario(scenario or "default", cell)
    layouts = sc.cell.layouts
    if layout is not None and layout not in layouts:
        raise ScenarioError(
            f"--layout {layout!r}: unknown in cell {sc.cell.name!r}; valid choices: "
            f"{sorted(layouts)}"
        )
    config = CoverageConfig(
        safeguard=safeguard,
        cell=sc.cell,
        layout=layouts[layout] if layout is not None else sc.layout,
        step_m=step if step is not None else (QUICK_STEP_M if quick else 0.05),
        headings=headings if headings is not None else (QUICK_HEADINGS if quick else 4),
        cycle_time_s=1.0 / sc.safety_hz,
        velocity_scale=sc.program_speed,
    )
    name = config.layout.name if sc.cell.is_default else f"{sc.cell.name}-{config.layout.name}"
    out_dir = out if out is not None else Path("runs") / f"coverage-{name}"
    prepare_out_dir(out_dir)
    with quiet_stdout():
        m = compute_coverage(config)
        summary = coverage_summary(m)
        out_dir.mkdir(parents=True, exist_ok=True)
        png = plot_coverage(m, summary, out_dir / f"coverage_{safeguard}.png")
    path = out_dir / f"coverage_{safeguard}.json"
    atomic_write_text(path, json.dumps(summary, indent=1) + "\n")
    click.echo(_table(summary))
    click.echo(f"wrote {png} and {path}", err=True)
