"""Train a PPO safeguard (stable-baselines3) in ``fenceless/Cell-v0`` for a few minutes of CPU.

Needs the extras ``gym`` and ``rl`` (``pip install -e '.[gym,rl]'``; stable-baselines3 needs
PyTorch: install a CPU build of torch first where the default one is large). From the
repository's root::

    PYTHONPATH=examples python examples/train_ppo.py --minutes 12 --out runs/ppo

Two environments, one per process (the ``default`` scenario: a worker walking to the feeder,
and ``reach_in``: a worker reaching into the arm's sweep), deciding at 20 Hz
(:data:`ppo_policy.DECISION_PERIOD_S`): on this shared 2-core machine the 100 Hz cycle of the
scenarios ran at about 100 steps/s of wall time, so 20 Hz gives the agent five times more
simulated time per minute; as a safeguard in a 100 Hz loop the policy decides every fifth cycle
and holds its override in between (:class:`ppo_policy.PPOPolicy`). The reward is the
environment's default (seconds of nominal production, minus 30 s per moving contact), normalised
by a running estimate of its scale for training (``VecNormalize``, rewards only). It stops after
``--minutes`` of wall time, saves ``OUT/ppo_cell.zip`` and prints the steps it ran.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

SCENARIOS = ("default", "reach_in")


def make_env(scenario: str) -> Any:
    """A factory of one monitored, compacted environment of ``scenario``."""

    def build() -> Any:
        import gymnasium
        from ppo_policy import DECISION_PERIOD_S, CompactObservation
        from stable_baselines3.common.monitor import Monitor

        import fenceless.gym  # noqa: F401  (registers fenceless/Cell-v0)

        env = gymnasium.make(
            "fenceless/Cell-v0", scenario=scenario, safety_hz=1.0 / DECISION_PERIOD_S
        )
        return Monitor(CompactObservation(env))

    return build


def main() -> None:
    """Train, save, report."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import SubprocVecEnv, VecNormalize

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=12.0, help="wall time to train")
    parser.add_argument("--out", type=Path, default=Path("runs/ppo"), help="output folder")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    torch.set_num_threads(1)
    args.out.mkdir(parents=True, exist_ok=True)

    class WallClock(BaseCallback):  # type: ignore[misc]
        """Stops training after the wall-time budget."""

        def __init__(self, seconds: float) -> None:
            super().__init__()
            self.deadline = time.perf_counter() + seconds

        def _on_step(self) -> bool:
            return time.perf_counter() < self.deadline

    venv = VecNormalize(
        SubprocVecEnv([make_env(s) for s in SCENARIOS]),
        norm_obs=False,
        norm_reward=True,
        gamma=0.995,
    )
    model = PPO(
        "MlpPolicy",
        venv,
        n_steps=1024,
        batch_size=256,
        n_epochs=5,
        gamma=0.995,
        learning_rate=3e-4,
        policy_kwargs={"net_arch": [64, 64]},
        seed=args.seed,
        device="cpu",
        verbose=1,
    )
    t0 = time.perf_counter()
    model.learn(total_timesteps=10**8, callback=WallClock(60.0 * args.minutes))
    wall = time.perf_counter() - t0
    path = args.out / "ppo_cell.zip"
    model.save(path)
    venv.close()
    print(
        f"trained {model.num_timesteps} env steps ({model.num_timesteps / wall:.0f} steps/s, "
        f"{len(SCENARIOS)} envs) in {wall / 60:.1f} min; saved {path}"
    )


if __name__ == "__main__":
    main()
