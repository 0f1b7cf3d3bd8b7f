"""An episode's ``summary.json``: what ran, what the recorder and ground truth measured, how the
cell and the safeguard were set up (:func:`episode_summary`); :data:`SUMMARY_KEYS` are the keys
every summary has (the public interface)."""

from __future__ import annotations

import dataclasses
import math
import platform
from importlib import metadata
from typing import TYPE_CHECKING, Any

from fenceless.experiments.episode.config import EpisodeConfig
from fenceless.experiments.episode.recorder import Recorder

if TYPE_CHECKING:
    from fenceless.cell.cell import Cell

SUMMARY_KEYS = (
    "scenario",
    "cell",
    "safeguard",
    "seed",
    "duration_s",
    "wall_time_s",
    "cycles_completed",
    "productivity_index",
    "nominal_productivity_index",
    "contacts",
    "contacts_moving",
    "contacts_over_body_limit",
    "min_separation_m",
    "time_stopped_s",
    "protective_stops",
)
"""The keys every ``summary.json`` has (the public interface; the summary holds more)."""


def _version(pkg: str) -> str:
    try:
        return metadata.version(pkg)
    except metadata.PackageNotFoundError:
        return "unknown"


def episode_summary(
    cfg: EpisodeConfig,
    seed: int,
    cell: Cell,
    recorder: Recorder,
    settings: dict[str, object],
    n_steps: int,
    dt: float,
    step_time: float,
) -> dict[str, Any]:
    """The summary of an episode of ``cfg`` run with ``seed`` for ``n_steps`` physics steps of
    ``dt`` [s] (``step_time`` [s]: the loop's wall time; ``wall_time_s`` is the caller's)."""
    sc = cfg.scenario
    stopping = cell.stopping
    metrics = recorder.metrics(cell.nominal_productivity(n_steps * dt))
    truth = cell.truth.summary()
    return {
        "scenario": sc.name,
        "cell": sc.cell.name,
        "cell_source": sc.cell.describe()["source"],
        "safeguard": cfg.safeguard,
        "seed": seed,
        "duration_s": round(n_steps * dt, 9),
        "wall_time_s": None,  # filled by the caller
        "cycles_completed": cell.path.cycle_index(cell.timer.state[0]),
        "productivity_index": metrics.pop("productivity_index"),
        "nominal_productivity_index": metrics.pop("nominal_productivity_index"),
        "productivity_ratio": metrics.pop("productivity_ratio"),
        **truth,
        **metrics,
        "oracle": cfg.oracle,
        "monitor_only": cfg.monitor_only,
        "worker_model": "csv" if cfg.worker_csv else sc.worker.model,
        "worker_models": [
            "csv" if cfg.worker_csv and k == 0 else w.model for k, w in enumerate(sc.workers)
        ],
        "worker_csv": str(cfg.worker_csv) if cfg.worker_csv else None,
        "reaches": sum(len(p.reaches.reaches) for p in cell.people),
        "layout": sc.layout.name,
        "sensors": [s.name for s in cell.sensor_specs],
        "sensors_simulated": [s.name for s in cell.active_sensors],
        "sensor_layout": cell.sensor_layout(),
        "program_speed": sc.program_speed,
        "resets_s": list(sc.resets),
        "faults": [
            {
                k: v
                for k, v in dataclasses.asdict(f).items()
                if v is not None and not (isinstance(v, float) and math.isinf(v))
            }
            for f in (*sc.faults, *cfg.faults)
        ],
        "path_cycle_s": round(cell.path.duration, 6),
        "safeguard_settings": settings,
        "stopping": stopping.summary(),
        "rates_hz": {"physics": sc.physics_hz, "safety": sc.safety_hz, "trace": sc.trace_hz},
        "steps": n_steps,
        "cost_per_step_us": round(1e6 * step_time / n_steps, 3),
        "versions": {
            "fenceless": _version("fenceless"),
            "pybullet": _version("pybullet"),
            "pin": _version("pin"),
            "ruckig": _version("ruckig"),
            "numpy": _version("numpy"),
            "python": platform.python_version(),
        },
    }
