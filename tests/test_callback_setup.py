"""The callback's set-up: the absorbing rows' weights, computed by hand."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

from airl_wrappers import AIRLCallback, Demonstrations
from tests.conftest import resumed_callback
from tests.test_callback_options import pendulum_trpo


def cartpole_ppo() -> PPO:
    return PPO("MlpPolicy", make_vec_env("CartPole-v1", seed=0), n_steps=64, batch_size=64, seed=0)


def ready(demos: Demonstrations, model: Any = None, **options: object) -> AIRLCallback:
    """A callback set up (seed 0) on ``model``, by default a CartPole PPO."""
    airl = AIRLCallback(demos, seed=0, **options)  # type: ignore[arg-type]
    airl.init_callback(cartpole_ppo() if model is None else model)
    return airl


def pendulum_ready(demos: Demonstrations, **options: object) -> AIRLCallback:
    return ready(demos, pendulum_trpo(), **options)


def test_an_absorbing_row_weighs_the_horizon_its_episode_did_not_live(
    cartpole_demos: Demonstrations,
) -> None:
    airl = ready(cartpole_demos)
    assert airl.time_limit == 500  # CartPole-v1's TimeLimit
    weights = airl._absorbing_weights([10, 499, 500, 700])
    assert weights is not None and weights.dtype == np.float32
    assert weights.tolist() == [490.0, 1.0, 1.0, 1.0]  # max(T − length, 1)


def test_without_a_time_limit_the_horizon_is_the_discounts(cartpole_demos: Demonstrations) -> None:
    for gamma, horizon in ((0.99, 100), (0.9, 10)):
        airl = ready(cartpole_demos, gamma=gamma)
        airl.time_limit = None
        weights = airl._absorbing_weights([3, horizon - 1, horizon + 5])
        assert weights is not None
        assert weights.tolist() == [horizon - 3.0, 1.0, 1.0]  # 1 / (1 − γ) steps


def test_episode_weighting_leaves_every_absorbing_row_at_one(
    cartpole_demos: Demonstrations,
) -> None:
    assert ready(cartpole_demos, absorbing_weight="episode")._absorbing_weights([10, 20]) is None


def test_an_env_without_a_spec_has_no_time_limit(pendulum_demos: Demonstrations) -> None:
    from gymnasium.envs.classic_control import PendulumEnv
    from sb3_contrib import TRPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    env = DummyVecEnv([PendulumEnv])  # made directly, not by gym.make: spec is None
    model = TRPO("MlpPolicy", env, n_steps=64, batch_size=64, seed=0)
    assert ready(pendulum_demos, model).time_limit is None


def test_episode_ends_that_were_a_guess_are_resolved_against_the_time_limit(
    pendulum_demos: Demonstrations,
) -> None:
    from airl_wrappers import Episode

    # imitation's files: every end flagged terminal, unsure which were time limits.
    episodes = [Episode(ep.obs, ep.acts, ep.rewards, True, False) for ep in pendulum_demos.episodes]
    assert len(episodes[0]) == 200  # Pendulum-v1's limit
    short = episodes[1]
    episodes[1] = Episode(short.obs[:51], short.acts[:50], short.rewards[:50], True, False)
    unsure = Demonstrations(episodes, {"unsure_ends": list(range(len(episodes)))})
    airl = pendulum_ready(unsure)
    ends = [(ep.terminated, ep.truncated) for ep in airl.demonstrations.episodes]
    assert ends[0] == (False, True) and ends[1] == (True, False)
    assert airl.demonstrations.metadata["unsure_ends"] == [1]


def test_a_loaded_state_builds_the_reward_model_it_was_saved_with(
    cartpole_demos: Demonstrations,
) -> None:
    saved = ready(cartpole_demos, g_hidden=(8,), h_hidden=(4,))
    # the default widths, until the state is applied
    fresh = resumed_callback(cartpole_demos, saved.state_dict(), cartpole_ppo(), seed=0)
    assert fresh.reward_net is not None
    assert fresh.reward_net.config.g_hidden == (8,) and fresh.reward_net.config.h_hidden == (4,)


@pytest.mark.parametrize("absorbing", [True, False])
def test_gail_gets_a_state_action_net_of_its_own_width(
    pendulum_demos: Demonstrations, absorbing: bool
) -> None:
    config = pendulum_ready(
        pendulum_demos, discriminator="gail", g_hidden=(), absorbing=absorbing
    ).reward_net.config  # type: ignore[union-attr]
    assert (config.g_hidden, config.h_hidden, config.kind) == ((32, 32), (), "gail")
    assert config.state_only is False and config.absorbing is absorbing
    wide = pendulum_ready(pendulum_demos, discriminator="gail", g_hidden=(8,))
    assert wide.reward_net is not None and wide.reward_net.config.g_hidden == (8,)


def test_an_undiscounted_run_with_absorbing_states_is_refused_by_name(
    pendulum_demos: Demonstrations,
) -> None:
    with pytest.raises(ValueError) as caught:
        pendulum_ready(pendulum_demos, gamma=1.0)
    assert str(caught.value) == (
        "absorbing states need a discount below 1, and gamma is 1.0: pass "
        "AIRLCallback(gamma=0.99), or absorbing=False for an env that never terminates"
    )


@pytest.mark.parametrize("scaling", ["expert", "none", "bounds", "auto"])
def test_the_reward_model_starts_with_the_chosen_scaling(
    pendulum_demos: Demonstrations, scaling: str
) -> None:
    airl = pendulum_ready(pendulum_demos, obs_scaling=scaling)
    assert airl.reward_net is not None
    obs = np.concatenate([ep.obs for ep in pendulum_demos.episodes]).astype(np.float64)
    expected = {
        "expert": (obs.mean(0), obs.std(0)),
        "none": (np.zeros(3), np.ones(3)),
        "bounds": (np.zeros(3), np.array([1.0, 1.0, 8.0])),  # Pendulum's box: ±1, ±1, ±8
        "auto": (np.zeros(3), np.array([1.0, 1.0, 8.0])),  # every dimension is bounded
    }[scaling]
    assert (airl.obs_moments is None) is (scaling != "running")  # "auto" has nothing to run
    np.testing.assert_allclose(airl.reward_net.obs_mean.numpy(), expected[0], rtol=1e-5)
    np.testing.assert_allclose(airl.reward_net.obs_std.numpy(), expected[1], rtol=1e-5)


def test_the_trainer_gets_the_callbacks_discriminator_settings(
    pendulum_demos: Demonstrations,
) -> None:
    airl = pendulum_ready(pendulum_demos, disc_grad_penalty=0.25)
    assert airl.trainer is not None and airl.trainer.grad_penalty == 0.25
    assert airl.trainer.generator is airl.generator


def test_the_sampling_seed_is_the_callbacks_or_drawn_over_31_bits(
    pendulum_demos: Demonstrations,
) -> None:
    import torch
    from sb3_contrib import TRPO

    torch.manual_seed(123)  # the global stream must not decide a given seed
    assert pendulum_ready(pendulum_demos).generator.initial_seed() == 0
    drawn = []
    for i in range(24):
        airl = AIRLCallback(pendulum_demos)  # no seed: one drawn from the global stream
        torch.manual_seed(i)
        airl.init_callback(TRPO("MlpPolicy", "Pendulum-v1", n_steps=64, batch_size=64))
        drawn.append(airl.generator.initial_seed())
    assert all(0 <= s < 2**31 for s in drawn) and max(drawn) > 2**30 and len(set(drawn)) > 20


def test_a_checkpoint_carries_the_episode_clock_into_the_resumed_recorder(
    cartpole_demos: Demonstrations,
) -> None:
    from tests.test_callback import learn

    model = cartpole_ppo()
    airl = AIRLCallback(cartpole_demos, seed=0, disc_batch_size=16)
    learn(model, airl, rollouts=2)
    clock = airl.state_dict()["episode_clock"]
    assert clock["steps"] == 128  # two rollouts of 64 steps
    assert clock == airl.recorder.clock() and 0 < clock["episode_start"][0] <= 128
    # given before learn: applied at set-up
    resumed = resumed_callback(cartpole_demos, airl.state_dict(), model, seed=0)
    assert resumed.recorder.clock() == clock
    live = ready(cartpole_demos)  # and into a callback already set up
    live.load_state_dict(airl.state_dict())
    assert live.recorder.clock() == clock
