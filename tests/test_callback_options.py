"""The callback's discriminator and entropy options, checked against numbers computed here."""

from __future__ import annotations

import functools
import warnings
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from sb3_contrib import TRPO
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

from airl_wrappers import (
    AIRLCallback,
    Demonstrations,
    Episode,
    average_rewards,
    collect_demonstrations,
    load_reward,
    snapshot_path,
)
from airl_wrappers.callback_relabel import DIVERGED
from airl_wrappers.discriminator import Batch
from airl_wrappers.errors import HORIZON_MESSAGE, NonFiniteError, VariableHorizonWarning
from airl_wrappers.metrics import pearson
from airl_wrappers.policy_density import clipped_gaussian_log_prob
from airl_wrappers.reward_file import read_reward_file
from airl_wrappers.reward_net import RewardNet
from tests.conftest import resumed_callback
from tests.test_callback import assert_same_parameters, learn


def pendulum_trpo(n_envs: int = 1, n_steps: int = 64, **policy: Any) -> TRPO:
    env = make_vec_env("Pendulum-v1", n_envs=n_envs, seed=0)
    return TRPO(
        "MlpPolicy", env, n_steps=n_steps, batch_size=n_steps * n_envs, seed=0, policy_kwargs=policy
    )


def test_clipped_log_pi_enters_the_policy_reward(pendulum_demos: Demonstrations) -> None:
    # log_std_init=1: σ ≈ 2.7 against bounds ±2, so many samples execute at a bound.
    model = pendulum_trpo(log_std_init=1.0)
    airl = AIRLCallback(
        pendulum_demos,
        seed=0,
        disc_batch_size=16,
        policy_reward="g",
        entropy_weight=0.5,
        log_pi="clipped",
    )
    snap = learn(model, airl).snapshots[0]
    model.policy.load_state_dict(snap["policy"])
    assert isinstance(airl.reward_net, RewardNet)
    airl.reward_net.load_state_dict(snap["net"])
    obs = torch.as_tensor(snap["obs"].reshape(-1, 3))
    executed = np.clip(snap["actions"].reshape(-1, 1), -2, 2)
    assert (np.abs(executed) == 2).mean() > 0.2
    with torch.no_grad():
        normal = model.policy.get_distribution(obs).distribution
        bound = torch.tensor([2.0])
        log_pi = clipped_gaussian_log_prob(
            normal.mean, normal.stddev, torch.as_tensor(executed), -bound, bound
        )
        g = airl.reward_net.g(obs).numpy()
    expected = g - 0.5 * log_pi.numpy()  # no truncation in this 64-step rollout: no bootstrap
    np.testing.assert_allclose(snap["rewards"].reshape(-1), expected, rtol=1e-5, atol=1e-5)
    # and it differs from the sampled action's density, which SB3 stored
    assert not np.allclose(log_pi.numpy(), snap["log_probs"].reshape(-1), atol=0.1)
    np.testing.assert_allclose(
        airl._log_pi(airl.replay.rollouts[-1]).numpy(), log_pi.numpy(), rtol=1e-6
    )


def test_clipped_log_pi_applies_to_gsde_policies(pendulum_demos: Demonstrations) -> None:
    # gSDE's per-step distribution is a diagonal Gaussian too: the executed action's clipped
    # density, not the sample's, as for the plain Gaussian above.
    env = make_vec_env("Pendulum-v1", seed=0)
    kwargs = {"log_std_init": 1.0}
    model = TRPO(
        "MlpPolicy", env, n_steps=64, batch_size=64, seed=0, use_sde=True, policy_kwargs=kwargs
    )
    airl = AIRLCallback(pendulum_demos, seed=0, disc_batch_size=16, log_pi="clipped")
    learn(model, airl)
    assert airl._clipped_log_pi()
    rows = airl.replay.rollouts[-1]
    executed = torch.as_tensor(rows["g_acts"])
    assert (executed.abs() == 2).float().mean() > 0.2
    with torch.no_grad():
        normal = model.policy.get_distribution(torch.as_tensor(rows["obs"])).distribution
        bound = torch.tensor([2.0])
        expected = clipped_gaussian_log_prob(normal.mean, normal.stddev, executed, -bound, bound)
    torch.testing.assert_close(airl._log_pi(rows), expected)


