"""People from scanner points: single-linkage clusters, covers and the tracker's hold rules."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.cluster.hierarchy import fcluster, linkage

from fenceless.safety.errors import SafetyError
from fenceless.safety.perception.people import (
    PeopleTracker,
    TrackerSettings,
    cluster_points,
    cover_points,
)

LINK = 0.4


def _reference_labels(points: np.ndarray, link: float) -> list[frozenset[int]]:
    """Single linkage from scipy's hierarchy (an independent implementation)."""
    if points.shape[0] == 1:
        return [frozenset([0])]
    labels = fcluster(linkage(points, method="single"), t=link, criterion="distance")
    return sorted((frozenset(np.flatnonzero(labels == k).tolist()) for k in set(labels)), key=min)


@pytest.mark.parametrize("seed", range(12))
def test_clusters_are_exactly_single_linkage_in_any_point_order(seed: int) -> None:
    """On random blobs of points (some touching), in a random order, the clusters equal scipy's
    single linkage at the same distance, each sorted and ordered by its first index."""
    rng = np.random.default_rng(seed)
    centres = rng.uniform(-2.0, 2.0, size=(rng.integers(1, 6), 2))
    blobs = [c + rng.normal(0.0, 0.12, size=(rng.integers(1, 25), 2)) for c in centres]
    pts = np.concatenate(blobs)
    pts = pts[rng.permutation(pts.shape[0])]
    got = cluster_points(pts, LINK)
    assert [frozenset(g.tolist()) for g in got] == _reference_labels(pts, LINK)
    assert all(np.all(np.diff(g) > 0) for g in got)
    assert [int(g[0]) for g in got] == sorted(int(g[0]) for g in got)


def test_a_chain_of_points_is_one_cluster_and_a_gap_splits_it() -> None:
    """Points 0.3 m apart in a line are one cluster (linked through the chain), a 0.5 m gap
    starts another; no points give no cluster."""
    line = np.stack([np.arange(5) * 0.3, np.zeros(5)], axis=1)
    far = line + np.array([1.2 + 0.5, 0.0])
    got = cluster_points(np.concatenate([line, far]), LINK)
    assert [g.tolist() for g in got] == [[0, 1, 2, 3, 4], [5, 6, 7, 8, 9]]
    assert cluster_points(np.zeros((0, 2)), LINK) == []


@pytest.mark.parametrize("bad", [np.zeros((3, 3)), np.array([[0.0, np.nan]])])
def test_clustering_refuses_malformed_points(bad: np.ndarray) -> None:
    """Points must be finite and planar."""
    with pytest.raises(SafetyError, match="expected finite"):
        cluster_points(bad, LINK)


@pytest.mark.parametrize("seed", range(6))
def test_the_cover_keeps_every_point_within_its_radius(seed: int) -> None:
    """Every point of a noisy arc (with a jump) is within cover_m of a kept point, and the cover
    keeps fewer points than the arc has."""
    rng = np.random.default_rng(seed)
    a = np.sort(rng.uniform(0.0, 1.5, 120))
    arc = np.stack([np.cos(a), np.sin(a)], axis=1) * 0.6 + rng.normal(0.0, 0.003, (120, 2))
    arc[60:] += 0.8
    keep = cover_points(arc, 0.02)
    d = np.hypot(*(arc[:, None, :] - arc[keep][None, :, :]).transpose(2, 0, 1)).min(axis=1)
    assert d.max() < 0.02 and 0 in keep and 60 in keep
    assert keep.size < arc.shape[0]
    assert cover_points(arc, 0.0).tolist() == list(range(120))


# ---------------------------------------------------------------- the tracker


def _legs(x: float, y: float) -> np.ndarray:
    """Points on two leg circles 0.2 m apart (radius 0.07 m), as a scanner sees their front."""
    a = np.linspace(-1.2, 1.2, 12)
    ring = np.stack([-0.07 * np.cos(a), 0.07 * np.sin(a)], axis=1)
    return np.concatenate([ring + np.array([x, y - 0.1]), ring + np.array([x, y + 0.1])])


def _distance(points: np.ndarray) -> float:
    """Distance from the origin (a robot that is a point at the origin)."""
    return float(np.hypot(points[:, 0], points[:, 1]).min())


def _tracker(**kw: float) -> PeopleTracker:
    return PeopleTracker(TrackerSettings(monitored_distance_m=2.0, **kw))  # type: ignore[arg-type]


