"""AIRLCallback inside real SB3 learn loops: what it records, relabels and recomputes."""

from __future__ import annotations

import warnings
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from sb3_contrib import TRPO
from stable_baselines3 import A2C, PPO, SAC
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecNormalize

from airl_wrappers import (
    AIRLCallback,
    AIRLError,
    Demonstrations,
    UnsupportedAlgorithmError,
    load_reward,
)
from airl_wrappers.reward_net import GAILNet
from tests.conftest import resumed_callback


class Probe(BaseCallback):
    """Copies the buffer and the AIRL callback's records right after AIRL's rollout end."""

    def __init__(self, airl: AIRLCallback) -> None:
        super().__init__()
        self.airl = airl
        self.snapshots: list[dict[str, Any]] = []

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        buf = self.model.rollout_buffer
        assert self.airl.reward_net is not None
        self.snapshots.append(
            {
                "rewards": buf.rewards.copy(),
                "returns": buf.returns.copy(),
                "advantages": buf.advantages.copy(),
                "values": buf.values.copy(),
                "episode_starts": buf.episode_starts.copy(),
                "log_probs": buf.log_probs.copy(),
                "actions": buf.actions.copy(),
                "last_values": self.locals["values"].clone(),
                "dones": self.locals["dones"].copy(),
                "obs": self.airl.recorder.obs.copy(),
                "next_obs": self.airl.recorder.next_obs.copy(),
                "terminated": self.airl.recorder.terminated.copy(),
                "env_rewards": self.airl.recorder.env_rewards.copy(),
                "logged": dict(self.model.logger.name_to_value),
                "net": {k: v.clone() for k, v in self.airl.reward_net.state_dict().items()},
                # the policy before this rollout's update, which produced the buffer
                "policy": {k: v.clone() for k, v in self.model.policy.state_dict().items()},
            }
        )


def learn(model: Any, airl: AIRLCallback, rollouts: int = 1) -> Probe:
    probe = Probe(airl)
    model.learn(model.n_steps * model.n_envs * rollouts, callback=CallbackList([airl, probe]))
    return probe


def assert_same_parameters(a: torch.nn.Module | None, b: torch.nn.Module | None) -> None:
    """Every parameter of the two modules is equal, bit for bit."""
    assert a is not None and b is not None
    for x, y in zip(a.parameters(), b.parameters(), strict=True):
        assert torch.equal(x, y)


def gae(
    rewards: np.ndarray,
    values: np.ndarray,
    starts: np.ndarray,
    last_values: np.ndarray,
    dones: np.ndarray,
    gamma: float,
    lam: float,
) -> np.ndarray:
    """GAE written out independently of SB3's implementation."""
    n = len(rewards)
    adv = np.zeros_like(rewards)
    running = np.zeros(rewards.shape[1])
    for t in reversed(range(n)):
        next_values = last_values if t == n - 1 else values[t + 1]
        not_done = 1.0 - (dones if t == n - 1 else starts[t + 1])
        delta = rewards[t] + gamma * next_values * not_done - values[t]
        running = delta + gamma * lam * not_done * running
        adv[t] = running
    return adv


