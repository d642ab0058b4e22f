"""The callback's set-up: the absorbing rows' weights, computed by hand."""

from __future__ import annotations

import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

from airl_wrappers import AIRLCallback, Demonstrations


def ready(demos: Demonstrations, **options: object) -> AIRLCallback:
    env = make_vec_env("CartPole-v1", n_envs=1, seed=0)
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=64, seed=0)
    airl = AIRLCallback(demos, seed=0, **options)  # type: ignore[arg-type]
    airl.init_callback(model)
    return airl


def test_an_absorbing_row_weighs_the_horizon_its_episode_did_not_live(
    cartpole_demos: Demonstrations,
) -> None:
    airl = ready(cartpole_demos)
    assert airl.time_limit == 500  # CartPole-v1's TimeLimit
    weights = airl._absorbing_weights([10, 499, 500, 700])
    assert weights is not None and weights.dtype == np.float32
    assert weights.tolist() == [490.0, 1.0, 1.0, 1.0]  # max(T − length, 1)


def test_without_a_time_limit_the_horizon_is_the_discounts(cartpole_demos: Demonstrations) -> None:
    for gamma, horizon in ((0.99, 100), (0.9, 10)):
        airl = ready(cartpole_demos, gamma=gamma)
        airl.time_limit = None
        weights = airl._absorbing_weights([3, horizon - 1, horizon + 5])
        assert weights is not None
        assert weights.tolist() == [horizon - 3.0, 1.0, 1.0]  # 1 / (1 − γ) steps


def test_episode_weighting_leaves_every_absorbing_row_at_one(
    cartpole_demos: Demonstrations,
) -> None:
    assert ready(cartpole_demos, absorbing_weight="episode")._absorbing_weights([10, 20]) is None


def test_an_env_without_a_spec_has_no_time_limit(pendulum_demos: Demonstrations) -> None:
    from gymnasium.envs.classic_control import PendulumEnv
    from sb3_contrib import TRPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    env = DummyVecEnv([PendulumEnv])  # made directly, not by gym.make: spec is None
    airl = AIRLCallback(pendulum_demos, seed=0)
    airl.init_callback(TRPO("MlpPolicy", env, n_steps=64, batch_size=64, seed=0))
    assert airl.time_limit is None


def test_episode_ends_that_were_a_guess_are_resolved_against_the_time_limit(
    pendulum_demos: Demonstrations,
) -> None:
    from sb3_contrib import TRPO

    from airl_wrappers import Episode

    # imitation's files: every end flagged terminal, unsure which were time limits.
    episodes = [Episode(ep.obs, ep.acts, ep.rewards, True, False) for ep in pendulum_demos.episodes]
    assert len(episodes[0]) == 200  # Pendulum-v1's limit
    short = episodes[1]
    episodes[1] = Episode(short.obs[:51], short.acts[:50], short.rewards[:50], True, False)
    unsure = Demonstrations(episodes, {"unsure_ends": list(range(len(episodes)))})
    airl = AIRLCallback(unsure, seed=0)
    env = make_vec_env("Pendulum-v1", n_envs=1, seed=0)
    airl.init_callback(TRPO("MlpPolicy", env, n_steps=64, batch_size=64, seed=0))
    ends = [(ep.terminated, ep.truncated) for ep in airl.demonstrations.episodes]
    assert ends[0] == (False, True) and ends[1] == (True, False)
    assert airl.demonstrations.metadata["unsure_ends"] == [1]


def test_a_loaded_state_builds_the_reward_model_it_was_saved_with(
    cartpole_demos: Demonstrations,
) -> None:
    saved = ready(cartpole_demos, g_hidden=(8,), h_hidden=(4,))
    fresh = AIRLCallback(cartpole_demos, seed=0)  # the default widths
    fresh.load_state_dict(saved.state_dict())
    env = make_vec_env("CartPole-v1", n_envs=1, seed=0)
    fresh.init_callback(PPO("MlpPolicy", env, n_steps=64, batch_size=64, seed=0))
    assert fresh.reward_net is not None
    assert fresh.reward_net.config.g_hidden == (8,) and fresh.reward_net.config.h_hidden == (4,)
