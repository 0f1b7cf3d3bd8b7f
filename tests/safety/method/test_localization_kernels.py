"""The localizer's compiled kernels (:mod:`fenceless.safety.method.localization_kernels`) against
its Python
code, bit for bit: the field-of-view excesses and whole fixes (position, residual, None or the
same error)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from fenceless.safety import jit
from fenceless.safety.method.localization import RangeLocalizer
from fenceless.safety.perception.foreground import Perception
from fenceless.safety.sensing import SensorSpec

needs_kernels = pytest.mark.skipif(not jit.enabled(), reason="the kernels are switched off")


@needs_kernels
def test_field_of_view_kernel_equals_fov_excess() -> None:
    """The compiled field-of-view excesses against :meth:`RangeLocalizer.fov_excess`, bit for
    bit: points near and far, behind the sensors, on a sensor (inf), body wider than its
    distance (asin(1))."""
    rng = np.random.default_rng(14)
    specs = []
    for k in range(5):
        a = rng.uniform(0, 2 * math.pi)
        w = rng.uniform(0.05, 0.6)
        d = np.array([[math.cos(a + e), math.sin(a + e), 0.0] for e in (-w, 0.0, w)])
        specs.append(
            SensorSpec(
                f"u{k}", "ultrasonic", rng.uniform(-1, 1, 3), d, 0.2, 7.0, 40.0, 0.0, 0.0, True
            )
        )
    loc = RangeLocalizer(specs, body_radius_m=0.15, fov_margin_deg=3.0, max_residual_m=0.1)
    for _ in range(500):
        idx = [int(v) for v in rng.choice(5, int(rng.integers(1, 6)), replace=False)]
        pts = rng.uniform(-3.0, 3.0, (int(rng.integers(1, 4)), 2)) * rng.choice([1.0, 0.05])
        if rng.uniform() < 0.2:
            pts[0] = loc.geometry[idx[0]].position_xy
        got = loc._fov_many(idx, pts)
        ref = [[loc.fov_excess(i, p) for i in idx] for p in pts]
        assert got == ref


def _locate(loc: RangeLocalizer, seeing: list[tuple[int, float]], fast: bool) -> Any:
    loc.fast = fast
    loc.forget()
    times = {s.name: 1.0 + 0.01 * k for k, s in enumerate(loc.specs)}
    try:
        fix = loc.locate(seeing, times, lambda p: np.hypot(p[:, 0], p[:, 1]))
    except Exception as exc:  # the same error, the same message
        return type(exc), str(exc)
    if fix is None:
        return None
    return fix.t, fix.position.tolist(), fix.sensors, fix.residual


@needs_kernels
def test_locate_kernel_equals_the_python_fix() -> None:
    """The compiled fix against the Python one, bit for bit: 2 to 6 seeing sensors, consistent
    and noisy ranges, circles that do not meet, bodies partly or not in view, coincident
    sensors (the kernel hands those cases back to the Python code)."""
    rng = np.random.default_rng(15)
    outcomes: dict[str, int] = {}
    for trial in range(600):
        p = rng.uniform(-3.0, 3.0, 2)
        specs = []
        for k in range(6):
            pos = rng.uniform(-2, 2, 3) if trial % 10 else np.zeros(3)  # coincident sensors
            w = rng.uniform(0.2, 0.8)
            a = math.atan2(p[1] - pos[1], p[0] - pos[0]) + rng.uniform(-1.2, 1.2) * w
            d = np.array([[math.cos(a + e), math.sin(a + e), 0.0] for e in (-w, 0.0, w)])
            specs.append(SensorSpec(f"u{k}", "ultrasonic", pos, d, 0.2, 7.0, 40.0, 0.0, 0.0, True))
        loc = RangeLocalizer(
            specs,
            body_radius_m=0.15,
            fov_margin_deg=3.0,
            max_residual_m=0.1,
        )
        for _ in range(10):
            idx = sorted(int(v) for v in rng.choice(6, int(rng.integers(2, 7)), replace=False))
            q = p + rng.normal(0.0, 0.3, 2)
            noise = float(rng.choice([0.0, 0.01, 0.05, 0.5]))
            seeing = [
                (
                    i,
                    float(
                        np.hypot(*(q - loc.geometry[i].position_xy)) - 0.15 + rng.normal(0.0, noise)
                    ),
                )
                for i in idx
            ]
            with np.errstate(invalid="ignore", divide="ignore"):
                got = _locate(loc, seeing, True)
                ref = _locate(loc, seeing, False)
            assert got == ref
            kind = "none" if ref is None else "error" if isinstance(ref[0], type) else "fix"
            outcomes[kind] = outcomes.get(kind, 0) + 1
    assert min(outcomes.values()) > 200, outcomes


@needs_kernels
def test_seeing_kernel_equals_the_python_loop() -> None:
    """Each sensor's first point and its range, bit for bit: points in any sensor order,
    sensors with no point, indices of no sensor (ignored)."""
    rng = np.random.default_rng(16)
    specs = [
        SensorSpec(
            f"u{k}",
            "ultrasonic",
            rng.uniform(-2, 2, 3),
            np.array([[1.0, 0.0, 0.0]]),
            0.2,
            7.0,
            40.0,
            0.0,
            0.0,
            True,
        )
        for k in range(6)
    ]
    loc = RangeLocalizer(specs, body_radius_m=0.15, fov_margin_deg=3.0, max_residual_m=0.1)
    for _ in range(2000):
        n = int(rng.integers(0, 30))
        index = rng.integers(0, 8, n).astype(np.intp)
        points = rng.uniform(-4, 4, (n, 3)) * rng.choice([1.0, 1e-3, 1e3])
        seen = Perception(points, index, tuple(s.name for s in specs), (), 0.0)
        loc.fast = True
        got = loc.seeing(seen)
        loc.fast = False
        assert got == loc.seeing(seen)