def test_a_squashing_policy_gets_the_experts_actions_in_its_own_units(
    pendulum_demos: Demonstrations,
) -> None:
    # gSDE with squash_output: SB3's distribution and buffer hold actions in [-1, 1], and the
    # demonstrations hold Pendulum's, in [-2, 2]: log π must see a / 2.
    env = make_vec_env("Pendulum-v1", seed=0)
    kwargs = {"squash_output": True}
    model = PPO(
        "MlpPolicy", env, n_steps=64, batch_size=64, seed=0, use_sde=True, policy_kwargs=kwargs
    )
    airl = AIRLCallback(pendulum_demos, seed=0)
    airl.init_callback(model)
    acts = pendulum_demos.transitions().acts.reshape(-1, 1)
    assert np.abs(acts).max() > 1.5  # beyond ±1, where the unscaled action would saturate tanh
    np.testing.assert_allclose(airl.expert["pi_acts"], acts / 2.0, atol=1e-6)
    np.testing.assert_array_equal(airl.expert["g_acts"], acts)  # g sees the env's units
    with torch.no_grad():
        dist = model.policy.get_distribution(torch.as_tensor(airl.expert["obs"]))
        expected = dist.log_prob(torch.as_tensor(acts / 2.0))
    torch.testing.assert_close(airl._log_pi(airl.expert), expected, rtol=1e-4, atol=1e-4)


def test_under_vec_normalize_clipped_log_pi_relabels_at_the_inputs_the_policy_saw(
    pendulum_demos: Demonstrations,
) -> None:
    # VecNormalize's statistics move on every step, so the rollout's raw rows normalised at
    # its end are not what the policy sampled from; the buffer's observations are.
    from stable_baselines3.common.vec_env import VecNormalize

    env = VecNormalize(make_vec_env("Pendulum-v1", seed=0), norm_reward=False)
    model = TRPO("MlpPolicy", env, n_steps=64, batch_size=64, seed=0)
    airl = AIRLCallback(pendulum_demos, seed=0, disc_batch_size=16, log_pi="clipped")
    seen: list[Any] = []
    log_pi = airl._log_pi

    def spy(rows: Any, policy_obs: Any = None) -> torch.Tensor:
        seen.append(None if policy_obs is None else policy_obs.copy())
        return log_pi(rows, policy_obs)

    airl._log_pi = spy  # type: ignore[method-assign]
    buffers = []
    relabel = airl.relabel

    def keep(rows: Any) -> Any:
        buffers.append(model.rollout_buffer.observations.copy())
        return relabel(rows)

    airl.relabel = keep  # type: ignore[method-assign]
    learn(model, airl)
    given = [obs for obs in seen if obs is not None]
    assert len(given) == 1  # the relabel's call; the discriminator's rows have no buffer
    np.testing.assert_array_equal(given[0], buffers[0])
    rows = airl.replay.rollouts[-1]
    stale = env.normalize_obs(rows["obs"]).reshape(given[0].shape)
    assert np.abs(stale - given[0]).max() > 0.1  # the difference it makes


def test_discriminator_budget_scales_with_the_rollout(pendulum_demos: Demonstrations) -> None:
    # 2 envs x 16 steps = 32 rows, ratio 2 -> 64 samples a round in batches of 16: 4 steps.
    for n_envs, n_steps, expected in ((2, 16, 4), (1, 64, 8)):
        model = pendulum_trpo(n_envs=n_envs, n_steps=n_steps)
        airl = AIRLCallback(
            pendulum_demos, seed=0, disc_updates=None, disc_sample_ratio=2.0, disc_batch_size=16
        )
        learn(model, airl, rollouts=2)
        assert airl.n_disc_updates() == expected
        assert airl.trainer is not None
        state = airl.trainer.optimizer.state_dict()["state"][0]
        assert int(state["step"]) == 2 * expected
    fixed = AIRLCallback(pendulum_demos, disc_updates=3)
    learn(pendulum_trpo(), fixed)
    assert fixed.n_disc_updates() == 3


def test_snapshots_appear_at_their_rounds_and_hold_that_rounds_reward(
    pendulum_demos: Demonstrations, tmp_path: Any
) -> None:
    path = tmp_path / "reward.airl"
    airl = AIRLCallback(
        pendulum_demos, seed=0, disc_batch_size=16, save_reward_path=path, save_reward_every=2
    )
    probe = learn(pendulum_trpo(), airl, rollouts=5)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "reward-round00002.airl",
        "reward-round00004.airl",
        "reward.airl",
    ]
    obs = np.random.default_rng(0).uniform(-1, 1, size=(50, 3)).astype(np.float32)
    assert isinstance(airl.reward_net, RewardNet)
    for rounds in (2, 4):
        airl.reward_net.load_state_dict(probe.snapshots[rounds - 1]["net"])
        with torch.no_grad():
            then = airl.reward_net.g(torch.as_tensor(obs)).numpy()
        saved = load_reward(snapshot_path(path, rounds))
        np.testing.assert_allclose(saved.g(obs), then, rtol=1e-6)
        assert saved.metadata["extra"]["rounds"] == rounds
    first, second = (load_reward(snapshot_path(path, r)).g(obs) for r in (2, 4))
    assert not np.allclose(first, second)  # the reward did change between them
    with pytest.raises(ValueError, match="save_reward_path"):
        AIRLCallback(pendulum_demos, save_reward_every=2)


