"""The coverage map's fast path gives the reference's verdicts.

* ``CoverageProbe.seen_many`` (the batch verdicts of :mod:`fenceless.experiments.coverage.sight`)
  against ``CoverageProbe.seen`` (the cell's sensor model and the safeguard's own foreground
  filter, one placement at a time), on the default cell's three scanners and eight rangers;
* the compiled fan kernel against its numpy reference, on real and tilted fans;
* ``CoverageProbe.standable_many`` (exact box-box depths) against ``CoverageProbe.standable``
  (PyBullet's ``getClosestPoints`` on the real bodies), and the depth on known cases;
* headings a half turn apart are the same body (computed once).
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from fenceless.cell.cell import Cell
from fenceless.cell.sensors.kinds import safety_laser_scanner, sensor_pose
from fenceless.cell.sim.world import quiet_stdout
from fenceless.experiments.coverage.probe import CoverageProbe
from fenceless.experiments.coverage.sight import Fan, fan_seen, fan_seen_reference
from fenceless.experiments.coverage.standing import penetration_depths
from fenceless.safety import jit

SAFEGUARDS = ("zones", "predictive", "predictive_zones")


@pytest.fixture(scope="module")
def probes() -> Iterator[dict[str, CoverageProbe]]:
    """A probe per safeguard on one default cell (three scanners, eight rangers)."""
    with quiet_stdout(), Cell() as cell:
        yield {n: CoverageProbe(cell, n) for n in SAFEGUARDS}


def _placements(rng: np.random.Generator) -> np.ndarray:
    """Feet points [m]: anywhere in the map, and crowded around the table, the feeders and the
    pedestal (fixture echoes, shadows, obstacles)."""
    return np.vstack(
        [rng.uniform(-3.8, 3.8, (150, 2)), rng.uniform([-0.6, -1.2], [1.8, 1.8], (200, 2))]
    )


@pytest.mark.parametrize("name", SAFEGUARDS)
def test_batch_verdicts_equal_the_safeguards_own_filter(probes, name) -> None:
    """On 350 placements x 5 random headings, seen_many names exactly the sensors whose
    noise-free reading passes the safeguard's filter (probe.seen), with and without the cull."""
    probe = probes[name]
    rng = np.random.default_rng(sum(map(ord, name)))
    pts = _placements(rng)
    seen, tried = 0, 0
    for h in rng.uniform(-math.pi, math.pi, 5):
        every = np.ones((pts.shape[0], len(probe.sensor_names)), dtype=bool)
        fast = probe.seen_many(pts, float(h), probe.candidates(pts))
        np.testing.assert_array_equal(fast, probe.seen_many(pts, float(h), every))
        ref = np.array([probe.seen(p, float(h)) for p in pts])
        np.testing.assert_array_equal(fast, ref)
        seen, tried = seen + int(ref.sum()), tried + ref.size
    assert 0.05 * tried < seen < 0.95 * tried  # both verdicts are common


@pytest.mark.skipif(not jit.enabled(), reason="the kernels are switched off")
@pytest.mark.parametrize("min_beams", [1, 2, 4])
def test_fan_kernel_equals_its_numpy_reference(probes, min_beams) -> None:
    """A real scanner (its fixture background) and a tilted 360 deg fan with random thresholds:
    kernel and reference agree on every placement, some seen and some not."""
    probe = probes["zones"]
    rng = np.random.default_rng(min_beams)
    real = probe._fans[0][1]
    fans = [
        Fan(
            real.origin, real.directions, real.static, real.thresholds, real.min_range,
            real.max_range, min_beams, real.normal,
        ),
        _tilted_fan(rng, min_beams),
    ]  # fmt: skip
    pts = _placements(rng)
    for fan in fans:
        assert fan.windowed
        for h in rng.uniform(-math.pi, math.pi, 3):
            parts = probe.body_parts(float(h))
            got = fan_seen(fan, pts, *parts)
            ref = fan_seen_reference(fan, pts, *parts)
            np.testing.assert_array_equal(got, ref)
            assert 0 < got.sum() < got.size


