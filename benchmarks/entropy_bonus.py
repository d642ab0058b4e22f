"""Entropy-regularised on-policy experts: the reward r − α·log π(a|s), as the authors' TRPO
experts were trained (inverse_rl's ``entropy_weight``, 0.1 on the ant).

sb3-contrib's TRPO has no entropy term, so the bonus goes into the rewards after each rollout
and the advantages are recomputed. log π is that of the action the env executed under the
Gaussian clipped to the bounds: on the sampled action a wider policy would earn the bonus
for free once its samples fall beyond a bound (see ``airl_wrappers.policy_density``).
"""

from __future__ import annotations

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.policies import ActorCriticPolicy
from torch.distributions import Normal

from airl_wrappers.policy_density import clipped_gaussian_log_prob


class EntropyBonus(BaseCallback):
    """Adds −α·log π(executed action | s) to every reward of the rollout, then recomputes
    returns and advantages with the buffer's own GAE."""

    def __init__(self, alpha: float) -> None:
        super().__init__()
        if not alpha > 0:
            raise ValueError(f"alpha must be > 0, got {alpha}; leave the callback out for none")
        self.alpha = alpha

    def _on_step(self) -> bool:
        return True

    def bonus(self, buffer: RolloutBuffer) -> np.ndarray:
        """−α·log π of each buffered step, shaped (n_steps, n_envs) like the rewards."""
        space = self.model.action_space
        if not isinstance(space, spaces.Box):
            raise TypeError("EntropyBonus needs a Box action space (a Gaussian policy)")
        obs = torch.as_tensor(buffer.observations.reshape(-1, *buffer.obs_shape))
        acts = torch.as_tensor(buffer.actions.reshape(-1, buffer.action_dim))
        low, high = (torch.as_tensor(b, dtype=torch.float32) for b in (space.low, space.high))
        policy = self.model.policy
        assert isinstance(policy, ActorCriticPolicy), "EntropyBonus needs an actor-critic policy"
        with torch.no_grad():
            normal = policy.get_distribution(obs.to(self.model.device)).distribution
            assert isinstance(normal, Normal), "EntropyBonus needs a diagonal Gaussian policy"
            log_pi = clipped_gaussian_log_prob(
                normal.mean.cpu(), normal.stddev.cpu(), torch.clamp(acts, low, high), low, high
            )
        return -self.alpha * log_pi.numpy().reshape(buffer.rewards.shape)

    def _on_rollout_end(self) -> None:
        if not isinstance(self.model, OnPolicyAlgorithm):
            raise TypeError("EntropyBonus is for on-policy learners (TRPO, PPO, A2C)")
        buffer = self.model.rollout_buffer
        bonus = self.bonus(buffer)
        buffer.rewards += bonus
        self.logger.record("expert/entropy_bonus", float(bonus.mean()))
        buffer.compute_returns_and_advantage(
            last_values=self.locals["values"], dones=self.locals["dones"]
        )


def entropy_bonus_callbacks(alpha: float | None) -> list[BaseCallback]:
    """The callbacks a re-optimising learner takes for an ``--…-entropy-weight`` flag:
    one `EntropyBonus` when α is given, none when it is not (or 0)."""
    return [EntropyBonus(alpha)] if alpha else []
