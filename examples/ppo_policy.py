"""A PPO policy (stable-baselines3) trained in ``fenceless/Cell-v0``, as a safeguard.

:func:`compact` turns the environment's observation into the network's input (the same function
in training, :class:`CompactObservation`, and at run time, :class:`PPOPolicy`):

* each scanner's 541 beams in 60 sectors: the nearest FOREGROUND range of the sector (a valid
  echo shorter than the empty-cell reference by more than 0.1 m; else the maximum range), over
  the maximum range;
* each ranger's foreground depth (how much shorter than its reference), over its maximum range;
* per sensor: the fraction of invalid rays and whether the reading is older than 0.1 s;
* the robot state and the planned path's look-ahead as given (robot/valid included).

The network's action ``a`` in [-1, 1] is the override ``(a + 1) / 2`` (stable-baselines3 works
best with actions centred on 0).

As a safeguard (from the repository's root; the model trained by ``examples/train_ppo.py``)::

    PYTHONPATH=examples fenceless compare --safeguards ssm,policy:ppo_policy:PPOPolicy

The model is read from ``$FENCELESS_PPO_MODEL`` (default ``runs/ppo/ppo_cell.zip``).
"""

from __future__ import annotations

import os
from typing import Any

import gymnasium
import numpy as np

DECISION_PERIOD_S = 0.05
"""The policy decides every 50 ms (20 Hz, the rate it was trained at); in a faster safety loop
it holds its override in between."""
MODEL_ENV = "FENCELESS_PPO_MODEL"
DEFAULT_MODEL = "runs/ppo/ppo_cell.zip"
SECTORS = 60
MARGIN_M = 0.1
STALE_S = 0.1
ROBOT_KEYS = (
    "robot/q",
    "robot/qd",
    "robot/path_speed",
    "robot/tool_m",
    "robot/tool_speed",
    "robot/valid",
    "path/tool_m",
)


class Compactor:
    """:func:`compact` for one cell: the sensors and their references from the context."""

    def __init__(self, context: Any) -> None:
        self.sensors = [
            (
                s.name,
                float(s.max_range),
                np.asarray(context.background.get(s.name, np.full(s.n_ranges, np.inf))),
                s.n_ranges > 1,
            )
            for s in context.sensors
        ]

    def __call__(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        """The network's input, float32 (see the module docstring)."""
        parts: list[np.ndarray] = []
        health: list[float] = []
        for name, top, ref, beams in self.sensors:
            r = obs[f"{name}/range_m"].astype(float)
            valid = obs[f"{name}/valid"] > 0.5
            echo = valid & (obs[f"{name}/no_echo"] < 0.5)
            with np.errstate(invalid="ignore"):
                fg = echo & ~(r >= ref - MARGIN_M)
            if beams:
                near = np.where(fg, r, top)
                pad = (-len(near)) % SECTORS
                near = np.concatenate([near, np.full(pad, top)]).reshape(SECTORS, -1)
                parts.append(near.min(axis=1) / top)
            else:
                depth = np.where(fg, np.nan_to_num(ref - r, posinf=top), 0.0)
                parts.append(np.clip(depth / top, 0.0, 1.0))
            health += [1.0 - float(valid.mean()), float(obs[f"{name}/age_s"][0] > STALE_S)]
        parts.append(np.array(health))
        parts += [np.ravel(obs[k]).astype(float) for k in ROBOT_KEYS]
        return np.concatenate(parts).astype(np.float32)


class CompactObservation(gymnasium.Wrapper):  # type: ignore[type-arg]
    """``fenceless/Cell-v0`` with :func:`compact` observations and actions in [-1, 1]."""

    def __init__(self, env: gymnasium.Env) -> None:  # type: ignore[type-arg]
        super().__init__(env)
        self._compact: Compactor | None = None
        n = self._size()
        self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (n,), np.float32)
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def _size(self) -> int:
        space = self.env.observation_space
        n = 0
        for key in space.spaces:  # type: ignore[attr-defined]
            part = key.partition("/")[2]
            if part == "range_m":
                beams = space[key].shape[0]  # type: ignore[index]
                n += SECTORS if beams > 1 else 1
                n += 2
        return n + sum(int(np.prod(space[k].shape)) for k in ROBOT_KEYS)  # type: ignore[index]

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self._compact = Compactor(self.env.unwrapped.context)  # type: ignore[attr-defined]
        return self._compact(obs), info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        s = (np.clip(np.asarray(action, dtype=float), -1.0, 1.0) + 1.0) / 2.0
        obs, reward, terminated, truncated, info = self.env.step(s.astype(np.float32))
        assert self._compact is not None
        return self._compact(obs), float(reward), terminated, truncated, info


_MODELS: dict[str, Any] = {}


def _model(path: str) -> Any:
    """The saved PPO model at ``path``, loaded once per process."""
    if path not in _MODELS:
        import torch
        from stable_baselines3 import PPO

        torch.set_num_threads(1)  # one episode per process core
        if not os.path.isfile(path):
            raise FileNotFoundError(f"no trained model at {path!r}: run examples/train_ppo.py")
        _MODELS[path] = PPO.load(path, device="cpu")
    return _MODELS[path]


class PPOPolicy:
    """The trained PPO network as a ``policy:`` safeguard (deterministic: the mean action)."""

    def __init__(self, path: str | None = None) -> None:
        self.model = _model(path or os.environ.get(MODEL_ENV, DEFAULT_MODEL))
        self.compact: Compactor | None = None
        self.every, self.calls, self.last = 1, 0, 0.0

    def reset(self, context: Any) -> None:
        """Take the cell's sensors and empty-cell references and the loop's cycle time."""
        self.compact = Compactor(context)
        cycle = context.cycle_time_s or DECISION_PERIOD_S
        self.every, self.calls = max(1, round(DECISION_PERIOD_S / cycle)), 0

    def __call__(self, obs: dict[str, np.ndarray]) -> float:
        """The override in [0, 1] (a new one every :data:`DECISION_PERIOD_S`)."""
        assert self.compact is not None
        if self.calls % self.every == 0:
            action, _ = self.model.predict(self.compact(obs), deterministic=True)
            self.last = float((np.clip(float(np.ravel(action)[0]), -1.0, 1.0) + 1.0) / 2.0)
        self.calls += 1
        return self.last
