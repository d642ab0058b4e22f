"""benchmarks.pendulum_g against g = cos θ, whose values are known at every state."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from airl_wrappers import load_demonstrations, load_reward
from airl_wrappers.data import demos_path
from benchmarks import pendulum_g
from tests.conftest import linear_pendulum_reward


class Still:
    """A policy that never pushes."""

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, None]:
        return np.zeros(1, np.float32), None


def test_g_over_theta_is_cos_theta_at_nine_angles(tmp_path: Path) -> None:
    reward = load_reward(linear_pendulum_reward(tmp_path / "r.airl", [1.0, 0.0, 0.0]))
    theta, g = pendulum_g.g_over_theta(reward, speed=4.0)
    np.testing.assert_allclose(theta / np.pi, np.linspace(-1, 1, 9))
    # upright (θ = 0) pays 1, hanging (±π) −1, the sides 0, whatever the speed
    np.testing.assert_allclose(g, [-1, -0.7071, 0, 0.7071, 1, 0.7071, 0, -0.7071, -1], atol=1e-4)


def test_g_returns_sum_g_over_each_episodes_states(tmp_path: Path) -> None:
    reward = load_reward(linear_pendulum_reward(tmp_path / "r.airl", [1.0, 0.0, 0.0]))
    demos = load_demonstrations(demos_path("Pendulum-v1"))
    by_hand = np.mean(
        [np.cos(np.arctan2(ep.obs[:-1, 1], ep.obs[:-1, 0])).sum() for ep in demos.episodes]
    )
    assert len(demos.episodes[0].obs) == len(demos.episodes[0].acts) + 1
    np.testing.assert_allclose(pendulum_g.demos_g_return(reward), by_hand, rtol=1e-5)

    model: Any = Still()
    g_return, true_return, speed = pendulum_g.policy_g_return(reward, model, episodes=2)
    env = gym.make("Pendulum-v1")
    g_sums, true_sums = [], []
    for i in range(2):  # the same episodes, through the env's own state (θ, θ̇)
        env.reset(seed=100 + i)
        g_sum = true_sum = 0.0
        for _ in range(200):
            g_sum += float(np.cos(env.unwrapped.state[0]))
            true_sum += float(env.step(np.zeros(1, np.float32))[1])
        g_sums.append(g_sum)
        true_sums.append(true_sum)
    np.testing.assert_allclose(g_return, np.mean(g_sums), rtol=1e-4)
    np.testing.assert_allclose(true_return, np.mean(true_sums), rtol=1e-6)
    assert 0 < speed < 8


def test_sampled_demos_scores_the_set_of_sampled_actions(tmp_path: Path, capsys: Any) -> None:
    linear_pendulum_reward(tmp_path / "reward.airl", [0.0, 1.0, 0.0])  # g = sin θ
    reward = load_reward(tmp_path / "reward.airl")
    by_hand = {}
    for sampled in (False, True):
        demos = load_demonstrations(demos_path("Pendulum-v1", sampled=sampled))
        by_hand[sampled] = np.mean([ep.obs[:-1, 1].sum() for ep in demos.episodes])
        got = pendulum_g.demos_g_return(reward, sampled)
        np.testing.assert_allclose(got, by_hand[sampled], rtol=1e-5)
    assert abs(by_hand[True] - by_hand[False]) > 1  # the two sets tell apart (cos θ does not)
    # no irl/ or reopt/ model in ROOT: only the reward's own lines are printed
    assert pendulum_g.main([str(tmp_path), "--sampled-demos"]) == 0
    out = capsys.readouterr().out
    assert f"expert demonstrations (sampled): g-return {by_hand[True]:8.1f}" in out
    assert "policy:" not in out
