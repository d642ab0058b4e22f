"""GAE(λ) as the callback recomputes it: by hand, against SB3's own loop, and the dispatch."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from gymnasium import spaces
from stable_baselines3.common.buffers import RolloutBuffer

from airl_wrappers.callback_relabel import recompute_advantages
from airl_wrappers.gae import gae_advantages


def test_two_steps_by_hand_with_an_episode_start_between_them() -> None:
    # Env 0: an episode starts at t = 1, so t = 0 does not bootstrap; env 1 runs on.
    rewards = np.array([[1.0, 1.0], [2.0, 2.0]], np.float32)
    values = np.array([[0.5, 0.5], [1.0, 1.0]], np.float32)
    starts = np.array([[0.0, 0.0], [1.0, 0.0]], np.float32)
    gamma, lam = 0.9, 0.5
    adv = gae_advantages(
        rewards, values, starts, np.array([3.0, 3.0]), np.array([0, 1]), gamma, lam
    )
    # t = 1: env 0 bootstraps V = 3 (not done): 2 + 0.9·3 − 1 = 3.7; env 1 is done: 2 − 1 = 1.
    # t = 0: env 0 ends there: 1 − 0.5 = 0.5; env 1: δ = 1 + 0.9·1 − 0.5 = 1.4, + 0.45·1 = 1.85.
    np.testing.assert_allclose(adv, [[0.5, 1.85], [3.7, 1.0]], rtol=1e-6)
    assert adv.dtype == np.float32


def filled_buffer(n_steps: int, n_envs: int, seed: int) -> RolloutBuffer:
    rng = np.random.default_rng(seed)
    box = spaces.Box(-1, 1, (2,))
    buf = RolloutBuffer(n_steps, box, box, gamma=0.97, gae_lambda=0.9, n_envs=n_envs)
    buf.rewards[:] = rng.normal(size=(n_steps, n_envs))
    buf.values[:] = rng.normal(size=(n_steps, n_envs))
    buf.episode_starts[:] = rng.random((n_steps, n_envs)) < 0.05
    return buf


@pytest.mark.parametrize("n_envs", [1, 3])
def test_recompute_matches_sb3s_own_loop(n_envs: int) -> None:
    last_values = torch.randn(n_envs, 1, generator=torch.Generator().manual_seed(n_envs))
    dones = np.arange(n_envs) % 2 == 1
    ours, theirs = filled_buffer(300, n_envs, seed=n_envs), filled_buffer(300, n_envs, n_envs)
    recompute_advantages(ours, last_values, dones)
    theirs.compute_returns_and_advantage(last_values=last_values, dones=dones)
    assert ours.episode_starts.any()
    np.testing.assert_allclose(ours.advantages, theirs.advantages, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(ours.returns, theirs.returns, rtol=1e-5, atol=1e-5)


def test_a_buffer_with_its_own_method_keeps_it() -> None:
    class Custom(RolloutBuffer):
        def compute_returns_and_advantage(
            self, last_values: torch.Tensor, dones: np.ndarray
        ) -> None:
            self.advantages[:] = 7.0

    box = spaces.Box(-1, 1, (2,))
    buf = Custom(4, box, box, n_envs=1)
    recompute_advantages(buf, torch.zeros(1, 1), np.zeros(1, bool))
    assert (buf.advantages == 7.0).all()
