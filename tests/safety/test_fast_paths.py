"""The safeguards' fast paths against their references (the latency work of the cycle).

Each fast path must give what the code it short-cuts gives, bit for bit where it keeps the
arithmetic: the foreground filter's screen (scalar checks for one-range sensors, the compiled
pass :func:`fenceless.safety.perception.foreground_kernels.screen_ranges` for scanners) against the
full check, the robot state's compiled check against :func:`fenceless.safety.robot.robot_geometry`'s
numpy one, the compiled prediction against the numpy integration,
:class:`fenceless.safety.standards.SeparationSearch` against the vectorised S_p search, the
localizer's cached two-circle roots against :func:`locate_two`, the scalar override against the
array one. The Gauss-Newton fix is bit-identical between its kernel and its Python loop and within
1e-8 m of scipy's Levenberg-Marquardt (which stops up to ~2e-9 m short of the minimum on the cell's
recorded fixes).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np
import pytest

from fenceless.safety import jit
from fenceless.safety.geometry import distances_to_robot
from fenceless.safety.method.cost import speed_override
from fenceless.safety.method.localization import (
    RangeLocalizer,
    gauss_newton_fix,
    locate_least_squares,
    locate_two,
)
from fenceless.safety.method.prediction import MotionTracker, TrackerSettings, prediction_times
from fenceless.safety.method.trilateration import _gauss_newton_reference
from fenceless.safety.perception.foreground import ForegroundFilter, Perception
from fenceless.safety.robot import RobotState, robot_geometry
from fenceless.safety.sensing import SensorReading, SensorSpec
from fenceless.safety.standards import (
    SeparationSearch,
    SsmParameters,
    max_override_for_separation,
    separation_at_override,
)
from fenceless.safety.stopping import StoppingBehaviour

needs_kernels = pytest.mark.skipif(not jit.enabled(), reason="the kernels are switched off")


# ------------------------------------------------------------------------------ perception


def _specs() -> list[SensorSpec]:
    angles = np.linspace(-1.0, 1.0, 41)
    scan = np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], axis=1)
    beam = np.stack([np.cos(angles[::8]), np.sin(angles[::8]), np.zeros(6)], axis=1)
    return [
        SensorSpec("scan", "scanner", np.array([0.0, 0.0, 0.2]), scan, 0.05, 5.5, 25.0, 0.01),
        SensorSpec(
            "us", "ultrasonic", np.array([1.0, 0.0, 0.5]), beam, 0.2, 7.0, 40.0, 0.01, 0.0, True
        ),
        SensorSpec(  # with no reference: no contour, only the range bounds
            "us2", "ultrasonic", np.array([0.0, 1.0, 0.5]), beam, 0.2, 7.0, 40.0, 0.01, 0.0, True
        ),
    ]


def _background(rng: np.random.Generator) -> dict[str, np.ndarray]:
    ref = rng.uniform(1.0, 5.0, 41)
    ref[rng.random(41) < 0.3] = np.inf
    ref[3] = np.nan  # no reference: any echo is foreground
    return {"scan": ref, "us": np.array([4.0]), "us2": np.array([np.nan])}


def _reading(rng: np.random.Generator, name: str, n: int, ref: np.ndarray, t: float) -> Any:
    """A reading that is usually valid, often with foreground, sometimes faulty."""
    base = np.where(np.isfinite(ref), ref, np.inf)
    base[np.isnan(ref)] = rng.uniform(0.3, 6.0)  # no reference: some range
    r = base + rng.normal(0.0, 0.01, n)
    kind = int(rng.integers(0, 14))
    if kind < 4:  # foreground
        k = rng.integers(0, n, size=max(1, n // 4))
        r[k] = rng.uniform(0.3, 2.0, k.size)
    elif kind == 4:
        r[int(rng.integers(0, n))] = np.nan
    elif kind == 5 and n > 2:
        r[1:3] = np.nan  # a run of two
    elif kind == 6:
        r[0] = -np.inf
    elif kind == 7:
        r[-1] = 50.0  # beyond max range
    elif kind == 8:
        r[0] = 0.001  # below min range
    elif kind == 9:
        r[:] = np.inf  # no echo where the reference has one: contour
    elif kind == 10:
        return SensorReading(name, t + 1.0, r)  # in the future
    elif kind == 11:
        return SensorReading(name, t - 1.0, r)  # stale
    elif kind == 12:
        return SensorReading(name, t, r[:-1] if n > 1 else np.zeros(2))  # wrong shape
    return SensorReading(name, t - float(rng.uniform(0.0, 0.04)), r)


def _same_perception(a: Perception, b: Perception) -> None:
    np.testing.assert_array_equal(a.points_in_world, b.points_in_world)
    np.testing.assert_array_equal(a.sensor_index, b.sensor_index)
    assert a.faults == b.faults
    assert a.newest_reading_t == b.newest_reading_t
    assert dict(a.reading_times) == dict(b.reading_times)


@pytest.mark.parametrize("max_nan_run", [0, 2])
def test_filter_screen_equals_full_check(max_nan_run: int) -> None:
    """3000 random cycles (valid, foreground, every fault kind): the same perception."""
    rng = np.random.default_rng(7)
    specs = _specs()
    bg = _background(rng)
    kw: dict[str, Any] = {"margin_m": 0.1, "stale_after_s": 0.05, "max_nan_run": max_nan_run}
    fast = ForegroundFilter(specs, bg, names=["scan", "us", "us2"], **kw)
    full = ForegroundFilter(specs, bg, names=["scan", "us", "us2"], **kw)
    full.fast = False
    faults = foreground = 0
    for k in range(3000):
        t = 0.01 * k
        readings = {s.name: _reading(rng, s.name, s.n_ranges, bg[s.name], t) for s in specs}
        if k % 17 == 0:
            del readings["us"]
        got, ref = fast(t, readings), full(t, readings)
        _same_perception(got, ref)
        faults += bool(ref.faults)
        foreground += ref.points_in_world.shape[0] > 0
    assert 500 < faults < 2900 and foreground > 500


def test_one_ray_sensors_that_are_not_nearest_echo_screen_like_the_full_check() -> None:
    """A one-ray scanner and a laser (one range, a mask, not a nearest echo) keep their
    foreground on the fast path: the same perception as the full check over random cycles,
    and a worker in the beam is seen."""
    ray = np.array([[0.0, 1.0, 0.0]])
    specs = [
        SensorSpec("beam", "scanner", np.array([0.2, -1.0, 0.9]), ray, 0.05, 4.0, 50.0, 0.01),
        SensorSpec("laser", "laser", np.array([1.0, -1.0, 0.5]), ray, 0.05, 4.0, 50.0, 0.01),
    ]
    bg = {"beam": np.array([np.inf]), "laser": np.array([3.0])}
    kw: dict[str, Any] = {"names": ["beam", "laser"], "margin_m": 0.1, "stale_after_s": 0.05}
    fast = ForegroundFilter(specs, bg, **kw)
    full = ForegroundFilter(specs, bg, **kw)
    full.fast = False
    worker = {n: SensorReading(n, 0.0, np.array([0.94])) for n in ("beam", "laser")}
    seen = fast(0.0, worker)
    assert seen.points_in_world.shape == (2, 3) and list(seen.sensor_index) == [0, 1]
    _same_perception(seen, full(0.0, worker))
    rng = np.random.default_rng(9)
    foreground = 0
    for k in range(600):
        t = 0.01 * k
        readings = {s.name: _reading(rng, s.name, 1, bg[s.name], t) for s in specs}
        got, ref = fast(t, readings), full(t, readings)
        _same_perception(got, ref)
        foreground += ref.points_in_world.shape[0]
    assert foreground > 100


@needs_kernels
def test_filter_kernel_off_gives_the_same_perception() -> None:
    """With the kernels off the scanner readings take the full check: the same perception."""
    rng = np.random.default_rng(8)
    specs = _specs()
    bg = _background(rng)
    filt = ForegroundFilter(
        specs, bg, names=["scan", "us", "us2"], margin_m=0.1, stale_after_s=0.05
    )
    for _ in range(500):
        readings = {s.name: _reading(rng, s.name, s.n_ranges, bg[s.name], 1.0) for s in specs}
        got = filt(1.0, readings)
        with jit.reference():
            ref = filt(1.0, readings)
        _same_perception(got, ref)


# ------------------------------------------------------------------------------ robot state


def _state(rng: np.random.Generator) -> RobotState:
    m = 3
    return RobotState(
        t=0.0,
        q=np.zeros(4),
        qd=np.zeros(4),
        path_speed=float(rng.uniform(0, 1)),
        tool_position_in_world=rng.normal(size=3),
        tool_speed=float(rng.uniform(0, 2)),
        link_segments_in_world=rng.normal(size=(m, 2, 3)),
        link_radii=rng.uniform(0.01, 0.1, m),
        link_speeds=rng.uniform(0, 2, m),
    )


def _broken(rng: np.random.Generator, s: RobotState, kind: int) -> RobotState:
    bad = [np.nan, np.inf, -np.inf, 1e308][int(rng.integers(0, 4))]
    if kind == 0:
        a = np.array(s.link_segments_in_world)
        a[tuple(rng.integers(0, n) for n in a.shape)] = bad
        return replace(s, link_segments_in_world=a)
    if kind == 1:
        a = np.array(s.link_radii)
        a[int(rng.integers(0, 3))] = -0.01 if bad == 1e308 else bad
        return replace(s, link_radii=a)
    if kind == 2:
        return replace(s, path_speed=float(bad))
    if kind == 3:
        return replace(s, link_speeds=np.array(s.link_speeds)[:2])
    if kind == 4:
        listed: Any = [0.0, 0.0, 1.0]  # a list, not an array
        return replace(s, tool_position_in_world=listed)
    if kind == 5:  # huge but finite values: their sum overflows, the full check accepts
        return replace(s, link_segments_in_world=np.full((3, 2, 3), 1e308))
    return replace(s, tool_speed=float(bad))


def test_robot_state_fast_check_equals_the_full_check() -> None:
    rng = np.random.default_rng(3)
    accepted = 0
    for k in range(2000):
        s = _state(rng)
        if k % 2:
            s = _broken(rng, s, k % 7)
        got = robot_geometry(s)
        with jit.reference():
            ref = robot_geometry(s)
        assert (got is None) == (ref is None), (k, s)
        if ref is not None and got is not None:
            for x, y in zip(got, ref, strict=True):
                np.testing.assert_array_equal(x, y)
            accepted += 1
    assert 1000 < accepted < 1500


# ------------------------------------------------------------------------------ prediction


def _tracker(rng: np.random.Generator, n: int) -> MotionTracker:
    settings = TrackerSettings(0.3, 0.2, 1.0, 2.5, float(rng.uniform(0.5, 2.5)), 0.5)
    dt = prediction_times(2.0, [0.02, 0.01, 0.04, 0.0025][n % 4])
    dt.setflags(write=False)
    tr = MotionTracker(settings, dt)
    t, p = 0.0, rng.normal(size=2)
    v = rng.normal(size=2) * rng.uniform(0.0, 2.0)
    for _ in range(int(rng.integers(1, 40))):
        t += float(rng.uniform(0.02, 0.06))
        v = v + rng.normal(size=2) * 0.3
        p = p + v * 0.05 + rng.normal(size=2) * 0.02
        tr.add(t, p.copy())
    return tr


@needs_kernels
def test_prediction_kernel_equals_numpy() -> None:
    rng = np.random.default_rng(11)
    for k in range(1000):
        tr = _tracker(rng, k)
        t = tr.newest_time + float(rng.uniform(0.0, 0.3))
        got = tr.predict(t)
        with jit.reference():
            ref = tr.predict(t)
        np.testing.assert_array_equal(got, ref)


@needs_kernels
def test_estimate_kernel_equals_numpy() -> None:
    """The compiled motion estimate against the numpy one, bit for bit: windows of 0 to 300
    fixes (numpy's pairwise sums: a loop below 8 terms, 8 running sums to 128, halves beyond),
    uneven spacing, caps reached or not, one or two fixes."""
    rng = np.random.default_rng(12)
    for k in range(1500):
        smoothing = [0.0, 0.25, 0.2, 1.5, 6.0][k % 5]
        settings = TrackerSettings(
            float(rng.uniform(0.05, 0.5)),
            smoothing,
            float(rng.choice([0.0, 1.0])),
            float(rng.uniform(0.5, 3.0)),
            float(rng.uniform(0.5, 2.5)),
            0.5,
        )
        tr = MotionTracker(settings, prediction_times(2.0, 0.02))
        t, p = 0.0, rng.normal(size=2)
        v = rng.normal(size=2) * rng.uniform(0.0, 3.0)
        for _ in range(int(rng.integers(1, 400 if smoothing > 1.0 else 40))):
            # every 4th tracker on a dyadic grid: window edges fall exactly on fix times
            t += 0.0625 if k % 4 == 3 else float(rng.uniform(0.002, 0.06))
            v = v + rng.normal(size=2) * 0.3
            p = p + v * 0.05 + rng.normal(size=2) * 0.02
            tr.add(t, p.copy())
        got = tr._estimate_now()
        ref = tr._estimate_reference(*tr._history())
        for x, y in zip(
            (got.position, got.velocity, got.acceleration),
            (ref.position, ref.velocity, ref.acceleration),
            strict=True,
        ):
            np.testing.assert_array_equal(x, y)


def test_tracker_history_buffer_keeps_the_deque_rule() -> None:
    """The history buffers (compacted and grown) hold what a deque with the same rule holds."""
    from collections import deque

    rng = np.random.default_rng(13)
    settings = TrackerSettings(0.3, 0.2, 1.0, 2.5, 2.0, 0.5)
    tr = MotionTracker(settings, prediction_times(2.0, 0.02))
    ref: deque[tuple[float, np.ndarray]] = deque()
    t = 0.0
    for k in range(5000):
        step = 1e-4 if 3000 <= k < 4500 else float(rng.choice([0.0, -0.01, 0.001, 0.02, 1e-4]))
        t += step if k % 700 else 0.0
        p = rng.normal(size=2)
        tr.add(t, p)
        if ref and t <= ref[-1][0] + 1e-9:
            if t >= ref[-1][0] - 1e-9:
                ref[-1] = (t, p)
        else:
            ref.append((t, p))
            keep = t - 3.0 * 0.3 - 0.2 - 1e-9
            while len(ref) > 3 and ref[1][0] < keep:
                ref.popleft()
        if k % 2500 == 1000:
            tr.clear()
            ref.clear()
        times, pts = tr._history()
        np.testing.assert_array_equal(times, [e[0] for e in ref])
        np.testing.assert_array_equal(
            pts.reshape(-1, 2), np.array([e[1] for e in ref]).reshape(-1, 2)
        )
        assert tr.newest_time == (ref[-1][0] if ref else -math.inf)
    assert tr._times.shape[0] > 1024  # grown


# ------------------------------------------------------------------------------ localization


def test_gauss_newton_kernel_agrees_with_its_numpy_reference_and_least_squares() -> None:
    """The compiled closed-form iteration, the vectorised numpy reference (np.linalg.solve) and
    Levenberg-Marquardt (scipy) find the same fix within 1e-8 m, and give up together."""
    rng = np.random.default_rng(5)
    worst_ref = worst_lm = 0.0
    fixes = 0
    for _ in range(1000):
        n = int(rng.integers(3, 9))
        S = rng.uniform(-2.0, 2.0, (n, 2))
        p = rng.uniform(-3.0, 3.0, 2)
        r = np.hypot(S[:, 0] - p[0], S[:, 1] - p[1]) + rng.normal(0.0, 0.02, n)
        start = p + rng.normal(0.0, 0.05, 2)
        x = gauss_newton_fix(S, r, start)
        ref = _gauss_newton_reference(S, r, start, 60, 1e-13)
        if x is None:
            assert ref is None
            continue
        assert ref is not None
        fixes += 1
        worst_ref = max(worst_ref, float(np.hypot(*(x - ref))))
        lm = locate_least_squares(S, r, initial_guess=start).position
        worst_lm = max(worst_lm, float(np.hypot(*(x - lm))))
    assert fixes > 900
    assert worst_ref < 1e-9 and worst_lm < 1e-8


def test_gauss_newton_gives_up_where_it_cannot_converge() -> None:
    collinear = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    assert gauss_newton_fix(collinear, np.array([1.0, 1.0, 1.0]), np.array([1.0, 0.0])) is None
    on_sensor = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    assert gauss_newton_fix(on_sensor, np.array([0.5, 1.0, 1.0]), np.zeros(2)) is None


def test_cached_roots_equal_locate_two() -> None:
    rng = np.random.default_rng(9)
    specs = []
    for k in range(4):
        a = rng.uniform(0, 2 * math.pi)
        d = np.array([[math.cos(a + e), math.sin(a + e), 0.0] for e in (-0.2, 0.0, 0.2)])
        specs.append(
            SensorSpec(
                f"u{k}", "ultrasonic", rng.uniform(-1, 1, 3), d, 0.2, 7.0, 40.0, 0.0, 0.0, True
            )
        )
    loc = RangeLocalizer(specs, body_radius_m=0.15, fov_margin_deg=3.0, max_residual_m=0.1)
    met = 0
    for _ in range(3000):
        i, j = (int(v) for v in rng.choice(4, 2, replace=False))
        r1, r2 = (float(v) for v in rng.uniform(0.01, 3.0, 2))
        got = loc._roots(i, r1, j, r2)
        try:
            P1, P2 = loc.geometry[i].position_xy, loc.geometry[j].position_xy
            ref = [locate_two(P1, r1, P2, r2, side=s) for s in (+1, -1)]
        except Exception:
            ref = []
        assert len(got) == len(ref)
        for g, e in zip(got, ref, strict=True):
            np.testing.assert_array_equal(g, e)
        met += bool(ref)
    assert 500 < met < 2900


@needs_kernels
def test_distances_to_robot_kernel_equals_numpy() -> None:
    """The compiled distances to the robot against numpy, bit for bit: tool only or links,
    degenerate links, strided link views, a NaN point or link."""
    rng = np.random.default_rng(17)
    for k in range(2000):
        pts = rng.uniform(-3, 3, (int(rng.integers(1, 4)), 2))
        if k % 50 == 0:
            pts[0, k % 2] = math.nan
        tool = rng.uniform(-1, 1, 2)
        segs3 = rng.uniform(-1, 1, (int(rng.integers(0, 5)), 2, 3))
        if k % 7 == 0 and segs3.shape[0]:
            segs3[0, 1] = segs3[0, 0] + [0.0, 1e-10][k % 2]  # a point, or nearly one
        if k % 50 == 25 and segs3.shape[0]:
            segs3[-1, 0, 1] = math.nan
        segs = segs3[:, :, :2]  # a strided view, as the safeguard passes it
        links = bool(k % 3)
        got = distances_to_robot(pts, tool, segs, links)
        with jit.reference():
            ref = distances_to_robot(pts, tool, segs, links)
        np.testing.assert_array_equal(got, ref)


@needs_kernels
def test_all_finite_kernel() -> None:
    from fenceless.safety import robot_kernels as kernels

    rng = np.random.default_rng(18)
    for k in range(500):
        a = rng.normal(size=(int(rng.integers(1, 30)), 27))
        if k % 2:
            a[int(rng.integers(a.shape[0])), int(rng.integers(27))] = [
                math.nan,
                math.inf,
                -math.inf,
            ][k % 3]
        tool, links = a[:, :3], a[:, 3:].reshape(a.shape[0], 4, 2, 3)
        for x in (tool, links):
            assert kernels.all_finite(x) == bool(np.all(np.isfinite(x)))


# ------------------------------------------------------------------------------ SSM and cost


def test_separation_search_equals_the_vectorised_search() -> None:
    stop = StoppingBehaviour(
        max_path_acceleration=2.0, max_path_jerk=20.0, max_tool_speed=1.5, max_point_speed=1.8
    )
    search = SeparationSearch(stop)
    rng = np.random.default_rng(2)
    hits = set()
    for k in range(600):
        p = SsmParameters(
            v_h=[1.6, float(rng.uniform(0, 2))][k % 2],
            robot_speed_bound=float(rng.uniform(1.0, 2.5)),
            t_r=0.1,
            c=1.2,
            z_d=0.05,
            z_r=0.01,
            speed_floor=float(rng.choice([0.0, rng.uniform(0, 1.2)])),
        )
        lo = float(separation_at_override(0.0, p, stop))
        hi = float(separation_at_override(1.0, p, stop))
        for d in (lo - 0.1, lo, hi, hi + 0.1, *rng.uniform(lo - 0.05, hi + 0.05, 5)):
            s = search.max_override(d, p)
            assert s == max_override_for_separation(d, p, stop)
            hits.add(0.0 < s < 1.0)
            assert search.separation(s, p) == float(separation_at_override(s, p, stop))
            rest = replace(p, speed_floor=0.0)
            assert search.max_override(d, p, floor=0.0) == max_override_for_separation(
                d, rest, stop
            )
    assert hits == {True, False}
    assert search.max_override(math.nan, p) == 0.0


def test_separation_search_follows_numpys_probes_on_an_unsorted_table() -> None:
    """A table that is not monotone: numpy's binary search answers where it lands, so must
    the search (the same probes, not the true crossing)."""
    stop = StoppingBehaviour(max_path_acceleration=2.0, max_path_jerk=20.0, max_tool_speed=1.5)
    b, t, d = stop.worst_case_table
    rng = np.random.default_rng(4)
    t2 = t + rng.uniform(0.0, 0.05, t.size)  # ragged
    for a in (t2,):
        a.setflags(write=False)
    stop.__dict__["worst_case_table"] = (b, t2, d)
    search = SeparationSearch(stop)
    p = SsmParameters(1.6, 1.8, 0.1, 1.2, 0.05, 0.01, 0.3)
    for dist in rng.uniform(1.4, 2.6, 300):
        assert search.max_override(dist, p) == max_override_for_separation(dist, p, stop)


def test_scalar_override_equals_the_array_override() -> None:
    for c in [0.0, 0.1, 4.1666, 1.0 / 0.24, 5.0, math.inf, math.nan, 1e-300]:
        got = speed_override(c, 1.0 / 0.24)
        ref = speed_override(np.array([c]), 1.0 / 0.24)[0]
        assert float(got) == float(ref)