@pytest.mark.parametrize("policy_reward", ["f", "g", "gail", "f of (s, a)"])
def test_relabelled_rewards_and_gae(pendulum_demos: Demonstrations, policy_reward: str) -> None:
    # n_envs=2, episodes truncated by a 7-step time limit inside a 16-step rollout.
    env = make_vec_env("Pendulum-v1", n_envs=2, seed=0, env_kwargs={"max_episode_steps": 7})
    model = TRPO("MlpPolicy", env, n_steps=16, batch_size=32, gamma=0.9, gae_lambda=0.8, seed=0)
    airl = AIRLCallback(
        pendulum_demos,
        entropy_weight=0.5,
        seed=0,
        disc_batch_size=16,
        policy_reward="g" if policy_reward == "g" else "f",
        discriminator="gail" if policy_reward == "gail" else "airl",
        state_only=policy_reward != "f of (s, a)",
    )
    snap = learn(model, airl).snapshots[0]

    truncated_steps = np.zeros((16, 2), bool)
    truncated_steps[[6, 13], :] = True  # steps 7 and 14 of each env end by the time limit
    np.testing.assert_array_equal(snap["episode_starts"][[7, 14]], 1.0)
    assert not snap["terminated"].any()
    # the bootstrap term SB3 added is γ·V(terminal obs), only at truncations
    net = airl.reward_net
    assert net is not None
    net.load_state_dict(snap["net"])
    model.policy.load_state_dict(snap["policy"])
    with torch.no_grad():
        terminal_values = (
            model.policy.predict_values(torch.as_tensor(snap["next_obs"].reshape(-1, 3)))
            .numpy()
            .reshape(16, 2)
        )
        obs, next_obs = (torch.as_tensor(snap[k].reshape(32, -1)) for k in ("obs", "next_obs"))
        terminated = torch.as_tensor(snap["terminated"].reshape(32))
        acts = torch.as_tensor(np.clip(snap["actions"].reshape(32, 1), -2, 2))  # executed
        if isinstance(net, GAILNet):
            d = net.logits(obs, acts).numpy().reshape(16, 2)
            learned = d  # log D − log(1 − D) with D = σ(d)
        else:
            f = net.f(obs, acts, next_obs, terminated).numpy().reshape(16, 2)
            learned = f if policy_reward != "g" else net.g(obs).numpy().reshape(16, 2)
    bootstrap = np.where(truncated_steps, 0.9 * terminal_values, 0.0)
    expected = learned - 0.5 * snap["log_probs"] + bootstrap
    np.testing.assert_allclose(snap["rewards"], expected, rtol=1e-5, atol=1e-5)
    # terminal observations (not the reset ones) serve as s' at the truncated steps
    np.testing.assert_array_equal(
        snap["next_obs"][:-1][~truncated_steps[:-1]], snap["obs"][1:][~truncated_steps[:-1]]
    )
    assert not np.allclose(snap["next_obs"][6], snap["obs"][7])
    adv = gae(
        snap["rewards"],
        snap["values"],
        snap["episode_starts"],
        snap["last_values"].numpy().reshape(-1),
        snap["dones"],
        0.9,
        0.8,
    )
    np.testing.assert_allclose(snap["advantages"], adv, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(snap["returns"], adv + snap["values"], rtol=1e-5, atol=1e-5)


def test_terminations_zero_next_potential_and_warn(cartpole_demos: Demonstrations) -> None:
    env = make_vec_env("CartPole-v1", n_envs=2, seed=1, env_kwargs={"max_episode_steps": 60})
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=64, n_epochs=1, seed=0)
    airl = AIRLCallback(
        cartpole_demos, state_only=False, seed=0, disc_batch_size=16, absorbing=False
    )
    with pytest.warns(UserWarning, match="live longer"):
        snap = learn(model, airl).snapshots[0]
    ends = snap["episode_starts"][1:] == 1.0
    # every episode end in this rollout is a real termination (a random CartPole falls early)
    assert ends.any()
    np.testing.assert_array_equal(snap["terminated"][:-1], ends.astype(np.float32))
    # g(s, a) of a discrete action is the one-hot row
    last = airl.replay.rollouts[-1]
    np.testing.assert_array_equal(last["g_acts"].argmax(1), snap["actions"].reshape(-1))


