"""Who sees a worker standing where: one cell, noise-free sensors, a safeguard's own filters.

:class:`CoverageProbe` answers, for one placement of the worker's body (a floor point and a
heading), which of the safeguard's sensors see it and whether the body fits there; it is the
measuring instrument of :mod:`fenceless.experiments.coverage.maps` (which explains the choices:
noise-free sensors, the body moved rigidly, standability, exact culling).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from fenceless.cell.cell import Cell
from fenceless.cell.sensors.beam_shapes import OrientedBoxes
from fenceless.cell.sensors.sim import AnalyticSensorSim
from fenceless.cell.sensors.static_scene import dense_beam_directions
from fenceless.experiments.coverage.sight import Fan, echo_seen, fan_seen
from fenceless.experiments.coverage.standing import link_boxes, penetration_depths
from fenceless.experiments.errors import ScenarioError
from fenceless.safety.base import Safeguard
from fenceless.safety.perception.foreground import ForegroundFilter
from fenceless.safety.registry import make_safeguard
from fenceless.safety.sensing import SensorReading

_CHUNK = 4096
"""Placements per block of the per-ray cull (bounds its memory)."""

STAND_TOL_M = 1e-3
"""Overlap depth [m] beyond which a placement is not standable (Bullet's contact rounding)."""


def safeguard_layers(sg: Safeguard[Any]) -> list[tuple[str, ForegroundFilter]]:
    """The foreground filters a safeguard reads, as (layer name, filter): its own, or those of
    the safeguards it layers (``predictive_zones``: predictive, zones); none for ``none``."""
    if sg.filter is not None:
        return [(sg.name, sg.filter)]
    out: list[tuple[str, ForegroundFilter]] = []
    for value in vars(sg).values():
        if isinstance(value, Safeguard) and value is not sg:
            out.extend(safeguard_layers(value))
    return out


class CoverageProbe:
    """One cell with noise-free sensors and the safeguard's filters: who sees a placement.

    Args:
        cell: the cell (kept open by the caller).
        safeguard: a registered name.
        cycle_time_s: the safety-cycle period given to the safeguard [s].
    """

    def __init__(self, cell: Cell, safeguard: str, cycle_time_s: float = 0.01) -> None:
        self.cell = cell
        self._boxes: OrientedBoxes | None = None
        rng = np.random.default_rng(0)  # never drawn from: no noise, no dropout
        sims: dict[str, AnalyticSensorSim] = {}
        for sim in cell.sensors:
            if not isinstance(sim, AnalyticSensorSim):
                raise ScenarioError("coverage needs the cell's analytic sensor model")
            spec = replace(sim.spec, noise_std=0.0, dropout=0.0)
            sims[spec.name] = AnalyticSensorSim(
                spec, cell.world, rng, sim.static_ranges, lambda: self._boxes
            )
        self.background = {n: s.measure(0.0).ranges.copy() for n, s in sims.items()}
        context = cell.safeguard_context(self.background, cycle_time_s)
        self.safeguard = make_safeguard(safeguard, context)
        self.layers = safeguard_layers(self.safeguard)
        used = {n for _, f in self.layers for n in f.sensor_names}
        self.sensor_names = tuple(s.name for s in cell.sensor_specs if s.name in used)
        """The sensors the safeguard reads, in the cell's order."""
        self.sims = [sims[n] for n in self.sensor_names]
        self._index = {n: i for i, n in enumerate(self.sensor_names)}
        self._empty = {n: SensorReading(n, 0.0, self.background[n]) for n in self.sensor_names}
        self.layer_masks = np.array(
            [[n in f.sensor_names for n in self.sensor_names] for _, f in self.layers], bool
        ).reshape(len(self.layers), len(self.sensor_names))
        """Which sensors each layer reads, shape (layers, sensors)."""
        self._thresholds = [
            np.where(np.isnan(self.background[n]), np.inf, self.background[n] - margin)
            for n, margin in self._margins().items()
        ]
        self._reference_boxes()
        self._obstacles = self._static_obstacles()
        self._fast_path()

    def _margins(self) -> dict[str, float]:
        """Each sensor's foreground margin [m] (the smallest over the layers that read it)."""
        out: dict[str, float] = {}
        for name in self.sensor_names:
            out[name] = min(f.margin_m for _, f in self.layers if name in f.sensor_names)
        return out

    def _fast_path(self) -> None:
        """The batch verdicts' sensors (:mod:`fenceless.experiments.coverage.sight`): per layer
        and sensor it reads, a :class:`Fan` (multi-ray) or a beam (nearest echo) with that
        layer's threshold (reference - margin, ``inf`` where the reference is NaN)."""
        self._fans: list[tuple[int, Fan]] = []
        self._echoes: list[tuple[int, int]] = []  # (sensor index, layer index)
        self._echo_thr: list[float] = []
        for li, (_, filt) in enumerate(self.layers):
            for name in filt.sensor_names:
                i = self._index[name]
                spec = self.sims[i].spec
                bg = self.background[name]
                thr = np.where(np.isnan(bg), np.inf, bg - filt.margin_m)
                if spec.nearest_echo:
                    self._echoes.append((i, li))
                    self._echo_thr.append(float(thr[0]))
                    continue
                R = spec.R_world_sensor
                normal = R[:, 2] if R is not None else np.array([0.0, 0.0, 1.0])
                fan = Fan(
                    spec.position_in_world,
                    spec.ray_directions_in_world,
                    self.sims[i].static_ranges,
                    thr,
                    spec.min_range,
                    spec.max_range,
                    filt.min_object_beams if spec.n_rays > 1 else 1,
                    normal,
                )
                self._fans.append((i, fan))

    def body_key(self, heading_rad: float) -> frozenset[Any]:
        """The body's boxes facing ``heading_rad`` as a set of corner sets (rounded to 1 nm):
        equal keys are the same body (e.g. headings a half turn apart for the standing
        worker), so their verdicts are equal."""
        offsets, rotations, half = self.body_parts(heading_rad)
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        corners = offsets[:, None, :] + np.einsum("kij,ckj->kci", rotations, signs[:, None] * half)
        q = np.round(corners * 1e9).astype(np.int64)
        return frozenset(frozenset(map(tuple, box.tolist())) for box in q)

    def echo_masking(self) -> dict[str, dict[str, Any]]:
        """Per nearest-echo sensor the safeguard reads: its fixture echo [m] (the empty-cell
        reference), the margin, the range beyond which that echo masks a person
        (``mask_distance_m`` = echo - margin: the reading is the NEAREST echo, so a body farther
        than that reads as the fixture) and the static link that sends the echo."""
        c = self.cell.world.client
        out: dict[str, dict[str, Any]] = {}
        margins = self._margins()
        for sim in self.sims:
            spec = sim.spec
            if not spec.nearest_echo:
                continue
            echo = float(self.background[spec.name][0])
            dirs = dense_beam_directions(spec)
            o = spec.position_in_world
            hits = c.rayTestBatch(
                np.broadcast_to(o, dirs.shape).tolist(), (o + spec.max_range * dirs).tolist()
            )
            hit = min((h for h in hits if h[0] >= 0), key=lambda h: h[2], default=None)
            out[spec.name] = {
                "fixture_echo_m": round(echo, 4) if math.isfinite(echo) else None,
                "margin_m": margins[spec.name],
                "mask_distance_m": round(echo - margins[spec.name], 4)
                if math.isfinite(echo)
                else None,
                "masked_by": None if hit is None else self._link_name(hit[0], hit[1]),
            }
        return out

    def _link_name(self, body: int, link: int) -> str:
        """``<body>/<link>`` of a PyBullet body's link (-1: its base)."""
        c = self.cell.world.client
        base, name = (part.decode() for part in c.getBodyInfo(body))
        link_name = base if link < 0 else c.getJointInfo(body, link)[12].decode()
        return f"{name}/{link_name}"

    def body_parts(self, heading_rad: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The body's boxes facing ``heading_rad`` relative to its feet point: centres [m] (k,
        3), rotations (k, 3, 3), half extents [m] (k, 3)."""
        c, s = math.cos(heading_rad), math.sin(heading_rad)
        Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return self._ref.centers @ Rz.T, Rz @ self._ref.rotations, self._ref.half_extents

    def seen_many(self, xy: np.ndarray, heading_rad: float, only: np.ndarray) -> np.ndarray:
        """:meth:`seen` for many placements facing one heading, bool (n, sensors): the same
        verdicts, computed in batch (:mod:`fenceless.experiments.coverage.sight`).

        Args:
            xy: the feet points [m], (n, 2).
            heading_rad: the heading [rad].
            only: which sensors to measure per placement, bool (n, sensors) (the others read
                the empty cell: not seen; :meth:`candidates` gives an exact choice).
        """
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        out = np.zeros((xy.shape[0], len(self.sims)), dtype=bool)
        offsets, rotations, half = self.body_parts(heading_rad)
        for i, fan in self._fans:
            rows = np.flatnonzero(only[:, i] & ~out[:, i])
            if rows.size:
                out[rows, i] |= fan_seen(fan, xy[rows], offsets, rotations, half)
        if not self._echoes:
            return out
        sensors = np.array([i for i, _ in self._echoes])
        beams = [b for i in sensors if (b := self.sims[i].beam) is not None]
        static = np.array([self.sims[i].static_ranges[0] for i in sensors])
        lo = np.array([self.sims[i].spec.min_range for i in sensors])
        hi = np.array([self.sims[i].spec.max_range for i in sensors])
        thr = np.array(self._echo_thr)
        lift = np.zeros(3)
        for p in np.flatnonzero(only[:, sensors].any(axis=1)):
            want = only[p, sensors]
            lift[:2] = xy[p]
            boxes = OrientedBoxes.trusted(offsets + lift, rotations, half)
            pick = np.flatnonzero(want)
            hit = echo_seen(
                [beams[k] for k in pick], static[pick], thr[pick], lo[pick], hi[pick], boxes
            )
            out[p, sensors[pick[hit]]] = True
        return out

    def _reference_boxes(self) -> None:
        """The body's boxes at the origin facing +x (arms hanging), and its horizontal radius."""
        self.cell.place_worker(0, np.zeros(2), 0.0)
        ref = self.cell.worker_boxes()
        assert ref is not None
        self._ref = ref
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        pts = ref.centers[:, None, :] + np.einsum(
            "kij,kcj->kci", ref.rotations, corners[None] * ref.half_extents[:, None, :]
        )
        self.body_radius_m = float(np.hypot(pts[..., 0], pts[..., 1]).max()) + 1e-6
        """Largest horizontal distance of a body point from the feet point [m]."""
        self.cell.place_worker(0, self.cell.parked_xy(0), 0.0)

    def body_boxes(self, xy: np.ndarray, heading_rad: float) -> OrientedBoxes:
        """The body's boxes standing at ``xy`` [m], shape (2,), facing ``heading_rad``."""
        c, s = math.cos(heading_rad), math.sin(heading_rad)
        Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        centers = self._ref.centers @ Rz.T + np.array([xy[0], xy[1], 0.0])
        return OrientedBoxes(centers, Rz @ self._ref.rotations, self._ref.half_extents)

    def candidates(self, xy: np.ndarray) -> np.ndarray:
        """Which sensors may see a body standing at each point, bool shape (N, sensors).

        False is exact: no point of a body within ``body_radius_m`` of ``xy`` (horizontally)
        can come nearer than the sensor's threshold inside one of its rays or, for a level
        beam, inside its azimuth wedge.
        """
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        r = self.body_radius_m
        out = np.zeros((xy.shape[0], len(self.sims)), dtype=bool)
        for i, (sim, thr) in enumerate(zip(self.sims, self._thresholds, strict=True)):
            spec = sim.spec
            d_vec = xy - spec.position_in_world[:2]
            d = np.hypot(d_vec[:, 0], d_vec[:, 1])
            theta = np.arctan2(d_vec[:, 1], d_vec[:, 0])
            spread = np.arcsin(np.minimum(1.0, r / np.maximum(d, 1e-12)))
            inside = d <= r
            near = np.maximum(d - r, 0.0)
            R = spec.R_world_sensor
            if spec.nearest_echo:
                level = R is not None and abs(R[2, 0]) < 1e-9 and abs(R[2, 2] - 1.0) < 1e-9
                ok = near < thr[0]
                if level and R is not None and spec.beam_half_angles_rad is not None:
                    off = _wrap(theta - math.atan2(R[1, 0], R[0, 0]))
                    ok &= inside | (np.abs(off) <= spec.beam_half_angles_rad[0] + spread)
                out[:, i] = ok
                continue
            dirs = spec.ray_directions_in_world
            horizontal = np.hypot(dirs[:, 0], dirs[:, 1])
            flat = horizontal < 1e-9
            unit = dirs[:, :2] / np.maximum(horizontal, 1e-300)[:, None]
            bearing = np.stack([np.cos(theta), np.sin(theta)], axis=1)
            for a in range(0, xy.shape[0], _CHUNK):
                b = slice(a, a + _CHUNK)
                # |azimuth - theta| <= spread as cosines (a matrix product; a hair of slack).
                towards = bearing[b] @ unit.T
                hit = inside[b, None] | flat[None] | (towards >= np.cos(spread[b])[:, None] - 1e-12)
                out[b, i] = (hit & (near[b, None] < thr[None])).any(axis=1)
        return out

    def seen(
        self, xy: np.ndarray, heading_rad: float, only: np.ndarray | None = None
    ) -> np.ndarray:
        """Which sensors see the body at ``xy`` [m] facing ``heading_rad`` [rad], bool
        (sensors,): measured noise-free (the sensors in ``only``, bool (sensors,); the others
        read the empty cell) and judged by each layer's filter."""
        self._boxes = self.body_boxes(np.asarray(xy, dtype=float), heading_rad)
        readings = dict(self._empty)
        for i, sim in enumerate(self.sims):
            if only is None or only[i]:
                readings[sim.name] = sim.measure(0.0)
        self._boxes = None
        out = np.zeros(len(self.sims), dtype=bool)
        for _, filt in self.layers:
            seen = filt(0.0, readings)
            if seen.faults:
                raise ScenarioError(f"coverage: a noise-free reading faulted: {seen.faults}")
            for k in np.unique(seen.sensor_index):
                out[self._index[filt.sensor_names[int(k)]]] = True
        return out

    def _static_obstacles(self) -> list[tuple[int, int, np.ndarray]]:
        """(body id, link, xy AABB [xmin, ymin, xmax, ymax] [m]) of every static obstacle (and
        their collision boxes in ``_obstacle_boxes``: :func:`fenceless.experiments.coverage.
        standing.link_boxes`)."""
        c = self.cell.world.client
        out = []
        robot = self.cell.robot
        first_moving = min(robot.joint_indices)
        floor = [
            j
            for j in range(c.getNumJoints(self.cell.fixtures))
            if c.getJointInfo(self.cell.fixtures, j)[12].decode() == "floor"
        ]
        links = [
            (self.cell.fixtures, j)
            for j in range(-1, c.getNumJoints(self.cell.fixtures))
            if j not in floor
        ]
        links += [(robot.body, j) for j in range(first_moving)]  # pedestal, base; not the plate
        for body, link in links:
            if not c.getCollisionShapeData(body, link):
                continue
            lo, hi = c.getAABB(body, link)
            out.append((body, link, np.array([lo[0], lo[1], hi[0], hi[1]])))
        self._obstacle_boxes = link_boxes(c, [(b, k) for b, k, _ in out])
        return out

    def obstacle_boxes_xy(self) -> list[np.ndarray]:
        """Footprints of the static obstacles, each [xmin, ymin, xmax, ymax] [m]."""
        return [b for _, _, b in self._obstacles]

    def near_obstacles(self, xy: np.ndarray) -> np.ndarray:
        """Which obstacles a body standing at each point may touch, bool (N, obstacles)."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        r = self.body_radius_m
        boxes = np.array([b for _, _, b in self._obstacles]).reshape(-1, 4)
        dx = np.maximum(boxes[None, :, 0] - xy[:, None, 0], xy[:, None, 0] - boxes[None, :, 2])
        dy = np.maximum(boxes[None, :, 1] - xy[:, None, 1], xy[:, None, 1] - boxes[None, :, 3])
        return np.hypot(np.maximum(dx, 0.0), np.maximum(dy, 0.0)) <= r

    def standable(self, xy: np.ndarray, heading_rad: float, near: np.ndarray | None = None) -> bool:
        """Whether the body fits at ``xy`` [m] facing ``heading_rad`` (no static obstacle is
        penetrated deeper than ``STAND_TOL_M``); ``near``: the obstacles to test (default all).
        Leaves the PyBullet body there (the noise-free sensors never see it; :meth:`park`)."""
        c = self.cell.world.client
        self.cell.place_worker(0, np.asarray(xy, dtype=float), heading_rad)
        w = self.cell.worker.body_id
        for k, (body, link, _) in enumerate(self._obstacles):
            if near is not None and not near[k]:
                continue
            pts = c.getClosestPoints(w, body, 0.0, linkIndexB=link)
            if any(p[8] < -STAND_TOL_M for p in pts):
                return False
        return True

    def standable_many(self, xy: np.ndarray, heading_rad: float, near: np.ndarray) -> np.ndarray:
        """:meth:`standable` for many placements facing one heading, bool (n,), by exact
        box-box penetration depths (:mod:`fenceless.experiments.coverage.standing`) between the
        body's boxes and the obstacles' collision boxes whose AABBs meet (a test compares it
        with :meth:`standable`, PyBullet's).

        Args:
            xy: the feet points [m], (n, 2); near: the obstacles to consider, bool (n, obstacles).
        """
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        out = np.ones(xy.shape[0], dtype=bool)
        oc, oR, oh, owner = self._obstacle_boxes
        if oc.shape[0] == 0 or xy.shape[0] == 0:
            return out
        offsets, rotations, half = self.body_parts(heading_rad)
        ext = np.einsum("kij,kj->ki", np.abs(rotations), half)  # body boxes' AABB half sizes
        o_ext = np.einsum("mij,mj->mi", np.abs(oR), oh)
        feet = np.concatenate((xy, np.zeros((xy.shape[0], 1))), axis=1)
        centers = feet[:, None] + offsets[None]  # (n, k, 3)
        gap = np.abs(centers[:, :, None] - oc[None, None]) - ext[None, :, None] - o_ext
        p, k, m = np.nonzero((gap <= 0.0).all(axis=3) & near[:, None, owner])
        if p.size:
            depth = penetration_depths(centers[p, k], rotations[k], half[k], oc[m], oR[m], oh[m])
            out[p[depth > STAND_TOL_M]] = False
        return out

    def park(self) -> None:
        """Put the worker's body back where it is parked (out of every sensor's view)."""
        self.cell.place_worker(0, self.cell.parked_xy(0), 0.0)

    def arm_swept(self, xy: np.ndarray, n_samples: int = 200) -> np.ndarray:
        """Which floor points [m], shape (N, 2), the arm's capsules cover (top view) at some of
        ``n_samples`` instants of one program cycle, bool (N,)."""
        path = self.cell.path
        q, _, _ = path.sample_many(np.linspace(0.0, path.duration, n_samples, endpoint=False))
        segs = np.concatenate([self.cell.kinematics.link_segments(qi) for qi in q])
        radii = np.tile(self.cell.link_radii, n_samples)
        a, ab = segs[:, 0, :2], segs[:, 1, :2] - segs[:, 0, :2]
        ab2 = np.maximum((ab * ab).sum(-1), 1e-12)
        reach = float(np.max(np.hypot(*segs[:, :, :2].reshape(-1, 2).T))) + float(radii.max())
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        out = np.zeros(xy.shape[0], dtype=bool)
        for i in np.flatnonzero(np.hypot(xy[:, 0], xy[:, 1]) <= reach):
            t = np.clip(((xy[i] - a) * ab).sum(-1) / ab2, 0.0, 1.0)
            out[i] = bool((np.hypot(*(xy[i] - a - t[:, None] * ab).T) <= radii).any())
        return out


def _wrap(a: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi) [rad]."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi
