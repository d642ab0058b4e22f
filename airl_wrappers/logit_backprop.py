"""Closed-form backpropagation for the ReLU MLPs of `reward_net.mlp`, input gradient included.

The discriminator's gradient penalty needs ∂(logit)/∂x and then the gradient of its square
with respect to the weights: a double backward, which autograd runs as hundreds of small ops
a step on networks this size, where calls cost more than rows. For a ReLU MLP both have
short closed forms: the input gradient is the chain of weight matrices with the ReLU masks
between them (the masks are constant almost everywhere, so they carry no gradient of their
own), and its weight gradient is a second pass along the same chain. The same arithmetic as
autograd's (tests compare them), about 1.5× faster a step (``python -m benchmarks.disc_step``).

Notation for an MLP with layers l = 1..L (torch's ``Linear``: zₗ = aₗ₋₁Wₗᵀ + bₗ): aₗ =
relu(zₗ) = mₗ ⊙ zₗ for l < L, out = z_L. The input gradient is J = v₁ with v_L = W_L and
vₗ = (vₗ₊₁ ⊙ mₗ) Wₗ.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import torch
from torch import nn

from airl_wrappers.reward_net import GAILNet, RewardNet

if TYPE_CHECKING:
    from airl_wrappers.discriminator import Batch


Rows = slice | torch.Tensor  # a slice where the rows are contiguous: a view, not a copy


@dataclass
class Trace:
    """One forward pass of an MLP over N rows: its checked ``Linear`` layers, each layer's
    input aₗ₋₁ (a₀ = x; for l > 1 also the ReLU output that gives mask mₗ₋₁) and the output,
    kept for `input_gradient` and `backward`."""

    layers: list[nn.Linear]
    inputs: list[torch.Tensor]
    out: torch.Tensor


@dataclass
class Chain:
    """The input gradient J = ∂out/∂x of some rows of a `Trace`, with the chain's
    intermediate rows uₗ = vₗ₊₁ ⊙ mₗ (first layer first) and those rows' ReLU outputs."""

    activations: list[torch.Tensor]
    us: list[torch.Tensor]
    jac: torch.Tensor


def linear_layers(net: nn.Sequential) -> list[nn.Linear]:
    """The ``Linear`` layers of an MLP built by `reward_net.mlp` (ReLU between each pair)."""
    modules = list(net)
    pattern = [nn.ReLU if i % 2 else nn.Linear for i in range(len(modules))]
    if len(modules) % 2 == 0 or any(
        type(m) is not kind for m, kind in zip(modules, pattern, strict=True)
    ):
        raise TypeError(f"expected Linear layers with ReLU between them, got {net}")
    return [m for m in modules if isinstance(m, nn.Linear)]


def masked(grad: torch.Tensor, activation: torch.Tensor) -> torch.Tensor:
    """grad ⊙ m, m = 1 where the ReLU output ``activation`` is positive: autograd's own ReLU
    backward, one op (a bool mask cast to float costs several times more here)."""
    return torch.ops.aten.threshold_backward(grad, activation, 0.0)


def forward(net: nn.Sequential, x: torch.Tensor) -> Trace:
    """out = net(x), shape (N,), with what `backward` needs."""
    layers = linear_layers(net)
    inputs = [x]
    for layer in layers[:-1]:
        inputs.append(torch.relu(torch.addmm(layer.bias, inputs[-1], layer.weight.t())))
    last = layers[-1]
    out = torch.addmm(last.bias, inputs[-1], last.weight.t()).squeeze(-1)
    return Trace(layers, inputs, out)


def input_gradient(trace: Trace, rows: Rows) -> Chain:
    """∂out/∂x for the ``rows`` of ``trace``: v_L = W_L, vₗ = (vₗ₊₁ ⊙ mₗ) Wₗ, J = v₁."""
    layers = trace.layers
    activations = [a[rows] for a in trace.inputs[1:]]
    v = layers[-1].weight.expand(len(trace.out[rows]), -1)
    us: list[torch.Tensor] = []
    for layer, activation in zip(reversed(layers[:-1]), reversed(activations), strict=True):
        us.insert(0, masked(v, activation))
        v = us[0] @ layer.weight
    return Chain(activations, us, v)


def backward(
    trace: Trace,
    grad_out: torch.Tensor,
    chain: Chain | None = None,
    grad_jac: torch.Tensor | None = None,
) -> None:
    """Accumulate into each parameter's ``.grad`` the gradient of Σ grad_out·out and, given
    a ``chain`` from `input_gradient`, of Σ grad_jac·J over its rows."""
    layers = trace.layers
    weights: list[torch.Tensor] = []
    biases: list[torch.Tensor] = []
    dz = grad_out.unsqueeze(-1)
    for i in range(len(layers) - 1, -1, -1):
        weights.insert(0, dz.t() @ trace.inputs[i])
        biases.insert(0, dz.sum(0))
        if i > 0:
            dz = masked(dz @ layers[i].weight, trace.inputs[i])
    if chain is not None and grad_jac is not None:
        dv = grad_jac
        for i, u in enumerate(chain.us):
            weights[i] = weights[i] + u.t() @ dv
            dv = masked(dv @ layers[i].weight.t(), chain.activations[i])
        weights[-1] = weights[-1] + dv.sum(0, keepdim=True)
    for layer, dw, db in zip(layers, weights, biases, strict=True):
        for param, grad in ((layer.weight, dw), (layer.bias, db)):
            param.grad = grad if param.grad is None else param.grad + grad


