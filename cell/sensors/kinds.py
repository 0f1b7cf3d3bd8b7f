"""The sensor kinds of the cell: what each looks like as a
:class:`~fenceless.safety.sensing.SensorSpec`.

* ``laser`` (:func:`laser_distance_sensor`) -- one ray along the sensor's x axis.
* ``ultrasonic`` (:func:`ultrasonic_sensor`) -- a cone or fan of rays around the x axis; ONE range
  per update, the nearest echo over the beam (a sonar hears the first echo, not a direction).
* ``scanner`` (:func:`safety_laser_scanner`) -- a fan of rays in the sensor's x-y plane, one range
  per ray; **safety-rated** (``SensorSpec.safety_rated``: a type 3 ESPE that locks out within its
  response time when its measurement freezes, :mod:`fenceless.cell.sensors.self_test`). The
  rangers and the laser are not.

**Adding a kind** is one factory here, registered with :func:`register_sensor_kind` under its
name, the prefix of the fixture frames that mount it (``mount_<prefix>...``) and the cell's
default settings. The simulation (:mod:`fenceless.cell.sensors.sim`) is generic: it casts a spec's
rays and reduces them per ``SensorSpec.nearest_echo``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from fenceless.cell.errors import CellError
from fenceless.safety.sensing import SensorSpec

# --------------------------------------------------------------------------------------------
# Poses and factories
# --------------------------------------------------------------------------------------------


def _check_pose(name: str, T_world_sensor: np.ndarray) -> np.ndarray:
    """``T_world_sensor`` as a validated 4x4 rigid transform, or a CellError."""
    T = np.asarray(T_world_sensor, dtype=float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise CellError(
            f"sensor {name!r}: T_world_sensor has shape {T.shape}, expected a finite 4x4 "
            "homogeneous transform"
        )
    R = T[:3, :3]
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or not abs(np.linalg.det(R) - 1.0) < 1e-6:
        raise CellError(
            f"sensor {name!r}: the rotation of T_world_sensor is not orthonormal with det +1 "
            f"(got det {np.linalg.det(R):.6g}); expected a rigid transform"
        )
    if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0], atol=1e-9):
        raise CellError(
            f"sensor {name!r}: last row of T_world_sensor is {T[3].tolist()}, expected [0, 0, 0, 1]"
        )
    return T


def sensor_pose(
    position: Sequence[float], yaw: float = 0.0, pitch: float = 0.0, roll: float = 0.0
) -> np.ndarray:
    """A 4x4 ``T_world_sensor`` from a position [m] and Z-Y-X Euler angles [rad].

    ``yaw`` turns the sensor's x axis (its boresight) about world z, ``pitch`` tilts it (positive
    pitch points it down, the right-hand rotation about the sensor's y axis), ``roll`` spins it
    about its boresight. Shape (4, 4).
    """
    cz, sz = math.cos(yaw), math.sin(yaw)
    cy, sy = math.cos(pitch), math.sin(pitch)
    cx, sx = math.cos(roll), math.sin(roll)
    Rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    Ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    T = np.eye(4)
    T[:3, :3] = Rz @ Ry @ Rx
    p = np.asarray(position, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise CellError(f"position={position!r}: expected a finite (x, y, z) in metres")
    T[:3, 3] = p
    return T


def laser_distance_sensor(
    name: str,
    T_world_sensor: np.ndarray,
    max_range: float = 20.0,
    min_range: float = 0.05,
    rate_hz: float = 1000.0,
    noise_std: float = 0.002,
    dropout: float = 0.0,
) -> SensorSpec:
    """A laser distance sensor: one ray along the sensor's x axis.

    Defaults are those of a long-range laser time-of-flight/triangulation distance sensor
    (the paper's assumption: rate of 1 kHz or better, millimetre noise).

    Args:
        name: unique sensor name.
        T_world_sensor: sensor pose in the world, shape (4, 4); the ray is its x axis.
        max_range: longest range [m]. min_range: shortest range [m].
        rate_hz: update rate [Hz]. noise_std: Gaussian range noise [m].
        dropout: probability that an update gives NaN.
    """
    T = _check_pose(name, T_world_sensor)
    return SensorSpec(
        name=name,
        kind="laser",
        position_in_world=T[:3, 3].copy(),
        ray_directions_in_world=T[:3, 0].reshape(1, 3).copy(),
        min_range=min_range,
        max_range=max_range,
        rate_hz=rate_hz,
        noise_std=noise_std,
        dropout=dropout,
    )


def cone_directions(fov_deg: float, n_rays: int) -> np.ndarray:
    """Unit directions filling a cone of full angle ``fov_deg`` around +x, shape (n_rays, 3).

    Ray 0 is the axis; the others follow a golden-angle spiral with ``cos`` of the off-axis angle
    evenly spaced (equal solid angle per ray), the last one on the cone's edge.
    """
    if not (math.isfinite(fov_deg) and 0.0 < fov_deg < 180.0):
        raise CellError(f"fov_deg={fov_deg!r}: expected a full cone angle in (0, 180) degrees")
    if isinstance(n_rays, bool) or not isinstance(n_rays, int) or n_rays < 1:
        raise CellError(f"n_rays={n_rays!r}: expected an integer >= 1")
    if n_rays == 1:
        return np.array([[1.0, 0.0, 0.0]])
    half = math.radians(fov_deg) / 2.0
    k = np.arange(n_rays)
    cos_theta = 1.0 - (1.0 - math.cos(half)) * k / (n_rays - 1)
    sin_theta = np.sqrt(np.clip(1.0 - cos_theta**2, 0.0, None))
    phi = k * math.pi * (3.0 - math.sqrt(5.0))
    return np.stack([cos_theta, sin_theta * np.cos(phi), sin_theta * np.sin(phi)], axis=1)


def fan_directions(fov_deg: float, vertical_fov_deg: float, n_rays: int) -> np.ndarray:
    """Unit directions of a fan beam around +x, shape (n, 3), n close to ``n_rays``.

    A grid of azimuths in ``[-fov/2, fov/2]`` (about z) and elevations in
    ``[-vertical_fov/2, vertical_fov/2]`` (about y), with three elevations (one if
    ``n_rays < 6``) and as many azimuths as ``n_rays`` allows (at least 2).
    """
    for label, v in (("fov_deg", fov_deg), ("vertical_fov_deg", vertical_fov_deg)):
        if not (math.isfinite(v) and 0.0 < v < 180.0):
            raise CellError(f"{label}={v!r}: expected a full angle in (0, 180) degrees")
    if isinstance(n_rays, bool) or not isinstance(n_rays, int) or n_rays < 2:
        raise CellError(f"n_rays={n_rays!r}: expected an integer >= 2 for a fan beam")
    n_el = 3 if n_rays >= 6 else 1
    n_az = max(2, n_rays // n_el)
    az = np.radians(np.linspace(-fov_deg / 2.0, fov_deg / 2.0, n_az))
    el = (
        np.radians(np.linspace(-vertical_fov_deg / 2.0, vertical_fov_deg / 2.0, n_el))
        if n_el > 1
        else np.zeros(1)
    )
    grid_az, grid_el = np.meshgrid(az, el, indexing="ij")
    a, e = grid_az.ravel(), grid_el.ravel()
    return np.stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)], axis=1)


def ultrasonic_sensor(
    name: str,
    T_world_sensor: np.ndarray,
    fov_deg: float = 30.0,
    n_rays: int = 37,
    max_range: float = 7.0,
    min_range: float = 0.2,
    rate_hz: float = 20.0,
    noise_std: float = 0.01,
    dropout: float = 0.0,
    vertical_fov_deg: float | None = None,
) -> SensorSpec:
    """An ultrasonic sensor: a cone of rays around the sensor's x axis, nearest echo wins.

    Defaults are those of a low-cost long-range ultrasonic ranger like the paper's (about
    0.2-7 m, a beam of about 30 degrees, 10-20 Hz, centimetre noise). The reading is one range.

    Args:
        name: unique sensor name.
        T_world_sensor: sensor pose in the world, shape (4, 4); the cone axis is its x axis.
        fov_deg: full cone angle [deg]. n_rays: rays sampling the cone (>= 1).
        max_range, min_range: range limits [m]. rate_hz: update rate [Hz].
        noise_std: Gaussian noise on the reported range [m].
        dropout: probability that an update gives NaN.
        vertical_fov_deg: if given, the beam is a fan instead of a round cone: ``fov_deg``
            across (about the sensor z axis) and ``vertical_fov_deg`` up-down, sampled on an
            ``n_rays``-ray grid (see :func:`fan_directions`); wide-beam ultrasonic rangers have
            such elliptical beams.
    """
    T = _check_pose(name, T_world_sensor)
    local: np.ndarray
    half_az = math.radians(fov_deg) / 2.0
    if vertical_fov_deg is None:
        local = cone_directions(fov_deg, n_rays)
        half = (half_az, half_az)
    else:
        local = fan_directions(fov_deg, vertical_fov_deg, n_rays)
        # The beam is the rectangular pyramid |azimuth| <= fov/2, |y-z slope| <= tan(vfov/2)
        # (fenceless.cell.sensors.beam_geometry); the grid of rays is a sample of it (its corner
        # rays lie a little outside, where the pyramid's faces narrow).
        half = (half_az, math.radians(vertical_fov_deg) / 2.0)
    dirs = local @ T[:3, :3].T
    return SensorSpec(
        name=name,
        kind="ultrasonic",
        position_in_world=T[:3, 3].copy(),
        ray_directions_in_world=dirs,
        min_range=min_range,
        max_range=max_range,
        rate_hz=rate_hz,
        noise_std=noise_std,
        dropout=dropout,
        nearest_echo=True,
        R_world_sensor=T[:3, :3].copy(),
        beam_half_angles_rad=half,
    )


def scanner_angles(fov_deg: float, resolution_deg: float) -> np.ndarray:
    """Beam angles [rad] about the sensor's z axis, from -fov/2 to +fov/2 inclusive, shape (n,).

    ``n = round(fov / resolution) + 1`` (541 beams for 270 degrees at 0.5 degrees).
    """
    if not (math.isfinite(fov_deg) and 0.0 < fov_deg <= 360.0):
        raise CellError(f"fov_deg={fov_deg!r}: expected a scan angle in (0, 360] degrees")
    if not (math.isfinite(resolution_deg) and 0.0 < resolution_deg <= fov_deg):
        raise CellError(
            f"resolution_deg={resolution_deg!r}: expected an angle in (0, fov_deg={fov_deg}]"
        )
    steps = fov_deg / resolution_deg
    n_steps = round(steps)
    if abs(steps - n_steps) > 1e-6:
        raise CellError(
            f"fov_deg={fov_deg} is not a whole number of resolution_deg={resolution_deg} steps; "
            "expected fov_deg / resolution_deg to be an integer"
        )
    if fov_deg >= 360.0 - 1e-9:  # a full circle: do not cast the same beam twice
        return np.radians(-180.0 + resolution_deg * np.arange(n_steps))
    return np.radians(np.linspace(-fov_deg / 2.0, fov_deg / 2.0, n_steps + 1))


SCANNER_MULTIPLE_SAMPLING = 2
"""Scans a safety laser scanner needs to switch (SICK's "multiple sampling", preset n = 2)."""

S300_BASIC_RESPONSE_TIME_S = 0.080
"""SICK S300's basic response time t_B [s] with 2x multiple sampling: Operating Instructions
8010948/YY96/2016-02-17, pp. 58, 64 and 118 ("after a half basic response time (40 ms)");
Rockwell 442L-UM005B-EN-P (SafeZone Mini, the S300 Mini), p. 84, Table 16: 80 ms at 2x sampling,
+40 ms per further sample (so 40 ms per scan). The cell's scanner scans at 25 Hz (40 ms), so
its default response time, :data:`SCANNER_MULTIPLE_SAMPLING` scan periods, is this figure."""


def safety_laser_scanner(
    name: str,
    T_world_sensor: np.ndarray,
    fov_deg: float = 270.0,
    resolution_deg: float = 0.5,
    max_range: float = 5.5,
    min_range: float = 0.05,
    rate_hz: float = 25.0,
    noise_std: float = 0.01,
    dropout: float = 0.0,
    safety_rated: bool = True,
    response_time_s: float | None = None,
) -> SensorSpec:
    """A 2D safety laser scanner: a fan of rays in the sensor's x-y plane, centred on +x.

    Defaults are those of an industrial safety laser scanner (270 degree scan, about 0.5 degree
    resolution, a 40 ms scan cycle, protective-field range of about 5.5 m, centimetre noise).
    Mount it with z up at leg height (about 0.1-0.3 m above the floor) to see legs.

    Args:
        name: unique sensor name.
        T_world_sensor: scanner pose in the world, shape (4, 4); beams lie in its x-y plane.
        fov_deg: scan angle [deg]. resolution_deg: angle between beams [deg].
        max_range, min_range: range limits [m]. rate_hz: scans per second [Hz].
        noise_std: Gaussian noise per beam [m]. dropout: probability that a beam gives NaN.
        safety_rated: a type 3 ESPE that tests itself (default); False for a measurement
            LiDAR without self-test.
        response_time_s: a rated scanner's response time [s] (default
            :data:`SCANNER_MULTIPLE_SAMPLING` scan periods: 80 ms at 25 Hz, the SICK S300's
            basic response time :data:`S300_BASIC_RESPONSE_TIME_S`).
    """
    T = _check_pose(name, T_world_sensor)
    if safety_rated and response_time_s is None:
        response_time_s = SCANNER_MULTIPLE_SAMPLING / rate_hz if rate_hz > 0.0 else None
    a = scanner_angles(fov_deg, resolution_deg)
    local = np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=1)
    return SensorSpec(
        name=name,
        kind="scanner",
        position_in_world=T[:3, 3].copy(),
        ray_directions_in_world=local @ T[:3, :3].T,
        R_world_sensor=T[:3, :3].copy(),
        min_range=min_range,
        max_range=max_range,
        rate_hz=rate_hz,
        noise_std=noise_std,
        dropout=dropout,
        safety_rated=safety_rated,
        response_time_s=response_time_s,
    )


