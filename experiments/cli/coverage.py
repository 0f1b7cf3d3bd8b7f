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
    lines.append(_fields_table(s))
    echo = [
        [n, e["fixture_echo_m"], e["mask_distance_m"], e["masked_by"]]
        for n, e in s["echo_masking"].items()
    ]
    if echo:
        lines.append(
            tabulate(
                echo,
                headers=["ranger", "fixture echo [m]", "masks a person beyond [m]", "echo from"],
                floatfmt=".3f",
            )
        )
    lines.append(f"note: {s['note']}")
    lines.append(
        f"{s['placements']} placements sensed ({s['distinct_headings']} distinct headings) in "
        f"{s['runtime_s']:.1f} s"
    )
    return "\n\n".join(lines)


def _fields_table(s: dict[str, Any]) -> str:
    """Blind area inside each field of the layout's safeguards, and the nearest blind point."""
    rows = [
        [f["name"], f["radius_m"], s["blind_in_protective_field_m2"][f["name"]]]
        for f in s["protective_fields"]
    ]
    out = tabulate(rows, headers=["field", "radius [m]", "blind inside m²"], floatfmt=".3f")
    nb = s["nearest_blind"]
    if nb is None:
        return out + "\nno blind cell in the region"
    x, y = nb["xy_m"]
    return (
        out + f"\nnearest blind point to J1: ({x:+.2f}, {y:+.2f}), {nb['distance_to_j1_m']:.2f} m,"
        f" blind facing {nb['heading_deg']:g}° ({len(nb['blind_headings_deg'])} of "
        f"{s['headings']} headings)"
    )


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
@click.option(
    "--headings",
    type=int,
    default=None,
    help="Body headings per cell (default 36: 10° apart; quick 2).",
)
@click.option("--quick", is_flag=True, help="A coarse map: 0.1 m grid, 2 headings.")
@click.option(
    "--detection",
    is_flag=True,
    help="Instead of the map: detection rates per sensor and 0.5 m distance band, measured in "
    "the real cell (fixtures, robot, noise); DIR/detection_<safeguard>.json and a table.",
)
@click.option(
    "--per-band",
    type=int,
    default=50,
    show_default=True,
    help="--detection: positions per sensor and band (each at 4 headings).",
)
@click.option("--seed", type=int, default=0, show_default=True, help="--detection: the seed.")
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
    detection: bool,
    per_band: int,
    seed: int,
    out: Path | None,
) -> None:
    """Map which of a safeguard's sensors see a worker standing at each floor cell."""
    from fenceless.cell.sim.world import quiet_stdout
    from fenceless.experiments.coverage.maps import (
        DEFAULT_HEADINGS,
        CoverageConfig,
        compute_coverage,
    )
    from fenceless.experiments.coverage.plot import plot_coverage
    from fenceless.experiments.coverage.summary import coverage_summary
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
        headings=headings
        if headings is not None
        else (QUICK_HEADINGS if quick else DEFAULT_HEADINGS),
        cycle_time_s=1.0 / sc.safety_hz,
        velocity_scale=sc.program_speed,
    )
    name = config.layout.name if sc.cell.is_default else f"{sc.cell.name}-{config.layout.name}"
    out_dir = out if out is not None else Path("runs") / f"coverage-{name}"
    if detection:
        from fenceless.experiments.coverage.detection import DetectionConfig

        dconfig = DetectionConfig(
            safeguard=config.safeguard,
            layout=config.layout,
            positions_per_band=per_band,
            seed=seed,
            cycle_time_s=config.cycle_time_s,
            velocity_scale=config.velocity_scale,
            cell=config.cell,
        )  # validated before the folder is touched
        prepare_out_dir(out_dir)
        _detection(dconfig, out_dir)
        return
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


def _detection(dconfig: Any, out_dir: Path) -> None:
    """``--detection``: measure, write ``detection_<safeguard>.json``, print the table."""
    from fenceless.cell.sim.world import quiet_stdout
    from fenceless.experiments.coverage.detection import detection_rates

    with quiet_stdout():
        rates = detection_rates(dconfig)
        out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"detection_{dconfig.safeguard}.json"
    atomic_write_text(path, json.dumps(rates, indent=1) + "\n")
    click.echo(detection_table(rates))
    click.echo(f"wrote {path}", err=True)


def detection_table(rates: dict[str, Any]) -> str:
    """The detection rates as a text table: a row per sensor, a column per band (percent
    detected, '-' where no placement fits)."""
    width = max(len(v["bands"]) for v in rates["sensors"].values()) if rates["sensors"] else 0
    band = rates["band_m"]
    headers = ["sensor", *(f"{k * band:g}-{(k + 1) * band:g} m" for k in range(width))]
    rows = []
    for name, v in rates["sensors"].items():
        cells = ["-" if b["rate"] is None else f"{100.0 * b['rate']:.0f}" for b in v["bands"]]
        rows.append([name, *cells, *([""] * (width - len(cells)))])
    n = rates["positions_per_band"] * rates["headings_per_position"]
    return "\n".join(
        [
            f"detection rate [%] per distance band from the sensor ({rates['layout']} layout, "
            f"{rates['safeguard']}'s filters; up to {n} placements per band, seed "
            f"{rates['seed']})",
            tabulate(rows, headers=headers, disable_numparse=True),
            f"setting: {rates['setting']}",
        ]
    )
