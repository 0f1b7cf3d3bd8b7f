"""Constant-acceleration prediction of the worker's path (paper eqs 6-8).

From the three newest position samples ``P0 = P(t_o)``, ``P1 = P(t_o - Δt)``,
``P2 = P(t_o - 2Δt)`` the velocity and acceleration at ``t_o`` are estimated by backward
differences and the path is extrapolated at constant acceleration:

* eq (7): ``v = (P0 - P1) / Δt``
* eq (8), corrected: ``a = (P0 - 2 P1 + P2) / Δt²``
* eq (6): ``P̃(t_p) = P0 + v t_p + a t_p² / 2`` for ``t_p`` in ``[0, Δt_f]``.

Eq (8) as printed in the paper reads ``(P0 - 2 P1 - P2) / Δt²``: the last sign is wrong (it is not
a difference at all — a worker standing still would get an acceleration of ``-2 P / Δt²``). The
paper's Table 4 is reproduced only with the correct second difference (see
``experiments/PAPER_NOTES.md``), which is what this module uses.

Positions may be planar (d = 2) or spatial (d = 3); all arrays are world frame, SI units.

:class:`MotionTracker` runs the same model live on a stream of position fixes arriving at
uneven times, with the robustness settings a noisy sensor needs (a longer difference baseline,
smoothing, a dead band and caps on the acceleration and speed); with those switched off it is
eqs 6-8 exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fenceless.safety import jit
from fenceless.safety.errors import SafetyError

_add_reduce = np.add.reduce

_HISTORY_ROWS = 1024
"""Rows of the tracker's history buffers (compacted when full; the history itself is the
fixes of three baselines plus the smoothing window)."""


@dataclass(frozen=True)
class MotionEstimate:
    """The worker's state at the present time ``t_o`` from backward differences.

    Attributes:
        position: ``P(t_o)`` [m], shape (d,).
        velocity: ``Ṗ(t_o)`` by eq (7) [m/s], shape (d,).
        acceleration: ``P̈(t_o)`` by the corrected eq (8) [m/s²], shape (d,).
    """

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray

    def at(self, t_p: np.ndarray) -> np.ndarray:
        """Predicted positions (eq 6) at prediction times ``t_p`` [s] after ``t_o``.

        Args:
            t_p: prediction times [s], shape (n,), each >= 0 (the model extrapolates forward).

        Returns:
            Predicted positions [m], shape (n, d).
        """
        tp = np.asarray(t_p, dtype=float)
        if tp.ndim != 1:
            raise SafetyError(f"t_p has shape {tp.shape}, expected (n,) prediction times [s]")
        if not np.all(np.isfinite(tp)) or np.any(tp < 0.0):
            raise SafetyError("t_p must be finite and >= 0 s (times after the present sample)")
        return (
            self.position[None, :]
            + tp[:, None] * self.velocity[None, :]
            + 0.5 * (tp * tp)[:, None] * self.acceleration[None, :]
        )


def estimate_motion(history: np.ndarray, dt: float) -> MotionEstimate:
    """Velocity and acceleration at the newest sample from the last three samples.

    Args:
        history: position samples at a fixed interval, oldest first [m], shape (n, d), n >= 3;
            only the last three rows are used.
        dt: sampling interval Δt [s], > 0.

    Returns:
        The motion estimate at the newest sample.

    Raises:
        SafetyError: fewer than three samples, bad shape, non-finite samples or Δt.
    """
    h = np.asarray(history, dtype=float)
    if h.ndim != 2 or h.shape[0] < 3 or h.shape[1] < 1:
        raise SafetyError(
            f"history has shape {h.shape}, expected (n, d) with n >= 3 samples, oldest first"
        )
    step = float(dt)
    if not math.isfinite(step) or step <= 0.0:
        raise SafetyError(f"dt={dt!r} s, expected a finite sampling interval > 0")
    p2, p1, p0 = h[-3], h[-2], h[-1]
    if not (np.all(np.isfinite(p0)) and np.all(np.isfinite(p1)) and np.all(np.isfinite(p2))):
        raise SafetyError(
            "the last three position samples contain NaN/inf; a prediction needs three valid "
            "samples (treat the worker as unknown)"
        )
    velocity = (p0 - p1) / step
    acceleration = (p0 - 2.0 * p1 + p2) / (step * step)
    return MotionEstimate(position=p0.copy(), velocity=velocity, acceleration=acceleration)


def prediction_times(horizon: float, step: float) -> np.ndarray:
    """Prediction times ``t_p = 0, Δt_p, 2Δt_p, ...`` up to and including ``horizon`` [s].

    Args:
        horizon: ``Δt_f``, the prediction horizon [s], >= 0.
        step: ``Δt_p``, the prediction sampling interval [s], > 0.

    Returns:
        Times [s], shape (floor(horizon / step) + 1,); a horizon within 1e-9 relative of a
        multiple of the step includes that multiple.
    """
    H, s = float(horizon), float(step)
    if not math.isfinite(H) or H < 0.0:
        raise SafetyError(f"horizon={horizon!r} s, expected a finite value >= 0")
    if not math.isfinite(s) or s <= 0.0:
        raise SafetyError(f"step={step!r} s, expected a finite value > 0")
    n = math.floor(H / s * (1.0 + 1e-9)) + 1
    return s * np.arange(n, dtype=float)


def predict_path(history: np.ndarray, dt: float, t_p: np.ndarray) -> np.ndarray:
    """Predicted positions at ``t_p`` after the newest sample (eqs 6-8 in one call).

    Args:
        history: position samples at interval ``dt``, oldest first [m], shape (n, d), n >= 3.
        dt: sampling interval [s].
        t_p: prediction times after the newest sample [s], shape (m,), >= 0.

    Returns:
        Predicted positions [m], shape (m, d).
    """
    return estimate_motion(history, dt).at(t_p)


@dataclass(frozen=True)
class TrackerSettings:
    """The live motion estimator's settings (see :class:`MotionTracker`).

    Attributes:
        difference_dt_s: baseline h of the backward differences [s] (paper: one sensor period).
        smoothing_s: each difference sample is the mean of the fixes of this preceding window
            [s]; 0 = raw fixes (paper).
        acceleration_deadband_mps2: soft threshold subtracted from ``|a|`` [m/s²]; 0 = paper.
        max_acceleration_mps2: cap on the estimated ``|acceleration|`` [m/s²].
        max_speed_mps: cap on the estimated and predicted speed [m/s].
        acceleration_time_s: the acceleration acts for this long in the prediction, then the
            velocity stays constant [s]; >= the horizon = paper.
    """

    difference_dt_s: float
    smoothing_s: float
    acceleration_deadband_mps2: float
    max_acceleration_mps2: float
    max_speed_mps: float
    acceleration_time_s: float


class MotionTracker:
    """Eqs 6-8 live: a history of position fixes -> velocity, acceleration, predicted path.

    Velocity and acceleration come from backward differences over a baseline
    ``h = difference_dt_s`` (the fixes nearest to ``t0 - h`` and ``t0 - 2h``):
    ``v = (P0 - P1) / (t0 - t1)`` (eq 7) and the correct second difference for uneven spacing,
    ``a = 2 [(P0 - P1)/(t0 - t1) - (P1 - P2)/(t1 - t2)] / (t0 - t2)`` (eq 8 with its sign
    corrected). Each of P0, P1, P2 is the mean of the fixes of the preceding ``smoothing_s``; the
    estimate is brought forward to the newest fix's time; ``|a|`` is reduced by the dead band and
    capped, ``|v|`` capped. With two fixes the prediction is constant velocity, with one
    constant position.

    Args:
        settings: the estimator's settings.
        prediction_dt: prediction times after the present [s], shape (n,) (from
            :func:`prediction_times`).
    """

    def __init__(self, settings: TrackerSettings, prediction_dt: np.ndarray) -> None:
        self.settings = settings
        self.prediction_dt = prediction_dt
        # The history: fix times and positions in rows lo..hi-1 of two buffers (oldest first;
        # compacted to the front when the end is reached), so an estimate reads them as arrays.
        self._times = np.empty(_HISTORY_ROWS)
        self._points = np.empty((_HISTORY_ROWS, 2))
        self._lo = 0
        self._hi = 0
        self._estimate: tuple[tuple[int, float, float], MotionEstimate] | None = None
        self._last_added: object | None = None

    @property
    def empty(self) -> bool:
        """True when there is no fix in the history."""
        return self._hi == self._lo

    @property
    def newest_time(self) -> float:
        """Time [s] of the newest fix (``-inf`` when empty)."""
        return float(self._times[self._hi - 1]) if self._hi > self._lo else -math.inf

    def clear(self) -> None:
        """Forget every fix."""
        self._lo = self._hi = 0

    def _history(self) -> tuple[np.ndarray, np.ndarray]:
        """The fix times (n,) and positions (n, 2), oldest first (views of the buffers)."""
        return self._times[self._lo : self._hi], self._points[self._lo : self._hi]

    def add(self, t: float, position: np.ndarray, token: object | None = None) -> None:
        """Add the fix ``position`` [m], shape (2,), taken at ``t`` [s].

        ``token`` identifies the fix: adding the same token again at the same time (no new
        reading) changes nothing. A fix at the newest time replaces the newest entry; an older
        one is ignored. Fixes older than three baselines plus the smoothing window are dropped.
        """
        cfg = self.settings
        times = self._times
        newest = self.newest_time
        if t == newest and token is not None and token is self._last_added:
            return
        p = np.asarray(position, dtype=float)
        if p.shape != (2,):
            raise SafetyError(f"fix position has shape {p.shape}, expected (2,) [m]")
        self._last_added = token
        self._estimate = None
        if t <= newest + 1e-9:
            if t >= newest - 1e-9:
                times[self._hi - 1] = t
                self._points[self._hi - 1] = p
            return
        if self._hi == times.shape[0]:  # compact: the history to the front (grown if full)
            n = self._hi - self._lo
            size = 2 * n if n == times.shape[0] else times.shape[0]
            self._times = np.concatenate([times[self._lo : self._hi], np.empty(size - n)])
            self._points = np.concatenate(
                [self._points[self._lo : self._hi], np.empty((size - n, 2))]
            )
            self._lo, self._hi = 0, n
            times = self._times
        times[self._hi] = t
        self._points[self._hi] = p
        self._hi += 1
        keep = t - 3.0 * cfg.difference_dt_s - cfg.smoothing_s - 1e-9
        while self._hi - self._lo > 3 and times[self._lo + 1] < keep:
            self._lo += 1

    def _smoothed(self, times: np.ndarray, pts: np.ndarray, j: int) -> tuple[float, np.ndarray]:
        """Fix j averaged with the fixes of the preceding ``smoothing_s`` (time and position)."""
        w = self.settings.smoothing_s
        if w <= 0.0:
            return float(times[j]), pts[j]
        start = int(np.searchsorted(times, times[j] - w, side="right"))
        k = j + 1 - start
        # ndarray.mean's arithmetic (numpy's _mean: the sum, then one division) without its
        # Python wrapper
        return (
            float(_add_reduce(times[start : j + 1]) / k),
            _add_reduce(pts[start : j + 1], 0) / k,
        )

    def estimate(self) -> MotionEstimate | None:
        """Velocity and acceleration at the newest fix (None when there is no fix)."""
        if self.empty:
            return None
        key = (self._hi - self._lo, self.newest_time, float(self._times[self._lo]))
        if self._estimate is not None and self._estimate[0] == key:
            return self._estimate[1]
        est = self._estimate_now()
        self._estimate = (key, est)
        return est

    def _estimate_now(self) -> MotionEstimate:
        """The estimate from the history: compiled
        (:func:`fenceless.safety.method.prediction_kernels.estimate_motion`, the same arithmetic)
        unless :mod:`fenceless.safety.jit` selects the numpy below."""
        cfg = self.settings
        times, pts = self._history()
        if jit.ENABLED:
            from fenceless.safety.method import prediction_kernels as kernels

            out = np.empty((3, 2))
            kernels.estimate_motion(
                times,
                pts,
                cfg.difference_dt_s,
                cfg.smoothing_s,
                cfg.acceleration_deadband_mps2,
                cfg.max_acceleration_mps2,
                cfg.max_speed_mps,
                out,
            )
            return MotionEstimate(out[0], out[1], out[2])
        return self._estimate_reference(times, pts)

    def _estimate_reference(self, times: np.ndarray, pts: np.ndarray) -> MotionEstimate:
        """:meth:`_estimate_now` in numpy (the reference)."""
        cfg = self.settings
        h = cfg.difference_dt_s
        n = times.size
        zero = np.zeros(2)
        t0, p0 = self._smoothed(times, pts, n - 1)
        if n < 2:
            return MotionEstimate(pts[-1].copy(), zero, zero.copy())
        j1 = int(np.argmin(np.abs(times[:-1] - (times[-1] - h))))
        t1, p1 = self._smoothed(times, pts, j1)
        if t0 - t1 <= 1e-9:
            return MotionEstimate(pts[-1].copy(), zero, zero.copy())
        v = (p0 - p1) / (t0 - t1)
        a = zero.copy()
        if j1 >= 1:
            j2 = int(np.argmin(np.abs(times[:j1] - (times[j1] - h))))
            t2, p2 = self._smoothed(times, pts, j2)
            if t1 - t2 > 1e-9:
                a = 2.0 * (v - (p1 - p2) / (t1 - t2)) / (t0 - t2)
        na = float(np.hypot(*a))
        if na > 0.0:
            shrunk = max(0.0, na - cfg.acceleration_deadband_mps2)
            a = a * (min(shrunk, cfg.max_acceleration_mps2) / na)
        nv = float(np.hypot(*v))
        if nv > cfg.max_speed_mps:
            v = v * (cfg.max_speed_mps / nv)
        # Smoothing delays the estimate to t0 (mean time of the newest window): bring the
        # position forward to the newest fix's time along the estimated motion.
        lead = float(times[-1]) - t0
        position = p0 + v * lead + 0.5 * a * lead * lead
        return MotionEstimate(position, v + a * lead, a)

    def predict(self, t: float) -> np.ndarray:
        """Worker positions [m] at ``t + dt`` for the prediction times ``dt``, shape (n, 2).

        Constant acceleration from the newest fix (the fix's age ``t - t_fix`` compensated), the
        acceleration acting for at most ``acceleration_time_s``, the speed ``|v + a τ|`` capped
        at ``max_speed_mps`` and integrated (trapezoid rule: exact when the cap is not reached).
        Compiled (:func:`fenceless.safety.method.prediction_kernels.predict_path`, the same
        arithmetic) unless :mod:`fenceless.safety.jit` selects the numpy below.
        """
        est = self.estimate()
        if est is None:
            raise SafetyError("no fix in the history: nothing to predict")
        cfg = self.settings
        lag = max(0.0, float(t) - self.newest_time)
        if jit.ENABLED and est.position.shape == (2,):
            from fenceless.safety.method import prediction_kernels as kernels

            out = np.empty((self.prediction_dt.shape[0], 2))
            kernels.predict_path(
                est.position,
                est.velocity,
                est.acceleration,
                lag,
                self.prediction_dt,
                cfg.acceleration_time_s,
                cfg.max_speed_mps,
                out,
            )
            return out
        tau = np.concatenate(([0.0], lag + self.prediction_dt))
        t_acc = np.minimum(tau, cfg.acceleration_time_s)
        vel = est.velocity[None, :] + t_acc[:, None] * est.acceleration[None, :]
        speed = np.hypot(vel[:, 0], vel[:, 1])
        vmax = cfg.max_speed_mps
        vel = vel * np.minimum(1.0, vmax / np.maximum(speed, 1e-12))[:, None]
        step = 0.5 * (vel[1:] + vel[:-1]) * np.diff(tau)[:, None]
        return est.position[None, :] + np.cumsum(step, axis=0)
