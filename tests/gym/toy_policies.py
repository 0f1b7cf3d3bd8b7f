"""Toy policies for the tests (importable as ``policy:tests.gym.toy_policies:NAME``)."""

from __future__ import annotations

from typing import Any

import numpy as np

NOT_CALLABLE = 3


def full_speed(obs: dict[str, np.ndarray]) -> float:
    """Always 1."""
    return 1.0


def half_speed(obs: dict[str, np.ndarray]) -> np.ndarray:
    """Always 0.5, as a stable-baselines3 action (an array of one value)."""
    return np.array([0.5], dtype=np.float32)


def broken(obs: dict[str, np.ndarray]) -> float:
    """Raises."""
    raise KeyError("no such sensor")


def nan_out(obs: dict[str, np.ndarray]) -> float:
    """NaN."""
    return float("nan")


def too_fast(obs: dict[str, np.ndarray]) -> float:
    """Above 1."""
    return 1.5


def two_values(obs: dict[str, np.ndarray]) -> list[float]:
    """Two numbers."""
    return [0.5, 0.5]


class Recording:
    """Records every observation and the context it was reset with; slows down with time."""

    instances: list[Recording] = []  # noqa: RUF012

    def __init__(self) -> None:
        self.observations: list[dict[str, np.ndarray]] = []
        self.context: Any = None
        self.resets = 0
        Recording.instances.append(self)

    def reset(self, context: Any) -> None:
        self.context = context
        self.resets += 1

    def __call__(self, obs: dict[str, np.ndarray]) -> float:
        self.observations.append({k: v.copy() for k, v in obs.items()})
        return 1.0 - 0.25 * (len(self.observations) % 4)  # exact in float32