def _tilted_fan(rng: np.random.Generator, min_beams: int) -> Fan:
    """A 360 deg scanner 0.6 m up, tilted 8 deg, with random finite thresholds."""
    T = sensor_pose((0.4, -0.3, 0.6), yaw=0.7, pitch=math.radians(8.0), roll=0.1)
    spec = safety_laser_scanner("tilted", T, fov_deg=360.0, resolution_deg=0.5, max_range=4.0)
    n = spec.n_rays
    static = np.where(rng.random(n) < 0.5, np.inf, rng.uniform(2.5, 4.0, n))
    thresholds = np.where(np.isfinite(static), static - 0.05, np.inf)
    thresholds[rng.random(n) < 0.3] = rng.uniform(0.5, 2.0)  # short thresholds here and there
    return Fan(
        spec.position_in_world, spec.ray_directions_in_world, static, thresholds,
        spec.min_range, spec.max_range, min_beams, T[:3, 2],
    )  # fmt: skip


def test_a_fan_foreground_on_its_own_background_takes_the_reference(probes) -> None:
    """A fan whose static scene is already foreground cannot use windows; the reference runs."""
    real = probes["zones"]._fans[0][1]
    loud = Fan(
        real.origin, real.directions, real.static, real.static + 1.0, real.min_range,
        real.max_range, 2, real.normal,
    )  # fmt: skip
    assert not loud.windowed
    pts = np.array([[2.0, 2.0], [-2.0, -2.0]])
    assert fan_seen(loud, pts, *probes["zones"].body_parts(0.0)).all()


def test_batch_standability_equals_pybullet_on_the_real_bodies(probes) -> None:
    """On 350 placements x 4 headings, the exact box depths judge standability as PyBullet's
    getClosestPoints does on the cell's own bodies (and both verdicts occur)."""
    probe = probes["zones"]
    rng = np.random.default_rng(17)
    pts = _placements(rng)
    near = probe.near_obstacles(pts)
    blocked = 0
    for h in rng.uniform(-math.pi, math.pi, 4):
        fast = probe.standable_many(pts, float(h), near)
        ref = np.array([probe.standable(p, float(h)) for p in pts])
        np.testing.assert_array_equal(fast, ref)
        blocked += int((~ref).sum())
    probe.park()
    assert blocked > 100


def test_penetration_depth_of_known_box_pairs() -> None:
    """Axis-aligned overlap 0.1 m; a 45 deg turned cube's corner 0.05 m into a face; boxes
    0.2 m apart give a negative depth."""
    eye = np.eye(3)[None]
    h = np.array([[0.5, 0.5, 0.5]])
    d = penetration_depths(np.zeros((1, 3)), eye, h, np.array([[0.9, 0.0, 0.0]]), eye, h)
    assert d[0] == pytest.approx(0.1)
    R = Rotation.from_euler("z", 45, degrees=True).as_matrix()[None]
    corner = 0.5 * math.sqrt(2.0)
    c = np.array([[0.5 + corner - 0.05, 0.0, 0.0]])
    assert penetration_depths(np.zeros((1, 3)), eye, h, c, R, h)[0] == pytest.approx(0.05)
    far = np.array([[1.2, 0.0, 0.0]])
    assert penetration_depths(np.zeros((1, 3)), eye, h, far, eye, h)[0] == pytest.approx(-0.2)


def test_headings_a_half_turn_apart_are_one_body_and_others_are_not(probes) -> None:
    """The standing body is symmetric under a half turn (computed once), not under 10 deg."""
    probe = probes["zones"]
    for h in np.radians([0.0, 10.0, 70.0]):
        assert probe.body_key(h) == probe.body_key(h + math.pi)
        assert probe.body_key(h) != probe.body_key(h + math.radians(10.0))
