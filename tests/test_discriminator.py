"""The discriminator's logit f − log π and its logistic loss, by hand."""

from __future__ import annotations

import math

import pytest
import torch

from airl_wrappers.discriminator import (
    Batch,
    DiscriminatorTrainer,
    airl_logits,
    discriminator_loss,
    interpolate,
)
from airl_wrappers.reward_net import GAILNet, RewardNet, RewardNetConfig, make_net


def test_logit_is_log_odds_of_d() -> None:
    f, log_pi = torch.tensor([3.375]), torch.tensor([-0.5])
    logit = airl_logits(f, log_pi)
    assert logit.item() == pytest.approx(3.875)
    # D = e^f / (e^f + π) computed directly, then its log-odds.
    d = math.exp(3.375) / (math.exp(3.375) + math.exp(-0.5))
    assert logit.item() == pytest.approx(math.log(d) - math.log(1 - d))


def test_loss_by_hand() -> None:
    assert discriminator_loss(torch.zeros(3), torch.zeros(3)).item() == pytest.approx(math.log(2))
    expected = 0.5 * (math.log1p(math.exp(-2.0)) + math.log1p(math.exp(-1.0)))
    loss = discriminator_loss(torch.tensor([2.0]), torch.tensor([-1.0]))
    assert loss.item() == pytest.approx(expected)


def test_training_separates_expert_from_policy() -> None:
    torch.manual_seed(0)
    net = RewardNet(RewardNetConfig(obs_dim=1, act_dim=1, gamma=0.9))
    trainer = DiscriminatorTrainer(net, lr=1e-2)
    n = 128

    def batch(centre: float) -> Batch:
        obs = centre + 0.1 * torch.randn(n, 1)
        return Batch(obs, torch.zeros(n, 1), obs, torch.zeros(n), torch.zeros(n), torch.zeros(n))

    for _ in range(200):
        metrics = trainer.step(batch(1.0), batch(-1.0))
    assert metrics["expert_acc"] > 0.95 and metrics["policy_acc"] > 0.95
    assert metrics["disc_loss"] < 0.2


def test_gail_logit_is_d_of_state_and_action() -> None:
    cfg = RewardNetConfig(obs_dim=1, act_dim=1, state_only=False, g_hidden=(), kind="gail")
    net = GAILNet(cfg)
    layer = net.d_net[0]
    assert isinstance(layer, torch.nn.Linear)
    with torch.no_grad():
        layer.weight.copy_(torch.tensor([[2.0, -1.0]]))
        layer.bias.fill_(0.5)
    batch = Batch(
        torch.tensor([[1.0]]),
        torch.tensor([[3.0]]),
        torch.zeros(1, 1),
        torch.zeros(1),
        torch.tensor([-7.0]),
        torch.zeros(1),
    )
    # 2·1 − 1·3 + 0.5 = −0.5; log π plays no part in GAIL's logit
    assert DiscriminatorTrainer(net).logits(batch).item() == pytest.approx(-0.5)
    with pytest.raises(ValueError, match="unknown discriminator kind"):
        make_net(RewardNetConfig(obs_dim=1, act_dim=1, kind="gcl"))


def linear_net(w_g: list[float], w_h: list[float], gamma: float = 0.9) -> RewardNet:
    net = RewardNet(RewardNetConfig(obs_dim=2, act_dim=1, gamma=gamma, g_hidden=(), h_hidden=()))
    for layer, w in ((net.g_net[0], w_g), (net.h_net[0], w_h)):
        assert isinstance(layer, torch.nn.Linear)
        with torch.no_grad():
            layer.weight.copy_(torch.tensor([w]))
            layer.bias.fill_(0.3)
    return net


