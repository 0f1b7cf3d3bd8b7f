"""The falsifier's hazard archive (distinct kinds), its search methods and benchmark statistics
on synthetic objectives (no simulation), the heading dimension, the criteria and bad options."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fenceless.experiments.cli.main import main
from fenceless.experiments.errors import ScenarioError
from fenceless.experiments.falsify import search
from fenceless.experiments.falsify.benchmark import benchmark_stats, first_failure, table
from fenceless.experiments.falsify.hazards import (
    APPROACH_S,
    IMPROVED,
    NEW,
    NONE,
    HazardArchive,
    cycle_phase,
    describe,
    sector,
)
from fenceless.experiments.falsify.methods import Scored, default_popsize, run_search
from fenceless.experiments.falsify.search import check_criterion, criterion_objective
from fenceless.experiments.falsify.space import BehaviourSpace

CYCLE_S = 8.0
T = np.arange(0.0, 12.0 + 1e-9, 0.5)


def _walk_from(x: float, y: float) -> np.ndarray:
    """A track standing at (x, y) until 5 s, then at the origin."""
    xy = np.tile([x, y], (T.size, 1)).astype(float)
    xy[T >= 5.0] = 0.0
    return xy


def _event(t0: float, links: list[str], moving: bool = True) -> dict[str, object]:
    return {"t_start": t0, "t_end": t0 + 0.5, "links": links, "moving": moving}


def _summary(*events: dict[str, object]) -> dict[str, object]:
    return {
        "contact_events": list(events),
        "contacts_moving": sum(bool(e["moving"]) for e in events),
    }


# --------------------------------------------------------------------------- descriptors, archive


def test_sectors_and_phases_split_the_circle_and_the_cycle_evenly():
    """+x is E, +y is N, sector edges at 22.5 deg; the cycle's quarters wrap every cycle."""
    unit = [(math.cos(math.radians(a)), math.sin(math.radians(a))) for a in range(0, 360, 45)]
    assert [sector(x, y) for x, y in unit] == ["E", "NE", "N", "NW", "W", "SW", "S", "SE"]
    assert sector(math.cos(math.radians(22.4)), math.sin(math.radians(22.4))) == "E"
    assert sector(math.cos(math.radians(22.6)), math.sin(math.radians(22.6))) == "NE"
    assert [cycle_phase(t, 8.0) for t in (0.0, 1.99, 2.0, 5.9, 6.0, 8.1)] == [
        "q1", "q1", "q2", "q3", "q4", "q1"
    ]  # fmt: skip


def test_the_region_is_where_the_worker_stood_a_second_before_the_contact():
    """A contact at 5.2 s (worker at the origin) is named by the position at 4.2 s (north)."""
    d = describe(_event(5.2, ["quill", "arm2"]), T, _walk_from(0.0, 2.0), CYCLE_S)
    assert APPROACH_S == 1.0
    assert (d.region, d.link, d.phase) == ("N", "arm2+quill", "q3")


def test_the_archive_keeps_one_elite_per_kind_and_says_what_each_candidate_did():
    """Same kind: NONE unless better (IMPROVED, replaced); another link or region: NEW;
    non-moving contacts and contact-free episodes are never hazards."""
    arc = HazardArchive(CYCLE_S)
    north = _walk_from(0.0, 2.0)
    assert arc.add(_summary(), 0.3, 0.3, 1, T, north) == NONE
    assert arc.add(_summary(_event(5.2, ["arm2"], moving=False)), 0.0, 0.0, 2, T, north) == NONE
    assert arc.add(_summary(_event(5.2, ["arm2"])), -0.1, 0.0, 3, T, north, "a") == NEW
    assert arc.add(_summary(_event(5.3, ["arm2"])), -0.05, 0.0, 4, T, north, "b") == NONE
    assert arc.add(_summary(_event(5.4, ["arm2"])), -0.2, 0.0, 5, T, north, "c") == IMPROVED
    assert len(arc.elites) == 1
    (elite,) = arc.elites.values()
    assert (elite.payload, elite.evaluation, elite.found_at) == ("c", 5, 3)
    # two events of one episode, of two kinds (another link; another region): two new kinds
    west = _walk_from(-2.0, 0.0)
    two = _summary(_event(5.2, ["arm1"]), _event(5.2, ["arm2"]))
    assert arc.add(two, -0.1, 0.0, 6, T, west) == NEW
    assert sorted(arc.elites) == ["N/arm2/q3", "W/arm1/q3", "W/arm2/q3"]
    assert arc.ranked()[0].descriptor.key() == "N/arm2/q3"  # most severe first
    assert arc.kinds()["region:W"] == 2 and arc.kinds()["link:arm2"] == 2


