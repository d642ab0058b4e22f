"""The policy's side of an AIRL round: the learned reward written into SB3's rollout buffer,
and the returns and advantages that SB3 computed before ``on_rollout_end`` recomputed from it.
A mixin of ``AIRLCallback``, which owns the attributes it reads.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from stable_baselines3.common.buffers import RolloutBuffer

from airl_wrappers.callback_rounds import DiscriminatorRounds
from airl_wrappers.errors import require_finite
from airl_wrappers.gae import gae_advantages
from airl_wrappers.replay import Rollout
from airl_wrappers.reward_net import GAILNet

DIVERGED = (
    "The discriminator diverged: lower disc_lr, raise disc_grad_penalty, or check the "
    "demonstrations and observations for huge values. Training stopped before SB3 saw them."
)


def recompute_advantages(buf: RolloutBuffer, last_values: torch.Tensor, dones: np.ndarray) -> None:
    """SB3's ``compute_returns_and_advantage`` for the stock buffer, by the faster
    `gae_advantages`; a buffer class with its own method (a subclass's) gets that method."""
    own = type(buf).compute_returns_and_advantage is not RolloutBuffer.compute_returns_and_advantage
    if own:
        buf.compute_returns_and_advantage(last_values=last_values, dones=dones)
        return
    last = last_values.detach().cpu().numpy().reshape(-1)
    buf.advantages[:] = gae_advantages(
        buf.rewards, buf.values, buf.episode_starts, last, dones, buf.gamma, buf.gae_lambda
    )
    buf.returns = buf.advantages + buf.values


class BufferRelabel(DiscriminatorRounds):
    """Relabels the newest rollout in SB3's buffer with the learned policy reward."""

    policy_reward: str
    entropy_weight: float
    n_rounds: int
    locals: dict[str, Any]

    def relabel(self, rows: Rollout) -> np.ndarray:
        """Replace the buffer's rewards by f − α·log π (or g − α·log π), plus the absorbing
        state's γ·r_abs / (1 − γ) at true terminations, keep SB3's bootstrap at truncations,
        and recompute returns and advantages. ``rows``: the buffer's rollout, in its order."""
        assert self.reward_net is not None
        buf = self.algo.rollout_buffer
        obs, acts, next_obs, terminated = self._tensors(
            rows, ("obs", "g_acts", "next_obs", "terminated")
        )
        with torch.no_grad():
            if isinstance(self.reward_net, GAILNet):
                learned = self.reward_net.logits(obs, acts)  # log D − log(1 − D)
            elif self.policy_reward == "f":
                learned = self.reward_net.f(obs, acts, next_obs, terminated)
            else:
                learned = self.reward_net.g(obs, acts)
            tail = self.reward_net.absorbing_value().to(self.device)
            learned = learned + terminated.to(learned.dtype) * tail
        learned_np = learned.cpu().numpy().reshape(buf.rewards.shape)
        # log π of the sampled action under the current policy, as SB3 stored it, by default
        clipped = self._clipped_log_pi()
        if clipped:  # at the inputs the actions were sampled at (VecNormalize's, back then)
            seen = buf.observations if self.vec_normalize is not None else None
            log_pi = self._log_pi(rows, seen).cpu().numpy()
        else:
            log_pi = buf.log_probs
        reward = learned_np - self.entropy_weight * log_pi.reshape(buf.rewards.shape)
        # Never hand SB3 NaN advantages: it would train on them without a word.
        require_finite(reward, f"round {self.n_rounds + 1}: the relabelled reward", DIVERGED)
        bootstrap = buf.rewards - self.recorder.env_rewards
        buf.rewards[:] = reward + bootstrap
        recompute_advantages(buf, self.locals["values"], self.locals["dones"])
        return reward
