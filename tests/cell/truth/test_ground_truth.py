"""The fast ground truth (broad phase, skipped steps, exact distances from the URDF primitives)
scores episodes as the exhaustive reference does (``CellConfig(exhaustive_truth=True)``: every
step asks PyBullet for contacts and closest points).

Separations differ by PyBullet's collision margins (up to 1.3 mm measured, hence
``SEPARATION_TOL_M``); contacts, moving contacts and productivity are identical.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

import fenceless.experiments.episode.episode as episode
from fenceless.cell import Cell, CellConfig
from fenceless.cell.people.motion import ScriptedWaypoints
from fenceless.cell.people.worker import Worker
from fenceless.experiments.episode import EpisodeConfig, run_episode
from fenceless.experiments.scenarios.scenario import BUILTIN, load_scenario

SEPARATION_TOL_M = 1.5e-3
"""How far the fast separations may be from PyBullet's [m]."""


def _scores(scenario: str, safeguard: str, duration_s: float, exhaustive: bool, monkeypatch):
    """The scored summary keys of one episode, with the exhaustive ground truth or the fast one
    (``run_episode`` takes no cell options: its ``CellConfig`` is patched)."""
    with monkeypatch.context() as m:
        if exhaustive:
            m.setattr(episode, "CellConfig", functools.partial(CellConfig, exhaustive_truth=True))
        cfg = EpisodeConfig(load_scenario(scenario), safeguard, duration_s, seed=1, trace=False)
        s = run_episode(cfg)
    keys = ("contacts", "contacts_moving", "productivity_index")
    return {k: s[k] for k in keys}, (s["min_separation_m"], s["min_separation_moving_m"])


def _compare(scenario: str, safeguard: str, duration_s: float, monkeypatch) -> tuple:
    fast, fast_sep = _scores(scenario, safeguard, duration_s, False, monkeypatch)
    ref, ref_sep = _scores(scenario, safeguard, duration_s, True, monkeypatch)
    assert fast == ref
    for a, b in zip(fast_sep, ref_sep, strict=True):
        assert (a is None) == (b is None)
        if a is not None:
            assert a == pytest.approx(b, abs=SEPARATION_TOL_M)
    return fast, fast_sep


def _two_workers_run(exhaustive: bool) -> tuple[list[dict], list[tuple[float, float]]]:
    """1.2 s of a cell at full speed (chunks of 10 steps, every other one asking for exact
    last values) with two workers: the first stays 15 m away (beyond the 10 m the ground truth
    measures, so the reference's queries of it cost nothing), the second walks into the arm's
    sweep and is hit (1.07 s); the contact events and the running minima after each chunk."""
    far = ScriptedWaypoints(np.array([[11.0, 11.0], [11.0, 10.5]]), np.array([0.5]))
    walk = ScriptedWaypoints(np.array([[1.0, 1.6], [0.15, 0.62]]), np.array([1.2]))
    config = CellConfig(exhaustive_truth=exhaustive)
    minima = []
    with Cell(config, rng=np.random.default_rng(3), workers=[Worker(far), Worker(walk)]) as c:
        c.use_sensors(())
        for k in range(120):
            c.advance(1.0, 10, exact_last=k % 2 == 1)
            minima.append((c.truth.min_separation, c.truth.min_separation_moving))
        return [e.as_dict() for e in c.truth.events], minima


@pytest.mark.integration
def test_fast_ground_truth_follows_the_exhaustive_running_minima_over_every_worker() -> None:
    """Two workers, the second one hit by the moving arm: the same contact events, and after
    every chunk both running minima within 1.5 mm of the exhaustive reference's (the fast path
    takes the nearest of all workers, not only the first)."""
    events, minima = _two_workers_run(False)
    ref_events, ref_minima = _two_workers_run(True)
    assert events == ref_events
    assert [e["worker"] for e in events] == [1] and events[0]["moving"]
    np.testing.assert_allclose(minima, ref_minima, rtol=0.0, atol=SEPARATION_TOL_M)
    assert minima[0][0] < 1.5  # the second worker sets the minimum from the start


@pytest.mark.integration
@pytest.mark.parametrize(
    ("scenario", "safeguard", "duration_s", "contacts_moving"),
    [
        # the stopped arm is touched at 4.1 s (under ssm no longer: the body now turns at a
        # bounded rate and stands facing differently, so zones holds the case)
        ("default", "zones", 4.5, 0),
        ("reach_in", "none", 6.5, 1),  # the moving arm hits the reaching hand at 6.4 s
        ("two_workers", "zones", 4.5, 0),  # two bodies; the stopped arm is touched at 4.1 s
    ],
)
def test_fast_ground_truth_scores_short_episodes_as_the_exhaustive_reference(
    scenario: str, safeguard: str, duration_s: float, contacts_moving: int, monkeypatch
) -> None:
    """Contacts, moving contacts and productivity identical, both minimum separations within
    1.5 mm, on short episodes that reach a contact (one of them moving, one with a reach)."""
    fast, (sep, sep_moving) = _compare(scenario, safeguard, duration_s, monkeypatch)
    assert fast["contacts"] >= 1 and sep == 0.0
    assert fast["contacts_moving"] == contacts_moving
    assert sep_moving is not None and (sep_moving == 0.0) == bool(contacts_moving)


@pytest.mark.integration
def test_a_cell_nobody_comes_near_reports_the_capped_minima_like_the_reference() -> None:
    """Nobody in the cell for 0.3 s: the fast ground truth's summary gives the same contacts and
    minimum separations (capped at max_distance, 10 m) as the exhaustive reference."""
    out = []
    for exhaustive in (False, True):
        with Cell(CellConfig(exhaustive_truth=exhaustive), rng=np.random.default_rng(0)) as c:
            c.use_sensors(())
            for _ in range(30):
                c.advance(1.0, 10)
            s = c.truth.summary()
            out.append((s["contacts"], s["min_separation_m"], s["min_separation_moving_m"]))
    assert out[1] == (0, 10.0, 10.0)  # the reference: the 10 m cap
    assert out[0] == out[1]


@pytest.mark.slow
@pytest.mark.integration
@pytest.mark.parametrize("safeguard", ["none", "zones", "ssm", "predictive"])
@pytest.mark.parametrize(
    "scenario",
    sorted(BUILTIN),
)
def test_fast_ground_truth_scores_every_library_scenario_as_the_exhaustive_reference(
    scenario: str, safeguard: str, monkeypatch
) -> None:
    """Every library scenario under every kind of safeguard for 20 s: contacts, moving contacts
    and productivity identical, minimum separations within 1.5 mm."""
    _compare(scenario, safeguard, 20.0, monkeypatch)
