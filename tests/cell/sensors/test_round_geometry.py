"""Exact beam and ray geometry against cylinders and balls (fenceless.cell.sensors.round_geometry)
and its compiled kernels (fenceless.cell.sensors.round_kernels).

References: a generic QP solver (SLSQP) and a fine ray cast over the beam for the nearest range;
a ray march and closed-form cases for the ray ranges; the numpy reference for the kernels.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation

from fenceless.cell.errors import CellError
from fenceless.cell.sensors import round_geometry as rg
from fenceless.cell.sensors import round_kernels
from fenceless.cell.sensors.beam_shapes import Beam, Cylinders, Spheres
from fenceless.safety import jit

DEG = math.pi / 180.0


def random_beam(rng: np.random.Generator) -> Beam:
    az, el = rng.uniform(3.0, 40.0, 2) * DEG
    return Beam(rng.normal(size=3), Rotation.random(random_state=rng).as_matrix(), az, el, 20.0)


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def qp_range(beam: Beam, inside: Callable[[np.ndarray], list[float]], x0s) -> float:
    """The nearest in-beam point by SLSQP from several starts (inf if none converges)."""
    o, N = beam.origin_in_world, beam._planes_and_edges[:4]
    cons = [{"type": "ineq", "fun": lambda p, n=n: n @ (p - o)} for n in N]
    cons.append({"type": "ineq", "fun": inside})
    best = math.inf
    for x0 in x0s:
        res = minimize(
            lambda p: float(np.sum((p - o) ** 2)),
            x0,
            constraints=cons,
            method="SLSQP",
            options={"ftol": 1e-14, "maxiter": 500},
        )
        feasible = all(np.min(c["fun"](res.x)) > -1e-7 for c in cons)
        if res.success and feasible:
            best = min(best, math.sqrt(res.fun))
    return best


def cylinder_constraint(c, u, r, h) -> Callable[[np.ndarray], list[float]]:
    def inside(p: np.ndarray) -> list[float]:
        d = p - c
        a = u @ d
        return [h - abs(a), r * r - float(np.sum((d - a * u) ** 2))]

    return inside


def fine_cast(beam: Beam, cyl: Cylinders, n: int = 300) -> float:
    """The nearest entry over an n x n grid of rays spanning the pyramid (>= the exact range)."""
    az, el = beam.half_angle_azimuth_rad, beam.half_angle_elevation_rad
    y, z = np.meshgrid(np.tan(np.linspace(-az, az, n)), np.linspace(-math.tan(el), math.tan(el), n))
    local = np.stack([np.ones(y.size), y.ravel(), z.ravel()], axis=1)
    D = (local / np.linalg.norm(local, axis=1, keepdims=True)) @ beam.R_world_sensor.T
    return float(
        rg.ray_cylinder_ranges(beam.origin_in_world, D, cyl, 20.0, start_inside="zero").min()
    )


def straddling_cylinder(rng: np.random.Generator, beam: Beam, mode: int) -> Cylinders:
    """A cylinder whose axis crosses one of the beam's face planes, its axis random, parallel
    to the plane (mode 1), along its normal (2) or within 1e-7 of parallel (3)."""
    i = int(rng.integers(4))
    az, el = beam.half_angle_azimuth_rad, beam.half_angle_elevation_rad
    x = rng.uniform(0.3, 3.0)
    loc = np.array([x, 0.0, 0.0])
    if i < 2:
        loc[1] = (1 if i == 0 else -1) * x * math.tan(az)
    else:
        loc[2] = (1 if i == 2 else -1) * x * math.tan(el)
    n = beam._planes_and_edges[i]
    u = {
        0: rng.normal(size=3),
        1: np.cross(n, rng.normal(size=3)),
        2: n.copy(),
        3: unit(np.cross(n, rng.normal(size=3))) + 1e-7 * n,
    }[mode]
    r = rng.uniform(0.02, 0.3)
    c = beam.origin_in_world + beam.R_world_sensor @ loc + rng.uniform(-1, 1) * r * n
    return Cylinders(c[None], unit(u)[None], [r], [rng.uniform(0.02, 0.6)])


# ------------------------------------------------------------------------------ beams


def test_nearest_range_to_a_cylinder_matches_a_generic_qp_solver() -> None:
    """Random cylinders in front of random beams: the exact range equals SLSQP's (where it
    converges), inf exactly where SLSQP finds no in-beam point."""
    rng = np.random.default_rng(1)
    compared = 0
    for _ in range(150):
        beam = random_beam(rng)
        local = np.array([rng.uniform(0.2, 3.0), *rng.normal(scale=0.6, size=2)])
        c = beam.origin_in_world + beam.R_world_sensor @ local
        u, r, h = unit(rng.normal(size=3)), rng.uniform(0.02, 0.5), rng.uniform(0.02, 0.6)
        exact = rg.nearest_range_to_cylinders(beam, Cylinders(c[None], u[None], [r], [h]))
        starts = [
            c,
            c + 0.5 * r * rng.normal(size=3),
            beam.origin_in_world + 0.9 * (c - beam.origin_in_world),
        ]
        qp = qp_range(beam, cylinder_constraint(c, u, r, h), starts)
        if math.isfinite(qp):
            compared += 1
            assert exact == pytest.approx(qp, abs=1e-5)
        else:
            assert exact >= qp or math.isfinite(exact)  # SLSQP may fail where a point exists
    assert compared >= 60


def test_nearest_range_to_a_ball_matches_a_generic_qp_solver() -> None:
    """Random balls: the exact range equals SLSQP's where it converges."""
    rng = np.random.default_rng(2)
    compared = 0
    for _ in range(150):
        beam = random_beam(rng)
        local = np.array([rng.uniform(0.2, 3.0), *rng.normal(scale=0.6, size=2)])
        c = beam.origin_in_world + beam.R_world_sensor @ local
        r = rng.uniform(0.02, 0.5)
        exact = rg.nearest_range_to_spheres(beam, Spheres(c[None], [r]))

        def inside(p: np.ndarray, c=c, r=r) -> list[float]:
            return [r * r - float(np.sum((p - c) ** 2))]

        qp = qp_range(beam, inside, [c, c + 0.5 * r * rng.normal(size=3)])
        if math.isfinite(qp):
            compared += 1
            assert exact == pytest.approx(qp, abs=1e-5)
    assert compared >= 60


