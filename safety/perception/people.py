"""People from scanner points: leg clusters grouped into people, tracked over scans.

A safety laser scanner's foreground points (:mod:`fenceless.safety.perception.foreground`) are
bare points on the legs at the scan height. :func:`cluster_points` groups them by single linkage
in the floor plane (DBSCAN with ``min_samples = 1``: two points closer than ``link_m`` belong to
the same cluster, and so does every chain of such points), so the two legs of a person -- and
the faces of one leg that both scanners see -- make one cluster. :class:`PeopleTracker` keeps one
:class:`Track` per cluster over successive scans: two workers are two tracks.

**Association** (deterministic, no random draw). At each update the clusters are matched to the
tracks being followed by their centroids, nearest pair first (ties in track, then cluster
order), within a gate ``association_speed_mps * (t - t_seen) + gate_m``; a cluster no track
takes starts a new track (ids count up from 0).

**A track that is not seen.** It *coasts* for ``coast_s``: its last points stay in
:meth:`PeopleTracker.bound_points` with an extra allowance ``v_h * (t - t_seen)`` (where the
person can have got to since), so a leg that one scan misses never makes the robot faster. After
that the track ends:

* *left*: it was seen fewer than ``confirm_updates`` times (a one-scan phantom of range noise)
  or last seen farther than ``monitored_distance_m`` from the robot -- dropped;
* *merged*: a cluster seen now lies within ``v_h * (t - t_seen) + gate_m`` of where it was last
  seen (two people who walk together are one cluster; a person whose stride split the legs
  into two clusters is one again) -- dropped;
* *lost*: otherwise. The person was near the robot and vanished without being seen leaving;
  each track's :class:`~fenceless.safety.perception.presence.PresenceMonitor` is then ``lost``
  and the safeguard holds the robot (no blind release) until a cluster appears that the lost
  person could be -- a new cluster within ``v_h * (t - t_seen) + gate_m`` of the last position:
  the track is re-acquired -- or a manual reset (:meth:`PeopleTracker.reset`).

Assumptions, as in :mod:`fenceless.safety.perception.presence`: the *merged* and re-acquisition
rules take a person seen where the lost one could be for the lost one; a person who disappears
into a blind region right next to another person (or swaps places with them unseen) is dropped
or released wrongly. The tracker decides only coasting and holding: the safeguard's bound uses
every foreground point, whichever track it is given to, so a wrong association cannot make the
robot faster.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from fenceless.safety.errors import SafetyError
from fenceless.safety.perception.presence import PresenceMonitor
from fenceless.safety.validation import check_count, check_nonneg, check_positive


def cluster_points(points_xy: np.ndarray, link_m: float) -> list[np.ndarray]:
    """Single-linkage clusters of planar points (DBSCAN with ``min_samples = 1``).

    Exact single linkage, computed in two steps that are fast for scanner points (which come
    in beam order, so neighbours in space are mostly neighbours in the array): consecutive
    points closer than ``link_m`` form runs (each run is connected); then two runs are joined
    when any of their points are closer than ``link_m`` (checked exactly for the pairs of runs
    whose bounding boxes come that close), and the joined runs are the clusters.

    Args:
        points_xy: points [m], shape (n, 2).
        link_m: two points closer than this [m] are in the same cluster, > 0.

    Returns:
        index arrays into ``points_xy``, one per cluster, each sorted; the clusters ordered by
        their first index (deterministic).
    """
    p = np.asarray(points_xy, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or not np.all(np.isfinite(p)):
        raise SafetyError(f"points have shape {p.shape}, expected finite (n, 2)")
    check_positive("link_m", link_m)
    n = p.shape[0]
    if n <= 1:
        return [np.arange(n)] if n else []
    step = np.hypot(*np.diff(p, axis=0).T)
    starts = np.r_[0, np.flatnonzero(step >= link_m) + 1]
    ends = np.r_[starts[1:], n]
    lo = np.minimum.reduceat(p, starts, axis=0)
    hi = np.maximum.reduceat(p, starts, axis=0)
    k = starts.size
    parent = list(range(k))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    link2 = link_m * link_m
    for i in range(k - 1):
        gap = np.maximum(0.0, np.maximum(lo[i + 1 :] - hi[i], lo[i] - hi[i + 1 :]))
        for j in np.flatnonzero((gap * gap).sum(axis=1) < link2) + i + 1:
            ri, rj = root(i), root(int(j))
            if ri == rj:
                continue
            a, b = p[starts[i] : ends[i]], p[starts[j] : ends[j]]
            if float((((a[:, None, :] - b[None, :, :]) ** 2).sum(axis=2)).min()) < link2:
                parent[max(ri, rj)] = min(ri, rj)
    groups: dict[int, list[np.ndarray]] = {}
    for i in range(k):
        groups.setdefault(root(i), []).append(np.arange(starts[i], ends[i]))
    return [np.concatenate(g) for _, g in sorted(groups.items())]


def cover_points(points_xy: np.ndarray, cover_m: float) -> np.ndarray:
    """Indices of a subset of ``points_xy`` that covers every point within ``cover_m``.

    Walking the points in their order, a point is kept when the path length along the array
    since the last kept point reaches a new multiple of ``cover_m`` (or at a jump): every
    dropped point is joined to the kept point before it by consecutive steps shorter in total
    than ``cover_m``, so it lies within ``cover_m`` of it. Scanner points in beam order along a
    leg are 1-2 cm apart, so a 2 cm cover keeps about one in two to four.

    Args:
        points_xy: points [m], shape (n, 2).
        cover_m: cover radius [m], >= 0 (0 keeps every point).

    Returns:
        sorted indices, shape (k,), k >= 1 when n >= 1.
    """
    n = points_xy.shape[0]
    if n <= 1 or cover_m <= 0.0:
        return np.arange(n)
    path = np.r_[0.0, np.cumsum(np.hypot(*np.diff(points_xy, axis=0).T))]
    bucket = np.floor(path / cover_m)
    return np.flatnonzero(np.r_[True, np.diff(bucket) != 0])


@dataclass(frozen=True)
class TrackerSettings:
    """How clusters become people and tracks (SI units).

    Attributes:
        cluster_link_m: single-linkage distance of :func:`cluster_points` [m]. The worker's legs
            (0.16 x 0.14 m boxes 0.04 m apart, ``urdf/worker/worker.urdf``) are one cluster at
            any value above 0.05 m; 0.4 m also joins legs a normal stride apart.
        gate_m: association gate at zero elapsed time [m] (the centroid of the visible leg
            faces moves by up to the legs' width when the view changes).
        association_speed_mps: how fast a tracked cluster may move between updates [m/s] (3 m/s:
            the fastest track the scenarios accept).
        v_h_mps: human speed of the coasting allowance, the merge and re-acquisition gates [m/s].
        coast_s: how long a track that is not seen stays in the bound before it ends [s].
        confirm_updates: updates a track must be seen in before it can be lost (fewer: a phantom).
        monitored_distance_m: a track last seen within this horizontal distance of the robot
            that vanishes is lost (the robot is held) [m].
        cover_m: the bound's points are a subset covering a track's points within this
            distance, added to their allowance (:func:`cover_points`; 0 = every point) [m].
    """

    cluster_link_m: float = 0.4
    gate_m: float = 0.3
    association_speed_mps: float = 3.0
    v_h_mps: float = 1.6
    coast_s: float = 0.3
    confirm_updates: int = 2
    monitored_distance_m: float = 2.5
    cover_m: float = 0.02

    def __post_init__(self) -> None:
        for name in ("cluster_link_m", "association_speed_mps", "monitored_distance_m"):
            check_positive(name, getattr(self, name))
        for name in ("gate_m", "v_h_mps", "coast_s", "cover_m"):
            check_nonneg(name, getattr(self, name))
        if check_count("confirm_updates", self.confirm_updates) < 1:
            raise SafetyError(f"confirm_updates={self.confirm_updates}, expected an integer >= 1")


@dataclass
class Track:
    """One person as the tracker follows them.

    Attributes:
        id: the track's number (counts up from 0 in order of appearance).
        points_xy: the foreground points last associated [m], shape (k, 2).
        cover_xy: the subset of them that covers every one within ``cover_m`` [m].
        centroid_xy: their mean [m], shape (2,).
        t_seen: time of the update that last saw the track [s].
        hits: updates the track was seen in.
        distance_m: horizontal distance to the robot when last seen [m].
        presence: its no-blind-release state (``near``, ``clear`` or ``lost``).
    """

    id: int
    points_xy: np.ndarray
    cover_xy: np.ndarray
    centroid_xy: np.ndarray
    t_seen: float
    hits: int
    distance_m: float
    presence: PresenceMonitor = field(repr=False)

    @property
    def lost(self) -> bool:
        """True while the person is lost from view near the robot."""
        return self.presence.lost


DistanceFn = Callable[[np.ndarray], float]
"""Horizontal distance [m] from points (k, 2) to the robot (its nearest link capsule)."""


class PeopleTracker:
    """Tracks people from the scanners' foreground points (module docstring).

    Attributes: ``tracks`` (followed: seen or coasting), ``lost_tracks``, ``next_id``,
    ``losses`` (tracks that became lost), ``reacquired`` (lost tracks seen again), ``t_update``
    (time of the last update [s]).
    """

    def __init__(self, settings: TrackerSettings) -> None:
        self.settings = settings
        self.tracks: list[Track] = []
        self.lost_tracks: list[Track] = []
        self.next_id = 0
        self.losses = 0
        self.reacquired = 0
        self.t_update = -math.inf

    @property
    def lost(self) -> bool:
        """True while any person is lost from view near the robot."""
        return bool(self.lost_tracks)

    def reset(self, t: float) -> None:
        """A manual reset: every lost person is confirmed out of the hazard zone."""
        for track in self.lost_tracks:
            track.presence.reset(t)
        self.lost_tracks.clear()

    def update(self, t: float, points_xy: np.ndarray, distance: DistanceFn) -> None:
        """Fold in the foreground points of a new scan at time ``t`` [s].

        Args:
            t: time of the newest reading the points come from [s].
            points_xy: every foreground point [m], shape (n, 2).
            distance: the robot's horizontal distance from a set of points (for the hold).
        """
        cfg = self.settings
        self.t_update = float(t)
        pts = np.asarray(points_xy, dtype=float)
        clusters = [pts[i] for i in cluster_points(pts, cfg.cluster_link_m)]
        centroids = np.array([c.mean(axis=0) for c in clusters]).reshape(-1, 2)
        matches = self._associate(t, centroids)
        for i, j in matches:
            self._see(self.tracks[i], t, clusters[j], distance)
        taken = {j for _, j in matches}
        free = [j for j in range(len(clusters)) if j not in taken]
        for j, k in self._reacquire(t, free, centroids):
            track = self.lost_tracks.pop(k)
            self._see(track, t, clusters[j], distance)
            self.tracks.append(track)
            self.reacquired += 1
            free.remove(j)
        for j in free:
            self._new_track(t, clusters[j], distance)
        self._end_unseen(t, centroids)
        self.tracks.sort(key=lambda tr: tr.id)

    def bound_points(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The covering points of every followed track [m], shape (n, 2), and each point's
        allowance [m], shape (n,): ``cover_m``, plus ``v_h * (t - t_seen)`` for a track the
        last update did not see (coasting; for one it saw, the reaction time covers the scan's
        age)."""
        if not self.tracks:
            return np.zeros((0, 2)), np.zeros(0)
        cfg = self.settings
        pts = [tr.cover_xy for tr in self.tracks]
        extra = [
            np.full(
                tr.cover_xy.shape[0],
                cfg.cover_m
                + (cfg.v_h_mps * max(0.0, t - tr.t_seen) if tr.t_seen < self.t_update else 0.0),
            )
            for tr in self.tracks
        ]
        return np.concatenate(pts), np.concatenate(extra)

    # ------------------------------------------------------------------ pieces

    def _associate(self, t: float, centroids: np.ndarray) -> list[tuple[int, int]]:
        """(track, cluster) pairs: nearest first, each within the track's gate."""
        cfg = self.settings
        pairs: list[tuple[float, int, int]] = []
        for i, tr in enumerate(self.tracks):
            if not centroids.shape[0]:
                break
            gate = cfg.association_speed_mps * max(0.0, t - tr.t_seen) + cfg.gate_m
            d = np.hypot(*(centroids - tr.centroid_xy).T)
            pairs += [(float(d[j]), i, int(j)) for j in np.flatnonzero(d <= gate)]
        pairs.sort()
        used: set[int] = set()
        taken: set[int] = set()
        out: list[tuple[int, int]] = []
        for _, i, j in pairs:
            if i in used or j in taken:
                continue
            used.add(i)
            taken.add(j)
            out.append((i, j))
        return out

    def _reacquire(self, t: float, free: list[int], centroids: np.ndarray) -> list[tuple[int, int]]:
        """(cluster, lost track) pairs: a new cluster where a lost person could be now."""
        cfg = self.settings
        out: list[tuple[int, int]] = []
        used: set[int] = set()
        for j in free:
            best: tuple[float, int] | None = None
            for k, tr in enumerate(self.lost_tracks):
                if k in used:
                    continue
                d = float(np.hypot(*(centroids[j] - tr.centroid_xy)))
                if d <= cfg.v_h_mps * max(0.0, t - tr.t_seen) + cfg.gate_m and (
                    best is None or d < best[0]
                ):
                    best = (d, k)
            if best is not None:
                used.add(best[1])
                out.append((j, best[1]))
        # pop from the end first so the indices stay valid
        return sorted(out, key=lambda p: -p[1])

    def _see(self, track: Track, t: float, points: np.ndarray, distance: DistanceFn) -> None:
        track.points_xy, track.centroid_xy = points, points.mean(axis=0)
        track.cover_xy = points[cover_points(points, self.settings.cover_m)]
        track.t_seen, track.hits = t, track.hits + 1
        track.distance_m = float(distance(points))
        track.presence.update(t, track.distance_m)

    def _new_track(self, t: float, points: np.ndarray, distance: DistanceFn) -> None:
        track = Track(
            id=self.next_id,
            points_xy=points,
            cover_xy=points,
            centroid_xy=points.mean(axis=0),
            t_seen=t,
            hits=0,
            distance_m=math.nan,
            presence=PresenceMonitor(self.settings.monitored_distance_m),
        )
        self.next_id += 1
        self._see(track, t, points, distance)
        self.tracks.append(track)

    def _end_unseen(self, t: float, centroids: np.ndarray) -> None:
        cfg = self.settings
        kept: list[Track] = []
        for tr in self.tracks:
            if tr.t_seen >= t or t - tr.t_seen <= cfg.coast_s:
                kept.append(tr)
                continue
            reach = cfg.v_h_mps * (t - tr.t_seen) + cfg.gate_m
            merged = centroids.shape[0] > 0 and bool(
                np.any(np.hypot(*(centroids - tr.centroid_xy).T) <= reach)
            )
            if tr.hits < cfg.confirm_updates or merged:
                continue
            if tr.presence.update(t, None) == "lost":
                self.lost_tracks.append(tr)
                self.losses += 1
        self.tracks = kept
