"""The planned-path separation bound: the largest override whose worst-case stop stays clear."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fenceless.safety.errors import SafetyError
from fenceless.safety.reachable import ReachableBound

T_R = 0.06  # two 40 Hz scan periods + a 10 ms cycle [s]
V_H = 1.6
ALLOWANCE = 1.2 + 0.06  # C + Z_d + Z_r [m]


def _bound(stopping, step: float = 0.01) -> ReachableBound:
    return ReachableBound(
        stopping, reaction_time_s=T_R, v_h_mps=V_H, allowance_m=ALLOWANCE, path_step_s=step
    )


def _reference(cum: np.ndarray, floor: float, V: float, bound: ReachableBound, stopping) -> float:
    """The definition, scanned over every grid speed: b = max(s, floor) rounded up to the grid,
    the window Δ(b) = b T_r + D(b) read at the next sample up, clear when its distance is at
    least v_h (T_r + T_s(b)) + allowance + V h / 2."""
    grid, t_s, d_s = stopping.worst_case_table
    h = bound.path_step_s
    best = 0.0
    for s in grid:
        b = grid[np.searchsorted(grid, max(s, floor) - 1e-12)]
        j = int(np.searchsorted(grid, b - 1e-12))
        last = min(math.ceil((b * T_R + d_s[j]) / h - 1e-9), cum.size - 1)
        if cum[last] >= V_H * (T_R + t_s[j]) + ALLOWANCE + V * h / 2:
            best = float(s)
        else:
            break
    return best


@pytest.mark.parametrize("seed", range(20))
def test_the_override_is_the_largest_grid_speed_whose_window_is_clear(seed: int, stopping) -> None:
    """For random window distances (non-increasing along the window) and speed floors, the
    binary search returns exactly the largest clear grid speed of a linear scan of the
    definition, and its margin is the window's distance minus the required radius."""
    rng = np.random.default_rng(seed)
    bound = _bound(stopping)
    d = np.minimum.accumulate(rng.uniform(1.3, 2.6, bound.offsets.size))
    d = np.minimum(d, rng.uniform(1.6, 3.0))
    floor = float(rng.choice([0.0, rng.uniform(0.0, 1.0)]))
    s = bound.max_override(d, floor, 1.5)
    assert s == _reference(d, floor, 1.5, bound, stopping)
    margin = bound.margin_m(d, s, floor, 1.5)
    k = bound.window_end(s, floor)
    assert margin == pytest.approx(d[k] - bound.required_m(s, floor, 1.5))
    if s > 0.0:
        assert margin >= 0.0


def test_a_clear_window_gives_full_speed_and_a_blocked_one_a_stop(stopping) -> None:
    """Everything farther than the full-speed radius: s = 1; closer than the radius at rest
    already at the present position: s = 0 with a negative margin."""
    bound = _bound(stopping)
    n = bound.offsets.size
    assert bound.max_override(np.full(n, 5.0), 0.0, 1.5) == 1.0
    assert bound.max_override(np.full(n, 1.0), 0.0, 1.5) == 0.0
    assert bound.margin_m(np.full(n, 1.0), 0.0, 0.0, 1.5) < 0.0


def test_a_robot_at_full_speed_gets_full_speed_or_a_stop(stopping) -> None:
    """With the speed floor at 1 every override has the full-speed window: s is 1 or 0."""
    bound = _bound(stopping)
    for dist in np.linspace(1.3, 2.8, 60):
        s = bound.max_override(np.full(bound.offsets.size, dist), 1.0, 1.5)
        assert s in (0.0, 1.0)


def test_the_window_covers_the_longest_stop(stopping) -> None:
    """The samples reach Δ(1) = T_r + D(1), the path covered by the worst-case stop from full
    speed after the reaction time, and start at the present position."""
    bound = _bound(stopping)
    d1 = stopping.worst_case(1.0).path_distance_s
    assert bound.offsets[0] == 0.0
    assert bound.offsets[-1] >= T_R + d1 > bound.offsets[-2]
    assert bound.window_end(1.0, 0.0) == bound.offsets.size - 1
    assert bound.window_end(0.0, 0.0) == 0


def _rotating_arm(angles: np.ndarray) -> np.ndarray:
    """A 0.55 m link on the J1 axis at the given angles, shape (n, 1, 2, 2)."""
    tip = 0.55 * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    return np.stack([np.zeros_like(tip), tip], axis=1)[:, None]


def test_the_returned_override_keeps_a_finely_sampled_window_clear(stopping) -> None:
    """A link sweeping at 3 rad/s toward people around it, checked every 0.05 s of path time:
    at the returned override, the window sampled 50 times finer stays clear of the reachable
    radius (v_h T(b) + allowance) for every person; without the sampling term V h / 2 it does
    not, for some of them (the term is what makes the coarse check safe)."""
    omega, step = 3.0, 0.05
    bound = _bound(stopping, step=step)
    V = 0.55 * omega
    radii = np.array([0.0])
    links = _rotating_arm(omega * bound.offsets)
    violated_without = 0
    for r in np.linspace(1.6, 2.6, 21):
        for a in np.linspace(0.0, 1.6, 17):
            p = np.array([[r * math.cos(a), r * math.sin(a)]])
            cum = np.minimum.accumulate(bound.sample_distances(p, np.zeros(1), links, radii))
            for speed, expect_safe in ((V, True), (0.0, False)):
                s = bound.max_override(cum, 0.0, speed)
                if s == 0.0:
                    continue
                b = bound.grid[np.searchsorted(bound.grid, s - 1e-12)]
                j = int(np.searchsorted(bound.grid, b - 1e-12))
                fine = np.linspace(0.0, bound.window_s[j], 2000)
                d = bound.sample_distances(p, np.zeros(1), _rotating_arm(omega * fine), radii)
                clear = d.min() >= V_H * bound.time_to_rest_s[j] + ALLOWANCE - 1e-12
                if expect_safe:
                    assert clear, (r, a, s)
                else:
                    violated_without += not clear
    assert violated_without > 0


def test_each_point_is_charged_its_extra_allowance(stopping) -> None:
    """A point with an extra allowance e counts as e nearer: the same window distance as a
    point e nearer without one."""
    bound = _bound(stopping)
    links = _rotating_arm(np.zeros(bound.offsets.size))
    p = np.array([[2.0, 0.3]])
    plain = bound.sample_distances(p, np.zeros(1), links, np.array([0.05]))
    charged = bound.sample_distances(p, np.array([0.4]), links, np.array([0.05]))
    assert charged == pytest.approx(plain - 0.4)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("reaction_time_s", -0.01),
        ("v_h_mps", math.nan),
        ("allowance_m", -1.0),
        ("path_step_s", 0.0),
    ],
)
def test_the_bound_refuses_bad_settings(field: str, value: float, stopping) -> None:
    """Each setting is checked; the message names it."""
    kw = {"reaction_time_s": T_R, "v_h_mps": V_H, "allowance_m": ALLOWANCE, "path_step_s": 0.01}
    kw[field] = value
    with pytest.raises(SafetyError, match=field):
        ReachableBound(stopping, **kw)
