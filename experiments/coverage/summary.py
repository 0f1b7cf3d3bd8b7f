"""What a coverage map says, as plain JSON-able values (``coverage_<safeguard>.json``).

:func:`coverage_summary` turns a :class:`~fenceless.experiments.coverage.maps.CoverageMap` into
the areas seen by 0, 1 and 2+ sensors, the blind area inside every field of the layout's
safeguards, the blind point nearest to J1 with a heading at which it is blind, the per-cell
counts at the worst heading, the rangers' echo masking and the blind regions' outlines.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from fenceless.experiments.coverage.maps import CoverageMap
from fenceless.experiments.coverage.probe import STAND_TOL_M
from fenceless.experiments.coverage.regions import blind_regions

MOVING_ARM_NOTE = (
    "the map leaves the moving arm's links out (the fixtures, the pedestal and the base are "
    "in): where the arm shadows a beam depends on its pose; in an episode the sensors see the "
    "arm where it is and the safeguards remove its echoes (docs/cell.md)"
)


def _areas(counts: np.ndarray, where: np.ndarray, cell_area: float) -> dict[str, float]:
    """Area [m^2] of the cells in ``where`` seen by 0, 1 and >= 2 sensors."""
    return {
        "0": round(float((where & (counts == 0)).sum()) * cell_area, 6),
        "1": round(float((where & (counts == 1)).sum()) * cell_area, 6),
        "2+": round(float((where & (counts >= 2)).sum()) * cell_area, 6),
    }


def blind_in_fields(m: CoverageMap, blind: np.ndarray) -> dict[str, float]:
    """Blind area [m^2] inside each field of the layout's safeguards (``blind``: bool (ny, nx),
    standable region cells seen by none)."""
    cell_area = m.config.step_m**2
    return {
        f.name: round(float((blind & m.within(f.radius_m)).sum()) * cell_area, 6) for f in m.fields
    }


def nearest_blind(m: CoverageMap, counts_by_heading: np.ndarray) -> dict[str, Any] | None:
    """The blind cell nearest to J1 (``counts_by_heading``: (headings, ny, nx), -1 where the
    body does not fit), with the headings at which it is blind; None when none is."""
    blind_h = (counts_by_heading == 0) & (m.in_region & m.standable)[None]
    blind = blind_h.any(axis=0)
    if not blind.any():
        return None
    X, Y = np.meshgrid(m.x_m, m.y_m)
    cx, cy = m.region_center_m
    d = np.where(blind, np.hypot(X - cx, Y - cy), np.inf)
    j, i = np.unravel_index(int(np.argmin(d)), d.shape)
    n_h = m.config.headings
    at = [round(360.0 * k / n_h, 6) for k in np.flatnonzero(blind_h[:, j, i])]
    return {
        "xy_m": [round(float(m.x_m[i]), 6), round(float(m.y_m[j]), 6)],
        "distance_to_j1_m": round(float(d[j, i]), 4),
        "heading_deg": at[0],
        "blind_headings_deg": at,
    }


def _cells(m: CoverageMap) -> dict[str, Any]:
    """The grid's per-cell count at the worst heading and that heading (None outside the map;
    count -1: the body does not fit)."""
    n_h = m.config.headings
    count = np.where(m.mapped, m.count_min, -2)
    heading = np.where(m.standable, 360.0 * m.worst_heading / n_h, np.nan)
    return {
        "x0_m": round(float(m.x_m[0]), 6),
        "y0_m": round(float(m.y_m[0]), 6),
        "step_m": m.config.step_m,
        "nx": int(m.x_m.size),
        "ny": int(m.y_m.size),
        "count_worst_heading": [[None if v == -2 else int(v) for v in row] for row in count],
        "worst_heading_deg": [
            [None if not math.isfinite(v) else round(float(v), 4) for v in row] for row in heading
        ],
    }


def _layer(m: CoverageMap, i: int, ok: np.ndarray) -> dict[str, Any]:
    """Layer ``i``'s own areas, blind area per field and nearest blind point."""
    mask = m.layer_masks[i]
    blind = ok & (m.layer_count_min[i] == 0)
    cell_area = m.config.step_m**2
    return {
        "sensors": [s for s, used in zip(m.sensor_names, mask, strict=True) if used],
        "area_m2": _areas(m.layer_count_min[i], ok, cell_area),
        "blind_m2": round(float(blind.sum()) * cell_area, 6),
        "blind_in_protective_field_m2": blind_in_fields(m, blind),
        "nearest_blind": nearest_blind(m, m.layer_counts_by_heading[i]),
    }


