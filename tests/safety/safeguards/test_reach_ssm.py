"""``reach_ssm``: tracked people's reachable sets against the planned path, fail-safe rules."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from fenceless.experiments.episode.episode import EpisodeConfig, run_episode
from fenceless.experiments.scenarios.scenario import load_scenario
from fenceless.safety.base import Observation
from fenceless.safety.decision import Decision
from fenceless.safety.errors import SafetyError
from fenceless.safety.perception.foreground import FAULT_KINDS
from fenceless.safety.registry import SAFEGUARDS, make_safeguard
from fenceless.safety.safeguards.reach_ssm import ReachSsmConfig, ReachSsmSafeguard
from fenceless.safety.safeguards.ssm import SsmConfig, SsmSafeguard

OMEGA = 2.5  # the synthetic arm's sweep rate along its path [rad/s]: tip at 1.375 m/s < V


@pytest.fixture
def make_reach(scanner_context):
    """``make_reach(**settings)``: a reach_ssm safeguard on the synthetic scanner cell."""

    def make(**settings: object) -> ReachSsmSafeguard:
        return ReachSsmSafeguard(ReachSsmConfig(**settings), scanner_context)  # type: ignore[arg-type]

    return make


@pytest.fixture
def at_rest(robot_state):
    """``at_rest(t)``: the synthetic SCARA at rest (path speed 0) pointing along +x."""

    def state(t: float):
        return robot_state(t, path_speed=0.0, link_speeds=(0.0, 0.0, 0.0))

    return state


def _sweep(planned_path, sign: float):
    """The planned path: the arm turning from +x at OMEGA, toward +y (sign 1) or -y (-1)."""
    return planned_path(lambda tau: sign * OMEGA * np.asarray(tau, dtype=float))


def _run(g, scan_readings, state, path, worker, cycles: int = 4, t0: float = 0.0) -> Decision:
    """``cycles`` safety cycles 25 ms apart (each a new scan) with the same worker."""
    d = None
    for k in range(cycles):
        t = t0 + k * 0.025
        d = g.update(Observation(t, scan_readings(t, worker), state(t), path))
    assert d is not None
    return d


def _polar(r: float, a: float) -> tuple[float, float]:
    return r * math.cos(a), r * math.sin(a)


def test_a_person_beside_a_path_the_robot_is_not_taking_does_not_slow_it(
    make_reach, scanner_context, scan_readings, worker_legs, at_rest, planned_path
) -> None:
    """A worker 2.6 m from J1 at 69 deg: with the arm's path turning away from them the robot
    keeps full speed; with the same path turning toward them it slows; ssm slows for them
    whichever way the arm goes (it bounds the robot's travel in every direction)."""
    worker = worker_legs(*_polar(2.6, 1.2))
    away = _run(make_reach(), scan_readings, at_rest, _sweep(planned_path, -1.0), worker)
    toward = _run(make_reach(), scan_readings, at_rest, _sweep(planned_path, 1.0), worker)
    assert away.override == 1.0 and away.reason == "separation_ok"
    assert 0.0 < toward.override < 0.9 and toward.reason == "reduced_speed"
    ssm = SsmSafeguard(SsmConfig(), scanner_context)
    s_ssm = _run(ssm, scan_readings, at_rest, _sweep(planned_path, -1.0), worker).override
    assert s_ssm < 0.9


def test_the_override_never_exceeds_the_safe_bound(
    make_reach, scan_readings, worker_legs, at_rest, planned_path
) -> None:
    """Over workers all around the arm: the planned links over the window the robot may cover
    at the commanded s (checked afresh, 100 times finer than the safeguard's samples) stay at
    least the reachable radius v_h T(b) + C + Z_d + Z_r from every leg point, and the margin
    reported is >= the headroom."""
    path = _sweep(planned_path, 1.0)
    checked = 0
    for r in np.linspace(1.8, 3.2, 8):
        for a in np.linspace(-1.0, 2.5, 8):
            g = make_reach()
            d = _run(g, scan_readings, at_rest, path, worker_legs(*_polar(r, a)))
            if d.override == 0.0 or d.info["margin_m"] is None:
                continue
            bound = g.bound
            j = int(np.searchsorted(bound.grid, d.override - 1e-12))
            fine = np.linspace(0.0, bound.window_s[j], 3000)
            segs = path.link_segments(fine, path_speed=1.0)[:, :, :, :2]
            pts = scan_readings(0.0, worker_legs(*_polar(r, a)))
            fg = g.filter(0.0, pts).points_in_world[:, :2]
            radii = at_rest(0.0).link_radii
            dist = bound.sample_distances(fg, np.zeros(fg.shape[0]), segs, radii)
            need = g.config.v_h_mps * bound.time_to_rest_s[j] + g.c_m + 0.06
            assert dist.min() >= need - 1e-9, (r, a, d.override)
            assert d.info["margin_m"] >= 1.6 / 40 - 1e-9
            checked += 1
    assert checked >= 10


def test_two_workers_are_two_tracks(
    make_reach, scan_readings, worker_legs, at_rest, planned_path
) -> None:
    """Two workers 2 m apart are followed as two people; one worker's two legs are one."""
    g = make_reach()
    path_still = planned_path(0.0)
    one = _run(g, scan_readings, at_rest, path_still, worker_legs(2.5, 1.0))
    assert one.info["tracks"] == 1
    two = [*worker_legs(2.5, 1.0), *worker_legs(2.5, -1.0)]
    d = _run(g, scan_readings, at_rest, path_still, two, t0=1.0)
    assert d.info["tracks"] == 2 and [t.id for t in g.tracker.tracks] == [0, 1]


def test_pfl_raises_the_bounds_slowdowns_to_the_floor_and_keeps_faults_and_holds(
    make_reach, scanner_context, scan_readings, worker_legs, at_rest, planned_path, fault_readings
) -> None:
    """With pfl (links 0.73-1.24 m, T = 10 J) every worker position gives max(plain, floor),
    reason pfl_floor where raised; a sensor fault and a lost person still give 0."""
    ctx = dataclasses.replace(
        scanner_context, robot_kinetic_energy_j=10.0, robot_height_band_m=(0.73, 1.24)
    )

    def pfl() -> ReachSsmSafeguard:
        return ReachSsmSafeguard(ReachSsmConfig(pfl=True), ctx)

    path = _sweep(planned_path, 1.0)
    raised = 0
    for r in (1.4, 1.8, 2.4, 3.2):
        worker = worker_legs(*_polar(r, 0.6))
        on = pfl()
        a = _run(make_reach(), scan_readings, at_rest, path, worker)
        b = _run(on, scan_readings, at_rest, path, worker)
        floor = on.pfl.speed_mps / on.robot_speed_bound  # type: ignore[union-attr]
        assert b.override == max(a.override, floor)
        assert (b.reason == "pfl_floor") == (a.override < floor)
        raised += b.reason == "pfl_floor"
    assert raised >= 1
    g = pfl()
    d = g.update(Observation(1.0, fault_readings("nan", 1.0), at_rest(1.0), planned_path(0.0)))
    assert d.override == 0.0 and d.reason == "fault:nan"
    h = pfl()
    _run(h, scan_readings, at_rest, planned_path(0.0), worker_legs(1.5, 0.5))
    d = _run(h, scan_readings, at_rest, planned_path(0.0), [], cycles=20, t0=0.1)
    assert d.override == 0.0 and d.reason == "fault:lost_track"


def test_a_person_lost_near_the_robot_holds_it_until_seen_again_or_reset(
    make_reach, scan_readings, worker_legs, at_rest, planned_path
) -> None:
    """A worker 1.5 m from the arm who vanishes from both scanners is coasted, then held
    (fault:lost_track, s = 0) while nobody is seen; seen again where they could be, the hold
    ends; a later loss is ended by a manual reset."""
    g = make_reach()
    path = planned_path(0.0)
    near = worker_legs(1.5, 0.5)
    _run(g, scan_readings, at_rest, path, near)
    d = _run(g, scan_readings, at_rest, path, [], cycles=20, t0=0.1)
    assert d.override == 0.0 and d.reason == "fault:lost_track"
    d = _run(g, scan_readings, at_rest, path, worker_legs(3.2, 0.5), cycles=2, t0=0.7)
    assert d.reason == "fault:lost_track"  # someone farther than the lost one could have got
    d = _run(g, scan_readings, at_rest, path, worker_legs(1.7, 0.5), cycles=2, t0=0.8)
    assert d.reason != "fault:lost_track" and g.tracker.reacquired == 1
    _run(g, scan_readings, at_rest, path, [], cycles=20, t0=1.0)
    assert g.tracker.lost
    g.reset(1.6)
    assert _run(g, scan_readings, at_rest, path, [], cycles=1, t0=1.6).override == 1.0


def test_a_worker_walking_away_out_of_view_does_not_hold(
    make_reach, scan_readings, worker_legs, at_rest, planned_path
) -> None:
    """A worker seen leaving (last seen beyond the monitored distance) and then gone: clear."""
    g = make_reach()
    path = planned_path(0.0)
    x = np.linspace(1.5, 4.5, 40)
    for k, xi in enumerate(x):
        _run(g, scan_readings, at_rest, path, worker_legs(float(xi), 0.0), cycles=1, t0=k * 0.05)
    assert g.tracker.tracks and g.tracker.tracks[0].distance_m > g.monitored_distance_m
    d = _run(g, scan_readings, at_rest, path, [], cycles=20, t0=2.5)
    assert d.override == 1.0 and d.reason == "clear" and not g.tracker.lost


@pytest.mark.parametrize("kind", FAULT_KINDS)
def test_every_sensor_fault_stops_the_robot(
    make_reach, fault_readings, at_rest, planned_path, kind
) -> None:
    """Each fault kind of the scanners' filter gives s = 0 in the same cycle, fault:<kind>."""
    g = make_reach()
    d = g.update(Observation(1.0, fault_readings(kind, 1.0), at_rest(1.0), planned_path(0.0)))
    assert d.override == 0.0 and d.reason == f"fault:{kind}"


def test_a_malformed_robot_state_or_planned_path_stops_the_robot(
    make_reach, scan_readings, worker_legs, robot_state, planned_path
) -> None:
    """A NaN in the robot state: fault:invalid_robot_state; a planned path with a NaN link
    while someone is near: fault:invalid_path."""
    g = make_reach()
    bad = robot_state(0.0, tool_position=[np.nan, 0.0, 0.9])
    d = g.update(
        Observation(0.0, scan_readings(0.0, worker_legs(2.0, 0.0)), bad, planned_path(0.0))
    )
    assert d.override == 0.0 and d.reason == "fault:invalid_robot_state"

    class BrokenPath:
        def tool_positions(self, dt, path_speed=None):
            return np.full((len(dt), 3), np.nan)

        def link_segments(self, dt, path_speed=None):
            return np.full((len(dt), 3, 2, 3), np.nan)

    d = g.update(
        Observation(0.1, scan_readings(0.1, worker_legs(2.0, 0.0)), robot_state(0.1), BrokenPath())
    )
    assert d.override == 0.0 and d.reason == "fault:invalid_path"


def test_prediction_shaping_never_raises_the_override(
    make_reach, scan_readings, worker_legs, at_rest, planned_path
) -> None:
    """With the paper's prediction and cost on top, every cycle's override is at most the
    bound's alone, for a worker walking in at 1.6 m/s toward the arm's path; somewhere it is
    lower."""
    plain, shaped = make_reach(), make_reach(prediction_shaping=True)
    path = _sweep(planned_path, 1.0)
    lower = 0
    for k in range(60):
        t = k * 0.025
        worker = worker_legs(*_polar(3.6 - 1.6 * t, 1.0))
        a = plain.update(Observation(t, scan_readings(t, worker), at_rest(t), path))
        b = shaped.update(Observation(t, scan_readings(t, worker), at_rest(t), path))
        assert b.override <= a.override
        lower += b.override < a.override
    assert lower > 0


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("v_h_mps", -1.0),
        ("reach_m", math.nan),
        ("iso13855_edition", "1999"),
        ("t_r_s", -0.1),
        ("headroom_s", math.inf),
        ("path_step_s", 0.0),
        ("path_step_s", 0.5),
        ("cluster_link_m", 0.0),
        ("coast_s", -1.0),
        ("confirm_updates", 0),
        ("monitored_distance_m", 0.0),
        ("min_object_beams", 0),
        ("prediction_shaping", "yes"),
        ("scanners", (1,)),
    ],
)
def test_the_config_refuses_bad_values(field: str, value: object) -> None:
    """Every setting is validated; the message names the field."""
    with pytest.raises(SafetyError, match=field):
        ReachSsmConfig(**{field: value})  # type: ignore[arg-type]


