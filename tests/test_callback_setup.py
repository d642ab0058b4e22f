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
