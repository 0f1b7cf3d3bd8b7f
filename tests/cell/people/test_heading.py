"""The body turns like a person (fenceless.cell.people.heading): a bounded yaw rate, a slow
step back keeps facing, and no fingertip in the library moves faster than the body allows."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fenceless.cell.people.heading import (
    BACKSTEP_MAX_SPEED_MPS,
    MAX_YAW_RATE_DPS,
    heading_step,
)
from fenceless.cell.people.state import PeopleState
from fenceless.cell.people.steps import worker_steps
from fenceless.cell.sim.world import World
from fenceless.experiments.episode.config import EpisodeConfig, episode_workers
from fenceless.experiments.scenarios.scenario import DEFAULT_SET, load_scenario

SAMPLE_EVERY = 10
"""Fingertips are compared every this many physics steps (10 ms at 1 kHz)."""


def test_a_reversal_turns_at_most_the_yaw_rate_bound_per_step():
    """Walking off backward at walking speed turns the body by at most 180 °/s · dt a step."""
    dt = 1e-3
    h = heading_step(0.0, -1.4, 0.0, dt)
    assert abs(h) == pytest.approx(math.radians(MAX_YAW_RATE_DPS) * dt)
    for _ in range(2000):
        h = heading_step(h, -1.4, 0.0, dt)
    assert abs(abs(h) - math.pi) < 1e-9  # turned round within 1 s, then holds


def test_a_slow_step_back_keeps_facing_and_a_side_step_turns():
    """Slower than the back-step bound and > 120° off, the heading holds; 90° off, it turns."""
    slow = 0.5 * BACKSTEP_MAX_SPEED_MPS
    assert heading_step(0.3, -slow * math.cos(0.3), -slow * math.sin(0.3), 0.01) == 0.3
    assert heading_step(0.0, 0.0, slow, 0.01) > 0.0


def test_a_given_facing_wins_over_the_velocity_at_the_same_rate():
    """A track's facing is the target even when walking the other way, reached at the bound."""
    h = heading_step(0.0, 1.0, 0.0, 0.1, facing=math.pi / 2)
    assert h == pytest.approx(math.radians(MAX_YAW_RATE_DPS) * 0.1)
    assert heading_step(1.5, 1.0, 0.0, 0.1, facing=math.pi / 2) == pytest.approx(math.pi / 2)


def _fingertip_excess(name: str) -> tuple[float, float]:
    """The largest fingertip speed over its bound in library scenario ``name`` [m/s], outside
    and inside reaches (bound: body speed + yaw-rate bound x the fingertip's radius from the
    body axis, + the reach's hand speed inside reaches)."""
    sc = load_scenario(name)
    cfg = EpisodeConfig(sc, safeguard="none", trace=False)
    workers = episode_workers(cfg, np.random.SeedSequence(1).spawn(3)[0])
    world = World(time_step=1.0 / sc.physics_hz)
    try:
        people = PeopleState(world, workers, _geometry())
        dt = world.time_step
        ts = np.arange(1, round(sc.duration_s / dt) + 1) * dt

        class _NoRobot:
            def turn_radius(self, free: bool) -> float:
                return 0.0

        st = worker_steps(people, ts, dt, _NoRobot(), np.zeros(len(ts)))  # type: ignore[arg-type]
        omega = math.radians(MAX_YAW_RATE_DPS)
        hand_speed = max((r.hand_speed_mps for w in workers for r in w.reaches.reaches), default=0)
        excess = [0.0, 0.0]
        prev: tuple[np.ndarray, np.ndarray] | None = None
        for i in range(0, len(ts), SAMPLE_EVERY):
            people.set_step(i + 1, st.positions, st.velocities, st.headings, st.reaching, i)
            tips = people.hands()
            axis = np.repeat(people.xy[:, None, :], 2, axis=1)
            radius = np.linalg.norm(tips[..., :2] - axis, axis=-1)
            if prev is not None:
                span = SAMPLE_EVERY * dt
                speed = np.linalg.norm(tips - prev[0], axis=-1) / span
                for k in range(len(workers)):
                    v = np.linalg.norm(np.array(st.velocities[k][i - SAMPLE_EVERY : i + 1]), axis=1)
                    inside = people.reaching[k] or bool(st.reaching[k][i - SAMPLE_EVERY])
                    bound = (
                        v.max()
                        + omega * np.maximum(radius[k], prev[1][k])
                        + (hand_speed if inside else 0.0)
                    )
                    excess[int(inside)] = max(excess[int(inside)], float(np.max(speed[k] - bound)))
            prev = (tips, radius)
        return excess[0], excess[1]
    finally:
        world.close()


def _geometry():
    from fenceless.cell.people.geometry import WorkerGeometry

    return WorkerGeometry()


@pytest.mark.parametrize("name", DEFAULT_SET)
def test_no_fingertip_in_the_library_moves_faster_than_the_body_allows(name: str):
    """Every library scenario: fingertips no faster than walking + turning (+ the hand speed in
    a reach), measured every 10 ms (a 180° flip in one step would be ~100 m/s)."""
    outside, inside = _fingertip_excess(name)
    assert outside <= 1e-6 + 0.02, f"{name}: fingertips {outside:.3f} m/s over the bound"
    assert inside <= 1e-6 + 0.02, f"{name}: reaching fingertips {inside:.3f} m/s over the bound"


def test_a_track_heading_column_keeps_a_side_stepping_body_facing_the_given_way(tmp_path):
    """A CSV track walking +y fast with heading_deg 0 keeps facing +x; without the column it
    turns to +y (at the bound), and the heading survives a write and a re-read."""
    from fenceless.cell.people.motion import CsvTrack
    from fenceless.cell.people.reach import ReachSchedule
    from fenceless.cell.people.worker import Worker

    path = tmp_path / "side.csv"
    path.write_text("t,x,y,heading_deg\n0,1,0,0\n1,1,1.5,\n2,1,3,\n", encoding="utf-8")
    track = CsvTrack.from_csv(path)
    track.to_csv(tmp_path / "again.csv")
    again = CsvTrack.from_csv(tmp_path / "again.csv")
    assert np.array_equal(again.heading_deg, track.heading_deg, equal_nan=True)
    world = World(time_step=1e-3)
    try:
        people = PeopleState(world, [Worker(track, ReachSchedule())], _geometry())
        ts = np.arange(1, 2001) * 1e-3

        class _NoRobot:
            def turn_radius(self, free: bool) -> float:
                return 0.0

        st = worker_steps(people, ts, 1e-3, _NoRobot(), np.zeros(len(ts)))  # type: ignore[arg-type]
        h = np.array(st.headings[0])
        assert np.all(np.abs(h[:999]) < 1e-12)  # side-stepping at 1.5 m/s, facing +x
        assert h[1499] == pytest.approx(math.pi / 2)  # no heading given: turned to +y in 0.5 s
        assert h[1099] == pytest.approx(math.radians(MAX_YAW_RATE_DPS) * 0.1, abs=0.01)
    finally:
        world.close()


def test_a_person_starts_facing_the_way_they_set_off():
    """At t = 0 the heading is the direction of the first motion (a crossing along -y faces
    -y), not +x turned at the bounded rate during the first second."""
    from fenceless.cell.people.motion import StraightCrossing
    from fenceless.cell.people.state import initial_heading

    crossing = StraightCrossing(start=(1.0, 2.0), end=(1.0, -2.0), speed=1.2, start_time=0.5)
    assert initial_heading(crossing) == pytest.approx(-math.pi / 2)