# --------------------------------------------------------------------------- methods, benchmark

TARGET = np.full(6, 0.85)


def _ball(pop: list[np.ndarray]) -> list[Scored]:
    """A synthetic objective: distance to TARGET; a failure within 0.2 of it."""
    d = [float(np.linalg.norm(x - TARGET)) for x in pop]
    return [Scored(v, v, v < 0.2) for v in d]


def test_random_search_draws_the_box_uniformly_from_its_seed_in_generations():
    """`random`: the candidates are default_rng(seed).random((popsize, n)) per generation,
    and the budget is used exactly (a last partial generation)."""
    seen: list[np.ndarray] = []

    def record(pop: list[np.ndarray]) -> list[Scored]:
        seen.extend(pop)
        return [Scored(1.0, 1.0, False)] * len(pop)

    scores = run_search("random", 4, 10, 7, record, popsize=4)
    assert len(scores) == len(seen) == 10
    gen = np.random.default_rng(7)
    expected = np.vstack([gen.random((4, 4)) for _ in range(3)])[:10]
    np.testing.assert_array_equal(np.array(seen), expected)
    assert default_popsize(19) == 12


def test_cmaes_finds_a_small_failure_region_that_random_search_misses_at_the_same_budget():
    """On the synthetic ball (6-D, radius 0.2), CMA-ES falsifies every seed within 200
    evaluations and random search none; the statistics count exactly that."""
    runs = {m: [first_failure(run_search(m, 6, 200, s, _ball, popsize=8)) for s in range(4)]
            for m in ("cmaes", "random")}  # fmt: skip
    cma_stats = benchmark_stats(runs["cmaes"], 200)
    rnd_stats = benchmark_stats(runs["random"], 200)
    assert cma_stats["falsification_rate"] == 1.0 and rnd_stats["falsification_rate"] == 0.0
    assert rnd_stats["median_evaluations_to_first_failure"] is None
    assert rnd_stats["median_evaluations_all"] == 201
    hits = sorted(k for k in runs["cmaes"] if k is not None)
    assert cma_stats["median_evaluations_to_first_failure"] == (hits[1] + hits[2]) / 2
    # and the first failure really is the first falsified evaluation
    scores = run_search("cmaes", 6, 200, 0, _ball, popsize=8)
    k = first_failure(scores)
    assert (
        k is not None and scores[k - 1].falsified and not any(s.falsified for s in scores[: k - 1])
    )


def test_benchmark_statistics_of_known_first_failures():
    """[3, None, 5, 10]: rate 3/4, median 5 over the hits, all-runs median (5 + 10) / 2."""
    s = benchmark_stats([3, None, 5, 10], 48)
    assert s["falsification_rate"] == 0.75 and s["falsified_runs"] == 3
    assert s["median_evaluations_to_first_failure"] == 5
    assert s["mean_evaluations_to_first_failure"] == 6.0
    assert s["median_evaluations_all"] == 7.5
    assert (s["min_evaluations_to_first_failure"], s["max_evaluations_to_first_failure"]) == (3, 10)
    row = {"safeguard": "zones", "method": "random", **s, "median_hazard_kinds": 2}
    assert table([row]).splitlines()[1].split() == [
        "zones",
        "random",
        "4",
        "48",
        "3",
        "0.75",
        "5",
        "2",
    ]


