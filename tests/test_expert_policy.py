"""GaussianExpert: an SB3 actor in numpy, saved without pickle, acting like the model."""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
from sb3_contrib import TRPO
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecNormalize

from airl_wrappers import DemonstrationsError
from airl_wrappers.expert_policy import GaussianExpert


def test_mean_action_by_hand() -> None:
    # one hidden ReLU layer of 2 units, normalised input, a 1-d action
    w0, b0 = np.array([[1.0, -1.0], [2.0, 0.5]]), np.array([0.0, 1.0])
    w1, b1 = np.array([[3.0], [-2.0]]), np.array([0.5])
    expert = GaussianExpert(
        [(w0, b0), (w1, b1)], "ReLU", np.array([0.0]), np.array([1.0, 0.0]), np.array([4.0, 1.0])
    )
    # x = ((3 - 1) / 2, (1 - 0) / 1) = (1, 1); hidden = relu((1·1 + 1·2, −1 + 0.5 + 1)) = (3, 0.5)
    # action = 3·3 − 2·0.5 + 0.5 = 8.5
    assert expert.mean_action(np.array([3.0, 1.0]))[0] == pytest.approx(8.5, abs=1e-6)
    # normalised inputs are clipped at ±clip_obs, as VecNormalize clips them: x = (10, 1)
    # hidden = relu((10 + 2, −10 + 0.5 + 1)) = (12, 0); action = 36 + 0.5
    assert expert.mean_action(np.array([1e3, 1.0]))[0] == pytest.approx(36.5, abs=1e-6)


@pytest.mark.parametrize("algo", [PPO, TRPO])
def test_exported_actor_acts_like_the_sb3_policy(algo: type, tmp_path: Path) -> None:
    venv = VecNormalize(make_vec_env("Pendulum-v1", n_envs=1, seed=0))
    model = algo("MlpPolicy", venv, seed=0, policy_kwargs={"log_std_init": -0.5})
    venv.obs_rms.mean, venv.obs_rms.var = np.array([0.1, -0.2, 1.0]), np.array([0.5, 0.3, 4.0])
    raw = np.array([[0.6, -0.8, 3.0], [1.0, 0.0, -7.5], [-0.3, 0.95, 0.4]], dtype=np.float32)
    with torch.no_grad():
        dist = model.policy.get_distribution(torch.as_tensor(venv.normalize_obs(raw)))
    expert = GaussianExpert.from_sb3(model, venv)
    assert expert.activation == "Tanh"  # SB3's default MlpPolicy, for PPO and TRPO alike
    np.testing.assert_allclose(expert.mean_action(raw), dist.distribution.mean.numpy(), atol=1e-5)
    np.testing.assert_allclose(np.exp(expert.log_std), dist.distribution.stddev.numpy()[0])
    loaded = GaussianExpert.load(expert.save(tmp_path / "expert.npz"))
    np.testing.assert_array_equal(loaded.mean_action(raw), expert.mean_action(raw))


def test_relu_networks_and_no_normalisation() -> None:
    env = gym.make("Pendulum-v1")
    kwargs = {"net_arch": [16], "activation_fn": torch.nn.ReLU}
    model = PPO("MlpPolicy", env, seed=1, policy_kwargs=kwargs)
    expert = GaussianExpert.from_sb3(model)
    raw = np.array([[0.6, -0.8, 3.0]], dtype=np.float32)
    with torch.no_grad():
        mean = model.policy.get_distribution(torch.as_tensor(raw)).distribution.mean.numpy()
    assert expert.activation == "ReLU" and expert.obs_mean is None
    np.testing.assert_allclose(expert.mean_action(raw), mean, atol=1e-5)


def test_sampled_actions_are_seeded_and_gaussian() -> None:
    expert = GaussianExpert([(np.zeros((2, 2)), np.array([1.0, -1.0]))], "ReLU", np.log([0.5, 2]))
    obs = np.zeros(2)
    first = [expert.predict(obs, deterministic=False)[0] for _ in range(2)]
    assert not np.array_equal(first[0], first[1])
    again = GaussianExpert(expert.layers, "ReLU", expert.log_std, seed=7)
    samples = np.array([again.predict(obs, deterministic=False)[0] for _ in range(20_000)])
    expert.seed(7)  # the same seed, the same samples
    np.testing.assert_array_equal(expert.predict(obs, deterministic=False)[0], samples[0])
    np.testing.assert_allclose(samples.mean(0), [1.0, -1.0], atol=0.05)
    np.testing.assert_allclose(samples.std(0), [0.5, 2.0], rtol=0.03)
    np.testing.assert_array_equal(expert.predict(obs)[0], [1.0, -1.0])  # deterministic: μ


def test_sac_actor_is_a_squashed_gaussian_like_sb3s(tmp_path: Path) -> None:
    from stable_baselines3 import SAC

    venv = VecNormalize(make_vec_env("Pendulum-v1", n_envs=1, seed=0))
    venv.obs_rms.mean, venv.obs_rms.var = np.array([0.1, -0.2, 1.0]), np.array([0.5, 0.3, 4.0])
    model = SAC("MlpPolicy", venv, seed=0, policy_kwargs={"net_arch": [32, 32]})
    with torch.no_grad():
        model.actor.mu.bias.fill_(3.0)  # push some means past the tanh's linear part
    expert = GaussianExpert.load(GaussianExpert.from_sb3(model, venv).save(tmp_path / "sac.npz"))
    raw = np.array([[0.6, -0.8, 3.0], [1.0, 0.0, -7.5], [-0.3, 0.95, 0.4]], dtype=np.float32)
    sb3_action, _ = model.predict(venv.normalize_obs(raw), deterministic=True)  # in the bounds
    np.testing.assert_allclose(expert.predict(raw)[0], sb3_action, atol=1e-5)
    with torch.no_grad():
        _, log_std, _ = model.actor.get_action_dist_params(torch.as_tensor(venv.normalize_obs(raw)))
    # sampled: tanh of N(u, σ²) scaled to ±2, σ from the state-dependent layer
    expert.seed(3)
    samples = np.array([expert.predict(raw[:1], deterministic=False)[0][0] for _ in range(20_000)])
    u = np.arctanh(np.clip(samples[:, 0] / 2.0, -1 + 1e-7, 1 - 1e-7))
    assert np.abs(samples).max() <= 2.0
    mean_u = np.arctanh(sb3_action[0, 0] / 2.0)
    assert u.mean() == pytest.approx(mean_u, abs=0.03)
    assert u.std() == pytest.approx(math.exp(log_std[0, 0].item()), rel=0.03)


def test_other_files_and_policies_get_a_clear_error(tmp_path: Path) -> None:
    np.savez(tmp_path / "other.npz", x=np.zeros(3))
    with pytest.raises(DemonstrationsError, match="not an expert written by GaussianExpert"):
        GaussianExpert.load(tmp_path / "other.npz")
    with pytest.raises(ValueError, match="activation must be one of"):
        GaussianExpert([], "Sigmoid", np.zeros(1))
    from stable_baselines3 import DQN

    dqn = DQN("MlpPolicy", gym.make("CartPole-v1"), seed=0)
    with pytest.raises(ValueError, match="not a Gaussian MlpPolicy"):
        GaussianExpert.from_sb3(dqn)