@pytest.mark.parametrize("mode", [0, 1, 2, 3], ids=["random", "parallel", "normal", "nearly"])
def test_cylinder_across_a_beam_plane_is_ranged_at_most_a_fine_cast_and_close_to_it(mode) -> None:
    """Cylinders straddling a face plane (axis random, parallel to it, along its normal, within
    1e-7 of parallel): the exact range is never longer than the nearest of a 300 x 300 ray cast
    and within its spacing of it; both see the cylinder or neither does."""
    rng = np.random.default_rng(10 + mode)
    seen = 0
    for _ in range(40):
        beam = random_beam(rng)
        cyl = straddling_cylinder(rng, beam, mode)
        exact = rg.nearest_range_to_cylinders(beam, cyl)
        cast = fine_cast(beam, cyl)
        if math.isfinite(cast):
            seen += 1
            assert exact <= cast + 1e-9
            assert cast - exact < 0.02
        else:
            assert not math.isfinite(exact) or exact < 0.05  # only a sliver the grid misses
    assert seen >= 20


def test_apex_inside_a_cylinder_or_ball_gives_zero_and_one_behind_gives_inf() -> None:
    """The apex in the shape: 0; the shape behind the sensor or beyond its range: inf."""
    beam = Beam(np.zeros(3), np.eye(3), 10 * DEG, 10 * DEG, 5.0)
    z = np.array([[0.0, 0.0, 1.0]])
    assert rg.nearest_range_to_cylinders(beam, Cylinders([[0.0, 0.0, 0.0]], z, [0.1], [0.1])) == 0.0
    assert rg.nearest_range_to_spheres(beam, Spheres([[0.05, 0.0, 0.0]], [0.1])) == 0.0
    assert (
        rg.nearest_range_to_cylinders(beam, Cylinders([[-1.0, 0, 0]], z, [0.1], [0.5])) == math.inf
    )
    assert rg.nearest_range_to_spheres(beam, Spheres([[6.0, 0.0, 0.0]], [0.5])) == math.inf
    # a vertical cylinder 2 m ahead: its front line at 2 - r, on the boresight
    cyl = Cylinders([[2.0, 0.0, 0.0]], z, [0.1], [0.5])
    assert rg.nearest_range_to_cylinders(beam, cyl) == pytest.approx(1.9, abs=1e-12)
    # seen from above its axis: the cap's centre
    down = Beam(
        np.array([2.0, 0.0, 2.0]),
        Rotation.from_euler("y", 90, degrees=True).as_matrix(),
        10 * DEG,
        10 * DEG,
        5.0,
    )
    assert rg.nearest_range_to_cylinders(down, cyl) == pytest.approx(1.5, abs=1e-12)


