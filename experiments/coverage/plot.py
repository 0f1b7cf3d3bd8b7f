"""The top view of a coverage map (:mod:`fenceless.experiments.coverage.maps`) as a PNG (matplotlib,
Agg).

What is drawn: per grid cell, how many of the safeguard's sensors see a worker standing there
(the minimum over the headings: red 0, amber 1, green 2 or more; grey: the body does not fit),
strong inside the area region and pale in the ring around it; the static obstacles (fixtures,
pedestal, sensor posts) as dark boxes; the arm's sweep over one program cycle (hatched) and its
envelope circle; the safeguard's own fields (protective dash-dotted, predictive's monitored
distance dotted); each sensor's pose and field of view
(a scanner's wedge, with dots where its beams meet the fixtures; a nearest-echo ranger's wedge
ends at its nearest fixture echo, beyond which it cannot see anybody); the outlines of the blind
regions, the larger ones labelled with their areas.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from fenceless.experiments.coverage.maps import CoverageMap

COLOURS = ("#9e9e9e", "#d62728", "#ffbf00", "#2ca02c")
"""Cell colours: not standable, seen by 0, 1, >= 2 sensors."""

_SCANNER_SYMBOL_M = 0.2
_LABELLED_REGIONS = 4


def plot_coverage(m: CoverageMap, summary: dict[str, Any], out: Path) -> Path:
    """Write the top view of ``m`` (with its ``summary`` from
    :func:`fenceless.experiments.coverage.maps.coverage_summary`) to ``out``; returns ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Circle, Patch, Polygon, Rectangle, Wedge

    step = m.config.step_m
    X, Y = np.meshgrid(m.x_m, m.y_m)
    cat = np.where(m.standable, 1 + np.minimum(m.count_min, 2), 0).astype(float)
    cat[~m.mapped] = np.nan
    alpha = np.where(m.in_region, 0.85, 0.35)
    half = step / 2.0
    extent = (m.x_m[0] - half, m.x_m[-1] + half, m.y_m[0] - half, m.y_m[-1] + half)
    reach = max(
        [abs(v) for v in extent]
        + [float(np.hypot(*d["position_m"][:2])) + 0.25 for d in m.sensor_layout]
    )

    fig, ax = plt.subplots(figsize=(9, 8.5))
    ax.imshow(
        cat,
        origin="lower",
        extent=extent,
        cmap=ListedColormap(COLOURS),
        vmin=-0.5,
        vmax=3.5,
        alpha=alpha,
        interpolation="nearest",
    )
    for x0, y0, x1, y1 in m.obstacles_xy:
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fc="#404040", ec="black", lw=0.6))
    if m.arm_swept.any():
        ax.contourf(
            X, Y, m.arm_swept.astype(float), levels=[0.5, 1.5], colors="none", hatches=["////"]
        )
        ax.contour(X, Y, m.arm_swept.astype(float), levels=[0.5], colors="#1f4e9a", linewidths=1)
    cx, cy = m.region_center_m
    ax.add_patch(Circle((cx, cy), m.envelope_radius_m, fill=False, ls=":", ec="#1f4e9a", lw=1.2))
    ax.add_patch(Circle((cx, cy), m.region_radius_m, fill=False, ls="--", ec="black", lw=1.2))
    own = [f for f in m.fields if f.safeguard == m.config.safeguard]
    for f in own:
        style = "-." if f.protective else ":"
        ax.add_patch(Circle((cx, cy), f.radius_m, fill=False, ls=style, ec="#b35900", lw=1.2))
    for d in m.sensor_layout:
        name = str(d["name"])
        _draw_sensor(ax, d, m.background_m[name], m.ray_azimuths_rad[name], reach, Wedge, Polygon)
    _draw_blind_regions(ax, summary["blind_regions"], Polygon)
    handles = _legend(m, summary["area_m2"], own, Patch)
    ax.legend(handles=handles, loc="upper left", fontsize=7.5, framealpha=0.9)
    title = (
        f"{m.config.safeguard} ({m.config.layout.name} layout): sensors that see a standing "
        f"worker\nminimum over {m.config.headings} headings, {step * 100:.0f} cm grid; areas "
        f"within r = {m.region_radius_m:.2f} m (largest field + {m.config.region_margin_m:g} m)"
    )
    if not m.sensor_names:
        title += f"\n{m.config.safeguard!r} reads no sensors: nobody is ever seen"
    ax.set_title(title, fontsize=10)
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-reach, reach)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m] (toward the table)")
    ax.set_ylabel("y [m]")
    ax.grid(True, lw=0.3, alpha=0.5)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _draw_blind_regions(ax: Any, regions: list[dict[str, Any]], Polygon: Any) -> None:
    """Outline each blind region; label the largest with their areas."""
    for k, region in enumerate(regions):
        ax.add_patch(Polygon(region["outline_m"], closed=True, fill=False, ec="#7f0000", lw=1.6))
        if k < _LABELLED_REGIONS:
            x, y = region["centroid_m"]
            ax.annotate(
                f"{region['area_m2']:.2f} m²",
                (x, y),
                fontsize=8,
                color="#7f0000",
                ha="center",
                va="center",
                bbox={"fc": "white", "ec": "none", "alpha": 0.7, "pad": 1},
            )