# --------------------------------------------------------------------------------------------
# Registry
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SensorKind:
    """A sensor kind the cell can mount.

    Attributes:
        name: the kind's name (``SensorSpec.kind``).
        mount_prefix: fixture frames called ``mount_<mount_prefix><id>`` carry one such sensor,
            named ``<mount_prefix><id>``.
        make: ``(name, T_world_sensor, **settings) -> SensorSpec``.
        defaults: the cell's settings for the factory (read-only mapping).
    """

    name: str
    mount_prefix: str
    make: Callable[..., SensorSpec] = field(repr=False)
    defaults: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "defaults", MappingProxyType(dict(self.defaults)))


SENSOR_KINDS: dict[str, SensorKind] = {}
"""Every sensor kind by name."""


def register_sensor_kind(
    name: str, mount_prefix: str, make: Callable[..., SensorSpec], **defaults: Any
) -> SensorKind:
    """Register a sensor kind (see :class:`SensorKind`); returns it.

    Raises:
        CellError: the name or the mount prefix is taken.
    """
    for k in SENSOR_KINDS.values():
        if k.name == name or k.mount_prefix == mount_prefix:
            raise CellError(
                f"sensor kind {name!r} (mount prefix {mount_prefix!r}) clashes with {k.name!r}"
            )
    kind = SensorKind(name, mount_prefix, make, defaults)
    SENSOR_KINDS[name] = kind
    return kind


register_sensor_kind("scanner", "scanner_", safety_laser_scanner)
register_sensor_kind(
    "ultrasonic",
    "us_",
    ultrasonic_sensor,
    # The cell's wide-beam rangers: 60 deg across, 8 deg up-down, 40 Hz (fast enough for
    # three-sample differences), 27 rays (9 across, 3 rows).
    fov_deg=60.0,
    vertical_fov_deg=8.0,
    n_rays=27,
    rate_hz=40.0,
)
register_sensor_kind("laser", "laser_", laser_distance_sensor)