def test_the_saved_reward_is_the_mean_of_every_rounds_model(
    pendulum_demos: Demonstrations, tmp_path: Any
) -> None:
    path = tmp_path / "reward.airl"
    kwargs: dict[str, Any] = {"seed": 0, "disc_batch_size": 16, "save_reward_every": 1}
    airl = AIRLCallback(pendulum_demos, save_reward_path=path, **kwargs)
    probe = learn(pendulum_trpo(), airl, rollouts=3)
    nets = [{k: v.numpy() for k, v in snap["net"].items()} for snap in probe.snapshots]
    saved = read_reward_file(path)[1]
    for name, tensor in saved.items():  # (θ₁ + θ₂ + θ₃) / 3, parameter by parameter
        mean = np.mean([n[name] for n in nets], 0)
        np.testing.assert_allclose(tensor, mean, rtol=1e-5, atol=1e-7)
    assert not np.allclose(saved["g_net.0.weight"], nets[-1]["g_net.0.weight"])
    assert load_reward(path).metadata["extra"]["averaged_rounds"] == 3
    for rounds in (1, 2, 3):  # the snapshots stay each round's own model
        snapshot = read_reward_file(snapshot_path(path, rounds))[1]
        for name, tensor in snapshot.items():
            np.testing.assert_array_equal(tensor, nets[rounds - 1][name])
    # the same as averaging the snapshots afterwards
    posthoc = average_rewards([snapshot_path(path, r) for r in (1, 2, 3)], tmp_path / "mean.airl")
    obs = np.random.default_rng(0).uniform(-1, 1, size=(50, 3)).astype(np.float32)
    np.testing.assert_allclose(load_reward(posthoc).g(obs), load_reward(path).g(obs), rtol=1e-5)
    # average_reward=False: the last round's own model
    kwargs |= {"save_reward_every": None, "average_reward": False}
    last = AIRLCallback(pendulum_demos, **kwargs)
    probe = learn(pendulum_trpo(), last, rollouts=3)
    last.save_reward(tmp_path / "last.airl")
    for name, tensor in read_reward_file(tmp_path / "last.airl")[1].items():
        np.testing.assert_array_equal(tensor, probe.snapshots[-1]["net"][name].numpy())


def test_the_reward_average_resumes_and_refuses_what_it_cannot_average(
    pendulum_demos: Demonstrations,
) -> None:
    model = pendulum_trpo()
    airl = AIRLCallback(pendulum_demos, seed=0, disc_batch_size=16)
    learn(model, airl, rollouts=2)
    state = airl.state_dict()

    def resume(**kwargs: Any) -> AIRLCallback:
        return resumed_callback(pendulum_demos, state, model, **kwargs)

    assert_same_parameters(resume().average_net, airl.average_net)
    del state["average_net"]  # a checkpoint written before the option existed
    with pytest.raises(ValueError, match="holds no reward average.*average_reward=False"):
        resume()
    assert resume(average_reward=False).average_net is None
    running = AIRLCallback(pendulum_demos, obs_scaling="running")
    with pytest.raises(ValueError, match="obs_scaling='running' rescales.*average_reward=False"):
        running.init_callback(pendulum_trpo())
    # the refusal comes before anything is built: the same callback resumes once told how
    old = AIRLCallback(pendulum_demos)
    old.load_state_dict(state)
    with pytest.raises(ValueError, match="holds no reward average"):
        old.init_callback(model)
    assert old.reward_net is None
    # "auto" tracks running statistics only on unbounded dimensions, and is refused there
    space = gym.spaces.Box(
        np.array([-1, -1, -np.inf], np.float32), np.array([1, 1, np.inf], np.float32)
    )
    unbounded = make_vec_env(
        lambda: gym.wrappers.TransformObservation(gym.make("Pendulum-v1"), lambda o: o, space)
    )
    auto = AIRLCallback(pendulum_demos, obs_scaling="auto")
    with pytest.raises(ValueError, match="obs_scaling='auto' rescales.*'expert'"):
        auto.init_callback(TRPO("MlpPolicy", unbounded, n_steps=64, batch_size=64))
    AIRLCallback(pendulum_demos, obs_scaling="auto").init_callback(pendulum_trpo())  # bounded
    # GAIL saves no reward, so it has no average to refuse running statistics for
    gail = AIRLCallback(pendulum_demos, discriminator="gail", obs_scaling="running")
    learn(pendulum_trpo(), gail)
    assert gail.average_net is None and gail.obs_moments is not None
    with pytest.raises(TypeError, match="average_reward must be True or False, got 'yes'"):
        AIRLCallback(pendulum_demos, average_reward="yes")  # type: ignore[arg-type]


