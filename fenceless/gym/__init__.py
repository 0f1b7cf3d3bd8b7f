"""The cell as a Gymnasium environment (the optional extra ``fenceless[gym]``).

Importing this package registers ``fenceless/Cell-v0``::

    import gymnasium
    import fenceless.gym  # registers fenceless/Cell-v0

    env = gymnasium.make("fenceless/Cell-v0", scenario="default", safety_hz=20.0)
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

Public API: :class:`CellEnv` (:mod:`fenceless.gym.env`: spaces, ``info``, seeding, rendering),
:class:`RewardConfig` (:mod:`fenceless.gym.reward`), :class:`EnvError`, :data:`ENV_ID`. What
the observation holds: :mod:`fenceless.safety.policy.observation` (the same arrays a
``policy:package.module:name`` safeguard's callable takes).
"""

from __future__ import annotations

try:
    import gymnasium
except ImportError as exc:  # pragma: no cover - the extra is missing
    raise ImportError(
        "fenceless.gym needs Gymnasium: pip install 'fenceless[gym]' (gymnasium>=1.0)"
    ) from exc

from fenceless.gym.env import CellEnv
from fenceless.gym.errors import EnvError
from fenceless.gym.reward import RewardConfig

ENV_ID = "fenceless/Cell-v0"
"""The environment's Gymnasium id."""

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="fenceless.gym.env:CellEnv")

__all__ = ["ENV_ID", "CellEnv", "EnvError", "RewardConfig"]