def test_gradient_penalty_of_a_linear_f_by_hand() -> None:
    # f = w_g·s + γ·w_h·s' − w_h·s: ∇_s f = w_g − w_h, ∇_s' f = γ·w_h (no termination), so
    # ‖∇f‖² = ‖(1, 2) − (0.5, −1)‖² + ‖0.9·(0.5, −1)‖² = (0.25 + 9) + 0.81·1.25 = 10.2625,
    # wherever the interpolated inputs fall.
    net = linear_net([1.0, 2.0], [0.5, -1.0])
    n = 8

    def batch(centre: float, terminated: float) -> Batch:
        obs = centre + torch.randn(n, 2)
        zero = torch.zeros(n)
        return Batch(obs, torch.zeros(n, 1), obs + 1, torch.full((n,), terminated), zero, zero)

    trainer = DiscriminatorTrainer(
        net, grad_penalty=2.0, generator=torch.Generator().manual_seed(0)
    )
    norms = trainer.input_gradient_norm2(batch(0.0, 0.0))
    torch.testing.assert_close(norms, torch.full((n,), 10.2625))
    # at a true termination h(s') is zeroed, and with it the s' gradient: 9.25
    torch.testing.assert_close(
        trainer.input_gradient_norm2(batch(0.0, 1.0)), torch.full((n,), 9.25)
    )
    loss_only = DiscriminatorTrainer(linear_net([1.0, 2.0], [0.5, -1.0]), lr=0.0)
    expert, policy = batch(1.0, 0.0), batch(-1.0, 0.0)
    with_penalty = DiscriminatorTrainer(
        linear_net([1.0, 2.0], [0.5, -1.0]), lr=0.0, grad_penalty=2.0
    )
    metrics = with_penalty.step(expert, policy)
    assert metrics["grad_penalty"] == pytest.approx(10.2625, rel=1e-5)
    assert loss_only.step(expert, policy)["grad_penalty"] == 0.0  # off by default


def test_gradient_penalty_flattens_f_between_the_classes() -> None:
    # Expert at +1, policy at −1 on a line: without a penalty the logit f keeps steepening
    # (about 18 apart after 300 steps); with one it stays a few units apart while it still
    # ranks every expert state above every policy state.
    def train(grad_penalty: float) -> tuple[float, dict[str, float]]:
        torch.manual_seed(0)
        net = RewardNet(RewardNetConfig(obs_dim=1, act_dim=1, gamma=0.9))
        trainer = DiscriminatorTrainer(net, lr=1e-2, grad_penalty=grad_penalty)
        n, zero = 64, torch.zeros(64)
        for _ in range(300):
            e, p = 1.0 + 0.05 * torch.randn(n, 1), -1.0 + 0.05 * torch.randn(n, 1)
            expert, policy = (
                Batch(e, zero[:, None], e, zero, zero, zero),
                Batch(p, zero[:, None], p, zero, zero, zero),
            )
            metrics = trainer.step(expert, policy)
        with torch.no_grad():
            x = torch.tensor([[1.0], [-1.0]])
            f = net.f(x, None, x, torch.zeros(2))
        return float(f[0] - f[1]), metrics

    free_gap, _ = train(0.0)
    gap, metrics = train(0.1)
    assert metrics["expert_acc"] == 1.0 and metrics["policy_acc"] == 1.0
    assert 0 < gap < 0.25 * free_gap


def test_absorbing_rows_take_the_absorbing_logit_and_learn_who_ends_there() -> None:
    # Only policy episodes terminate: the absorbing state is policy-like, so its logit falls;
    # when only expert episodes end there, it rises. Other rows keep f − log π.
    def train(expert_ends: bool) -> float:
        torch.manual_seed(0)
        net = RewardNet(RewardNetConfig(obs_dim=1, act_dim=1, gamma=0.9, absorbing=True))
        trainer = DiscriminatorTrainer(net, lr=1e-2, grad_penalty=1.0)
        n = 32
        flags = torch.zeros(n)
        flags[:4] = 1.0
        for _ in range(100):
            e, p = torch.randn(n, 1), torch.randn(n, 1)  # the same states: only the ends differ
            zero = torch.zeros(n)
            expert = Batch(e, zero[:, None], e, zero, zero, flags if expert_ends else zero)
            policy = Batch(p, zero[:, None], p, zero, zero, zero if expert_ends else flags)
            trainer.step(expert, policy)
        assert net.absorbing_logit is not None
        batch = Batch(e, zero[:, None], e, zero, zero, flags)
        with torch.no_grad():
            logits = trainer.logits(batch)
            f = net.f(e, None, e, zero)
        torch.testing.assert_close(logits[:4], net.absorbing_logit.expand(4))
        torch.testing.assert_close(logits[4:], f[4:])
        return float(net.absorbing_logit.detach())

    assert train(expert_ends=False) < -0.5
    assert train(expert_ends=True) > 0.5