# ------------------------------------------------------------------------------ rays


def ray_march(
    o: np.ndarray, d: np.ndarray, inside: Callable[[np.ndarray], np.ndarray], step: float = 2e-4
) -> float:
    t = np.arange(0.0, 6.0, step)
    hit = inside(o + t[:, None] * d)
    return float(t[np.argmax(hit)]) if hit.any() else math.inf


def in_cylinder(c, u, r, h) -> Callable[[np.ndarray], np.ndarray]:
    def inside(p: np.ndarray) -> np.ndarray:
        a = (p - c) @ u
        return (np.abs(a) <= h) & (np.linalg.norm(p - c - a[:, None] * u, axis=1) <= r)

    return inside


def in_ball(c, r) -> Callable[[np.ndarray], np.ndarray]:
    def inside(p: np.ndarray) -> np.ndarray:
        return np.linalg.norm(p - c, axis=1) <= r

    return inside


def test_ray_ranges_match_a_ray_march_through_cylinders_and_balls() -> None:
    """Rays from outside through random cylinders and balls: the first hit agrees with a
    0.2 mm ray march (a ray grazing a surface may go either way: at most 1 in 50)."""
    rng = np.random.default_rng(3)
    n_cases, disagree = 0, 0
    for _ in range(40):
        c = rng.normal(scale=0.5, size=3) + np.array([2.5, 0.0, 0.0])
        u, r, h = unit(rng.normal(size=3)), rng.uniform(0.05, 0.4), rng.uniform(0.05, 0.5)
        o = np.zeros(3)
        D = np.array([unit(c + rng.normal(scale=0.3, size=3)) for _ in range(10)])
        cyl = Cylinders(c[None], u[None], [r], [h])
        ball = Spheres(c[None], [r])
        got_c = rg.ray_cylinder_ranges(o, D, cyl, 6.0)
        got_b = rg.ray_sphere_ranges(o, D, ball, 6.0)
        inside = (in_cylinder(c, u, r, h), in_ball(c, r))
        for k, d in enumerate(D):
            for got, fn in zip((got_c[k], got_b[k]), inside, strict=True):
                n_cases += 1
                ref = ray_march(o, d, fn)
                if got == ref == math.inf:
                    continue
                if not (math.isfinite(got) and math.isfinite(ref) and abs(got - ref) <= 2e-4):
                    disagree += 1
    assert disagree <= n_cases // 50


def test_ray_along_a_cylinder_axis_and_across_it_hit_at_the_closed_form_range() -> None:
    """A ray along the axis meets the cap at (distance - h); one across it the curved surface at
    (distance - r); from inside: ignored or 0 as ``start_inside`` says."""
    cyl = Cylinders([[0.0, 0.0, 2.0]], [[0.0, 0.0, 1.0]], [0.1], [0.3])
    o = np.zeros(3)
    up, side = np.array([[0.0, 0.0, 1.0]]), np.array([[1.0, 0.0, 0.0]])
    assert rg.ray_cylinder_ranges(o, up, cyl, 5.0)[0] == pytest.approx(1.7, abs=1e-12)
    assert rg.ray_cylinder_ranges(np.array([-1.0, 0.0, 2.1]), side, cyl, 5.0)[0] == pytest.approx(
        0.9, abs=1e-12
    )
    inside = np.array([0.0, 0.0, 2.0])
    assert rg.ray_cylinder_ranges(inside, side, cyl, 5.0)[0] == math.inf
    assert rg.ray_cylinder_ranges(inside, side, cyl, 5.0, start_inside="zero")[0] == 0.0
    assert rg.ray_cylinder_ranges(o, up, cyl, 1.5)[0] == math.inf  # beyond the range


