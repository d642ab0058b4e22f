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
        return Batch(obs, torch.zeros(n, 1), obs, torch.zeros(n), torch.zeros(n))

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
    )
    # 2·1 − 1·3 + 0.5 = −0.5; log π plays no part in GAIL's logit
    assert DiscriminatorTrainer(net).logits(batch).item() == pytest.approx(-0.5)
    with pytest.raises(ValueError, match="unknown discriminator kind"):
        make_net(RewardNetConfig(obs_dim=1, act_dim=1, kind="gcl"))