def test_interpolated_rows_with_an_absorbing_end_are_absorbing() -> None:
    zero, one = torch.zeros(2), torch.tensor([1.0, 0.0])
    obs = torch.zeros(2, 1)
    expert = Batch(obs, obs, obs, zero, zero, one)
    policy = Batch(obs + 1, obs, obs + 1, zero, zero, one.flip(0))
    mixed = interpolate(expert, policy, torch.Generator().manual_seed(0))
    assert mixed.absorbing.tolist() == [1.0, 1.0]
    assert interpolate(policy, policy, None).absorbing.tolist() == [0.0, 1.0]


def test_adam_is_fused_where_it_can_be_and_keeps_its_settings(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from airl_wrappers.discriminator import adam

    params = [torch.nn.Parameter(torch.zeros(3))]
    fused = adam(iter(params), 0.01, 0.5)  # an iterator: adam must not consume it twice
    assert fused.defaults["fused"] is True
    assert fused.defaults["lr"] == 0.01 and fused.defaults["weight_decay"] == 0.5
    assert fused.param_groups[0]["params"] == params

    real = torch.optim.Adam

    def no_fused(*args: object, fused: bool | None = None, **kwargs: object) -> torch.optim.Adam:
        if fused:
            raise RuntimeError("`fused=True` requires all the params to be ... supported devices")
        return real(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(torch.optim, "Adam", no_fused)
    plain = adam(iter(params), 0.01, 0.5)
    assert not plain.defaults["fused"]
    assert plain.defaults["lr"] == 0.01 and plain.defaults["weight_decay"] == 0.5
    assert plain.param_groups[0]["params"] == params


def test_interpolated_rows_lie_on_the_segments_at_one_point_per_row() -> None:
    n = 64
    gen = torch.Generator().manual_seed(3)
    zero = torch.zeros(n)
    a = Batch(torch.randn(n, 3), torch.randn(n, 1), torch.randn(n, 3), zero, zero, zero)
    b = Batch(torch.randn(n, 3) + 5, torch.randn(n, 1), torch.randn(n, 3), zero + 1, zero, zero)
    mixed = interpolate(a, b, gen)
    # x̂ = ε·a + (1 − ε)·b: one ε in [0, 1] per row, the same for s, a and s′.
    eps = (mixed.obs - b.obs) / (a.obs - b.obs)
    assert ((eps >= 0) & (eps <= 1)).all()
    for column in (
        (mixed.acts - b.acts) / (a.acts - b.acts),
        (mixed.next_obs - b.next_obs) / (a.next_obs - b.next_obs),
    ):
        torch.testing.assert_close(column, eps[:, :1].expand_as(column), rtol=1e-3, atol=1e-3)
    torch.testing.assert_close(eps, eps[:, :1].expand_as(eps), rtol=1e-3, atol=1e-3)
    # The nearer end's termination flag: a's (0) where ε ≥ 0.5, b's (1) where ε < 0.5.
    assert torch.equal(mixed.terminated, (eps[:, 0] < 0.5).float())
    assert 0.2 < float(eps.mean()) < 0.8  # the points spread along the segments


def test_the_penalty_counts_only_the_interpolated_rows() -> None:
    # g(s) = relu(s₀) (h = 0) has ‖∇f‖² = 1 where s₀ > 0 and 0 where s₀ < 0: expert rows
    # (s₀ = 10) alone would give 1 and policy rows (s₀ = −10) 0, and the interpolated rows give
    # the share of their points on the expert's side.
    net = RewardNet(RewardNetConfig(2, 1, g_hidden=(1,), h_hidden=()))
    with torch.no_grad():
        for p in net.parameters():
            p.zero_()
        net.g_net[0].weight.copy_(torch.tensor([[1.0, 0.0]]))  # type: ignore[operator]
        net.g_net[2].weight.fill_(1.0)  # type: ignore[operator]
    n, zero = 16, torch.zeros(16)
    expert = Batch(torch.full((n, 2), 10.0), torch.zeros(n, 1), torch.zeros(n, 2), zero, zero, zero)
    policy = Batch(
        torch.full((n, 2), -10.0), torch.zeros(n, 1), torch.zeros(n, 2), zero, zero, zero
    )
    trainer = DiscriminatorTrainer(net, lr=0.0, grad_penalty=1.0)
    trainer.generator = torch.Generator().manual_seed(5)
    points = interpolate(expert, policy, torch.Generator().manual_seed(5)).obs[:, 0]
    share = float((points > 0).float().mean())
    assert share not in (0.0, 0.5, 1.0)  # each wrong set of rows would give another number
    metrics = trainer.step(expert, policy)
    assert metrics["grad_penalty"] == pytest.approx(share, rel=1e-6)


def test_accuracies_by_hand() -> None:
    # f = s₀ + 0.3 + 0.9·0.3 − 0.3 = s₀ + 0.27 (linear_net's biases 0.3; log π = 0)
    net = linear_net([1.0, 0.0], [0.0, 0.0])
    n, zero = 4, torch.zeros(4)

    def batch(first: list[float]) -> Batch:
        obs = torch.tensor([[x, 0.0] for x in first])
        return Batch(obs, torch.zeros(n, 1), obs, zero, zero, zero)

    metrics = DiscriminatorTrainer(net, lr=0.0).step(
        batch([0.5, 0.7, -0.5, 0.9]), batch([-0.5, 0.3, -0.8, 0.6])
    )
    assert metrics["expert_acc"] == 0.75  # logits 0.77, 0.97, −0.23, 1.17
    assert metrics["policy_acc"] == 0.5  # logits −0.23, 0.57, −0.53, 0.87


def test_an_absorbing_rows_logit_is_r_abs_minus_its_log_pi() -> None:
    # By hand: f(s) = g(s) − h(s) for a live terminating row; r_abs = 0.7 for absorbing rows,
    # each less its own log π (AIRL); GAIL's absorbing rows take r_abs alone.
    net = RewardNet(RewardNetConfig(obs_dim=1, act_dim=1, gamma=0.9, absorbing=True))
    assert net.absorbing_logit is not None
    with torch.no_grad():
        net.absorbing_logit.fill_(0.7)
    obs, log_pi = torch.tensor([[0.3], [0.0], [0.0]]), torch.tensor([-1.5, -2.0, 0.0])
    flags, ones = torch.tensor([0.0, 1.0, 1.0]), torch.ones(3)
    batch = Batch(obs, torch.zeros(3, 1), obs, ones, log_pi, flags)
    with torch.no_grad():
        logits = DiscriminatorTrainer(net).logits(batch)
        live = net.g(obs[:1]) - net.h(obs[:1]) + 1.5
    torch.testing.assert_close(logits, torch.cat([live, torch.tensor([2.7, 0.7])]))
    gail = GAILNet(RewardNetConfig(obs_dim=1, act_dim=1, gamma=0.9, absorbing=True))
    assert gail.absorbing_logit is not None
    with torch.no_grad():
        gail.absorbing_logit.fill_(0.7)
        logits = DiscriminatorTrainer(gail).logits(batch)
    torch.testing.assert_close(logits[1:], torch.tensor([0.7, 0.7]))


def test_the_penalty_draws_its_points_from_the_trainers_generator() -> None:
    def penalty(seed: int) -> float:
        torch.manual_seed(0)  # the same network, and the same global random state
        net = RewardNet(RewardNetConfig(obs_dim=2, act_dim=1, g_hidden=(8,)))
        generator = torch.Generator().manual_seed(seed)
        trainer = DiscriminatorTrainer(net, grad_penalty=1.0, generator=generator)
        n, zero = 32, torch.zeros(32)
        expert = Batch(
            torch.randn(n, 2) + 3, torch.zeros(n, 1), torch.randn(n, 2), zero, zero, zero
        )
        policy = Batch(
            torch.randn(n, 2) - 3, torch.zeros(n, 1), torch.randn(n, 2), zero, zero, zero
        )
        return trainer.step(expert, policy)["grad_penalty"]

    assert penalty(1) == penalty(1)
    assert penalty(1) != penalty(2)


def test_adam_defaults_to_a_learning_rate_of_3e_4() -> None:
    net = RewardNet(RewardNetConfig(obs_dim=1, act_dim=1))
    assert DiscriminatorTrainer(net).optimizer.param_groups[0]["lr"] == 3e-4


def test_a_step_refuses_classes_of_different_sizes() -> None:
    net = RewardNet(RewardNetConfig(obs_dim=1, act_dim=1))
    zero = torch.zeros(4)

    def batch(n: int) -> Batch:
        obs = torch.zeros(n, 1)
        return Batch(obs, torch.zeros(n, 1), obs, zero[:n], zero[:n], zero[:n])

    with pytest.raises(ValueError, match=r"as many policy rows as expert rows \(3 against 4\)"):
        DiscriminatorTrainer(net).step(batch(4), batch(3))


def test_absorbing_lr_scale_multiplies_r_abs_step_and_no_other() -> None:
    # Adam's first step moves every parameter by its learning rate (m / √v = ±1): r_abs by
    # lr · scale, the networks' weights by lr, as with a scale of 1.
    def first_step(scale: float) -> tuple[float, torch.Tensor]:
        torch.manual_seed(0)
        net = RewardNet(RewardNetConfig(obs_dim=1, act_dim=1, gamma=0.9, absorbing=True))
        before = [p.detach().clone() for p in net.parameters()]
        trainer = DiscriminatorTrainer(net, lr=1e-2, absorbing_lr_scale=scale)
        n = 8
        flags = (torch.arange(n) < 2).float()
        zero = torch.zeros(n)
        e, p = torch.randn(n, 1), torch.randn(n, 1)
        trainer.step(
            Batch(e, zero[:, None], e, zero, zero, zero),
            Batch(p, zero[:, None], p, zero, zero, flags),
        )
        assert net.absorbing_logit is not None
        moved = [
            (q.detach() - b).abs().max()
            for q, b in zip(net.parameters(), before, strict=True)
            if q is not net.absorbing_logit
        ]
        return float(net.absorbing_logit.detach()), torch.stack(moved)

    r1, moved1 = first_step(1.0)
    r30, moved30 = first_step(30.0)
    assert r1 == pytest.approx(-1e-2, rel=1e-4)  # policy rows end there: it falls
    assert r30 == pytest.approx(-0.3, rel=1e-4)
    torch.testing.assert_close(moved30, moved1)
    assert float(moved1.max()) == pytest.approx(1e-2, rel=1e-3)


def test_a_lazy_step_is_a_step_at_that_many_times_lambda_and_a_skipped_one_has_none() -> None:
    # the step at penalty_scale k takes the gradient of loss + k·λ·penalty; at 0, of the loss
    torch.manual_seed(0)
    n, zero = 16, torch.zeros(16)
    expert = Batch(torch.randn(n, 2) + 1, torch.zeros(n, 1), torch.randn(n, 2), zero, zero, zero)
    policy = Batch(torch.randn(n, 2) - 1, torch.zeros(n, 1), torch.randn(n, 2), zero, zero, zero)
    start = RewardNet(RewardNetConfig(obs_dim=2, act_dim=1, g_hidden=(8,)))

    def grads(grad_penalty: float, scale: float | None) -> tuple[list[torch.Tensor], float]:
        net = RewardNet(RewardNetConfig(obs_dim=2, act_dim=1, g_hidden=(8,)))
        net.load_state_dict(start.state_dict())
        generator = torch.Generator().manual_seed(3)
        trainer = DiscriminatorTrainer(net, lr=0.0, grad_penalty=grad_penalty, generator=generator)
        args = () if scale is None else (scale,)
        metrics = trainer.step(expert, policy, *args)
        return [p.grad.clone() for p in net.parameters() if p.grad is not None], metrics[
            "grad_penalty"
        ]

    lazy, lazy_penalty = grads(0.5, 4.0)
    eager, eager_penalty = grads(2.0, None)
    assert lazy_penalty == pytest.approx(eager_penalty) and lazy_penalty > 0
    for a, b in zip(lazy, eager, strict=True):
        torch.testing.assert_close(a, b)
    skipped, skipped_penalty = grads(0.5, 0.0)
    plain, _ = grads(0.0, None)
    assert skipped_penalty == 0.0
    for a, b in zip(skipped, plain, strict=True):
        torch.testing.assert_close(a, b)
    assert any(not torch.allclose(a, b) for a, b in zip(lazy, plain, strict=True))
