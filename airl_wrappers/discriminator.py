"""The AIRL discriminator of §5: D = e^f / (e^f + π(a|s)), trained by logistic regression.

Plain torch: log π(a|s) arrives as a tensor, computed by whoever owns the policy.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import torch
import torch.nn.functional as F

from airl_wrappers.logit_backprop import LogitPass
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
    def cat(*batches: Batch) -> Batch:
        columns = zip(*(b._fields() for b in batches), strict=True)
        return Batch(*(torch.cat(column) for column in columns))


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


def adam(params: Iterable[Any], lr: float, weight_decay: float) -> torch.optim.Adam:
    """Adam, fused into one kernel where this torch and device have it: the same update, and
    on these small networks a per-parameter loop of small ops is about a quarter of a step.
    ``params`` are parameters, or parameter groups (dicts) with settings of their own."""
    params = list(params)
    try:
        return torch.optim.Adam(params, lr=lr, weight_decay=weight_decay, fused=True)
    except RuntimeError:  # torch < 2.4 on CPU, or a device without the fused kernel
        return torch.optim.Adam(params, lr=lr, weight_decay=weight_decay)


def own_absorbing_group(absorbing_lr_scale: float, has_absorbing: bool) -> bool:
    """Whether r_abs gets an optimizer group of its own: with a learning-rate scale other
    than 1, which is also how a checkpoint's optimizer tells the scale it ran with."""
    return bool(has_absorbing) and absorbing_lr_scale != 1.0


class DiscriminatorTrainer:
    """Adam on the logistic loss of the AIRL discriminator (or of GAIL's D(s, a)).

    ``grad_penalty`` λ adds λ·E‖∇ₓ f(x̂)‖² over inputs x̂ = (s, a, s′) interpolated between
    expert and policy rows (a zero-centred gradient penalty, one of the Lipschitz
    regularisers Orsini et al. 2021 found to help): it bounds how steeply g can fall where only
    policy samples go, which weight decay did not.

    A step's gradients are taken in closed form (`logit_backprop`), the same numbers as
    autograd's double backward at a fraction of the calls; the networks must be the ReLU
    MLPs that `reward_net.mlp` builds.
    """

    def __init__(
        self,
        reward_net: RewardNet | GAILNet,
        lr: float = 3e-4,
        weight_decay: float = 0.0,
        grad_penalty: float = 0.0,
        generator: torch.Generator | None = None,
        absorbing_lr_scale: float = 1.0,
    ):
        self.reward_net = reward_net
        # what builds a twin of this trainer (in `disc_worker`'s child process)
        self.settings = {
            "lr": lr,
            "weight_decay": weight_decay,
            "grad_penalty": grad_penalty,
            "absorbing_lr_scale": absorbing_lr_scale,
        }
        r_abs = reward_net.absorbing_logit
        params: Any = reward_net.parameters()
        if own_absorbing_group(absorbing_lr_scale, r_abs is not None):
            # Adam moves a parameter by about lr a step whatever its gradient, so one scalar
            # r_abs trails g, whose output moves through many parameters at once.
            rest = [p for p in reward_net.parameters() if p is not r_abs]
            params = [{"params": rest}, {"params": [r_abs], "lr": lr * absorbing_lr_scale}]
        self.optimizer = adam(params, lr, weight_decay)
        self.grad_penalty = float(grad_penalty)
        self.generator = generator

    def input_gradient_norm2(self, batch: Batch) -> torch.Tensor:
        """‖∇ₓ logit‖² per row, x = (s, a, s′): 0 in absorbing rows, whose logit is a constant."""
        if len(batch.obs) == 0:
            return batch.obs.new_zeros(0)
        with torch.no_grad():
            norms = LogitPass(self.reward_net, batch, len(batch.obs)).norms
        assert norms is not None
        return norms

    def logits(self, batch: Batch) -> torch.Tensor:
        """log D − log(1 − D) per row: f − log π (AIRL) or d(s, a) (GAIL); in absorbing rows
        r_abs − log π (AIRL) or r_abs (GAIL)."""
        net = self.reward_net
        if isinstance(net, GAILNet):
            return net.absorbing_rows(net.logits(batch.obs, batch.acts), batch.absorbing)
        f = net.f(batch.obs, batch.acts, batch.next_obs, batch.terminated)
        return airl_logits(net.absorbing_rows(f, batch.absorbing), batch.log_pi)

    def autograd_loss(self, expert: Batch, policy: Batch, penalty: Batch | None) -> torch.Tensor:
        """The loss `step` descends, as one autograd graph (the penalty over the rows
        ``penalty`` by a double backward): the reference its closed form is tested and timed
        against."""
        n = len(expert.obs)
        logits = self.logits(Batch.cat(expert, policy))
        loss = discriminator_loss(logits[:n], logits[n:])
        if penalty is None:
            return loss
        inputs = [
            t.detach().requires_grad_(True) for t in (penalty.obs, penalty.acts, penalty.next_obs)
        ]
        obs, acts, next_obs = inputs
        out = self.logits(
            Batch(obs, acts, next_obs, penalty.terminated, penalty.log_pi, penalty.absorbing)
        )
        grads = torch.autograd.grad(out.sum(), inputs, create_graph=True, allow_unused=True)
        norms = torch.stack([g.pow(2).sum(-1) for g in grads if g is not None]).sum(0)
        return loss + self.grad_penalty * norms.mean()

    def step(self, expert: Batch, policy: Batch, penalty_scale: float = 1.0) -> dict[str, float]:
        """One gradient step; returns the loss and each class's accuracy before the step.

        ``penalty_scale`` multiplies λ for this step: 0 skips the penalty (and its rows), and
        k on every k-th step only is the lazy penalty of Karras et al. (2020), about the same
        regularisation at a fraction of the cost."""
        # One pass over both classes (and the penalty's interpolated rows): the networks are
        # small, so calls cost more than rows.
        n = len(expert.obs)
        if len(policy.obs) != n:
            raise ValueError(
                f"a discriminator step takes as many policy rows as expert rows "
                f"({len(policy.obs)} against {n}): each class's mean is taken over n rows"
            )
        weight = self.grad_penalty * penalty_scale
        penalty_rows = n if weight > 0 else 0
        parts = [expert, policy]
        if penalty_rows:
            parts.append(interpolate(expert, policy, self.generator))
        batch = Batch.cat(*parts)
        with torch.no_grad():
            forward = LogitPass(self.reward_net, batch, penalty_rows)
            expert_logits, policy_logits = forward.logits[:n], forward.logits[n : 2 * n]
            loss = discriminator_loss(expert_logits, policy_logits)
            # d loss / d logit: −σ(−l)/2n for expert rows, σ(l)/2n for policy rows.
            grad_logits = torch.zeros_like(forward.logits)
            grad_logits[:n] = -torch.sigmoid(-expert_logits) / (2 * n)
            grad_logits[n : 2 * n] = torch.sigmoid(policy_logits) / (2 * n)
            penalty = torch.zeros(())
            grad_norms = None
            if forward.norms is not None:
                penalty = forward.norms.mean()
                grad_norms = torch.full_like(forward.norms, weight / n)
            self.optimizer.zero_grad(set_to_none=True)
            forward.backward(grad_logits, grad_norms)
        self.optimizer.step()
        return {
            "disc_loss": float(loss),
            "expert_acc": float((expert_logits > 0).float().mean()),
            "policy_acc": float((policy_logits < 0).float().mean()),
            "grad_penalty": float(penalty),
        }
