"""f(s, a, s') = g + γ·(1 − terminated)·h(s') − h(s), checked against numbers done by hand."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from airl_wrappers.reward_net import RewardNet, RewardNetConfig, mlp, run_mlp


def set_linear(layer: torch.nn.Module, weight: list[float], bias: float) -> None:
    assert isinstance(layer, torch.nn.Linear)
    with torch.no_grad():
        layer.weight.copy_(torch.tensor([weight]))
        layer.bias.fill_(bias)


@pytest.fixture
def linear_net() -> RewardNet:
    # g(s) = s·[1, 2] + 0.5 and h(s) = s·[-1, 1] + 0.25, γ = 0.9, no normalisation.
    net = RewardNet(RewardNetConfig(obs_dim=2, act_dim=3, gamma=0.9, g_hidden=(), h_hidden=()))
    set_linear(net.g_net[0], [1.0, 2.0], 0.5)
    set_linear(net.h_net[0], [-1.0, 1.0], 0.25)
    return net


S = torch.tensor([[1.0, 0.0]])
S_NEXT = torch.tensor([[0.0, 1.0]])


def test_g_and_h_by_hand(linear_net: RewardNet) -> None:
    assert linear_net.g(S).item() == pytest.approx(1.5)
    assert linear_net.h(S).item() == pytest.approx(-0.75)
    assert linear_net.h(S_NEXT).item() == pytest.approx(1.25)


def test_f_not_terminated_keeps_next_potential(linear_net: RewardNet) -> None:
    # 1.5 + 0.9 * 1.25 - (-0.75) = 3.375; a time-limit truncation is "not terminated".
    f = linear_net.f(S, None, S_NEXT, torch.tensor([0.0]))
    assert f.item() == pytest.approx(3.375)


def test_f_terminated_zeroes_next_potential(linear_net: RewardNet) -> None:
    # 1.5 + 0 - (-0.75) = 2.25
    f = linear_net.f(S, None, S_NEXT, torch.tensor([1.0]))
    assert f.item() == pytest.approx(2.25)


def test_f_batch_mixes_terminated_and_not(linear_net: RewardNet) -> None:
    f = linear_net.f(S.repeat(2, 1), None, S_NEXT.repeat(2, 1), torch.tensor([0.0, 1.0]))
    np.testing.assert_allclose(f.detach().numpy(), [3.375, 2.25], rtol=1e-6)


def test_normalisation_lives_inside_the_model() -> None:
    cfg = RewardNetConfig(obs_dim=2, act_dim=1, g_hidden=(), h_hidden=())
    net = RewardNet(cfg, obs_mean=np.array([1.0, 1.0]), obs_std=np.array([2.0, 4.0]))
    set_linear(net.g_net[0], [1.0, 2.0], 0.0)
    # s = (3, 5) -> ((3-1)/2, (5-1)/4) = (1, 1) -> g = 1 + 2 = 3
    assert net.g(torch.tensor([[3.0, 5.0]])).item() == pytest.approx(3.0)


def test_state_action_g_uses_the_action() -> None:
    cfg = RewardNetConfig(obs_dim=1, act_dim=2, state_only=False, g_hidden=(), h_hidden=())
    net = RewardNet(cfg)
    set_linear(net.g_net[0], [1.0, 10.0, -10.0], 0.0)
    obs = torch.tensor([[2.0], [2.0]])
    acts = torch.tensor([[1.0, 0.0], [0.0, 1.0]])  # one-hot of actions 0 and 1
    np.testing.assert_allclose(net.g(obs, acts).detach().numpy(), [12.0, -8.0])
    with pytest.raises(
        ValueError, match=r"^this reward is state-action: g\(s, a\) needs the actions$"
    ):
        net.g(obs)
    # f passes the actions on to g: with h = 0 (its layer zeroed), f = g(s, a).
    set_linear(net.h_net[0], [0.0], 0.0)
    f = net.f(obs, acts, obs, torch.zeros(2))
    np.testing.assert_allclose(f.detach().numpy(), [12.0, -8.0])


def test_gail_logits_are_one_per_row_and_use_the_action() -> None:
    from airl_wrappers.reward_net import GAILNet

    net = GAILNet(RewardNetConfig(obs_dim=1, act_dim=2, g_hidden=(), kind="gail"))
    set_linear(net.d_net[0], [1.0, 10.0, -10.0], 0.5)
    obs = torch.tensor([[2.0], [2.0], [0.0]])
    acts = torch.tensor([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    np.testing.assert_allclose(net.logits(obs, acts).detach().numpy(), [12.5, -7.5, 0.5])


def test_default_architecture_is_linear_g_and_two_layer_h() -> None:
    net = RewardNet(RewardNetConfig(obs_dim=5, act_dim=2))
    assert [type(m).__name__ for m in net.g_net] == ["Linear"]
    widths = [m.out_features for m in net.h_net if isinstance(m, torch.nn.Linear)]
    assert widths == [32, 32, 1]


def test_absorbing_value_is_the_discounted_tail_of_its_reward() -> None:
    # Σ_{k≥1} 0.9ᵏ·(−2) = 0.9·(−2) / (1 − 0.9) = −18
    net = RewardNet(RewardNetConfig(obs_dim=2, act_dim=1, gamma=0.9, absorbing=True))
    assert net.absorbing_logit is not None and float(net.absorbing_logit) == 0.0
    with torch.no_grad():
        net.absorbing_logit.fill_(-2.0)
    assert float(net.absorbing_value()) == pytest.approx(-18.0)
    rows = net.absorbing_rows(torch.tensor([5.0, 6.0, 7.0]), torch.tensor([0.0, 1.0, 0.0]))
    torch.testing.assert_close(rows, torch.tensor([5.0, -2.0, 7.0]))
    plain = RewardNet(RewardNetConfig(obs_dim=2, act_dim=1, gamma=0.9))
    assert plain.absorbing_logit is None and float(plain.absorbing_value()) == 0.0
    assert "absorbing_logit" not in plain.state_dict()  # old reward files load unchanged
    with pytest.raises(ValueError, match="gamma < 1"):
        RewardNet(RewardNetConfig(obs_dim=2, act_dim=1, gamma=1.0, absorbing=True))


def test_configs_written_before_absorbing_states_read_as_without() -> None:
    config = RewardNetConfig(obs_dim=2, act_dim=1, absorbing=True)
    old = {k: v for k, v in config.to_dict().items() if k != "absorbing"}
    assert RewardNetConfig.from_dict(config.to_dict()).absorbing
    assert not RewardNetConfig.from_dict(old).absorbing


def test_config_round_trips_every_field() -> None:
    from airl_wrappers.reward_net import RewardNetConfig as Config

    config = Config(5, 2, False, 0.9, (8,), (4, 3), "gail", True)
    data = config.to_dict()
    assert data["g_hidden"] == (8,) and data["kind"] == "gail"
    again = Config.from_dict(data)
    assert again == config
    assert isinstance(again.gamma, float) and isinstance(again.g_hidden, tuple)
    # JSON turns tuples into lists and may hold numbers as strings: both read back.
    loose = data | {"g_hidden": [8], "h_hidden": [4, 3], "obs_dim": "5", "gamma": "0.9"}
    assert Config.from_dict(loose) == config


def test_make_net_builds_the_kind_asked_for_with_its_scaling() -> None:
    from airl_wrappers.reward_net import GAILNet, make_net

    mean, std = np.array([1.0, 2.0]), np.array([3.0, 4.0])
    airl = make_net(RewardNetConfig(2, 1, g_hidden=(4,)), mean, std)
    gail = make_net(RewardNetConfig(2, 1, g_hidden=(4,), kind="gail"), mean, std)
    assert type(airl) is RewardNet and type(gail) is GAILNet
    for net in (airl, gail):
        assert net.config.g_hidden == (4,)
        np.testing.assert_array_equal(net.obs_mean.numpy(), mean)
        np.testing.assert_array_equal(net.obs_std.numpy(), std)
    with pytest.raises(ValueError, match="unknown discriminator kind 'other'"):
        make_net(RewardNetConfig(2, 1, kind="other"))


def test_run_mlp_is_the_sequential_call_bit_for_bit_with_the_same_gradients() -> None:
    torch.manual_seed(0)
    x = torch.randn(64, 5)
    for hidden in ((), (7,), (32, 32)):
        layers = mlp(5, hidden)
        w = torch.randn(64, 1)
        assert torch.equal(run_mlp(layers, x), layers(x))
        grads = []
        for functional in (False, True):
            layers.zero_grad()
            ((run_mlp(layers, x) if functional else layers(x)) * w).sum().backward()
            grads.append([p.grad.clone() for p in layers.parameters() if p.grad is not None])
        assert len(grads[0]) == len(grads[1]) == 2 * (len(hidden) + 1)
        assert all(torch.equal(a, b) for a, b in zip(*grads, strict=True))


def test_run_mlp_refuses_a_layer_it_does_not_know() -> None:
    with pytest.raises(TypeError, match="Tanh"):
        run_mlp(torch.nn.Sequential(torch.nn.Linear(2, 2), torch.nn.Tanh()), torch.zeros(1, 2))
