"""benchmarks.entropy_bonus: r − α·log π of the executed action, then GAE recomputed."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
import torch
from sb3_contrib import TRPO
from stable_baselines3.common.callbacks import BaseCallback, CallbackList

from airl_wrappers.gae import gae_advantages
from benchmarks.entropy_bonus import EntropyBonus, entropy_bonus_callbacks


class Spy(BaseCallback):
    """Before the bonus: the rewards, and the policy's mean and std on each buffered row."""

    def __init__(self) -> None:
        super().__init__()
        self.seen: dict[str, Any] = {}

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        buffer = self.model.rollout_buffer
        obs = torch.as_tensor(buffer.observations.reshape(-1, 3))
        with torch.no_grad():
            normal = self.model.policy.get_distribution(obs).distribution
        self.seen = {
            "rewards": buffer.rewards.copy(),
            "mean": normal.mean.numpy().ravel(),
            "std": normal.stddev.numpy().ravel(),
            "acts": buffer.actions.ravel().copy(),
            "last_values": self.locals["values"].numpy().ravel(),
            "last_dones": self.locals["dones"].copy(),
        }


def hand_log_pi(a: float, mu: float, sigma: float, bound: float = 2.0) -> float:
    """log p of the executed action clip(a) under N(μ, σ²) clipped to [−bound, bound]."""
    if a >= bound:
        return math.log(0.5 * math.erfc((bound - mu) / (sigma * math.sqrt(2))))
    if a <= -bound:
        return math.log(0.5 * math.erfc((bound + mu) / (sigma * math.sqrt(2))))
    return -((a - mu) ** 2) / (2 * sigma**2) - math.log(sigma) - 0.5 * math.log(2 * math.pi)


def test_bonus_is_minus_alpha_log_pi_of_the_executed_action_and_gae_is_recomputed() -> None:
    model = TRPO("MlpPolicy", "Pendulum-v1", n_steps=64, batch_size=64, seed=0, device="cpu")
    with torch.no_grad():
        model.policy.log_std.fill_(math.log(3.0))  # wide: many samples beyond ±2
    spy = Spy()
    model.learn(64, callback=CallbackList([spy, EntropyBonus(0.5)]))
    buffer, seen = model.rollout_buffer, spy.seen
    acts = seen["acts"]
    assert (np.abs(acts) > 2).sum() >= 10 and (np.abs(acts) < 2).sum() >= 10
    expected = np.array(
        [
            -0.5 * hand_log_pi(a, m, s)
            for a, m, s in zip(acts, seen["mean"], seen["std"], strict=True)
        ]
    )
    added = (buffer.rewards - seen["rewards"]).ravel()
    np.testing.assert_allclose(added, expected, rtol=1e-4, atol=1e-5)
    # A clipped action's bonus is the (small) −α·log of a tail mass, not −α·log of a density.
    beyond = np.abs(acts) > 2
    assert added[beyond].max() < added[~beyond].max()
    # Returns and advantages follow the new rewards (not the ones GAE first ran on).
    adv = gae_advantages(
        buffer.rewards,
        buffer.values,
        buffer.episode_starts,
        seen["last_values"],
        seen["last_dones"],
        model.gamma,
        model.gae_lambda,
    )
    np.testing.assert_allclose(buffer.advantages, adv, rtol=1e-4, atol=1e-4)


def test_alpha_must_be_positive() -> None:
    with pytest.raises(ValueError, match="alpha must be > 0"):
        EntropyBonus(0.0)


def test_a_flag_gives_one_bonus_and_no_flag_none() -> None:
    assert entropy_bonus_callbacks(None) == [] and entropy_bonus_callbacks(0.0) == []
    (bonus,) = entropy_bonus_callbacks(0.1)
    assert isinstance(bonus, EntropyBonus) and bonus.alpha == 0.1
