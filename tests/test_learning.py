"""A learning check: AIRL with the package defaults learns a reward that a fresh learner can use.

It fails when the algorithm is broken, not only when it crashes: swapped discriminator
labels, a relabelling that ignores g, or a wrapper that hands back the wrong reward each turn
the learned reward's ranking around, or leave the re-optimised policy at the random level.
A one-dimensional reach task with a fixed horizon keeps it to a few seconds.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor

from airl_wrappers import AIRLCallback, LearnedRewardWrapper, collect_demonstrations, load_reward
from airl_wrappers.metrics import pearson

TARGET, HORIZON = 0.7, 25


class Reach1D(gym.Env[np.ndarray, np.ndarray]):
    """x ∈ [-1, 1] moves by 0.1·a; the true reward is −|x − 0.7|; episodes only truncate."""

    observation_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
    action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, *, seed: int | None = None, options: Any = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self.x = float(self.np_random.uniform(-0.1, 0.1))
        return np.array([self.x], np.float32), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        self.x = float(np.clip(self.x + 0.1 * np.clip(action[0], -1, 1), -1, 1))
        return np.array([self.x], np.float32), -abs(self.x - TARGET), False, False, {}


def make_env() -> gym.Env:
    return gym.wrappers.TimeLimit(Reach1D(), HORIZON)


def expert(obs: np.ndarray) -> np.ndarray:
    return np.clip(5.0 * (TARGET - obs), -1.0, 1.0).astype(np.float32)


def true_return(model: Any) -> float:
    env = Monitor(make_env())
    env.reset(seed=123)
    return float(evaluate_policy(model, env, n_eval_episodes=10, deterministic=True)[0])


@pytest.fixture(scope="module")
def learned(tmp_path_factory: pytest.TempPathFactory) -> Any:
    torch.set_num_threads(1)
    demos = collect_demonstrations(expert, make_env(), 20, seed=0)
    airl = AIRLCallback(demos, state_only=True, seed=0)  # every other setting: the defaults
    env = make_vec_env(make_env, n_envs=4, seed=0)
    policy = PPO("MlpPolicy", env, n_steps=128, seed=0).learn(12_288, callback=airl)
    return airl.save_reward(tmp_path_factory.mktemp("learning") / "reward.airl"), demos, policy


def score(model: Any, demos: Any) -> float:
    """(R − R_random) / (R_expert − R_random) of the true return."""
    random_return = -TARGET * HORIZON  # a random walk stays near 0, |x − 0.7| ≈ 0.7 a step
    expert_return = float(demos.returns().mean())
    return (true_return(model) - random_return) / (expert_return - random_return)


def test_the_learned_reward_ranks_expert_states_above_random_ones(learned: Any) -> None:
    path, demos, _ = learned
    reward = load_reward(path)
    expert_states = np.concatenate([e.obs for e in demos.episodes])
    rng = np.random.default_rng(0)
    random_states = rng.uniform(-0.3, 0.3, (500, 1)).astype(np.float32)  # where a random walk is
    assert reward.g(expert_states).mean() > reward.g(random_states).mean()
    grid = np.linspace(-1, 1, 201, dtype=np.float32)[:, None]
    assert pearson(reward.g(grid), -np.abs(grid[:, 0] - TARGET)) > 0.5


def test_a_fresh_learner_on_the_learned_reward_beats_random_by_a_clear_margin(
    learned: Any,
) -> None:
    path, demos, _ = learned
    env = make_vec_env(
        make_env,
        n_envs=4,
        seed=1,
        wrapper_class=LearnedRewardWrapper,
        wrapper_kwargs={"reward": path},
    )
    fresh = PPO("MlpPolicy", env, n_steps=128, seed=1).learn(12_288)
    # Measured: 0.69 (PPO on the true reward: 0.99 at this budget; g still rises a little past
    # the target, where no expert goes). With swapped labels: −1.3.
    assert score(fresh, demos) > 0.4


def test_the_airl_policy_itself_learns(learned: Any) -> None:
    _, demos, policy = learned
    assert score(policy, demos) > 0.4  # measured 0.67; with swapped labels −1.3