def test_two_people_are_two_tracks_and_keep_their_ids_as_they_walk() -> None:
    """Two workers 1.5 m apart are two tracks; walking at 1.6 m/s for 2 s (25 Hz scans) each
    keeps its id; one person's two legs are one track."""
    tr = _tracker()
    for k in range(50):
        t = k * 0.04
        tr.update(t, np.concatenate([_legs(1.0 + 1.6 * t, 0.0), _legs(1.0, 1.5)]), _distance)
        assert [x.id for x in tr.tracks] == [0, 1]
    a, b = tr.tracks
    assert a.centroid_xy[0] == pytest.approx(1.0 + 1.6 * 49 * 0.04, abs=0.1)
    assert b.centroid_xy[1] == pytest.approx(1.5, abs=0.05)
    assert a.hits == b.hits == 50 and not tr.lost


def test_a_track_lost_near_the_robot_holds_until_seen_where_it_could_be() -> None:
    """A person 1 m from the robot who vanishes coasts for coast_s (its points stay, growing at
    v_h), then is lost; someone appearing 4 m away is a new track and does not release it; the
    person seen again near where they vanished is re-acquired (same id), and the hold ends."""
    tr = _tracker(coast_s=0.3)
    for k in range(5):
        tr.update(k * 0.04, _legs(1.0, 0.0), _distance)
    t_seen = 4 * 0.04
    tr.update(t_seen + 0.2, np.zeros((0, 2)), _distance)
    pts, extra = tr.bound_points(t_seen + 0.25)
    assert pts.shape[0] > 0 and np.allclose(extra, 0.02 + 1.6 * 0.25)
    assert not tr.lost
    tr.update(t_seen + 0.4, np.zeros((0, 2)), _distance)
    assert tr.lost and tr.tracks == [] and tr.losses == 1
    tr.update(t_seen + 0.5, _legs(4.0, 0.0), _distance)
    assert tr.lost and [x.id for x in tr.tracks] == [1]
    tr.update(t_seen + 0.6, np.concatenate([_legs(4.0, 0.0), _legs(1.3, 0.2)]), _distance)
    assert not tr.lost and tr.reacquired == 1
    assert sorted(x.id for x in tr.tracks) == [0, 1]


def test_a_manual_reset_releases_a_lost_person() -> None:
    """The reset (someone outside confirms the cell is empty) ends every hold."""
    tr = _tracker()
    for k in range(3):
        tr.update(k * 0.04, _legs(1.0, 0.0), _distance)
    tr.update(1.0, np.zeros((0, 2)), _distance)
    assert tr.lost
    tr.reset(1.1)
    assert not tr.lost


def test_a_person_who_leaves_far_away_or_a_one_scan_phantom_does_not_hold() -> None:
    """A track last seen beyond the monitored distance that vanishes is dropped; so is one seen
    in a single update (fewer than confirm_updates), even next to the robot."""
    far = _tracker()
    for k in range(5):
        far.update(k * 0.04, _legs(3.0, 0.0), _distance)
    far.update(1.0, np.zeros((0, 2)), _distance)
    assert not far.lost and far.tracks == []
    phantom = _tracker()
    phantom.update(0.0, _legs(0.8, 0.0), _distance)
    phantom.update(1.0, np.zeros((0, 2)), _distance)
    assert not phantom.lost and phantom.tracks == []


def test_two_people_who_meet_merge_without_a_hold() -> None:
    """Two people who walk up to each other become one cluster: the track that loses its
    cluster is merged into the other (someone is seen where it could be), not lost."""
    tr = _tracker()
    for k in range(5):
        tr.update(k * 0.04, np.concatenate([_legs(1.0, 0.0), _legs(1.0, 1.0)]), _distance)
    assert len(tr.tracks) == 2
    for k in range(5, 60):  # the second walks up to the first at 1 m/s and stays beside them
        y = max(0.3, 1.0 - (k - 4) * 0.04)
        tr.update(k * 0.04, np.concatenate([_legs(1.0, 0.0), _legs(1.0, y)]), _distance)
    assert len(tr.tracks) == 1 and not tr.lost and tr.losses == 0


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("cluster_link_m", 0.0),
        ("gate_m", -0.1),
        ("association_speed_mps", float("nan")),
        ("v_h_mps", -1.0),
        ("coast_s", float("inf")),
        ("confirm_updates", 0),
        ("monitored_distance_m", 0.0),
        ("cover_m", -0.01),
    ],
)
def test_tracker_settings_refuse_bad_values(field: str, value: float) -> None:
    """Each setting is checked, the message names it."""
    with pytest.raises(SafetyError, match=field):
        TrackerSettings(**{field: value})  # type: ignore[arg-type]