def test_g_sees_clipped_actions_and_log_pi_the_sampled_ones(
    pendulum_demos: Demonstrations,
) -> None:
    env = make_vec_env("Pendulum-v1", n_envs=1, seed=0)
    # log_std_init=1 makes most sampled actions exceed the bounds [-2, 2]
    model = TRPO(
        "MlpPolicy", env, n_steps=64, batch_size=64, seed=0, policy_kwargs={"log_std_init": 1.0}
    )
    airl = AIRLCallback(pendulum_demos, state_only=False, seed=0, disc_batch_size=16)
    snap = learn(model, airl).snapshots[0]
    sampled = snap["actions"].reshape(-1, 1)
    last = airl.replay.rollouts[-1]
    assert (np.abs(sampled) > 2).mean() > 0.2
    model.policy.load_state_dict(snap["policy"])
    np.testing.assert_array_equal(last["g_acts"], np.clip(sampled, -2, 2))
    np.testing.assert_array_equal(last["pi_acts"], sampled)
    with torch.no_grad():
        dist = model.policy.get_distribution(torch.as_tensor(snap["obs"].reshape(-1, 3)))
        log_pi = dist.log_prob(torch.as_tensor(sampled)).numpy()
    np.testing.assert_allclose(log_pi, snap["log_probs"].reshape(-1), rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(airl._log_pi(last).numpy(), log_pi, rtol=1e-5, atol=1e-5)


class RecordObs(gym.Wrapper):  # type: ignore[type-arg]
    """Keeps every observation the raw env emitted, to compare with what AIRL recorded."""

    seen: list[np.ndarray] = []

    def reset(self, **kwargs: Any) -> Any:
        obs, info = self.env.reset(**kwargs)
        RecordObs.seen.append(obs.copy())
        return obs, info

    def step(self, action: Any) -> Any:
        out = self.env.step(action)
        RecordObs.seen.append(out[0].copy())
        return out


def test_vecnormalize_reward_model_sees_original_observations(
    pendulum_demos: Demonstrations,
) -> None:
    RecordObs.seen = []
    env = VecNormalize(
        make_vec_env(
            "Pendulum-v1",
            n_envs=1,
            seed=0,
            wrapper_class=RecordObs,
            env_kwargs={"max_episode_steps": 10},
        ),
        norm_reward=False,
    )
    model = PPO("MlpPolicy", env, n_steps=32, batch_size=32, n_epochs=1, seed=0)
    airl = AIRLCallback(pendulum_demos, seed=0, disc_batch_size=16)
    snap = learn(model, airl).snapshots[0]
    seen = np.array(RecordObs.seen)  # reset, 10 steps, reset, 10 steps, ...
    episodes = [seen[i * 11 : (i + 1) * 11] for i in range(4)]
    obs = np.concatenate([ep[:-1] for ep in episodes])[:32]
    next_obs = np.concatenate([ep[1:] for ep in episodes])[:32]
    np.testing.assert_allclose(snap["obs"].reshape(32, 3), obs, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(snap["next_obs"].reshape(32, 3), next_obs, rtol=1e-5, atol=1e-5)
    assert np.abs(obs - model.rollout_buffer.observations.reshape(32, 3)).max() > 0.1


def test_bad_policy_reward_is_refused(pendulum_demos: Demonstrations) -> None:
    with pytest.raises(ValueError, match='"f" or "g"'):
        AIRLCallback(pendulum_demos, policy_reward="h")  # type: ignore[arg-type]


def test_off_policy_algorithms_are_refused(pendulum_demos: Demonstrations) -> None:
    model = SAC("MlpPolicy", "Pendulum-v1", learning_starts=10, seed=0)
    with pytest.raises(UnsupportedAlgorithmError) as caught:
        model.learn(20, callback=AIRLCallback(pendulum_demos))
    assert str(caught.value) == (
        "AIRLCallback works with on-policy algorithms (TRPO, PPO, A2C), not SAC: its replay "
        "buffer holds no rollout to relabel. Use sb3_contrib.TRPO or stable_baselines3.PPO."
    )


@pytest.mark.parametrize("algo", [TRPO, PPO, A2C])
@pytest.mark.parametrize("env_id", ["Pendulum-v1", "CartPole-v1"])
def test_end_to_end_logs_are_finite(
    algo: Any,
    env_id: str,
    pendulum_demos: Demonstrations,
    cartpole_demos: Demonstrations,
) -> None:
    demos = pendulum_demos if env_id == "Pendulum-v1" else cartpole_demos
    env = make_vec_env(env_id, n_envs=2, seed=0)
    kwargs = {"n_steps": 64} | ({} if algo is A2C else {"batch_size": 64})
    model = algo("MlpPolicy", env, seed=0, **kwargs)
    airl = AIRLCallback(demos, seed=0, disc_batch_size=32, replay_iterations=2)
    probe = learn(model, airl, rollouts=3)
    logged = probe.snapshots[-1]["logged"]
    assert len(airl.replay.rollouts) == 2 and airl.n_rounds == 3
    keys = ["airl/disc_loss", "airl/expert_acc", "airl/policy_acc", "airl/reward_mean"]
    keys += ["airl/absorbing_reward"]  # on by default, logged even where nothing terminates
    for key in keys:
        assert key in logged and np.isfinite(logged[key]), key


def test_resumed_discriminator_matches_uninterrupted(pendulum_demos: Demonstrations) -> None:
    env = make_vec_env("Pendulum-v1", n_envs=1, seed=0)
    model = TRPO("MlpPolicy", env, n_steps=64, batch_size=64, seed=0)
    airl = AIRLCallback(pendulum_demos, seed=0, disc_batch_size=16)
    learn(model, airl, rollouts=2)
    state = airl.state_dict()

    # the seed given is overridden by the restored one
    resumed = resumed_callback(pendulum_demos, state, model, seed=123, disc_batch_size=16)
    for cb in (airl, resumed):
        cb.train_discriminator()
    assert airl.reward_net is not None and resumed.reward_net is not None
    for (name, a), b in zip(
        airl.reward_net.state_dict().items(), resumed.reward_net.state_dict().values(), strict=True
    ):
        assert torch.equal(a, b), name
    assert resumed.n_rounds == 2


def test_checkpoint_file_round_trip(pendulum_demos: Demonstrations, tmp_path: Any) -> None:
    env = make_vec_env("Pendulum-v1", n_envs=1, seed=0)
    model = TRPO("MlpPolicy", env, n_steps=64, batch_size=64, seed=0)
    airl = AIRLCallback(pendulum_demos, seed=0, disc_batch_size=16)
    learn(model, airl)
    path = airl.save_checkpoint(tmp_path / "airl.ckpt")
    other = AIRLCallback(pendulum_demos)
    other.load_checkpoint(path)
    other.init_callback(model)
    assert_same_parameters(airl.reward_net, other.reward_net)
    assert len(other.replay) == len(airl.replay) == 64


def test_discriminator_options_reach_the_optimizer(pendulum_demos: Demonstrations) -> None:
    model = TRPO("MlpPolicy", make_vec_env("Pendulum-v1", n_envs=1, seed=0), n_steps=64, seed=0)
    airl = AIRLCallback(pendulum_demos, disc_lr=5e-4, disc_weight_decay=0.01)
    airl.init_callback(model)
    assert airl.trainer is not None
    group = airl.trainer.optimizer.param_groups[0]
    assert (group["lr"], group["weight_decay"]) == (5e-4, 0.01)


def test_gail_baseline_trains_and_refuses_to_save_a_reward(
    pendulum_demos: Demonstrations, tmp_path: Any
) -> None:
    model = TRPO("MlpPolicy", make_vec_env("Pendulum-v1", n_envs=1, seed=0), n_steps=64, seed=0)
    gail = AIRLCallback(pendulum_demos, discriminator="gail", seed=0, disc_batch_size=16)
    probe = learn(model, gail, rollouts=2)
    assert isinstance(gail.reward_net, GAILNet)
    assert [m.out_features for m in gail.reward_net.d_net if hasattr(m, "out_features")] == [
        32,
        32,
        1,
    ]
    assert np.isfinite(probe.snapshots[-1]["logged"]["airl/disc_loss"])
    with pytest.raises(AIRLError, match="not a reward that transfers"):
        gail.save_reward(tmp_path / "gail.airl")
    state = gail.state_dict()
    resumed = AIRLCallback(pendulum_demos, discriminator="gail")
    resumed.load_checkpoint(gail.save_checkpoint(tmp_path / "gail.ckpt"))
    resumed.init_callback(model)
    assert isinstance(resumed.reward_net, GAILNet)
    assert state["config"]["kind"] == "gail"


def test_reward_is_saved_when_training_ends(pendulum_demos: Demonstrations, tmp_path: Any) -> None:
    model = TRPO("MlpPolicy", make_vec_env("Pendulum-v1", n_envs=1, seed=0), n_steps=64, seed=0)
    path = tmp_path / "end.airl"
    learn(model, AIRLCallback(pendulum_demos, seed=0, save_reward_path=path))
    assert load_reward(path).metadata["extra"]["rounds"] == 1


def test_the_defaults_are_the_measured_ones() -> None:
    import inspect

    params = inspect.signature(AIRLCallback.__init__).parameters
    chosen = {  # each chosen by a measurement in docs/results.md; the docstring gives its number
        "replay_iterations": 20,
        "entropy_weight": 0.1,
        "disc_sample_ratio": 4.0,
        "disc_batch_size": 256,
        "disc_lr": 1e-3,
        "disc_grad_penalty": 1e-3,
        "policy_reward": "g",
        "log_pi": "sampled",
        "absorbing": True,
        "absorbing_weight": "horizon",
        "absorbing_log_pi": "auto",
        "absorbing_lr_scale": "auto",
        "verbose": 0,
    }
    assert {name: params[name].default for name in chosen} == chosen


def test_construction_options_reach_the_callback(
    pendulum_demos: Demonstrations, tmp_path: Any
) -> None:
    path = pendulum_demos.save(tmp_path / "demos.npz")
    airl = AIRLCallback(path, seed=3, verbose=1, entropy_weight=0.0, replay_current_share=0.0)
    assert airl.demonstrations.n_transitions == pendulum_demos.n_transitions  # loaded from disk
    assert (airl.seed, airl.verbose, airl.entropy_weight) == (3, 1, 0.0)
    assert AIRLCallback(pendulum_demos, replay_current_share=0.5).replay_current_share == 0.5
    every = AIRLCallback(pendulum_demos, save_reward_every=1, save_reward_path=tmp_path / "r")
    assert every.save_reward_every == 1
    for bad in (0, 1.5, True):
        with pytest.raises(ValueError) as caught:
            AIRLCallback(pendulum_demos, save_reward_every=bad, save_reward_path=tmp_path / "r")
        assert str(caught.value) == (
            f"save_reward_every must be a whole number ≥ 1, got {bad!r}; it counts rounds "
            "(rollouts)"
        )
    with pytest.raises(ValueError, match=r"save_reward_every=2 needs a save_reward_path"):
        AIRLCallback(pendulum_demos, save_reward_every=2)


@pytest.mark.parametrize(
    ("option", "choices"),
    [
        ("policy_reward", '"f" or "g"'),
        ("discriminator", '"airl" or "gail"'),
        ("absorbing_weight", '"episode" or "horizon"'),
        ("absorbing_log_pi", '"auto" or "zero" or "mean"'),
        ("log_pi", '"clipped" or "sampled"'),
    ],
)
def test_a_bad_choice_is_named_with_its_choices(
    pendulum_demos: Demonstrations, option: str, choices: str
) -> None:
    with pytest.raises(ValueError) as caught:
        AIRLCallback(pendulum_demos, **{option: "nope"})  # type: ignore[arg-type]
    assert str(caught.value) == f"{option} must be {choices}, got 'nope'"


def test_a_checkpoint_for_other_spaces_is_refused_by_name(
    pendulum_demos: Demonstrations, cartpole_demos: Demonstrations
) -> None:
    cartpole = AIRLCallback(cartpole_demos, seed=0)
    cartpole.init_callback(PPO("MlpPolicy", make_vec_env("CartPole-v1", seed=0), n_steps=64))
    pendulum = AIRLCallback(pendulum_demos, seed=0)
    pendulum.load_state_dict(cartpole.state_dict())
    model = TRPO("MlpPolicy", make_vec_env("Pendulum-v1", seed=0), n_steps=64, batch_size=64)
    with pytest.raises(ValueError) as caught:
        pendulum.init_callback(model)
    assert str(caught.value) == (
        "the checkpoint's reward model was built for 4-dimensional observations and "
        "2-dimensional actions, and this env has 3 and 1: resume it with the env it was "
        "trained on"
    )
    # (A callback already built meets another env's spaces in its demonstrations' check first.)


def test_a_checkpoint_with_other_absorbing_options_is_refused_by_name(
    pendulum_demos: Demonstrations,
) -> None:
    def trpo() -> TRPO:
        return TRPO("MlpPolicy", make_vec_env("Pendulum-v1", seed=0), n_steps=64, batch_size=64)

    old = AIRLCallback(pendulum_demos, seed=0, absorbing_log_pi="zero", absorbing_lr_scale=1.0)
    learn(trpo(), old)
    state = old.state_dict()
    assert state["absorbing_options"] == ["zero", 1.0] and old.n_rounds == 1
    legacy = {k: v for k, v in state.items() if k != "absorbing_options"}  # before session 24
    for saved, expected in (
        (state, "absorbing_log_pi='zero' and absorbing_lr_scale=1.0, and this callback has "
         "'mean' and 30.0: pass the checkpoint's to resume it"),
        (legacy, "absorbing_lr_scale 1, and this callback has 30.0: pass the checkpoint's"),
    ):  # fmt: skip
        fresh = AIRLCallback(pendulum_demos, seed=0)  # "auto" on a Box: "mean" and 30
        fresh.load_state_dict(saved)
        for _ in range(2):  # refused before anything is built, so a retry is refused too
            with pytest.raises(ValueError) as caught:
                fresh.init_callback(trpo())
            assert str(caught.value).startswith("the checkpoint was trained with " + expected)
            assert fresh.reward_net is None
    for saved in (state, legacy):  # the old run's options, passed: it resumes
        options = {"absorbing_log_pi": "zero", "absorbing_lr_scale": 1.0}
        same = resumed_callback(pendulum_demos, saved, trpo(), **options)
        assert same.n_rounds == 1
    # "auto" resolves by the checkpoint's network: a GAIL run resumes without options
    gail = AIRLCallback(pendulum_demos, seed=0, discriminator="gail")
    learn(trpo(), gail)
    again = resumed_callback(pendulum_demos, gail.state_dict(), trpo())  # discriminator "airl"
    assert isinstance(again.reward_net, GAILNet) and again.n_rounds == 1
    assert (again.absorbing_log_pi, again.absorbing_lr_scale) == ("zero", 1.0)


@pytest.mark.parametrize("absorbing", [True, False])
def test_the_horizon_warning_comes_at_set_up_only_without_absorbing_states(
    pendulum_demos: Demonstrations, absorbing: bool
) -> None:
    from airl_wrappers import Episode
    from airl_wrappers.errors import VariableHorizonWarning

    first, *rest = pendulum_demos.episodes
    cut = Episode(
        first.obs[:41], first.acts[:40], None if first.rewards is None else first.rewards[:40], True
    )
    ended = Demonstrations([cut, *rest])
    model = TRPO("MlpPolicy", make_vec_env("Pendulum-v1", seed=0), n_steps=64, batch_size=64)
    for demos, expected in ((ended, not absorbing), (pendulum_demos, False)):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            AIRLCallback(demos, seed=0, absorbing=absorbing).init_callback(model)
        warned = [w for w in caught if issubclass(w.category, VariableHorizonWarning)]
        assert len(warned) == int(expected)