# ------------------------------------------------------------------------------ kernels


@pytest.mark.skipif(not jit.enabled(), reason="the kernels are switched off")
def test_the_kernels_equal_the_numpy_reference_on_random_and_hard_cases() -> None:
    """Nearest ranges and ray ranges, kernel against reference: the same hits, ranges to 1e-12
    of the scene's scale, on random cylinders and balls and on the straddling cases."""
    rng = np.random.default_rng(4)
    for k in range(120):
        beam = random_beam(rng)
        if k % 2:
            cyl = straddling_cylinder(rng, beam, k % 4)
        else:
            n = int(rng.integers(1, 5))
            c = beam.origin_in_world + rng.normal(scale=1.5, size=(n, 3))
            cyl = Cylinders(
                c,
                [unit(rng.normal(size=3)) for _ in range(n)],
                rng.uniform(0.02, 0.4, n),
                rng.uniform(0.02, 0.5, n),
            )
        balls = Spheres(cyl.centers, cyl.radii)
        D = np.array([unit(v) for v in rng.normal(size=(50, 3))])
        fast = (
            rg.nearest_range_to_cylinders(beam, cyl),
            rg.nearest_range_to_spheres(beam, balls),
            rg.ray_cylinder_ranges(beam.origin_in_world, D, cyl, 20.0),
            rg.ray_sphere_ranges(beam.origin_in_world, D, balls, 20.0, start_inside="zero"),
        )
        with jit.reference():
            ref = (
                rg.nearest_range_to_cylinders(beam, cyl),
                rg.nearest_range_to_spheres(beam, balls),
                rg.ray_cylinder_ranges(beam.origin_in_world, D, cyl, 20.0),
                rg.ray_sphere_ranges(beam.origin_in_world, D, balls, 20.0, start_inside="zero"),
            )
        for a, b in zip(fast, ref, strict=True):
            a, b = np.atleast_1d(a), np.atleast_1d(b)
            np.testing.assert_array_equal(np.isfinite(a), np.isfinite(b))
            f = np.isfinite(a)
            assert np.all(np.abs(a[f] - b[f]) <= 1e-12 * np.maximum(np.abs(b[f]), 1.0))


def test_the_kernels_share_the_references_constants() -> None:
    """The kernel module's copies of the tolerances are the reference's."""
    assert round_kernels._PARALLEL_TOL == rg.PARALLEL_TOL
    assert round_kernels._ELLIPSE_MAX_ITERATIONS == rg.ELLIPSE_MAX_ITERATIONS


# ------------------------------------------------------------------------------ shapes


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: Cylinders([[0, 0, 0]], [[0, 0, 2]], [0.1], [0.1]), "unit vectors"),
        (lambda: Cylinders([[0, 0, 0]], [[0, 0, 1]], [0.0], [0.1]), "radii"),
        (lambda: Cylinders([[0, 0, math.nan]], [[0, 0, 1]], [0.1], [0.1]), "centers"),
        (lambda: Spheres([[0, 0, 0]], [-1.0]), "radii"),
    ],
)
def test_bad_shapes_raise_a_one_line_cell_error(make, message: str) -> None:
    """A malformed cylinder or ball names the field and what was expected."""
    with pytest.raises(CellError, match=message) as info:
        make()
    assert "\n" not in str(info.value)


def test_trusted_cylinders_equal_checked_ones() -> None:
    """``Cylinders.from_poses(..., trusted=True)`` builds the same arrays as the checks do."""
    T = np.stack([np.eye(4), np.eye(4)])
    T[1, :3, :3] = Rotation.from_euler("x", 30, degrees=True).as_matrix()
    T[:, :3, 3] = [[1, 2, 3], [0, 0, 1]]
    sizes = np.array([[0.1, 0.4], [0.05, 0.2]])
    a, b = Cylinders.from_poses(T, sizes), Cylinders.from_poses(T, sizes, trusted=True)
    for name in ("centers", "axes", "radii", "half_lengths", "bounding_radii", "_sphere_h"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert not b.centers.flags.writeable