def coverage_summary(m: CoverageMap) -> dict[str, Any]:
    """The map as plain JSON-able values: ``safeguard``, ``layout``, ``sensors``, ``layers``
    (per layer its sensors, areas, blind area, blind area per field and nearest blind point),
    ``sensor_layout``, ``grid_step_m``, ``headings``, ``headings_deg``, ``distinct_headings``,
    ``region`` (centre, radius, areas), ``protective_fields`` (the layout's safeguards' fields,
    :mod:`fenceless.experiments.coverage.fields`), ``fields_not_applicable``, ``area_m2``
    {``0``, ``1``, ``2+``} over the region's standable cells, ``blind_m2`` (= ``area_m2["0"]``),
    ``blind_in_protective_field_m2`` (per field), ``nearest_blind`` (the blind cell nearest to
    J1, a heading at which it is blind and all such headings; None: none), ``echo_masking``
    (per nearest-echo sensor: fixture echo, margin, ``mask_distance_m``, ``masked_by``),
    ``sensor_area_m2``, ``seen_fraction``, ``blind_cells`` ([x, y] [m] of the standable region
    cells no sensor sees at some heading), ``blind_regions``
    (:func:`fenceless.experiments.coverage.regions.blind_regions`), ``cells`` (per cell the
    number of sensors at the worst heading, and that heading), ``method``, ``note``,
    ``runtime_s``, ``placements``. Areas in m^2, lengths in m."""
    step = m.config.step_m
    cell_area = step * step
    region = m.in_region
    ok = region & m.standable
    X, Y = np.meshgrid(m.x_m, m.y_m)
    blind = ok & (m.count_min == 0)
    note = MOVING_ARM_NOTE
    if not m.sensor_names:
        note = f"safeguard {m.config.safeguard!r} reads no sensors: nobody is ever seen; {note}"
    return {
        "safeguard": m.config.safeguard,
        "layout": m.config.layout.name,
        "sensors": list(m.sensor_names),
        "layers": {name: _layer(m, i, ok) for i, name in enumerate(m.layer_names)},
        "sensor_layout": [dict(d) for d in m.sensor_layout],
        "grid_step_m": step,
        "headings": m.config.headings,
        "headings_deg": [round(360.0 * k / m.config.headings, 6) for k in range(m.config.headings)],
        "distinct_headings": m.distinct_headings,
        "region": {
            "center_m": list(m.region_center_m),
            "radius_m": round(m.region_radius_m, 6),
            "envelope_radius_m": round(m.envelope_radius_m, 6),
            "margin_m": m.config.region_margin_m,
            "area_m2": round(float(region.sum()) * cell_area, 6),
            "standable_area_m2": round(float(ok.sum()) * cell_area, 6),
            "not_standable_area_m2": round(float((region & ~m.standable).sum()) * cell_area, 6),
        },
        "protective_fields": [f.as_dict() for f in m.fields],
        "fields_not_applicable": dict(m.fields_refused),
        "area_m2": _areas(m.count_min, ok, cell_area),
        "blind_m2": round(float(blind.sum()) * cell_area, 6),
        "blind_in_protective_field_m2": blind_in_fields(m, blind),
        "nearest_blind": nearest_blind(m, m.counts_by_heading),
        "echo_masking": {k: dict(v) for k, v in m.echo_masking.items()},
        "sensor_area_m2": {
            name: {
                "every_heading": round(float((ok & m.sensor_seen[i]).sum()) * cell_area, 6),
                "some_heading": round(float((ok & m.sensor_seen_any[i]).sum()) * cell_area, 6),
            }
            for i, name in enumerate(m.sensor_names)
        },
        "seen_fraction": {
            "mean": round(float(np.nanmean(np.where(ok, m.seen_fraction, np.nan))), 6)
            if ok.any()
            else None,
            "area_m2_seen_at_every_heading": round(
                float((ok & (m.seen_fraction == 1.0)).sum()) * cell_area, 6
            ),
            "area_m2_seen_at_some_heading_only": round(
                float((ok & (m.seen_fraction > 0.0) & (m.seen_fraction < 1.0)).sum()) * cell_area,
                6,
            ),
        },
        "blind_cells": [
            [round(float(x), 6), round(float(y), 6)]
            for x, y in zip(X[blind], Y[blind], strict=True)
        ],
        "blind_regions": blind_regions(blind, m.x_m, m.y_m, m.seen_fraction),
        "cells": _cells(m),
        "method": {
            "seen": "a sensor sees the worker when the safeguard's own foreground filter returns "
            "at least one foreground ray or echo of it (noise-free sensors; reference = the "
            "empty cell with the fixtures and the robot's pedestal and base: first-echo masking "
            "in place)",
            "count": "minimum over the standable headings: a cell is seen only if it is seen at "
            "every heading at which the body fits",
            "standable": "no static obstacle (fixtures but the floor; pedestal and robot base) "
            f"penetrated deeper than {STAND_TOL_M} m in PyBullet getClosestPoints, in some heading",
            "body": "the worker URDF standing, arms hanging",
            "region": "disc around J1 out to the largest field of the layout's safeguards "
            f"(at least the envelope) + {m.config.region_margin_m:g} m",
        },
        "note": note,
        "runtime_s": round(m.runtime_s, 3),
        "placements": m.placements,
    }
