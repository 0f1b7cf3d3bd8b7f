"""The bench's scaling episodes: N people turned about the base, N sensors on a ring."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fenceless.cell import Cell
from fenceless.cell.config import CellConfig
from fenceless.experiments.bench.scaling import (
    MIN_TARGET_GAP_M,
    growth,
    with_sensors,
    with_workers,
)
from fenceless.experiments.episode import EpisodeConfig, run_episode
from fenceless.experiments.scenarios.scenario import load_scenario


@pytest.mark.parametrize("n", [1, 2, 4, 8])
def test_n_workers_walk_the_first_ones_distance_profile_from_n_sides(n: int) -> None:
    """Each copy starts as far from the robot's base as the first worker, at its own angle
    (360°/n apart); the targets stay at least the gap apart; the scenario's other fields are
    kept."""
    sc = load_scenario("default")
    got = with_workers(sc, n)
    assert len(got.workers) == n and got.duration_s == sc.duration_s
    first = np.array(sc.workers[0].params["start"])
    starts = np.array([w.params["start"] for w in got.workers])
    targets = np.array([w.params["target"] for w in got.workers])
    assert np.allclose(np.linalg.norm(starts, axis=1), np.linalg.norm(first))
    angles = np.sort(np.mod(np.arctan2(starts[:, 1], starts[:, 0]), 2 * math.pi))
    if n > 1:
        assert np.allclose(np.diff(angles), 2 * math.pi / n)
        gaps = np.linalg.norm(targets[:, None] - targets[None], axis=2)[~np.eye(n, dtype=bool)]
        assert gaps.min() >= MIN_TARGET_GAP_M - 1e-9
    assert np.allclose(starts[0], first)


@pytest.mark.parametrize("n", [8, 16, 32])
def test_n_sensors_are_built_in_the_cell(n: int) -> None:
    """The layout has the cell's eight rangers and rangers on the ring up to n, all built."""
    sc = with_sensors(load_scenario("default"), n)
    with Cell(CellConfig(layout=sc.layout, cell=sc.cell)) as cell:
        names = [s.name for s in cell.sensor_specs]
    assert len(names) == n
    assert sum(name.startswith("ring_us_") for name in names) == n - 8


def test_eight_workers_pass_the_people_checks_and_run_an_episode() -> None:
    """The 8-worker scenario (no overlapping starts) runs; its summary names 8 workers."""
    sc = with_workers(load_scenario("default"), 8)
    summary = run_episode(
        EpisodeConfig(scenario=sc, safeguard="predictive", duration_s=0.2, trace=False)
    )
    assert summary["steps"] == 200
    assert len(summary["worker_models"]) == 8


def test_growth_is_one_for_a_linear_cost_and_zero_for_a_flat_one() -> None:
    """growth(): (c(n)/c(n0) - 1) / (n/n0 - 1), the largest over the counts."""
    assert growth({"1": 10.0, "2": 20.0, "4": 40.0}) == pytest.approx(1.0)
    assert growth({"8": 5.0, "16": 5.0}) == pytest.approx(0.0)
    assert growth({"1": 10.0, "2": 12.0, "8": 80.0}) == pytest.approx(1.0)