def test_overfitting_probes_are_logged(pendulum_demos: Demonstrations) -> None:
    airl = AIRLCallback(pendulum_demos, seed=0, disc_batch_size=16)
    snap = learn(pendulum_trpo(), airl).snapshots[0]
    assert isinstance(airl.reward_net, RewardNet)
    airl.reward_net.load_state_dict(snap["net"])
    with torch.no_grad():
        g = airl.reward_net.g(torch.as_tensor(snap["obs"].reshape(-1, 3))).numpy()
    logged = snap["logged"]
    assert logged["airl/g_range"] == pytest.approx(float(g.max() - g.min()), rel=1e-5)
    corr = pearson(g, snap["env_rewards"].reshape(-1))
    assert logged["airl/g_env_reward_corr"] == pytest.approx(corr, rel=1e-5)


def test_running_scaling_tracks_expert_and_policy_and_resumes(
    pendulum_demos: Demonstrations,
) -> None:
    model = pendulum_trpo()
    kwargs: dict[str, Any] = {"obs_scaling": "running", "average_reward": False}
    airl = AIRLCallback(pendulum_demos, seed=0, disc_batch_size=16, **kwargs)
    probe = learn(model, airl, rollouts=2)
    expert = np.concatenate([ep.obs for ep in pendulum_demos.episodes])
    seen = np.concatenate([expert, *(s["obs"].reshape(-1, 3) for s in probe.snapshots)])
    assert isinstance(airl.reward_net, RewardNet)
    np.testing.assert_allclose(airl.reward_net.obs_mean.numpy(), seen.mean(0), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(airl.reward_net.obs_std.numpy(), seen.std(0), rtol=1e-5)
    resumed = resumed_callback(pendulum_demos, airl.state_dict(), model, **kwargs)
    assert resumed.obs_moments is not None and resumed.obs_moments.count == len(seen)
    np.testing.assert_array_equal(resumed.obs_moments.mean, airl.obs_moments.mean)  # type: ignore[union-attr]


def test_auto_scaling_keeps_the_bounds_and_tracks_the_unbounded_dims(
    pendulum_demos: Demonstrations,
) -> None:
    # Pendulum with its angular velocity's ±8 bound removed, as a MuJoCo space leaves them.
    space = gym.spaces.Box(
        np.array([-1, -1, -np.inf], np.float32), np.array([1, 1, np.inf], np.float32)
    )

    def make() -> gym.Env[Any, Any]:
        return gym.wrappers.TransformObservation(gym.make("Pendulum-v1"), lambda o: o, space)

    model = TRPO("MlpPolicy", make_vec_env(make, seed=0), n_steps=64, batch_size=64, seed=0)
    airl = AIRLCallback(
        pendulum_demos, seed=0, disc_batch_size=16, obs_scaling="auto", average_reward=False
    )
    probe = learn(model, airl, rollouts=2)
    expert = np.concatenate([ep.obs for ep in pendulum_demos.episodes])
    seen = np.concatenate([expert, *(s["obs"].reshape(-1, 3) for s in probe.snapshots)])
    assert isinstance(airl.reward_net, RewardNet)
    mean, std = airl.reward_net.obs_mean.numpy(), airl.reward_net.obs_std.numpy()
    np.testing.assert_array_equal(mean[:2], [0.0, 0.0])  # cos θ and sin θ: their ±1 bounds
    np.testing.assert_array_equal(std[:2], [1.0, 1.0])
    assert mean[2] == pytest.approx(seen[:, 2].mean(), rel=1e-5, abs=1e-6)
    assert std[2] == pytest.approx(seen[:, 2].std(), rel=1e-5)
    assert std[2] != pytest.approx(expert[:, 2].std(), rel=1e-3)  # the rollouts moved it


def test_shrink_scaling_keeps_a_narrow_unbounded_dim_at_its_own_units(
    pendulum_demos: Demonstrations,
) -> None:
    # Pendulum with its angular velocity unbounded and shrunk 100-fold (std well below 1):
    # "shrink" centres it on the running mean and divides it by 1, not by its std.
    space = gym.spaces.Box(
        np.array([-1, -1, -np.inf], np.float32), np.array([1, 1, np.inf], np.float32)
    )
    scale = np.array([1.0, 1.0, 0.01], np.float32)

    def make() -> gym.Env[Any, Any]:
        return gym.wrappers.TransformObservation(
            gym.make("Pendulum-v1"), lambda o: o * scale, space
        )

    narrow = [
        Episode(ep.obs * scale, ep.acts, ep.rewards, ep.terminated, ep.truncated)
        for ep in pendulum_demos.episodes
    ]
    demos = Demonstrations(narrow, pendulum_demos.metadata)
    model = TRPO("MlpPolicy", make_vec_env(make, seed=0), n_steps=64, batch_size=64, seed=0)
    airl = AIRLCallback(
        demos, seed=0, disc_batch_size=16, obs_scaling="shrink", average_reward=False
    )
    probe = learn(model, airl, rollouts=2)
    expert = np.concatenate([ep.obs for ep in narrow])
    seen = np.concatenate([expert, *(s["obs"].reshape(-1, 3) for s in probe.snapshots)])
    assert seen[:, 2].std() < 0.1
    assert isinstance(airl.reward_net, RewardNet)
    mean, std = airl.reward_net.obs_mean.numpy(), airl.reward_net.obs_std.numpy()
    np.testing.assert_array_equal(std, [1.0, 1.0, 1.0])
    np.testing.assert_array_equal(mean[:2], [0.0, 0.0])
    assert mean[2] == pytest.approx(seen[:, 2].mean(), rel=1e-5, abs=1e-6)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"log_pi": "executed"}, "log_pi must be"),
        ({"obs_scaling": "minmax"}, "obs_scaling must be"),
        ({"replay_current_share": 1.5}, "replay_current_share"),
        ({"replay": "all"}, "replay must be"),
        ({"absorbing_lr_scale": 0}, "absorbing_lr_scale must be a finite number > 0, got 0"),
        ({"absorbing_lr_scale": float("nan")}, "absorbing_lr_scale must be"),
        ({"disc_log_pi_floor": 0.0}, "disc_log_pi_floor must be a finite number < 0"),
        ({"disc_grad_penalty_every": 0}, "disc_grad_penalty_every must be a whole number ≥ 1"),
        ({"disc_grad_penalty_every": 2.5}, "disc_grad_penalty_every must be a whole number"),
        ({"disc_grad_penalty_every": True}, "disc_grad_penalty_every must be a whole number"),
        ({"absorbing_lr_scale": "fast"}, 'absorbing_lr_scale must be "auto" or a number > 0'),
        ({"disc_log_pi_floor": float("-inf")}, "disc_log_pi_floor must be a finite number"),
        ({"disc_log_pi_floor": float("nan")}, "disc_log_pi_floor must be a finite number"),
    ],
)
def test_bad_options_are_named(
    pendulum_demos: Demonstrations, kwargs: dict[str, Any], match: str
) -> None:
    with pytest.raises(ValueError, match=match):
        AIRLCallback(pendulum_demos, **kwargs)


