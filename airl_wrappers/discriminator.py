"""The AIRL discriminator of §5: D = e^f / (e^f + π(a|s)), trained by logistic regression.

Plain torch: log π(a|s) arrives as a tensor, computed by whoever owns the policy.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import torch
import torch.nn.functional as F

from airl_wrappers.reward_net import GAILNet, RewardNet


@dataclass
class Batch:
    """Transitions as tensors; ``acts`` is what g sees, ``log_pi`` the current log π(a|s).

    Rows flagged ``absorbing`` (1.0) stand for the absorbing state after a termination: their
    f is the network's ``absorbing_logit`` r_abs, whatever their other columns hold, so their
    logit is r_abs − ``log_pi``, the log π the absorbing state's action is given (0 for a
    single action).
    """

    obs: torch.Tensor
    acts: torch.Tensor
    next_obs: torch.Tensor
    terminated: torch.Tensor
    log_pi: torch.Tensor
    absorbing: torch.Tensor

    def rows(self, index: slice) -> Batch:
        return Batch(*(t[index] for t in self._fields()))

    def _fields(self) -> tuple[torch.Tensor, ...]:
        return (self.obs, self.acts, self.next_obs, self.terminated, self.log_pi, self.absorbing)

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


def interpolate(expert: Batch, policy: Batch, generator: torch.Generator | None) -> Batch:
    """Rows on the segments between paired expert and policy rows, at uniform random points.

    The termination flag of the nearer end is kept (it is not a continuous input); log π is
    not an input of the networks, so it is carried along unchanged. A segment with an
    absorbing end is flagged absorbing: the absorbing state has no position to interpolate,
    so its row adds a zero gradient (such rows are one per episode, a small dilution).
    """
    n = len(expert.obs)
    eps = torch.rand(n, 1, generator=generator).to(expert.obs.device)

    def mix(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
        return eps * a + (1 - eps) * b

    nearer = torch.where(eps[:, 0] >= 0.5, expert.terminated, policy.terminated)
    return Batch(
        mix(expert.obs, policy.obs),
        mix(expert.acts, policy.acts),
        mix(expert.next_obs, policy.next_obs),
        nearer,
        policy.log_pi,
        torch.maximum(expert.absorbing, policy.absorbing),
    )


def adam(params: Iterable[torch.nn.Parameter], lr: float, weight_decay: float) -> torch.optim.Adam:
    """Adam, fused into one kernel where this torch and device have it: the same update, and
    on these small networks a per-parameter loop of small ops is about a quarter of a step."""
    params = list(params)
    try:
        return torch.optim.Adam(params, lr=lr, weight_decay=weight_decay, fused=True)
    except RuntimeError:  # torch < 2.4 on CPU, or a device without the fused kernel
        return torch.optim.Adam(params, lr=lr, weight_decay=weight_decay)


class DiscriminatorTrainer:
    """Adam on the logistic loss of the AIRL discriminator (or of GAIL's D(s, a)).

    ``grad_penalty`` λ adds λ·E‖∇ₓ f(x̂)‖² over inputs x̂ = (s, a, s′) interpolated between
    expert and policy rows (a zero-centred gradient penalty, one of the Lipschitz
    regularisers Orsini et al. 2021 found to help): it bounds how steeply g can fall where only
    policy samples go, which weight decay did not.
    """

    def __init__(
        self,
        reward_net: RewardNet | GAILNet,
        lr: float = 3e-4,
        weight_decay: float = 0.0,
        grad_penalty: float = 0.0,
        generator: torch.Generator | None = None,
    ):
        self.reward_net = reward_net
        self.optimizer = adam(reward_net.parameters(), lr, weight_decay)
        self.grad_penalty = float(grad_penalty)
        self.generator = generator

    def logits_and_gradient_norm2(
        self, batch: Batch, rows: slice = slice(None)
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """The logits of ``batch``, and ‖∇ₓ logit‖² (x = (s, a, s′)) of its ``rows``, with the
        graph kept for a backward pass. One forward pass serves both: each row's logit
        depends on its own inputs only, so the gradient of the rows' sum is per row."""
        obs, acts, next_obs = (
            t.detach().requires_grad_(True) for t in (batch.obs, batch.acts, batch.next_obs)
        )
        logits = self.logits(
            Batch(obs, acts, next_obs, batch.terminated, batch.log_pi, batch.absorbing)
        )
        inputs = [obs, acts, next_obs]
        grads = torch.autograd.grad(
            logits[rows].sum(), inputs, create_graph=True, allow_unused=True
        )
        zero = logits.new_zeros(len(logits[rows]))
        return logits, sum((g[rows].pow(2).sum(-1) for g in grads if g is not None), zero)

    def input_gradient_norm2(self, batch: Batch) -> torch.Tensor:
        """‖∇ₓ logit‖² per row, x = (s, a, s′), with the graph kept for a backward pass."""
        return self.logits_and_gradient_norm2(batch)[1]

    def logits(self, batch: Batch) -> torch.Tensor:
        """log D − log(1 − D) per row: f − log π (AIRL) or d(s, a) (GAIL); in absorbing rows
        r_abs − log π (AIRL) or r_abs (GAIL)."""
        net = self.reward_net
        if isinstance(net, GAILNet):
            return net.absorbing_rows(net.logits(batch.obs, batch.acts), batch.absorbing)
        f = net.f(batch.obs, batch.acts, batch.next_obs, batch.terminated)
        return airl_logits(net.absorbing_rows(f, batch.absorbing), batch.log_pi)

    def step(self, expert: Batch, policy: Batch) -> dict[str, float]:
        """One gradient step; returns the loss and each class's accuracy before the step."""
        # One forward pass over both classes (and the penalty's interpolated rows): the
        # networks are small, so calls cost more than rows.
        n = len(expert.obs)
        batch = Batch.cat(expert, policy)
        penalty = torch.zeros(())
        if self.grad_penalty > 0:
            batch = Batch.cat(batch, interpolate(expert, policy, self.generator))
            logits, norms = self.logits_and_gradient_norm2(batch, slice(2 * n, None))
            penalty = norms.mean()
        else:
            logits = self.logits(batch)
        expert_logits, policy_logits = logits[:n], logits[n : 2 * n]
        loss = discriminator_loss(expert_logits, policy_logits)
        self.optimizer.zero_grad(set_to_none=True)
        (loss + self.grad_penalty * penalty).backward()
        self.optimizer.step()
        return {
            "disc_loss": float(loss.detach()),
            "expert_acc": float((expert_logits > 0).float().mean()),
            "policy_acc": float((policy_logits < 0).float().mean()),
            "grad_penalty": float(penalty.detach()),
        }