def _legend(m: CoverageMap, areas: dict[str, float], own: list[Any], Patch: Any) -> list[Any]:
    """The legend's entries: the categories with their areas, the drawn outlines, the fields."""
    return [
        Patch(fc=COLOURS[1], label=f"seen by 0 sensors: {areas['0']:.2f} m²"),
        Patch(fc=COLOURS[2], label=f"seen by 1 sensor: {areas['1']:.2f} m²"),
        Patch(fc=COLOURS[3], label=f"seen by ≥ 2 sensors: {areas['2+']:.2f} m²"),
        Patch(fc=COLOURS[0], label="body does not fit"),
        Patch(fc="#404040", label="fixtures, pedestal, posts"),
        Patch(fc="none", ec="#1f4e9a", hatch="////", label="arm's sweep (one cycle)"),
        Patch(fc="none", ec="black", ls="--", label=f"region r = {m.region_radius_m:.2f} m"),
        *(
            Patch(
                fc="none",
                ec="#b35900",
                ls="-." if f.protective else ":",
                label=f"{f.name}: r = {f.radius_m:.2f} m",
            )
            for f in own
        ),
        Patch(fc="none", ec="#7f0000", lw=1.6, label="blind regions"),
    ]


def _draw_sensor(
    ax: Any,
    d: Any,
    background: np.ndarray,
    azimuths: np.ndarray,
    reach: float,
    wedge: Any,
    polygon: Any,
) -> None:
    """One sensor: its field of view (a scanner's wedge and the fixture echoes of its rays at
    ``azimuths`` [rad]; a ranger's wedge to its nearest echo) and a marker with its name."""
    x, y = float(d["position_m"][0]), float(d["position_m"][1])
    yaw, fov = float(d["yaw_deg"]), float(d["fov_deg"])
    colour = "#5a2d82" if d["kind"] == "scanner" else "#0b6e6e"
    if d["nearest_echo"]:
        echo = float(background[0]) if np.isfinite(background[0]) else float(d["max_range_m"])
        radius = min(echo, 2 * reach)
        fill = {"fc": colour, "alpha": 0.06, "ec": "none"}
        ax.add_patch(wedge((x, y), radius, yaw - fov / 2, yaw + fov / 2, **fill))
    else:
        echo_ok = np.isfinite(background) & (background <= 2 * reach)
        ex = x + background[echo_ok] * np.cos(azimuths[echo_ok])
        ey = y + background[echo_ok] * np.sin(azimuths[echo_ok])
        ax.plot(ex, ey, ls="none", marker=".", ms=1.5, color=colour, alpha=0.7)
        radius = _SCANNER_SYMBOL_M
    outline = {"fill": False, "ec": colour, "lw": 0.8, "alpha": 0.8}
    ax.add_patch(wedge((x, y), radius, yaw - fov / 2, yaw + fov / 2, **outline))
    ax.plot([x], [y], marker=(3, 0, yaw - 90), ms=8, color=colour, mec="black", mew=0.5)
    out = math.hypot(x, y)
    u = (x / out, y / out) if out > 1e-9 else (1.0, 0.0)
    ax.annotate(
        str(d["name"]),
        (x + 0.14 * u[0], y + 0.14 * u[1]),
        fontsize=7,
        color=colour,
        ha="center",
        va="center",
    )
