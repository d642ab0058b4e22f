"""The AIRL discriminator of §5: D = e^f / (e^f + π(a|s)), trained by logistic regression.

Plain torch: log π(a|s) arrives as a tensor, computed by whoever owns the policy.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F

from airl_wrappers.reward_net import GAILNet, RewardNet


@dataclass
class Batch:
    """Transitions as tensors; ``acts`` is what g sees, ``log_pi`` the current log π(a|s)."""

    obs: torch.Tensor
    acts: torch.Tensor
    next_obs: torch.Tensor
    terminated: torch.Tensor
    log_pi: torch.Tensor

    def rows(self, index: slice) -> Batch:
        return Batch(*(t[index] for t in self._fields()))

    def _fields(self) -> tuple[torch.Tensor, ...]:
        return (self.obs, self.acts, self.next_obs, self.terminated, self.log_pi)

    @staticmethod
    def cat(first: Batch, second: Batch) -> Batch:
        pairs = zip(first._fields(), second._fields(), strict=True)
        return Batch(*(torch.cat(pair) for pair in pairs))


def airl_logits(f: torch.Tensor, log_pi: torch.Tensor) -> torch.Tensor:
    """logit D = log D − log(1 − D) = f − log π(a|s), the policy's reward in Alg. 1."""
    return f - log_pi


def discriminator_loss(expert_logits: torch.Tensor, policy_logits: torch.Tensor) -> torch.Tensor:
    """Binary cross-entropy with expert = 1 and policy = 0, each class weighted equally."""
    return 0.5 * (
        F.binary_cross_entropy_with_logits(expert_logits, torch.ones_like(expert_logits))
        + F.binary_cross_entropy_with_logits(policy_logits, torch.zeros_like(policy_logits))
    )


class DiscriminatorTrainer:
    """Adam on the logistic loss of the AIRL discriminator (or of GAIL's D(s, a))."""

    def __init__(
        self, reward_net: RewardNet | GAILNet, lr: float = 3e-4, weight_decay: float = 0.0
    ):
        self.reward_net = reward_net
        self.optimizer = torch.optim.Adam(reward_net.parameters(), lr=lr, weight_decay=weight_decay)

    def logits(self, batch: Batch) -> torch.Tensor:
        if isinstance(self.reward_net, GAILNet):
            return self.reward_net.logits(batch.obs, batch.acts)
        f = self.reward_net.f(batch.obs, batch.acts, batch.next_obs, batch.terminated)
        return airl_logits(f, batch.log_pi)

    def step(self, expert: Batch, policy: Batch) -> dict[str, float]:
        """One gradient step; returns the loss and each class's accuracy before the step."""
        # One forward pass over both classes: the networks are small, so calls cost more
        # than rows.
        logits = self.logits(Batch.cat(expert, policy))
        expert_logits, policy_logits = logits[: len(expert.obs)], logits[len(expert.obs) :]
        loss = discriminator_loss(expert_logits, policy_logits)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
        return {
            "disc_loss": float(loss.detach()),
            "expert_acc": float((expert_logits > 0).float().mean()),
            "policy_acc": float((policy_logits < 0).float().mean()),
        }
