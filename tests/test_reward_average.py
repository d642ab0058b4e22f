"""average_rewards: the weighted parameter mean, checked by hand, and a clear error for files
that are not snapshots of one run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from gymnasium import spaces

from airl_wrappers import RewardFileError, average_rewards, load_reward
from airl_wrappers.reward_file import save_reward_file
from airl_wrappers.reward_net import RewardNet, RewardNetConfig

OBS = spaces.Box(-np.inf, np.inf, (3,), np.float32)
ACT = spaces.Box(-1.0, 1.0, (1,), np.float32)
LINEAR = RewardNetConfig(obs_dim=3, act_dim=1, g_hidden=(), h_hidden=(), gamma=0.9)


def linear_reward(
    path: Path,
    g_weight: list[float],
    g_bias: float,
    h_bias: float = 0.0,
    config: RewardNetConfig = LINEAR,
    std: float = 1.0,
) -> Path:
    """A reward file whose g(s) = g_weight · s / std + g_bias and h(s) = h_bias."""
    net = RewardNet(config, obs_mean=np.zeros(3), obs_std=np.full(3, std))
    with torch.no_grad():
        net.g_net[0].weight.copy_(torch.tensor([g_weight]))
        net.g_net[0].bias.fill_(g_bias)
        net.h_net[0].weight.zero_()
        net.h_net[0].bias.fill_(h_bias)
    return save_reward_file(path, net, OBS, ACT, {"rounds": int(g_bias)})


def test_uniform_mean_matches_hand_numbers(tmp_path: Path) -> None:
    a = linear_reward(tmp_path / "a.airl", [1.0, 0.0, 0.0], 0.0, h_bias=2.0)
    b = linear_reward(tmp_path / "b.airl", [0.0, 2.0, 0.0], 1.0, h_bias=4.0)
    out = average_rewards([a, b], tmp_path / "mean.airl")
    reward = load_reward(out)
    s = np.array([[1.0, 1.0, 1.0], [2.0, -1.0, 3.0]], np.float32)
    # w = (0.5, 1, 0), b = 0.5: g(1, 1, 1) = 0.5 + 1 + 0.5; g(2, -1, 3) = 1 - 1 + 0.5
    np.testing.assert_allclose(reward.g(s), [2.0, 0.5], rtol=1e-6)
    np.testing.assert_allclose(reward.h(s), [3.0, 3.0], rtol=1e-6)
    assert reward.metadata["extra"]["averaged_from"] == ["a.airl", "b.airl"]
    assert reward.metadata["extra"]["average_weights"] == [1.0, 1.0]
    assert reward.metadata["extra"]["rounds"] == 1  # the last file's own metadata is kept


def test_weights_weight_each_parameter(tmp_path: Path) -> None:
    a = linear_reward(tmp_path / "a.airl", [4.0, 0.0, 0.0], 0.0)
    b = linear_reward(tmp_path / "b.airl", [0.0, 0.0, 8.0], 4.0)
    reward = load_reward(average_rewards([a, b], tmp_path / "m.airl", weights=[3.0, 1.0]))
    # w = (3·4 + 0, 0, 8) / 4 = (3, 0, 2), b = 4 / 4 = 1: g(1, 5, 1) = 3 + 0 + 2 + 1
    np.testing.assert_allclose(reward.g(np.array([1.0, 5.0, 1.0], np.float32)), 6.0, rtol=1e-6)


def test_the_absorbing_logit_is_averaged_too(tmp_path: Path) -> None:
    config = RewardNetConfig(obs_dim=3, act_dim=1, g_hidden=(), h_hidden=(), absorbing=True)
    paths = []
    for i, logit in enumerate([-1.0, -3.0]):
        net = RewardNet(config)
        with torch.no_grad():
            assert net.absorbing_logit is not None
            net.absorbing_logit.fill_(logit)
        paths.append(save_reward_file(tmp_path / f"{i}.airl", net, OBS, ACT))
    mean = load_reward(average_rewards(paths, tmp_path / "m.airl"))
    assert mean.absorbing_value == pytest.approx(0.99 / 0.01 * -2.0)  # γ·r_abs / (1 − γ)


def test_one_file_averages_to_itself(tmp_path: Path) -> None:
    a = linear_reward(tmp_path / "a.airl", [1.0, -2.0, 0.5], 0.25)
    s = np.random.default_rng(0).normal(size=(20, 3)).astype(np.float32)
    mean = load_reward(average_rewards([a], tmp_path / "m.airl"))
    np.testing.assert_array_equal(mean.g(s), load_reward(a).g(s))


def test_files_of_other_runs_are_refused(tmp_path: Path) -> None:
    a = linear_reward(tmp_path / "a.airl", [1.0, 0.0, 0.0], 0.0)
    wider = RewardNetConfig(obs_dim=3, act_dim=1, g_hidden=(), h_hidden=(), gamma=0.99)
    other_gamma = linear_reward(tmp_path / "g.airl", [1.0, 0.0, 0.0], 0.0, config=wider)
    with pytest.raises(ValueError, match="differ in config"):
        average_rewards([a, other_gamma], tmp_path / "m.airl")
    scaled = linear_reward(tmp_path / "s.airl", [1.0, 0.0, 0.0], 0.0, std=2.0)
    with pytest.raises(ValueError, match="scale observations differently"):
        average_rewards([a, scaled], tmp_path / "m.airl")
    assert not (tmp_path / "m.airl").exists()


@pytest.mark.parametrize("weights", [[1.0], [1.0, -1.0], [0.0, 0.0], [1.0, float("nan")]])
def test_bad_weights_are_refused(tmp_path: Path, weights: list[float]) -> None:
    a = linear_reward(tmp_path / "a.airl", [1.0, 0.0, 0.0], 0.0)
    b = linear_reward(tmp_path / "b.airl", [0.0, 1.0, 0.0], 0.0)
    with pytest.raises(ValueError, match="weights must be 2 finite"):
        average_rewards([a, b], tmp_path / "m.airl", weights=weights)


def test_no_files_and_bad_files_get_clear_errors(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="at least one reward file"):
        average_rewards([], tmp_path / "m.airl")
    (tmp_path / "junk.airl").write_bytes(b"not a reward")
    with pytest.raises(RewardFileError, match="junk.airl"):
        average_rewards([tmp_path / "junk.airl"], tmp_path / "m.airl")
