"""Who sees a body, for many placements at once: the coverage map's fast path.

A coverage map asks, for every floor cell and heading, whether each sensor's noise-free reading
of the worker's body would pass the safeguard's foreground filter
(:meth:`fenceless.experiments.coverage.probe.CoverageProbe.seen` answers it for one placement,
through the cell's sensor simulation and the safeguard's own filter: the reference). This module
gives the same verdicts in batch:

* :class:`Fan` + :func:`fan_seen` -- a multi-ray sensor (a scanner): per ray, the body's first
  hit (the slab method of :func:`fenceless.cell.sensors.beam_geometry.ray_box_ranges`), the
  smaller of it and the static ray range, ``min_range`` / ``max_range`` applied, foreground where
  it is below the filter's threshold (reference minus margin), and **seen** when some run of at
  least ``min_object_beams`` adjacent foreground rays exists (the filter's
  :func:`fenceless.safety.sensing.object_runs`). Exactly the arithmetic of
  :meth:`fenceless.cell.sensors.sim.AnalyticSensorSim.measure` and
  :class:`fenceless.safety.perception.foreground.ForegroundFilter`, for a noise-free reading.
* :func:`echo_seen` -- nearest-echo sensors (ultrasonic rangers): the exact nearest point of the
  body in each beam (:func:`fenceless.cell.sensors.beam_geometry.nearest_ranges_in_beams`),
  against the static echo and the threshold.

:func:`fan_seen` runs the compiled kernel (:mod:`fenceless.experiments.coverage.sight_kernels`)
when the kernels are on and the fan allows it (planar, rays sorted by azimuth), else
:func:`fan_seen_reference` (numpy, per placement, from the cell's tested primitives).
``tests/experiments/test_coverage.py`` compares kernel, reference and the probe's filter.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from types import ModuleType

import numpy as np

from fenceless.cell.sensors.beam_geometry import nearest_ranges_in_beams, ray_box_ranges
from fenceless.cell.sensors.beam_shapes import Beam, OrientedBoxes
from fenceless.safety import jit
from fenceless.safety.sensing import object_runs

PLANAR_TOL = 1e-9
"""A fan is planar when every ray is perpendicular to its plane normal within this."""


@dataclass(frozen=True, eq=False)
class Fan:
    """A multi-ray sensor as the fast path needs it (world frame, [m]).

    Attributes:
        origin: the rays' origin, (3,); directions: unit rays, (n, 3).
        static: the static ray ranges (fixtures), (n,), ``inf`` = none.
        thresholds: a ray is foreground below this range, (n,) (reference - margin; ``inf``
            where the reference is NaN).
        min_range, max_range: the sensor's range limits.
        min_object_beams: the filter's run length.
        normal: the fan plane's unit normal (the sensor's z axis), (3,).
        u, v: in-plane axes (u along the middle ray: a scanner's boresight), (3,) each
            (derived);
        azimuths: each ray's angle from ``u`` about ``normal`` [rad], (n,) (derived);
        windowed: the fan is planar, its rays in increasing azimuth and no ray is foreground
            on the static scene alone, so only the rays that can meet a box need testing: the
            kernel's angular windows apply (derived).
    """

    origin: np.ndarray
    directions: np.ndarray
    static: np.ndarray
    thresholds: np.ndarray
    min_range: float
    max_range: float
    min_object_beams: int
    normal: np.ndarray
    u: np.ndarray = field(init=False, repr=False)
    v: np.ndarray = field(init=False, repr=False)
    azimuths: np.ndarray = field(init=False, repr=False)
    windowed: bool = field(init=False)

    def __post_init__(self) -> None:
        n = np.asarray(self.normal, dtype=float)
        d0 = self.directions[self.directions.shape[0] // 2]  # a scanner's boresight
        u = d0 - n * float(d0 @ n)
        u = u / max(float(np.linalg.norm(u)), 1e-300)
        v = np.cross(n, u)
        az = np.arctan2(self.directions @ v, self.directions @ u)
        planar = bool(np.abs(self.directions @ n).max(initial=0.0) <= PLANAR_TOL)
        ordered = bool(np.all(np.diff(az) > 0.0))
        r = np.where(self.static < self.min_range, self.min_range, self.static)
        r = np.where(r > self.max_range, math.inf, r)
        quiet = not bool((r < self.thresholds).any())
        object.__setattr__(self, "u", u)
        object.__setattr__(self, "v", v)
        object.__setattr__(self, "azimuths", az)
        object.__setattr__(self, "windowed", planar and ordered and quiet)


def fan_seen(
    fan: Fan,
    feet_xy: np.ndarray,
    offsets: np.ndarray,
    rotations: np.ndarray,
    half_extents: np.ndarray,
) -> np.ndarray:
    """Whether the fan sees the body at each placement, bool (p,).

    The body at placement ``i`` is the boxes ``feet_xy[i] (z = 0) + offsets[b]`` with rotations
    ``rotations[b]`` and ``half_extents[b]`` (one heading for all placements).

    Args:
        fan: the sensor.
        feet_xy: the placements [m], (p, 2).
        offsets: the boxes' centres relative to the feet point [m], (k, 3).
        rotations: ``R_world_box``, (k, 3, 3); half_extents: [m], (k, 3).
    """
    feet = np.ascontiguousarray(feet_xy, dtype=float).reshape(-1, 2)
    if jit.ENABLED and fan.windowed:
        return np.asarray(
            _kernels().fan_seen(
                fan.origin,
                fan.directions,
                fan.azimuths,
                fan.u,
                fan.v,
                fan.normal,
                fan.static,
                fan.thresholds,
                float(fan.min_range),
                float(fan.max_range),
                int(fan.min_object_beams),
                feet,
                np.ascontiguousarray(offsets, dtype=float),
                np.ascontiguousarray(rotations, dtype=float),
                np.ascontiguousarray(half_extents, dtype=float),
            ),
            dtype=bool,
        )
    return fan_seen_reference(fan, feet, offsets, rotations, half_extents)


def fan_seen_reference(
    fan: Fan,
    feet_xy: np.ndarray,
    offsets: np.ndarray,
    rotations: np.ndarray,
    half_extents: np.ndarray,
) -> np.ndarray:
    """:func:`fan_seen` in numpy, one placement at a time, from the cell's primitives
    (:func:`~fenceless.cell.sensors.beam_geometry.ray_box_ranges`,
    :func:`~fenceless.safety.sensing.object_runs`): the reference of the kernel."""
    feet = np.asarray(feet_xy, dtype=float).reshape(-1, 2)
    out = np.zeros(feet.shape[0], dtype=bool)
    lift = np.zeros(3)
    for i, xy in enumerate(feet):
        lift[:2] = xy
        boxes = OrientedBoxes.trusted(offsets + lift, rotations, half_extents)
        r = np.minimum(fan.static, ray_box_ranges(fan.origin, fan.directions, boxes, fan.max_range))
        r = np.where(r < fan.min_range, fan.min_range, r)
        r = np.where(r > fan.max_range, math.inf, r)
        out[i] = bool(object_runs(r < fan.thresholds, fan.min_object_beams).any())
    return out


def echo_seen(
    beams: Sequence[Beam],
    static: np.ndarray,
    thresholds: np.ndarray,
    min_ranges: np.ndarray,
    max_ranges: np.ndarray,
    boxes: OrientedBoxes,
) -> np.ndarray:
    """Whether each nearest-echo sensor sees the boxes, bool (n,): its reading (the smaller of
    its static echo and the boxes' exact nearest point in its beam, then the range limits) below
    its threshold. All arrays (n,) [m]."""
    if not beams:
        return np.zeros(0, dtype=bool)
    r = np.minimum(static, nearest_ranges_in_beams(beams, boxes))
    r = np.where(r < min_ranges, min_ranges, r)
    r = np.where(r > max_ranges, math.inf, r)
    return np.asarray(r < thresholds)


_KERNELS: ModuleType | None = None


def _kernels() -> ModuleType:
    """:mod:`fenceless.experiments.coverage.sight_kernels`, imported at the first use."""
    global _KERNELS
    if _KERNELS is None:
        from fenceless.experiments.coverage import sight_kernels

        _KERNELS = sight_kernels
    return _KERNELS
