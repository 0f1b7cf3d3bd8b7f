"""The piecewise-linear track's compiled look-up (fenceless.cell.people.motion.piecewise_kernels)
gives the same bits as the numpy look-up it replaced and as the per-step state.

Compiled with :func:`fenceless.safety.jit.compiled` (numba, or the same code interpreted under
``FENCELESS_NO_JIT``): the test restates the numpy formulation (vectorised) and compares with
``np.array_equal``.
"""

from __future__ import annotations

import numpy as np

from fenceless.cell.people.motion.base import PiecewiseLinear
from fenceless.cell.people.motion.piecewise_kernels import piecewise_states


def _piecewise_reference(track: PiecewiseLinear, t: np.ndarray):
    """The vectorised numpy lookup ``PiecewiseLinear.states`` had before the kernel."""
    times = track.times
    i = np.searchsorted(times, t, side="right") - 1
    last = len(times) - 1
    inside = (i >= 0) & (i < last)
    j = np.clip(i, 0, max(last - 1, 0))
    v = np.where(inside[:, None], track.velocities[j], 0.0)
    pos = np.where(
        inside[:, None],
        track.positions[j] + track.velocities[j] * (t - times[j])[:, None],
        np.where((i < 0)[:, None], track.positions[0], track.positions[-1]),
    )
    return pos, v


def test_piecewise_states_equal_the_numpy_lookup_and_the_per_step_state_bit_for_bit() -> None:
    """Worker tracks (random knots, repeated knot times among them): the kernel's positions and
    velocities equal the numpy lookup it replaced and ``state`` at every time, before, at,
    between and after the knots."""
    rng = np.random.default_rng(33)
    for n in (2, 3, 7, 40):
        times = np.sort(rng.uniform(0.0, 20.0, n))
        if n > 3:
            times[2] = times[1]  # a zero-length segment (a jump), never selected
        track = PiecewiseLinear(times, rng.uniform(-3.0, 3.0, (n, 2)))
        ts = np.concatenate(
            [
                rng.uniform(-2.0, 22.0, 500),
                times,
                np.nextafter(times, -np.inf),
                np.nextafter(times, np.inf),
            ]
        )
        pos, vel = track.states(ts)
        ref_pos, ref_vel = _piecewise_reference(track, ts)
        assert np.array_equal(pos, ref_pos) and np.array_equal(vel, ref_vel)
        for k, t in enumerate(ts):
            p, v = track.state(t)
            assert np.array_equal(p, pos[k]) and np.array_equal(v, vel[k])
        kernel = piecewise_states(track.times, track.positions, track.velocities, ts)
        assert np.array_equal(kernel[0], pos) and np.array_equal(kernel[1], vel)
        assert np.any(vel != 0.0)


def test_a_repeated_cycles_vectorised_states_equal_its_per_step_state_bit_for_bit() -> None:
    """approach_retreat with more cycles than are kept as knots: at random times in the
    knotted prefix, across its end into the periodic tail and before the start, ``states``
    gives exactly the bits of ``state`` at each time."""
    from fenceless.cell.people.motion.scripted import EXACT_CYCLES, ApproachRetreat

    m = ApproachRetreat(np.array([1.0, 2.6]), np.array([0.15, 0.62]), 1.0, 4.0, 2.0,
                        EXACT_CYCLES + 6, 1.0)  # fmt: skip
    track = m._track
    rng = np.random.default_rng(3)
    end = track.tail_start
    for lo, hi in ((0.0, 30.0), (0.0, end - 1e-9), (end - 5.0, end + 40.0), (-3.0, 1.0)):
        ts = np.sort(rng.uniform(lo, hi, 400))
        pos, vel = m.states(ts)
        per_step = [m.state(float(t)) for t in ts]
        assert np.array_equal(pos, np.array([p for p, _ in per_step]))
        assert np.array_equal(vel, np.array([v for _, v in per_step]))
