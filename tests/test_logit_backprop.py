"""The closed-form logits, input gradients and weight gradients, against autograd's."""

from __future__ import annotations

import itertools

import pytest
import torch

from airl_wrappers import logit_backprop as lb
from airl_wrappers.discriminator import Batch, DiscriminatorTrainer, interpolate
from airl_wrappers.reward_net import RewardNetConfig, make_net, mlp


@pytest.mark.parametrize("hidden", [(), (5,), (8, 4)])
@pytest.mark.parametrize("rows", [slice(6, 20), torch.tensor([1, 3, 4, 10, 19])])
def test_mlp_output_input_gradient_and_weight_gradients_match_autograd(
    hidden: tuple[int, ...], rows: slice | torch.Tensor
) -> None:
    torch.manual_seed(0)
    net = mlp(3, hidden).double()
    x = torch.randn(20, 3, dtype=torch.double, requires_grad=True)
    out = net(x).squeeze(-1)
    (jac,) = torch.autograd.grad(out.sum(), x, create_graph=True)
    grad_out = torch.randn(20, dtype=torch.double)
    grad_jac = torch.randn_like(jac[rows])
    expected = torch.autograd.grad(
        (grad_out * out).sum() + (grad_jac * jac[rows]).sum(), list(net.parameters())
    )

    trace = lb.forward(net, x.detach())
    chain = lb.input_gradient(trace, rows)
    torch.testing.assert_close(trace.out, out.detach(), rtol=1e-12, atol=1e-12)
    torch.testing.assert_close(chain.jac, jac[rows].detach(), rtol=1e-12, atol=1e-12)
    lb.backward(trace, grad_out, chain, grad_jac)
    for param, grad in zip(net.parameters(), expected, strict=True):
        torch.testing.assert_close(param.grad, grad, rtol=1e-12, atol=1e-12)


def test_backward_accumulates_into_existing_gradients() -> None:
    net = mlp(2, (3,)).double()
    x = torch.randn(4, 2, dtype=torch.double)
    trace = lb.forward(net, x)
    lb.backward(trace, torch.ones(4, dtype=torch.double))
    once = [p.grad.clone() for p in net.parameters()]  # type: ignore[union-attr]
    lb.backward(trace, torch.ones(4, dtype=torch.double))
    for param, grad in zip(net.parameters(), once, strict=True):
        torch.testing.assert_close(param.grad, 2 * grad)


@pytest.mark.parametrize(
    "layers",
    [
        [torch.nn.Linear(2, 3), torch.nn.Tanh(), torch.nn.Linear(3, 1)],
        [torch.nn.Linear(2, 3), torch.nn.ReLU()],  # the output would not be the last Linear's
        [torch.nn.Linear(2, 3), torch.nn.ReLU(), torch.nn.ReLU(), torch.nn.Linear(3, 1)],
        [],
    ],
    ids=["tanh", "trailing-relu", "two-relus", "empty"],
)
def test_a_network_that_is_not_a_relu_mlp_is_refused(layers: list[torch.nn.Module]) -> None:
    with pytest.raises(TypeError, match="Linear layers with ReLU"):
        lb.forward(torch.nn.Sequential(*layers), torch.zeros(1, 2))


def test_the_absorbing_logits_gradient_accumulates_too() -> None:
    config = RewardNetConfig(3, 2, True, 0.9, (4,), (4,), absorbing=True)
    net = make_net(config).double()
    batch = random_batch(8, 0)
    forward = lb.LogitPass(net, batch)
    grad = torch.linspace(-1.0, 1.0, 8, dtype=torch.double)
    forward.backward(grad, None)
    assert net.absorbing_logit is not None and net.absorbing_logit.grad is not None
    once = net.absorbing_logit.grad.clone()
    assert once.item() == pytest.approx(float((grad * batch.absorbing).sum()))
    forward.backward(grad, None)
    torch.testing.assert_close(net.absorbing_logit.grad, 2 * once)


def reference_gradients(
    trainer: DiscriminatorTrainer, expert: Batch, policy: Batch, penalty: Batch | None
) -> list[torch.Tensor]:
    """The gradients of `DiscriminatorTrainer.step`'s loss by autograd."""
    total = trainer.autograd_loss(expert, policy, penalty)
    params = list(trainer.reward_net.parameters())
    return [
        g if g is not None else torch.zeros_like(p)
        for g, p in zip(torch.autograd.grad(total, params, allow_unused=True), params, strict=True)
    ]


def random_batch(n: int, seed: int) -> Batch:
    gen = torch.Generator().manual_seed(seed)
    obs, next_obs = torch.randn(2, n, 3, generator=gen, dtype=torch.double)
    return Batch(
        obs,
        torch.randn(n, 2, generator=gen, dtype=torch.double),
        next_obs,
        (torch.rand(n, generator=gen) < 0.3).double(),
        torch.randn(n, generator=gen, dtype=torch.double),
        (torch.rand(n, generator=gen) < 0.25).double(),
    )


CONFIGS = [
    RewardNetConfig(3, 2, state_only, 0.9, g_hidden, h_hidden, kind, absorbing)
    for kind, state_only, absorbing, g_hidden, h_hidden in itertools.product(
        ["airl", "gail"], [True, False], [False, True], [(), (6, 5)], [(), (4,)]
    )
    if kind == "airl" or (not state_only and h_hidden == ())
]


@pytest.mark.parametrize(
    "config",
    CONFIGS,
    ids=lambda c: (
        f"{c.kind}-so{c.state_only:d}-abs{c.absorbing:d}-g{len(c.g_hidden)}-h{len(c.h_hidden)}"
    ),
)
@pytest.mark.parametrize("grad_penalty", [0.0, 0.7])
def test_a_step_takes_autograds_gradients(config: RewardNetConfig, grad_penalty: float) -> None:
    torch.manual_seed(1)
    net = make_net(config, obs_mean=torch.randn(3).numpy(), obs_std=(torch.rand(3) + 0.5).numpy())
    net.double()
    if net.absorbing_logit is not None:
        with torch.no_grad():
            net.absorbing_logit.fill_(0.4)
    trainer = DiscriminatorTrainer(net, lr=0.0, grad_penalty=grad_penalty)
    expert, policy = random_batch(12, 1), random_batch(12, 2)
    penalty = (
        interpolate(expert, policy, torch.Generator().manual_seed(3)) if grad_penalty else None
    )
    expected = reference_gradients(trainer, expert, policy, penalty)
    trainer.generator = torch.Generator().manual_seed(3)
    trainer.step(expert, policy)
    for (name, param), grad in zip(net.named_parameters(), expected, strict=True):
        assert param.grad is not None, name
        torch.testing.assert_close(param.grad, grad, rtol=1e-10, atol=1e-12, msg=name)


def test_a_penalty_gradient_without_penalty_rows_is_refused() -> None:
    net = make_net(RewardNetConfig(3, 2, True, 0.9, (4,), (4,))).double()
    forward = lb.LogitPass(net, random_batch(8, 0))
    with pytest.raises(ValueError, match="grad_norms needs penalty rows"):
        forward.backward(torch.zeros(8, dtype=torch.double), torch.ones(8, dtype=torch.double))
