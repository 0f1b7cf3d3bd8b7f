"""Sensor coverage maps: which of a safeguard's sensors see a worker standing where.

Public API: :class:`~fenceless.experiments.coverage.maps.CoverageConfig`,
:func:`~fenceless.experiments.coverage.maps.compute_coverage` (a
:class:`~fenceless.experiments.coverage.maps.CoverageMap`),
:func:`~fenceless.experiments.coverage.summary.coverage_summary` (its JSON),
:func:`~fenceless.experiments.coverage.plot.plot_coverage` (its PNG),
:func:`~fenceless.experiments.coverage.detection.detection_rates` (detection rates per sensor
and distance band in the real cell, with its
:class:`~fenceless.experiments.coverage.detection.DetectionConfig`); who sees one placement is
:class:`~fenceless.experiments.coverage.probe.CoverageProbe` (its batch fast path
:mod:`~fenceless.experiments.coverage.sight`, standability
:mod:`~fenceless.experiments.coverage.standing`), the fields a map must see into
:mod:`~fenceless.experiments.coverage.fields`, the blind regions
:mod:`~fenceless.experiments.coverage.regions`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from fenceless._lazy import lazy_exports

if TYPE_CHECKING:
    from fenceless.experiments.coverage.detection import DetectionConfig, detection_rates
    from fenceless.experiments.coverage.maps import CoverageConfig, CoverageMap, compute_coverage
    from fenceless.experiments.coverage.plot import plot_coverage
    from fenceless.experiments.coverage.probe import CoverageProbe
    from fenceless.experiments.coverage.summary import coverage_summary

__all__ = [
    "CoverageConfig",
    "CoverageMap",
    "CoverageProbe",
    "DetectionConfig",
    "compute_coverage",
    "coverage_summary",
    "detection_rates",
    "plot_coverage",
]
__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "CoverageConfig": "fenceless.experiments.coverage.maps",
        "CoverageMap": "fenceless.experiments.coverage.maps",
        "CoverageProbe": "fenceless.experiments.coverage.probe",
        "DetectionConfig": "fenceless.experiments.coverage.detection",
        "compute_coverage": "fenceless.experiments.coverage.maps",
        "coverage_summary": "fenceless.experiments.coverage.summary",
        "detection_rates": "fenceless.experiments.coverage.detection",
        "plot_coverage": "fenceless.experiments.coverage.plot",
    },
)
