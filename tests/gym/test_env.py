"""fenceless/Cell-v0 (fenceless.gym): Gymnasium's checker passes, the same seed gives the same
episode bit for bit, the reward adds up to the summary's productivity, a moving contact is
penalised and can end the episode, rgb_array rendering, a vector of two envs steps, and bad
arguments are refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import fenceless.gym  # noqa: E402
from fenceless.gym import ENV_ID, EnvError  # noqa: E402

pytestmark = pytest.mark.integration

SHORT_S = 1.0
"""A CI-sized episode [s]."""


def _make(**kwargs: object) -> gymnasium.Env:
    kwargs.setdefault("duration_s", SHORT_S)
    return gymnasium.make(ENV_ID, **kwargs)


def test_gymnasium_check_env_passes_with_rendering() -> None:
    """gymnasium.utils.env_checker.check_env accepts the environment (render included)."""
    env = _make(render_mode="rgb_array")
    try:
        check_env(env.unwrapped)
    finally:
        env.close()


def _run(env: gymnasium.Env, seed: int, actions: np.ndarray) -> list[dict[str, np.ndarray]]:
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, *_ = env.step(np.array([a], dtype=np.float32))
        out.append(obs)
    return out


def test_the_same_seed_gives_the_same_observations_bit_for_bit() -> None:
    """Two resets with one seed and the same actions: every observation array is equal; another
    seed gives different sensor noise."""
    env = _make(scenario="default")
    actions = np.linspace(1.0, 0.0, 12)
    try:
        a, b = _run(env, 7, actions), _run(env, 7, actions)
        c = _run(env, 8, actions)
    finally:
        env.close()
    assert all(x.keys() == y.keys() for x, y in zip(a, b, strict=True))
    assert all(np.array_equal(x[k], y[k]) for x, y in zip(a, b, strict=True) for k in x)
    assert any(not np.array_equal(x["scanner_0/range_m"], z["scanner_0/range_m"])
               for x, z in zip(a, c, strict=True))  # fmt: skip


def test_progress_rewards_add_up_to_the_productivity_ratio_times_the_duration() -> None:
    """Σ progress over the steps (plus the first cycle, run by reset) = productivity_ratio x
    T of the episode's summary, at a varying override; truncated exactly at the duration."""
    env = _make(duration_s=1.5, reward={"moving_contact_penalty_s": 0.0})
    inner = env.unwrapped
    env.reset(seed=0)
    ep = inner.episode
    first = 0.5 * ep.cycle_tool_path_m / inner._nominal_rate
    total, rewards, steps, truncated = first, 0.0, 0, False
    while not truncated:
        s = 0.3 + 0.7 * (steps % 2)
        _, r, terminated, truncated, info = env.step(np.array([s], dtype=np.float32))
        total, rewards, steps = total + info["progress_s"], rewards + r, steps + 1
        assert not terminated
    summary = ep.summary()
    env.close()
    assert steps == round(1.5 * 100) - 1
    assert 0.3 < summary["productivity_ratio"] < 0.95
    assert total == pytest.approx(summary["productivity_ratio"] * 1.5, rel=1e-5)
    assert rewards == pytest.approx(total - first, rel=1e-12)


def test_a_moving_contact_is_penalised_and_ends_the_episode_when_asked() -> None:
    """At full speed in reach_in the worker's arm is hit: the step's reward carries -penalty,
    info counts the contact, and terminate_on_contact ends the episode there."""
    env = _make(scenario="reach_in", duration_s=20.0, terminate_on_contact=True,
                reward={"moving_contact_penalty_s": 7.0})  # fmt: skip
    env.reset(seed=0)
    terminated = truncated = False
    while not (terminated or truncated):
        _, r, terminated, truncated, info = env.step(np.array([1.0], dtype=np.float32))
    env.close()
    assert terminated and not truncated
    assert info["new_moving_contacts"] == 1 and info["contacts_moving"] == 1
    assert r == pytest.approx(info["progress_s"] - 7.0)
    assert info["min_separation_moving_m"] == 0.0


def test_rgb_array_is_the_top_view() -> None:
    """render() gives an (H, W, 3) uint8 frame that changes as the robot moves."""
    env = _make(render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    for _ in range(30):
        env.step(np.array([1.0], dtype=np.float32))
    later = env.render()
    env.close()
    assert first.shape == later.shape and first.ndim == 3 and first.shape[2] == 3
    assert first.dtype == np.uint8 and not np.array_equal(first, later)


def test_an_async_vector_env_of_two_steps() -> None:
    """gymnasium.vector.AsyncVectorEnv of two environments resets and steps."""
    fns = [lambda: gymnasium.make(ENV_ID, duration_s=SHORT_S) for _ in range(2)]
    venv = gymnasium.vector.AsyncVectorEnv(fns)
    try:
        obs, _ = venv.reset(seed=[1, 2])
        assert obs["scanner_0/range_m"].shape == (2, 541)
        for _ in range(3):
            obs, rewards, terminated, truncated, _ = venv.step(np.ones((2, 1), np.float32))
        assert rewards.shape == (2,) and np.all(np.isfinite(rewards))
        assert not np.any(terminated | truncated)
    finally:
        venv.close()


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"reward": {"body_limit_penalty_s": 1.0}}, "body_limit_penalty_s"),
        ({"reward": {"moving_contact_penalty": 1.0}}, "unknown field"),
        ({"faults": "smoke"}, "faults='smoke'"),
        ({"render_mode": "ansi"}, "render_mode"),
    ],
)
def test_bad_arguments_are_refused_naming_them(kwargs, needle) -> None:
    """A body-limit weight, a misspelt reward field, an unknown
    fault set, an unsupported render mode: EnvError naming the argument."""
    with pytest.raises(EnvError, match=needle.replace("(", r"\(")):
        _make(**kwargs)


def test_an_action_of_the_wrong_size_is_refused_and_nan_stops() -> None:
    """Two numbers are refused; NaN is override 0 (fail safe)."""
    env = _make()
    env.reset(seed=0)
    with pytest.raises(EnvError, match="shape"):
        env.step(np.array([0.5, 0.5], dtype=np.float32))
    *_, info = env.step(np.array([math.nan], dtype=np.float32))
    env.close()
    assert info["override"] == 0.0


def test_the_package_registers_the_id() -> None:
    """Importing fenceless.gym registers fenceless/Cell-v0 (CellEnv)."""
    assert fenceless.gym.ENV_ID in gymnasium.registry


def test_an_unknown_cell_is_refused_naming_it_and_the_valid_cells() -> None:
    from fenceless.cell.errors import CellError

    with pytest.raises(CellError, match=r"unknown cell 'nosuch'.*'kr6', 'scara'"):
        _make(cell="nosuch")


def test_the_kr6_cell_steps_with_its_six_joints_in_the_observation() -> None:
    """cell="kr6": the observation's robot state has the arm's six joints and the env steps."""
    env = _make(cell="kr6")
    try:
        obs, _ = env.reset(seed=3)
        assert env.observation_space.contains(obs)
        assert obs["robot/q"].shape == (6,) and obs["robot/qd"].shape == (6,)
        for _ in range(3):
            obs, reward, _, _, _ = env.step(np.ones(1, np.float32))
        assert math.isfinite(reward) and env.observation_space.contains(obs)
    finally:
        env.close()