def test_defaults_and_a_sizing_the_scanners_cannot_serve(make_reach, scanner_context) -> None:
    """C defaults to ISO 13855:2024's 1.2 m (2010: 1.12 m at H = 0.2 m), T_r to two scan
    periods + the cycle; a reach so long that a person who limits the robot would stand beyond
    the scanners' range is refused when the safeguard is built."""
    g = make_reach()
    assert g.c_m == pytest.approx(1.2) and g.t_r_s == pytest.approx(2 / 40 + 0.01)
    assert make_reach(iso13855_edition="2010").c_m == pytest.approx(1.12)
    assert "reach_ssm" in SAFEGUARDS
    assert isinstance(make_safeguard("reach_ssm", scanner_context), ReachSsmSafeguard)
    with pytest.raises(SafetyError, match="beyond what the scanners see"):
        make_reach(reach_m=8.0)


@pytest.mark.integration
def test_reach_in_closed_loop_has_no_moving_contact(tmp_path) -> None:
    """The real cell, the reach_in worker for 8 s (walks up, reaches into the sweep at 5 s):
    no moving contact, the robot moved, and it was held only by the separation."""
    cfg = EpisodeConfig(
        scenario=load_scenario("reach_in"), safeguard="reach_ssm", duration_s=8.0, seed=1
    )
    s = run_episode(cfg, tmp_path)
    assert s["contacts_moving"] == 0 and s["reaches"] >= 1
    assert s["productivity_index"] > 0.0
    assert s["min_separation_moving_m"] > 0.3
    assert not any(r.startswith("fault:") for r in s["decision_reasons"])