def _third_generation_offset(method: str) -> float:
    """Distance of generation 3's mean from generation 1's first candidate, the only archive
    improver, with every candidate's objective equal."""
    calls: list[list[np.ndarray]] = []

    def score(pop: list[np.ndarray]) -> list[Scored]:
        calls.append(pop)
        status = [NEW if len(calls) == 1 and i == 0 else NONE for i in range(len(pop))]
        return [Scored(1.0, 1.0, False, st) for st in status]

    run_search(method, 6, 24, 1, score, popsize=8, sigma0=0.05)
    return float(np.linalg.norm(np.mean(calls[2], axis=0) - calls[0][0]))


def test_cmame_restarts_from_an_improver_once_the_archive_stalls():
    """`cmame`: after a generation that left the archive unchanged, the search restarts around
    an earlier improver (generation 3 centred on it); `cmaes` ignores the archive."""
    near, far = _third_generation_offset("cmame"), _third_generation_offset("cmaes")
    assert near < 0.5 * far


# --------------------------------------------------------------------------- heading, criteria


def test_a_heading_offset_turns_the_body_against_its_walking_direction():
    """With heading, each row's heading_deg is the walk direction plus its leg's offset; the
    CSV gains the column; without heading it has none (the original box is unchanged)."""
    plain = BehaviourSpace(1.6, 6.0, CYCLE_S, ())
    space = BehaviourSpace(1.6, 6.0, CYCLE_S, (), heading=True)
    assert [d.name for d in space.dims()][: plain.n] == [d.name for d in plain.dims()]
    assert space.n == plain.n + 2
    u = np.full(space.n, 0.5)
    u[-2] = 0.75  # leg 1: offset +pi/2 (side-step)
    track = space.track(space.decode(u))
    assert track.heading_rad is not None
    d = np.diff(track.xy, axis=0)
    moving = np.flatnonzero(np.hypot(d[:, 0], d[:, 1]) > 1e-6)[:5] + 1
    walk = np.arctan2(d[moving - 1, 1], d[moving - 1, 0])
    turned = np.angle(np.exp(1j * (track.heading_rad[moving] - walk)))
    np.testing.assert_allclose(turned, math.pi / 2, atol=1e-9)
    assert plain.track(plain.decode(np.full(plain.n, 0.5))).heading_rad is None


def test_the_body_limit_criterion_fails_only_over_the_limit_and_is_refused_without_it():
    """body_limit: a moving contact under the limit is not a failure (objective >= 0, drawn
    by the reserve); over it, it is; a summary without the key is refused in one message."""
    ev = {"t_start": 1.0, "t_end": 1.2, "max_link_speed_mps": 0.5, "moving": True,
          "relative_speed_mps": 0.2, "permissible_speed_mps": 0.5}  # fmt: skip
    under = {"min_separation_moving_m": 0.0, "contact_events": [ev], "contacts_over_body_limit": 0}
    f, margin, failed = criterion_objective("body_limit", under)
    assert (margin, failed) == (0.0, False) and f == pytest.approx(0.1 * 0.3)
    assert criterion_objective("moving_contact", under)[2] is True
    over = {**under, "contact_events": [{**ev, "exceeds_body_limit": True}]}
    over["contacts_over_body_limit"] = 1
    f_over, _, failed_over = criterion_objective("body_limit", over)
    assert failed_over and f_over < 0.0
    check_criterion("body_limit", under)
    check_criterion("moving_contact", {})
    with pytest.raises(ScenarioError, match="does not report body limits"):
        check_criterion("body_limit", {"contacts": 0})


# --------------------------------------------------------------------------- bad options

_BAD = [
    (["--method", "bogus"], "--method"),
    (["--criterion", "bogus"], "--criterion"),
    (["--repeats", "0"], "--repeats"),
    (["--hazard-gifs", "-1"], "--hazard-gifs"),
    (["--safeguard", "zones"], "--safeguard given 2 times"),
    (["--method", "cmaes", "--method", "random"], "--method given 2 times"),
]