@pytest.mark.parametrize("absorbing", [False, True])
def test_relabelled_reward_at_a_true_termination_drops_h_of_the_next_state(
    cartpole_demos: Demonstrations, absorbing: bool
) -> None:
    # CartPole with a 12-step time limit: a random policy both falls (terminated) and runs
    # out of time (truncated) within one 64-step rollout of each of 2 envs.
    env = make_vec_env("CartPole-v1", n_envs=2, seed=3, env_kwargs={"max_episode_steps": 12})
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=64, n_epochs=1, gamma=0.9, seed=0)
    airl = AIRLCallback(
        cartpole_demos,
        state_only=True,
        seed=0,
        disc_batch_size=16,
        entropy_weight=0.5,
        policy_reward="f",  # the policy's reward holds h(s'), which a termination must drop
        absorbing=absorbing,
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        snap = learn(model, airl).snapshots[0]
    # Absorbing states are the remedy the warning would otherwise ask for.
    assert any("live longer" in str(w.message) for w in caught) != absorbing
    terminated = snap["terminated"].astype(bool)
    truncated = (snap["episode_starts"][1:] == 1.0) & ~terminated[:-1]
    assert terminated.any() and truncated.any()
    assert isinstance(airl.reward_net, RewardNet)
    airl.reward_net.load_state_dict(snap["net"])
    with torch.no_grad():
        obs, next_obs = (torch.as_tensor(snap[k].reshape(128, 4)) for k in ("obs", "next_obs"))
        g = airl.reward_net.g(obs).numpy().reshape(64, 2)
        h, h_next = (airl.reward_net.h(x).numpy().reshape(64, 2) for x in (obs, next_obs))
    log_pi = snap["log_probs"]
    # by hand, at a true termination: f = g(s) + γ·0·h(s') − h(s), and with absorbing states
    # the absorbing state's reward r_abs over its tail, Σ_{k≥1} 0.9ᵏ·r_abs = 9·r_abs
    r_abs = float(snap["net"]["absorbing_logit"]) if absorbing else 0.0
    assert (r_abs < -1e-3) == absorbing  # only policy episodes terminate: ending is not expert-like
    expected = g - h - 0.5 * log_pi + np.where(terminated, 9.0 * r_abs, 0.0)
    np.testing.assert_allclose(
        snap["rewards"][terminated], expected[terminated], rtol=1e-5, atol=1e-5
    )
    # elsewhere (no truncation there) s' keeps its potential: f = g + γ h(s') − h(s)
    plain = ~terminated
    plain[:-1] &= ~truncated
    expected_plain = g + 0.9 * h_next - h - 0.5 * log_pi
    np.testing.assert_allclose(snap["rewards"][plain], expected_plain[plain], rtol=1e-5, atol=1e-5)
    assert not np.allclose(h_next[terminated], 0.0)  # so dropping it is visible


def test_after_a_few_rounds_the_discriminator_ranks_expert_above_policy(
    pendulum_demos: Demonstrations,
) -> None:
    # Swapped labels (expert as 0, policy as 1) would turn every inequality below around.
    model = pendulum_trpo(n_steps=256)
    airl = AIRLCallback(
        pendulum_demos,
        seed=0,
        disc_batch_size=64,
        replay_iterations=3,
        obs_scaling="none",
        g_hidden=(32, 32),
        disc_updates=32,
        disc_grad_penalty=0.0,
    )
    learn(model, airl, rollouts=6)
    assert isinstance(airl.reward_net, RewardNet) and airl.trainer is not None
    expert, policy = airl._batch(airl.expert), airl._batch(airl.replay.rollouts[-1])
    with torch.no_grad():
        f_expert, f_policy = (
            airl.reward_net.f(b.obs, None, b.next_obs, b.terminated).mean()
            for b in (expert, policy)
        )
        assert float(airl.trainer.logits(expert).mean()) > float(airl.trainer.logits(policy).mean())
    assert float(f_expert) > float(f_policy) + 1.0  # about 2 apart; swapped, about 3 the other way


@pytest.mark.parametrize("absorbing", [False, True])
def test_each_terminated_expert_episode_visits_the_absorbing_state_once(
    absorbing: bool,
) -> None:
    # Pushing right always topples the pole: every episode truly terminates, one by time limit.
    env = gym.make("CartPole-v1", max_episode_steps=500)
    demos = collect_demonstrations(lambda obs: 1, env, 3, seed=0)
    short = collect_demonstrations(lambda obs: 1, gym.make("CartPole-v1", max_episode_steps=4), 1)
    demos = Demonstrations(demos.episodes + short.episodes, demos.metadata)
    assert [ep.terminated for ep in demos.episodes] == [True, True, True, False]
    airl = AIRLCallback(demos, absorbing=absorbing)
    airl.init_callback(PPO("MlpPolicy", make_vec_env("CartPole-v1"), n_steps=64, seed=0))
    steps = sum(len(ep) for ep in demos.episodes)
    assert len(airl.expert["obs"]) == steps + 3 * absorbing
    assert airl.expert["absorbing"].sum() == 3 * absorbing
    assert not airl.expert["absorbing"][:steps].any()  # appended after the real rows


@pytest.mark.parametrize("absorbing_log_pi", ["zero", "mean"])
def test_the_absorbing_action_gets_zero_or_the_policys_mean_log_pi(absorbing_log_pi: str) -> None:
    # Pushing right topples the pole, and a random policy falls within a 64-step rollout: both
    # classes hold absorbing rows.
    demos = collect_demonstrations(lambda obs: 1, gym.make("CartPole-v1"), 3, seed=0)
    model = PPO("MlpPolicy", make_vec_env("CartPole-v1", seed=0), n_steps=64, n_epochs=1, seed=0)
    airl = AIRLCallback(demos, seed=0, disc_batch_size=32, absorbing_log_pi=absorbing_log_pi)
    airl.init_callback(model)
    assert airl.trainer is not None
    seen: list[tuple[Any, Any]] = []
    step = airl.trainer.step
    airl.trainer.step = lambda e, p: seen.append((e, p)) or step(e, p)  # type: ignore[method-assign]
    learn(model, airl)
    # One round: its steps' rows together are the rows it drew for each class.
    expert, policy = (functools.reduce(Batch.cat, (pair[i] for pair in seen)) for i in (0, 1))
    mean = float(policy.log_pi[policy.absorbing == 0].mean())
    mean = mean if absorbing_log_pi == "mean" else 0.0
    for batch in (expert, policy):
        ends = batch.absorbing.bool()
        torch.testing.assert_close(batch.log_pi[ends], torch.full((int(ends.sum()),), mean))
        assert (batch.log_pi[~ends] < 0).all()  # the live rows keep their own log π
    assert policy.absorbing.any() and expert.absorbing.any()
    assert mean < -0.5 or absorbing_log_pi == "zero"  # two actions: log π near log ½


@pytest.mark.parametrize(
    "options",
    [{}, {"absorbing_log_pi": "zero", "absorbing_lr_scale": 1.0}],
    ids=["auto (mean, 30)", "zero"],
)
def test_absorbing_states_change_nothing_where_no_episode_terminates(
    pendulum_demos: Demonstrations, options: dict[str, Any]
) -> None:
    # Pendulum only ever truncates: absorbing states, with either absorbing log π and any
    # rate for r_abs, must give the numbers of a run without them.
    runs = []
    for absorbing in (True, False):
        kwargs = options if absorbing else {}
        airl = AIRLCallback(
            pendulum_demos, seed=0, disc_batch_size=16, absorbing=absorbing, **kwargs
        )
        runs.append((airl, learn(pendulum_trpo(), airl, rollouts=2).snapshots))
    (on, on_snaps), (off, off_snaps) = runs
    for a, b in zip(on_snaps, off_snaps, strict=True):
        np.testing.assert_array_equal(a["rewards"], b["rewards"])
        np.testing.assert_array_equal(a["advantages"], b["advantages"])
    assert on.reward_net is not None and off.reward_net is not None
    assert on.reward_net.absorbing_logit is not None
    assert float(on.reward_net.absorbing_logit.detach()) == 0.0  # never trained: no such row
    off_state = off.reward_net.state_dict()
    for key, value in on.reward_net.state_dict().items():
        if key != "absorbing_logit":
            torch.testing.assert_close(value, off_state[key], rtol=0, atol=0)


def test_horizon_weights_give_each_absorbing_row_the_steps_its_episode_missed() -> None:
    # Episodes of a 40-step limit that topple early: the absorbing row of one that ended after
    # t steps weighs 40 − t, for expert rows here and for policy rows in the replay.
    env = gym.make("CartPole-v1", max_episode_steps=40)
    demos = collect_demonstrations(lambda obs: 1, env, 2, seed=0)
    lengths = [len(ep) for ep in demos.episodes]
    assert all(ep.terminated for ep in demos.episodes) and max(lengths) < 40
    model = PPO(
        "MlpPolicy",
        make_vec_env("CartPole-v1", n_envs=2, seed=0, env_kwargs={"max_episode_steps": 40}),
        n_steps=64,
        batch_size=64,
        n_epochs=1,
        seed=0,
    )
    airl = AIRLCallback(demos, absorbing_weight="horizon", seed=0, disc_batch_size=16)
    snap = learn(model, airl).snapshots[0]
    expert_weights = airl.expert["weight"][airl.expert["absorbing"] == 1.0]
    np.testing.assert_array_equal(expert_weights, [40 - t for t in lengths])
    # the policy's episode lengths, counted from the rollout's own episode starts
    starts = np.vstack([np.ones((1, 2)), snap["episode_starts"][1:]])
    expected = []
    for t, i in zip(*np.nonzero(snap["terminated"]), strict=True):
        begun = np.flatnonzero(starts[: t + 1, i])[-1]
        expected.append(40 - (t - begun + 1))
    rows = airl.replay.rollouts[-1]
    np.testing.assert_array_equal(rows["weight"][rows["absorbing"] == 1.0], expected)
    with pytest.raises(ValueError, match="absorbing_weight"):
        AIRLCallback(demos, absorbing_weight="steps")  # type: ignore[arg-type]


def test_a_non_finite_relabelled_reward_stops_training_by_name(
    pendulum_demos: Demonstrations, monkeypatch: pytest.MonkeyPatch
) -> None:
    model = pendulum_trpo()
    airl = AIRLCallback(pendulum_demos, seed=0, disc_batch_size=16)
    airl.init_callback(model)
    assert airl.reward_net is not None
    # g alone turns infinite: the discriminator's own pass (and so its metrics) stays finite.
    monkeypatch.setattr(
        airl.reward_net, "g", lambda obs, acts: torch.full((len(obs),), float("inf"))
    )
    with pytest.raises(NonFiniteError) as caught:
        learn(model, airl)
    assert str(caught.value) == (
        "round 1: the relabelled reward: 64 of 64 values are NaN or infinite. " + DIVERGED
    )


def test_the_variable_horizon_warning_is_its_own_category_and_comes_once(
    cartpole_demos: Demonstrations,
) -> None:
    airl = AIRLCallback(cartpole_demos, seed=0, absorbing=False)
    model = PPO("MlpPolicy", make_vec_env("CartPole-v1", n_envs=1, seed=0), n_steps=64, seed=0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        airl.init_callback(model)
        airl._warn_horizon()
        airl._warn_horizon()
    horizon = [w for w in caught if issubclass(w.category, VariableHorizonWarning)]
    assert len(horizon) == 1 and str(horizon[0].message) == HORIZON_MESSAGE


def test_a_rollout_the_recorder_did_not_see_whole_is_refused_by_name(
    pendulum_demos: Demonstrations,
) -> None:
    airl = AIRLCallback(pendulum_demos, seed=0)
    airl.init_callback(pendulum_trpo(n_steps=64))
    airl.recorder.t = 3
    with pytest.raises(RuntimeError) as caught:
        airl._on_rollout_end()
    assert str(caught.value) == "AIRLCallback recorded 3 steps of a 64-step rollout"


@pytest.mark.parametrize(
    ("env_id", "expected"),
    [("Pendulum-v1", ("mean", 30.0)), ("CartPole-v1", ("zero", 1.0))],
)
def test_auto_absorbing_options_resolve_by_the_action_space_and_reach_the_trainer(
    env_id: str, expected: tuple[str, float]
) -> None:
    env = gym.make(env_id)
    demos = collect_demonstrations(lambda obs: env.action_space.sample(), env, 1, seed=0)
    algo = PPO("MlpPolicy", make_vec_env(env_id, n_envs=1, seed=0), n_steps=64, seed=0)
    airl = AIRLCallback(demos, seed=0)
    assert (airl.absorbing_log_pi, airl.absorbing_lr_scale) == ("auto", "auto")  # until set-up
    airl.init_callback(algo)
    assert (airl.absorbing_log_pi, airl.absorbing_lr_scale) == expected
    assert airl.trainer is not None
    rates = sorted(group["lr"] for group in airl.trainer.optimizer.param_groups)
    assert rates == ([airl.disc_lr, 30 * airl.disc_lr] if expected[1] == 30 else [airl.disc_lr])
    gail = AIRLCallback(demos, seed=0, discriminator="gail")  # its logit has no log π
    gail.init_callback(PPO("MlpPolicy", make_vec_env(env_id, n_envs=1, seed=0), n_steps=64))
    assert (gail.absorbing_log_pi, gail.absorbing_lr_scale) == ("zero", 1.0)
    # a log π given alone keeps its own pairing: "zero" with 1, "mean" with 30
    for log_pi, scale in (("zero", 1.0), ("mean", 30.0)):
        alone = AIRLCallback(demos, seed=0, absorbing_log_pi=log_pi)  # type: ignore[arg-type]
        alone.init_callback(PPO("MlpPolicy", make_vec_env(env_id, n_envs=1, seed=0), n_steps=64))
        assert (alone.absorbing_log_pi, alone.absorbing_lr_scale) == (log_pi, scale)
    # an explicit choice is kept on either space
    fixed = AIRLCallback(demos, seed=0, absorbing_log_pi="zero", absorbing_lr_scale=2.0)
    fixed.init_callback(PPO("MlpPolicy", make_vec_env(env_id, n_envs=1, seed=0), n_steps=64))
    assert (fixed.absorbing_log_pi, fixed.absorbing_lr_scale) == ("zero", 2.0)