class LogitPass:
    """The discriminator's logits over a batch and, for its last ``penalty_rows`` rows,
    ‖∇ₓ logit‖² with x = (s, a, s′), computed in closed form and kept for `backward`.

    AIRL: logit = f − log π with f = g + γ·(1 − terminated)·h(s′) − h(s) (Eq. 4); GAIL:
    logit = d(s, a). Absorbing rows take the learned r_abs in place of f (or d), so their
    input gradient is 0. The networks see standardised observations, so ∂/∂s is a network's
    input gradient divided by the scale.
    """

    def __init__(self, net: RewardNet | GAILNet, batch: Batch, penalty_rows: int = 0):
        self.net = net
        obs = net.normalize(batch.obs)
        n = len(obs)
        self.rows = slice(n - penalty_rows, n)
        self.live = 1.0 - batch.absorbing if net.absorbing_logit is not None else None
        self.keep = net.config.gamma * (1.0 - batch.terminated.to(obs.dtype))
        self.chains: list[Chain] = []
        self.parts: list[torch.Tensor] = []
        if isinstance(net, GAILNet):
            self.traces = [forward(net.d_net, torch.cat([obs, batch.acts], dim=-1))]
            learned = self.traces[0].out
        else:
            g_in = obs if net.config.state_only else torch.cat([obs, batch.acts], dim=-1)
            g, h = (
                forward(net.g_net, g_in),
                forward(net.h_net, torch.cat([obs, net.normalize(batch.next_obs)])),
            )
            self.traces = [g, h]
            learned = g.out + self.keep * h.out[n:] - h.out[:n]
        if net.absorbing_logit is not None:
            learned = torch.where(batch.absorbing.bool(), net.absorbing_logit, learned)
        self.logits = learned if isinstance(net, GAILNet) else learned - batch.log_pi
        self.norms: torch.Tensor | None = None
        if penalty_rows:
            squares = [p.pow(2).sum(-1) for p in self._input_gradients()]
            self.norms = torch.stack(squares).sum(0)

    def _input_gradients(self) -> list[torch.Tensor]:
        """∂logit/∂s, ∂logit/∂a (empty for a state-only g) and ∂logit/∂s′ of the penalty rows."""
        net, rows, d, std = self.net, self.rows, self.net.config.obs_dim, self.net.obs_std
        if isinstance(net, GAILNet):
            self.chains = [input_gradient(self.traces[0], rows)]
            jac = self.chains[0].jac
            self.parts = [jac[:, :d] / std, jac[:, d:]]
        else:
            n, r = len(self.logits), rows.stop - rows.start
            h_rows = torch.cat([torch.arange(rows.start, n), torch.arange(n + rows.start, 2 * n)])
            self.chains = [
                input_gradient(self.traces[0], rows),
                input_gradient(self.traces[1], h_rows.to(self.logits.device)),
            ]
            jac_g, jac_h = self.chains[0].jac, self.chains[1].jac
            self.parts = [
                (jac_g[:, :d] - jac_h[:r]) / std,
                jac_g[:, d:],
                self.keep[rows].unsqueeze(-1) * jac_h[r:] / std,
            ]
        if self.live is not None:
            self.parts = [p * self.live[rows].unsqueeze(-1) for p in self.parts]
        return self.parts

    def backward(self, grad_logits: torch.Tensor, grad_norms: torch.Tensor | None) -> None:
        """Accumulate into the networks' ``.grad`` the gradient of Σ grad_logits·logits and,
        given ``grad_norms`` (only with penalty rows), of Σ grad_norms·norms."""
        net, std = self.net, self.net.obs_std
        if grad_norms is not None and self.norms is None:
            raise ValueError("grad_norms needs penalty rows: this pass computed no norms")
        if net.absorbing_logit is not None and self.live is not None:
            grad = (grad_logits * (1.0 - self.live)).sum()
            old = net.absorbing_logit.grad
            net.absorbing_logit.grad = grad if old is None else old + grad
            grad_logits = grad_logits * self.live
        # d norm / d part = 2·part, and each part is linear in its network's input gradient.
        grads = [] if grad_norms is None else [2 * p * grad_norms.unsqueeze(-1) for p in self.parts]
        if isinstance(net, GAILNet):
            grad_jac = torch.cat([grads[0] / std, grads[1]], dim=-1) if grads else None
            backward(self.traces[0], grad_logits, self._chain(0), grad_jac)
            return
        grad_g = grad_h = None
        if grads:
            grad_g = torch.cat([grads[0] / std, grads[1]], dim=-1)
            keep = self.keep[self.rows].unsqueeze(-1)
            grad_h = torch.cat([-grads[0] / std, keep * grads[2] / std])
        backward(self.traces[0], grad_logits, self._chain(0), grad_g)
        grad_h_out = torch.cat([-grad_logits, self.keep * grad_logits])
        backward(self.traces[1], grad_h_out, self._chain(1), grad_h)

    def _chain(self, i: int) -> Chain | None:
        return self.chains[i] if self.chains else None
