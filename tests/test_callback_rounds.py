"""The discriminator's side of a round: advantages after relabelling and the probes."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest
import torch
from gymnasium import spaces
from stable_baselines3.common.buffers import RolloutBuffer

from airl_wrappers import AIRLCallback, Demonstrations
from airl_wrappers.callback_rounds import recompute_advantages
from airl_wrappers.reward_net import RewardNet
from tests.test_callback import learn
from tests.test_callback_options import pendulum_trpo


def filled_buffer(n_steps: int, n_envs: int, seed: int) -> RolloutBuffer:
    box = spaces.Box(-1.0, 1.0, (3,))
    buf = RolloutBuffer(n_steps, box, spaces.Box(-1.0, 1.0, (1,)), n_envs=n_envs, gamma=0.9)
    rng = np.random.default_rng(seed)
    buf.rewards[:] = rng.normal(size=buf.rewards.shape)
    buf.values[:] = rng.normal(size=buf.values.shape)
    buf.episode_starts[:] = rng.random(buf.episode_starts.shape) < 0.2
    return buf


def test_the_stock_buffer_gets_sb3s_advantages_for_each_env() -> None:
    ours, sb3 = filled_buffer(16, 3, 0), filled_buffer(16, 3, 0)
    last = torch.tensor([[0.5], [-1.0], [2.0]])
    dones = np.array([False, True, False])
    recompute_advantages(ours, last, dones)
    RolloutBuffer.compute_returns_and_advantage(sb3, last, dones)
    np.testing.assert_allclose(ours.advantages, sb3.advantages, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(ours.returns, sb3.returns, rtol=1e-5, atol=1e-6)


def test_a_buffer_with_its_own_advantage_method_gets_that_method() -> None:
    calls: list[tuple[Any, Any]] = []

    class OwnAdvantages(RolloutBuffer):
        def compute_returns_and_advantage(
            self, last_values: torch.Tensor, dones: np.ndarray
        ) -> None:
            calls.append((last_values, dones))
            self.advantages[:] = 7.0

    stock = filled_buffer(4, 1, 1)
    buf = OwnAdvantages(4, spaces.Box(-1, 1, (3,)), spaces.Box(-1, 1, (1,)), n_envs=1)
    buf.rewards[:] = stock.rewards
    last, dones = torch.ones(1, 1), np.array([False])
    recompute_advantages(buf, last, dones)
    assert len(calls) == 1 and calls[0][0] is last and calls[0][1] is dones
    assert (buf.advantages == 7.0).all()


@pytest.fixture
def trained(pendulum_demos: Demonstrations) -> AIRLCallback:
    airl = AIRLCallback(pendulum_demos, seed=0, disc_batch_size=16)
    learn(pendulum_trpo(), airl)
    return airl


def probe_of(airl: AIRLCallback, obs: np.ndarray, env_reward: np.ndarray) -> dict[str, float]:
    airl = copy.copy(airl)
    airl.recorder = copy.copy(airl.recorder)
    airl.recorder.env_rewards = env_reward.reshape(-1, 1).astype(np.float32)
    acts = np.zeros((len(obs), 1), np.float32)
    return airl.probe({"obs": obs.astype(np.float32), "g_acts": acts})


def test_the_probe_reports_gs_range_and_its_correlation_where_both_vary(
    trained: AIRLCallback,
) -> None:
    assert isinstance(trained.reward_net, RewardNet)
    obs = np.random.default_rng(0).normal(size=(64, 3))
    with torch.no_grad():
        g = trained.reward_net.g(torch.as_tensor(obs, dtype=torch.float32), None).numpy()
    assert np.ptp(g) > 0
    out = probe_of(trained, obs, 1e-3 * g + 5.0)  # a range far below 1 still counts
    assert out["g_range"] == pytest.approx(float(np.ptp(g)), rel=1e-6)
    assert out["g_env_reward_corr"] == pytest.approx(1.0, abs=1e-4)
    anti = probe_of(trained, obs, -g)
    assert anti["g_env_reward_corr"] == pytest.approx(-1.0, abs=1e-4)
    # A constant env reward (or a constant g) has no correlation to report.
    assert set(probe_of(trained, obs, np.full(64, 3.0))) == {"g_range"}
    same = np.repeat(obs[:1], 64, axis=0)
    flat = probe_of(trained, same, g)
    assert set(flat) == {"g_range"} and flat["g_range"] == 0.0