@pytest.mark.parametrize(("args", "needle"), _BAD, ids=[" ".join(a) for a, _ in _BAD])
def test_bad_new_falsify_options_are_one_line_exit_2(args, needle, tmp_path, capsys):
    """Each bad value of the new options: one line naming it, exit 2, no output folder."""
    out = tmp_path / "o"
    argv = ["falsify", "--safeguard", "none", "--budget", "2", "--out", str(out), *args]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("fenceless: error:") and "\n" not in err
    assert needle in err
    assert not out.exists()


def test_body_limit_in_a_cell_without_body_limits_is_one_line_exit_2(tmp_path, capsys, monkeypatch):
    """--criterion body_limit when the probe episode's summary lacks contacts_over_body_limit."""
    real = search.probe_summary

    def without(scenario):  # type: ignore[no-untyped-def]
        s = real(scenario)
        s.pop(search.BODY_LIMIT_KEY, None)
        return s

    monkeypatch.setattr(search, "probe_summary", without)
    out = tmp_path / "o"
    argv = ["falsify", "--safeguard", "none", "--budget", "2", "--out", str(out)]
    assert main([*argv, "--criterion", "body_limit", "--duration", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("fenceless: error: --criterion body_limit: the cell's ground truth")
    assert "\n" not in err
    assert not (out / "falsify.json").exists()


# --------------------------------------------------------------------------- actions


def test_visits_send_the_worker_to_stations_in_any_order_and_skip_legs():
    """--actions: a turn's visit value picks free / a station / skip in equal bins; a visit
    ends at the station's fixture rim, a skipped leg neither walks nor dwells."""
    stations = search.stations()
    space = BehaviourSpace(1.6, 12.0, CYCLE_S, search.keep_out_discs(), stations=stations)
    names = [d.name for d in space.dims()]
    assert names[-2:] == ["turn1_visit", "turn2_visit"]
    values = (0.0, 0.16, 0.17, 0.34, 0.5, 0.67, 0.84, 1.0)
    assert [space.visit(v) for v in values] == [
        "free", "free", "feeder_1", "feeder_2", "table", "aisle", "skip", "skip"
    ]  # fmt: skip
    discs = np.array(space.keep_out)

    def run(v1: float, v2: float, start: float = 0.75) -> np.ndarray:
        u = np.full(space.n, 0.5)
        u[names.index("reach_on")] = 0.0
        u[names.index("start_azimuth_rad")] = start  # 0.75: +y (pi/2), 0.25: -y
        u[names.index("turn1_dwell_s")] = u[names.index("turn2_dwell_s")] = 0.0
        u[names.index("turn1_visit")], u[names.index("turn2_visit")] = v1, v2
        return space.track(space.decode(u)).xy

    def nearest_disc(p: np.ndarray) -> int:
        return int(np.argmin(np.hypot(*(discs[:, :2] - p).T) - discs[:, 2]))

    feeder_1, feeder_2, table, aisle, skip = 0.25, 0.4, 0.55, 0.7, 0.9
    assert nearest_disc(run(feeder_1, skip)[-1]) == 1  # against feeder_1 (from +y)
    assert nearest_disc(run(feeder_2, skip, start=0.25)[-1]) == 2  # against feeder_2 (from -y)
    xy = run(table, skip)
    assert nearest_disc(xy[-1]) in (3, 4)  # the table's discs, and a skipped leg stays there
    assert np.hypot(*(xy[-1] - xy[-200])) == 0.0
    # order matters: aisle then feeder_1 ends at the feeder, feeder_1 then aisle in the aisle
    assert nearest_disc(run(aisle, feeder_1)[-1]) == 1
    np.testing.assert_allclose(run(feeder_1, aisle)[-1], stations[3][1:], atol=1e-9)
    # the same station twice (repeat) ends where one visit does
    np.testing.assert_allclose(run(table, table)[-1], run(table, skip)[-1], atol=1e-9)
