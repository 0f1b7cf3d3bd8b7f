"""Tests of fenceless.safety.method.localization: two-circle fix, least-squares fix, surface-range
correction and the live range localizer."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fenceless.safety.errors import SafetyError
from fenceless.safety.method.localization import (
    InconsistentFixError,
    RangeLocalizer,
    RangeSensorGeometry,
    locate_least_squares,
    locate_two,
    surface_to_centre_ranges,
)
from fenceless.safety.sensing import SensorSpec


def test_two_circle_fix_recovers_a_3_4_5_point_on_the_chosen_side() -> None:
    """Sensors (0,0) and (6,0) reading 5 and 5 put the worker at (3, ±4); side picks the sign."""
    left = locate_two(np.array([0.0, 0.0]), 5.0, np.array([6.0, 0.0]), 5.0, side=+1)
    right = locate_two(np.array([0.0, 0.0]), 5.0, np.array([6.0, 0.0]), 5.0, side=-1)
    np.testing.assert_allclose(left, [3.0, 4.0], atol=1e-12)
    np.testing.assert_allclose(right, [3.0, -4.0], atol=1e-12)


def test_side_is_relative_to_the_directed_baseline() -> None:
    """Swapping the sensors flips which mirror root side=+1 means (left of S1 -> S2)."""
    p = locate_two(np.array([6.0, 0.0]), 5.0, np.array([0.0, 0.0]), 5.0, side=+1)
    np.testing.assert_allclose(p, [3.0, -4.0], atol=1e-12)


def test_paper_layout_gives_the_table2_worker_position() -> None:
    """Sensors (3,0), (6,0) reading 5√t, 4√t at t = 7π/10 give x = 1.5t + 4.5: (7.7987, 5.6525)."""
    t = 7 * math.pi / 10
    p = locate_two(np.array([3.0, 0.0]), 5 * math.sqrt(t), np.array([6.0, 0.0]), 4 * math.sqrt(t))
    assert p[0] == pytest.approx(1.5 * t + 4.5, abs=1e-12)
    np.testing.assert_allclose(p, [7.7987, 5.6525], atol=5e-5)


def test_tangent_circles_give_their_single_point() -> None:
    """Circles of radius 1 and 3 around sensors 4 m apart touch at (1, 0) on either side."""
    for side in (+1, -1):
        p = locate_two(np.array([0.0, 0.0]), 1.0, np.array([4.0, 0.0]), 3.0, side=side)
        np.testing.assert_allclose(p, [1.0, 0.0], atol=1e-12)


@pytest.mark.parametrize(
    ("r1", "r2", "what"),
    [(1.0, 2.0, "apart"), (0.5, 6.0, "nested")],
)
def test_circles_that_do_not_meet_raise(r1: float, r2: float, what: str) -> None:
    """Inconsistent readings (circles apart or one inside the other) raise, naming the radii."""
    with pytest.raises(SafetyError, match="do not meet"):
        locate_two(np.array([0.0, 0.0]), r1, np.array([4.0, 0.0]), r2)


@pytest.mark.parametrize("bad", [math.nan, math.inf, 0.0, -1.0])
def test_invalid_range_raises(bad: float) -> None:
    """NaN, inf (no echo), zero and negative ranges are rejected with the value in the message."""
    with pytest.raises(SafetyError, match="range1"):
        locate_two(np.array([0.0, 0.0]), bad, np.array([4.0, 0.0]), 3.0)


def test_coincident_sensors_bad_side_and_bad_shape_raise() -> None:
    """Two sensors at one point, a side other than ±1 and a 3-D sensor position are rejected."""
    with pytest.raises(SafetyError, match="coincide"):
        locate_two(np.array([1.0, 1.0]), 2.0, np.array([1.0, 1.0]), 2.0)
    with pytest.raises(SafetyError, match="side"):
        locate_two(np.array([0.0, 0.0]), 5.0, np.array([6.0, 0.0]), 5.0, side=0)
    with pytest.raises(SafetyError, match="shape"):
        locate_two(np.array([0.0, 0.0, 0.0]), 5.0, np.array([6.0, 0.0]), 5.0)


def test_least_squares_with_exact_ranges_has_zero_residual() -> None:
    """Three non-collinear sensors with exact ranges recover the point with residual ~0."""
    S = np.array([[0.0, 0.0], [5.0, 0.0], [0.0, 5.0]])
    p = np.array([1.5, 2.0])
    fix = locate_least_squares(S, np.hypot(*(S - p).T))
    np.testing.assert_allclose(fix.position, p, atol=1e-9)
    assert fix.residual < 1e-9


def test_least_squares_with_two_sensors_matches_the_closed_form() -> None:
    """With two consistent ranges the least-squares fix is the chosen closed-form root."""
    S = np.array([[3.0, 0.0], [6.0, 0.0]])
    r = np.array([5.0, 4.0]) * math.sqrt(2.0)
    fix = locate_least_squares(S, r, side=+1)
    np.testing.assert_allclose(fix.position, locate_two(S[0], r[0], S[1], r[1]), atol=1e-9)


def test_least_squares_residual_of_two_circles_apart_is_half_the_gap() -> None:
    """Circles apart by a gap g: the best point splits the gap, RMS residual g/2."""
    S = np.array([[0.0, 0.0], [4.0, 0.0]])
    fix = locate_least_squares(S, np.array([1.0, 2.0]))  # gap g = 1
    np.testing.assert_allclose(fix.position, [1.5, 0.0], atol=1e-9)
    assert fix.residual == pytest.approx(0.5, abs=1e-9)
    with pytest.raises(SafetyError, match="inconsistent"):
        locate_least_squares(S, np.array([1.0, 2.0]), max_residual=0.1)


def test_least_squares_residual_tracks_range_noise() -> None:
    """Noisy ranges (σ = 1 cm, seeded) from 4 sensors: fix within 3 cm, residual ~ noise."""
    rng = np.random.default_rng(7)
    S = np.array([[0.0, 0.0], [6.0, 0.0], [6.0, 6.0], [0.0, 6.0]])
    p = np.array([2.0, 3.5])
    r = np.hypot(*(S - p).T) + rng.normal(0.0, 0.01, 4)
    fix = locate_least_squares(S, r)
    assert np.hypot(*(fix.position - p)) < 0.03
    assert 0.0 < fix.residual < 0.03


def test_least_squares_rejects_missing_readings_and_bad_shapes() -> None:
    """A NaN range, one sensor only and mismatched lengths raise SafetyError."""
    S = np.array([[0.0, 0.0], [4.0, 0.0]])
    with pytest.raises(SafetyError, match="not finite"):
        locate_least_squares(S, np.array([1.0, math.nan]))
    with pytest.raises(SafetyError, match="n >= 2"):
        locate_least_squares(S[:1], np.array([1.0]))
    with pytest.raises(SafetyError, match="one per sensor"):
        locate_least_squares(S, np.array([1.0, 2.0, 3.0]))


def test_surface_ranges_corrected_by_body_radius_locate_the_centre() -> None:
    """A body of radius 0.2 at (3, 4): surface ranges + 0.2 give the centre exactly."""
    S = np.array([[0.0, 0.0], [6.0, 0.0]])
    centre = np.array([3.0, 4.0])
    surface = np.hypot(*(S - centre).T) - 0.2
    r = surface_to_centre_ranges(surface, 0.2)
    np.testing.assert_allclose(locate_two(S[0], r[0], S[1], r[1]), centre, atol=1e-12)
    with pytest.raises(SafetyError, match="body_radius"):
        surface_to_centre_ranges(surface, -0.1)


# ---------------------------------------------------------------- live localization


def _cone(name: str, xy: tuple[float, float], heading_deg: float, half_deg: float = 15.0):
    a = np.radians(heading_deg + np.linspace(-half_deg, half_deg, 7))
    return SensorSpec(
        name=name,
        kind="ultrasonic",
        position_in_world=np.array([xy[0], xy[1], 1.0]),
        ray_directions_in_world=np.stack([np.cos(a), np.sin(a), np.zeros(7)], axis=1),
        min_range=0.2,
        max_range=7.0,
        rate_hz=20.0,
        nearest_echo=True,
    )


def _localizer(specs, **kw: float) -> RangeLocalizer:
    args = {"body_radius_m": 0.15, "fov_margin_deg": 3.0, "max_residual_m": 0.1, **kw}
    return RangeLocalizer(specs, **args)


def _seeing(loc: RangeLocalizer, centre: np.ndarray) -> list[tuple[int, float]]:
    return [
        (i, float(np.hypot(*(centre - g.position_xy))) - loc.body_radius_m)
        for i, g in enumerate(loc.geometry)
    ]


def _robot_at_origin(pts: np.ndarray) -> np.ndarray:
    return np.hypot(pts[:, 0], pts[:, 1])


def test_sensor_geometry_is_the_floor_projection_of_the_beam() -> None:
    """Boresight = mean ray direction in xy, half-angle = widest ray, position = xy."""
    g = RangeSensorGeometry.of(_cone("a", (2.0, 1.0), 180.0, half_deg=20.0))
    np.testing.assert_allclose(g.position_xy, [2.0, 1.0])
    np.testing.assert_allclose(g.boresight_xy, [-1.0, 0.0], atol=1e-12)
    assert math.degrees(g.half_angle) == pytest.approx(20.0)
    assert g.arc_xy.shape == (7, 2)


def test_a_vertical_sensor_cannot_locate_in_the_floor_plane() -> None:
    """A sensor looking straight down is refused with the reason."""
    down = SensorSpec(
        name="down",
        kind="laser",
        position_in_world=np.array([0.0, 0.0, 2.0]),
        ray_directions_in_world=np.array([[0.0, 0.0, -1.0]]),
        min_range=0.05,
        max_range=4.0,
        rate_hz=50.0,
    )
    with pytest.raises(SafetyError, match="vertically"):
        RangeSensorGeometry.of(down)


def test_locate_picks_the_root_in_view_and_caches_the_fix() -> None:
    """Two cones facing -x: the fix in front of them, the same readings give the same fix."""
    loc = _localizer([_cone("a", (4.0, 0.6), 191.3), _cone("b", (4.0, -0.6), 168.7)])
    centre = np.array([2.0, 0.1])
    times = {"a": 1.0, "b": 1.02}
    fix = loc.locate(_seeing(loc, centre), times, _robot_at_origin)
    assert fix is not None
    np.testing.assert_allclose(fix.position, centre, atol=1e-9)
    assert fix.t == pytest.approx(1.01) and fix.sensors == ("a", "b") and fix.residual == 0.0
    shifted = centre + np.array([0.3, 0.0])
    assert loc.locate(_seeing(loc, shifted), times, _robot_at_origin) is fix  # cached
    loc.forget()
    moved = loc.locate(_seeing(loc, shifted), times, _robot_at_origin)
    assert moved is not None and moved is not fix
    np.testing.assert_allclose(moved.position, shifted, atol=1e-9)


def test_when_both_roots_are_in_view_the_one_nearer_the_robot_is_taken() -> None:
    """Sensors facing each other across the worker cannot tell the mirror roots apart: the fix
    is the root nearer to the robot (conservative)."""
    loc = _localizer([_cone("a", (0.0, -2.0), 90.0, 60.0), _cone("b", (0.0, 2.0), -90.0, 60.0)])
    centre = np.array([0.8, 0.3])
    mirror = np.array([-0.8, 0.3])
    assert max(loc.fov_excess(i, mirror)[1] for i in (0, 1)) < 0.0  # both roots in view

    def near_robot_at(x: float):
        return lambda pts: np.hypot(pts[:, 0] - x, pts[:, 1])

    fix = loc.locate(_seeing(loc, centre), {"a": 0.0, "b": 0.0}, near_robot_at(1.0))
    assert fix is not None
    np.testing.assert_allclose(fix.position, centre, atol=1e-9)
    loc.forget()
    fix = loc.locate(_seeing(loc, centre), {"a": 0.0, "b": 0.0}, near_robot_at(-1.0))
    assert fix is not None
    np.testing.assert_allclose(fix.position, mirror, atol=1e-9)


def test_one_seeing_sensor_gives_no_fix_but_an_echo_arc() -> None:
    """With one sensor there is no fix; its echo arc is range + body radius along every ray."""
    spec = _cone("a", (4.0, 0.0), 180.0)
    loc = _localizer([spec, _cone("b", (4.0, -1.0), 180.0)])
    assert loc.locate([(0, 2.0)], {"a": 0.0}, _robot_at_origin) is None
    arc = loc.echo_arc(0, 2.0)
    np.testing.assert_allclose(np.hypot(*(arc - [4.0, 0.0]).T), 2.15)
    assert arc.shape == (7, 2)


def test_a_fix_outside_a_cone_by_more_than_the_margin_is_inconsistent() -> None:
    """Circles that meet only where one cone cannot see raise InconsistentFixError."""
    loc = _localizer([_cone("a", (4.0, 0.6), 191.3), _cone("b", (4.0, -0.6), 168.7)])
    beside = np.array([4.0, 0.0])  # on the baseline, beside both sensors
    with pytest.raises(InconsistentFixError, match="field of view"):
        loc.locate(_seeing(loc, beside), {"a": 0.0, "b": 0.0}, _robot_at_origin)


def test_circles_that_do_not_meet_make_an_inconsistent_fix() -> None:
    """Ranges whose circles miss each other by more than max_residual_m are inconsistent."""
    loc = _localizer([_cone("a", (4.0, 0.6), 191.3), _cone("b", (4.0, -0.6), 168.7)])
    with pytest.raises(InconsistentFixError, match="residual"):
        loc.locate([(0, 0.3), (1, 0.3)], {"a": 0.0, "b": 0.0}, _robot_at_origin)
    tolerant = _localizer(
        [_cone("a", (4.0, 0.6), 191.3), _cone("b", (4.0, -0.6), 168.7)], max_residual_m=1.0
    )
    with pytest.raises(InconsistentFixError, match="field of view"):
        tolerant.locate([(0, 0.3), (1, 0.3)], {"a": 0.0, "b": 0.0}, _robot_at_origin)
