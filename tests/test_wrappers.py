"""LearnedRewardWrapper and its VecEnv twin: g of the state acted in, env reward in info."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from airl_wrappers import (
    LearnedRewardVecEnvWrapper,
    LearnedRewardWrapper,
    SpaceMismatchError,
    load_reward,
)
from airl_wrappers.reward_file import save_reward_file
from airl_wrappers.reward_net import RewardNet, RewardNetConfig
from airl_wrappers.wrappers import step_rewards


def reward_file(path: Path, env_id: str, state_only: bool = True) -> Path:
    env = gym.make(env_id)
    torch.manual_seed(0)
    obs_dim = int(np.prod(env.observation_space.shape))
    act_dim = int(getattr(env.action_space, "n", 0) or np.prod(env.action_space.shape))
    net = RewardNet(RewardNetConfig(obs_dim, act_dim, state_only=state_only))
    return save_reward_file(path, net, env.observation_space, env.action_space)


@pytest.fixture(scope="module")
def pendulum_reward(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return reward_file(tmp_path_factory.mktemp("r") / "pendulum.airl", "Pendulum-v1")


def test_reward_is_g_of_the_state_acted_in(pendulum_reward: Path) -> None:
    env = LearnedRewardWrapper(gym.make("Pendulum-v1"), pendulum_reward)
    reward = load_reward(pendulum_reward)
    raw = gym.make("Pendulum-v1")
    obs, _ = env.reset(seed=4)
    raw_obs, _ = raw.reset(seed=4)
    for _ in range(5):
        action = np.array([0.7], np.float32)
        new_obs, r, terminated, truncated, info = env.step(action)
        _, raw_r, _, _, _ = raw.step(action)
        assert r == pytest.approx(float(reward.g(obs)))
        assert info["env_reward"] == pytest.approx(raw_r)
        obs = new_obs


def test_state_action_reward_sees_the_action(tmp_path: Path) -> None:
    path = reward_file(tmp_path / "cp.airl", "CartPole-v1", state_only=False)
    env = LearnedRewardWrapper(gym.make("CartPole-v1"), path)
    reward = load_reward(path)
    obs, _ = env.reset(seed=0)
    _, r, *_ = env.step(1)
    assert r == pytest.approx(float(reward.g(obs, np.array(1))))
    assert reward.g(obs, np.array(0)) != reward.g(obs, np.array(1))


def test_space_mismatch_is_a_clear_error(pendulum_reward: Path) -> None:
    with pytest.raises(SpaceMismatchError, match="observation space differs.*shape"):
        LearnedRewardWrapper(gym.make("CartPole-v1"), pendulum_reward)
    with pytest.raises(SpaceMismatchError, match="action space differs"):
        LearnedRewardWrapper(
            gym.wrappers.RescaleAction(gym.make("Pendulum-v1"), -1.0, 1.0), pendulum_reward
        )


def test_passes_check_env_and_works_in_make_vec_env(pendulum_reward: Path) -> None:
    check_env(
        LearnedRewardWrapper(gym.make("Pendulum-v1"), pendulum_reward), skip_render_check=True
    )
    venv = make_vec_env(
        "Pendulum-v1",
        n_envs=2,
        seed=0,
        wrapper_class=LearnedRewardWrapper,
        wrapper_kwargs={"reward": str(pendulum_reward)},
    )
    venv.reset()
    _, rewards, _, infos = venv.step(np.zeros((2, 1), np.float32))
    assert rewards.shape == (2,) and all("env_reward" in i for i in infos)


@pytest.mark.parametrize(("shaped", "state_only"), [(False, True), (True, True), (False, False)])
def test_vec_wrapper_matches_per_env_wrapper(
    tmp_path: Path, pendulum_reward: Path, shaped: bool, state_only: bool
) -> None:
    if not state_only:  # g(s, a): the batched wrapper must pass each env's action on
        pendulum_reward = reward_file(tmp_path / "sa.airl", "Pendulum-v1", state_only=False)

    def fns(wrapped: bool) -> list:  # type: ignore[type-arg]
        def make(i: int):  # type: ignore[no-untyped-def]
            def thunk() -> gym.Env:  # type: ignore[type-arg]
                env = gym.make("Pendulum-v1", max_episode_steps=7)
                return LearnedRewardWrapper(env, pendulum_reward, shaped=shaped) if wrapped else env

            return thunk

        return [make(i) for i in range(3)]

    # At the auto-reset the batched wrapper must take h(s') of the terminal observation, which
    # the per-env wrapper sees directly.
    single = DummyVecEnv(fns(True))
    batched = LearnedRewardVecEnvWrapper(DummyVecEnv(fns(False)), pendulum_reward, shaped=shaped)
    single.seed(5)
    batched.seed(5)
    single.reset()
    batched.reset()
    rng = np.random.default_rng(0)
    for _ in range(12):  # crosses an auto-reset at step 7
        action = rng.uniform(-2, 2, size=(3, 1)).astype(np.float32)
        _, r1, d1, i1 = single.step(action)
        _, r2, d2, i2 = batched.step(action)
        np.testing.assert_allclose(r1, r2, rtol=1e-6)
        np.testing.assert_array_equal(d1, d2)
        assert [i["env_reward"] for i in i1] == pytest.approx([i["env_reward"] for i in i2])


def test_vec_wrapper_checks_the_spaces_unless_told_not_to(pendulum_reward: Path) -> None:
    with pytest.raises(SpaceMismatchError, match="observation space differs"):
        LearnedRewardVecEnvWrapper(DummyVecEnv([lambda: gym.make("CartPole-v1")]), pendulum_reward)
    venv = DummyVecEnv([lambda: gym.make("CartPole-v1")])
    LearnedRewardVecEnvWrapper(venv, pendulum_reward, check_spaces=False)  # the user's call


def test_vec_wrapper_refuses_vecnormalize(pendulum_reward: Path) -> None:
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]))
    with pytest.raises(ValueError, match="original observations"):
        LearnedRewardVecEnvWrapper(venv, pendulum_reward)


def test_step_before_reset_is_refused(pendulum_reward: Path) -> None:
    env = LearnedRewardWrapper(gym.make("Pendulum-v1"), pendulum_reward)
    with pytest.raises(gym.error.ResetNeeded):
        env.step(np.zeros(1, np.float32))


def absorbing_reward_file(path: Path, r_abs: float) -> Path:
    """A CartPole reward with g = 1 everywhere, γ = 0.9 and an absorbing reward ``r_abs``."""
    env = gym.make("CartPole-v1")
    net = RewardNet(RewardNetConfig(4, 2, state_only=True, gamma=0.9, absorbing=True))
    with torch.no_grad():
        for p in net.parameters():
            p.zero_()
        net.g_net[-1].bias.fill_(1.0)  # type: ignore[union-attr]
        assert net.absorbing_logit is not None
        net.absorbing_logit.fill_(r_abs)
    return save_reward_file(path, net, env.observation_space, env.action_space)


def test_a_true_termination_earns_the_absorbing_tail_and_a_time_limit_does_not(
    tmp_path: Path,
) -> None:
    path = absorbing_reward_file(tmp_path / "abs.airl", -2.0)
    assert load_reward(path).absorbing_value == pytest.approx(-18.0)  # 0.9·(−2) / 0.1
    for limit in (500, 5):  # CartPole falls under a constant push; or the 5-step limit ends it
        env = LearnedRewardWrapper(gym.make("CartPole-v1", max_episode_steps=limit), path)
        env.reset(seed=0)
        rewards, terminated, truncated = [], False, False
        while not (terminated or truncated):
            _, r, terminated, truncated, _ = env.step(1)
            rewards.append(r)
        assert terminated == (limit == 500) and truncated == (limit == 5)
        expected_last = 1.0 - 18.0 if terminated else 1.0
        assert rewards[-1] == pytest.approx(expected_last)
        assert rewards[:-1] == pytest.approx([1.0] * (len(rewards) - 1))
        venv = LearnedRewardVecEnvWrapper(
            DummyVecEnv([lambda n=limit: gym.make("CartPole-v1", max_episode_steps=n)]), path
        )
        venv.seed(0)
        venv.reset()
        vec_rewards = []
        for _ in range(len(rewards)):
            _, r_vec, _, _ = venv.step(np.array([1]))
            vec_rewards.append(float(r_vec[0]))
        assert vec_rewards == pytest.approx(rewards)


def shaped_reward_file(path: Path) -> Path:
    """CartPole: g = 1, h(s) = 2·θ + 0.5 (θ the pole angle), γ = 0.9, r_abs = −2."""
    env = gym.make("CartPole-v1")
    config = RewardNetConfig(4, 2, state_only=True, gamma=0.9, h_hidden=(), absorbing=True)
    net = RewardNet(config)
    with torch.no_grad():
        for p in net.parameters():
            p.zero_()
        net.g_net[-1].bias.fill_(1.0)  # type: ignore[union-attr]
        net.h_net[-1].weight[0, 2] = 2.0  # type: ignore[index]
        net.h_net[-1].bias.fill_(0.5)  # type: ignore[union-attr]
        assert net.absorbing_logit is not None
        net.absorbing_logit.fill_(-2.0)
    return save_reward_file(path, net, env.observation_space, env.action_space)


def test_shaped_reward_is_f_with_h_zeroed_only_at_a_true_termination(tmp_path: Path) -> None:
    path = shaped_reward_file(tmp_path / "shaped.airl")
    for limit in (500, 5):  # falls under a constant push (terminates), or truncated at 5
        env = LearnedRewardWrapper(
            gym.make("CartPole-v1", max_episode_steps=limit), path, shaped=True
        )
        obs, _ = env.reset(seed=0)
        rewards, expected, terminated, truncated = [], [], False, False
        while not (terminated or truncated):
            next_obs, r, terminated, truncated, _ = env.step(1)
            h, h_next = 2.0 * obs[2] + 0.5, 2.0 * next_obs[2] + 0.5
            tail = -18.0 if terminated else 0.0  # 0.9·(−2) / (1 − 0.9)
            expected.append(1.0 + (0.0 if terminated else 0.9 * h_next) - h + tail)
            rewards.append(r)
            obs = next_obs
        assert terminated == (limit == 500) and truncated == (limit == 5)
        assert rewards == pytest.approx(expected, abs=1e-5)
        # Unshaped, the same steps pay g = 1 (and the tail at the termination) only.
        plain = LearnedRewardWrapper(gym.make("CartPole-v1", max_episode_steps=limit), path)
        plain.reset(seed=0)
        first = plain.step(1)[1]
        assert first == pytest.approx(1.0) and rewards[0] != pytest.approx(1.0)


def test_step_rewards_pay_the_tail_on_terminated_rows_only_and_shaping_sees_the_actions(
    tmp_path: Path,
) -> None:
    # Two rows, the second truly terminated: g = 1 on both, the tail −18 on the second only.
    reward = load_reward(absorbing_reward_file(tmp_path / "abs.airl", -2.0))
    obs = np.zeros((2, 4), np.float32)
    paid = step_rewards(reward, obs, None, None, np.array([False, True]), shaped=False)
    np.testing.assert_allclose(paid, [1.0, 1.0 - 18.0], rtol=1e-6)
    # A state-action reward, shaped: f(s, a, s') of the actions given, by the reward's own f.
    sa = load_reward(reward_file(tmp_path / "sa.airl", "CartPole-v1", state_only=False))
    rng = np.random.default_rng(0)
    obs, next_obs = rng.normal(size=(2, 2, 4)).astype(np.float32)
    acts, ended = np.array([0, 1]), np.array([False, False])
    expected = sa.f(obs, acts, next_obs, ended)
    shaped = step_rewards(sa, obs, acts, next_obs, ended, shaped=True)
    np.testing.assert_allclose(shaped, expected, rtol=1e-6)
    assert not np.allclose(expected, sa.f(obs, 1 - acts, next_obs, ended))  # the actions matter


# --- what the mutation run found untested (docs/mutation.md, session 12) -------------------
def test_a_loaded_reward_is_used_as_it_is_and_recorded_by_name(pendulum_reward: Path) -> None:
    reward = load_reward(pendulum_reward)
    env = LearnedRewardWrapper(gym.make("Pendulum-v1"), reward)
    assert env.reward is reward
    assert env._saved_kwargs == {"reward": "<LearnedReward>", "check_spaces": True, "shaped": False}
    by_path = LearnedRewardWrapper(gym.make("Pendulum-v1"), pendulum_reward, shaped=True)
    assert by_path._saved_kwargs["reward"] == pendulum_reward and by_path._saved_kwargs["shaped"]


def test_reset_hands_seed_and_options_to_the_env(pendulum_reward: Path) -> None:
    seen: dict[str, object] = {}

    class Recording(gym.Wrapper):  # type: ignore[type-arg]
        def reset(self, **kwargs):  # type: ignore[no-untyped-def]
            seen.update(kwargs)
            return self.env.reset(seed=kwargs.get("seed"))

    env = LearnedRewardWrapper(Recording(gym.make("Pendulum-v1")), pendulum_reward)
    env.reset(seed=3, options={"x": 1})
    assert seen == {"seed": 3, "options": {"x": 1}}


def test_a_step_before_reset_says_so(pendulum_reward: Path) -> None:
    env = LearnedRewardWrapper(gym.make("Pendulum-v1"), pendulum_reward)
    with pytest.raises(gym.error.ResetNeeded) as error:
        env.step(np.zeros(1, np.float32))
    assert str(error.value) == "call reset() before step()"
    venv = LearnedRewardVecEnvWrapper(
        DummyVecEnv([lambda: gym.make("Pendulum-v1")]), pendulum_reward
    )
    venv.venv.reset()
    before = venv.venv.envs[0].unwrapped.state.copy()  # type: ignore[attr-defined]
    with pytest.raises(RuntimeError) as vec_error:
        venv.step(np.zeros((1, 1), np.float32))
    assert str(vec_error.value) == "call reset() before step()"
    # refused before the envs below stepped, not after
    np.testing.assert_array_equal(venv.venv.envs[0].unwrapped.state, before)  # type: ignore[attr-defined]


def test_a_reward_that_does_not_fit_names_the_problem_and_the_fix(pendulum_reward: Path) -> None:
    with pytest.raises(SpaceMismatchError) as error:
        LearnedRewardWrapper(gym.make("CartPole-v1"), pendulum_reward)
    text = str(error.value)
    assert text.startswith("this reward does not fit the environment")
    assert text.endswith(
        "Wrap an environment with the spaces the reward was learned on, or pass "
        "check_spaces=False if the difference (e.g. action bounds) is intended."
    )


def test_a_non_finite_reward_names_the_observation_and_the_fix() -> None:
    from airl_wrappers import NonFiniteError
    from airl_wrappers.wrappers import checked_rewards

    obs = np.array([[0.5, 1.0], [2.0, 3.0], [4.0, 5.0]])
    with pytest.raises(NonFiniteError) as error:
        checked_rewards(np.array([1.0, np.inf, np.nan]), obs)
    assert str(error.value) == (
        "the learned reward at observation [2.0, 3.0]: 2 of 3 values are NaN or infinite. "
        "Check the env's observations for NaN or huge values (the reward file itself is "
        "finite: it was checked when loaded)."
    )


def test_the_vec_wrapper_pays_g_by_default_as_float32(pendulum_reward: Path) -> None:
    reward = load_reward(pendulum_reward)
    venv = LearnedRewardVecEnvWrapper(make_vec_env("Pendulum-v1", n_envs=2, seed=0), reward)
    obs = venv.reset()
    _, rewards, _, _ = venv.step(np.zeros((2, 1), np.float32))
    assert rewards.dtype == np.float32
    np.testing.assert_allclose(rewards, reward.g(obs), rtol=1e-6)  # not f: unshaped by default


def test_the_vec_wrapper_refuses_vecnormalize_and_dict_observations_by_name(
    pendulum_reward: Path,
) -> None:
    with pytest.raises(ValueError) as error:
        LearnedRewardVecEnvWrapper(VecNormalize(make_vec_env("Pendulum-v1")), pendulum_reward)
    assert str(error.value) == (
        "LearnedRewardVecEnvWrapper got a VecNormalize: the reward needs original "
        "observations. Wrap the raw VecEnv first, then apply VecNormalize on top."
    )

    class DictObs(gym.ObservationWrapper):  # type: ignore[type-arg]
        def __init__(self, env: gym.Env) -> None:  # type: ignore[type-arg]
            super().__init__(env)
            self.observation_space = gym.spaces.Dict({"x": env.observation_space})

        def observation(self, obs):  # type: ignore[no-untyped-def]
            return {"x": obs}

    venv = DummyVecEnv([lambda: DictObs(gym.make("Pendulum-v1"))])
    wrapped = LearnedRewardVecEnvWrapper(venv, pendulum_reward, check_spaces=False)
    with pytest.raises(TypeError) as dict_error:
        wrapped.reset()
    assert str(dict_error.value) == (
        "LearnedRewardVecEnvWrapper got dict observations, which a learned reward does "
        "not take: flatten them first (gymnasium's FlattenObservation)."
    )


def test_without_a_terminal_observation_the_shaped_vec_reward_uses_the_returned_one(
    pendulum_reward: Path,
) -> None:
    # A VecEnv that is not SB3's may end an episode without info["terminal_observation"]:
    # s' is then the observation it returned, not a crash.
    class Ends(DummyVecEnv):
        def step_wait(self):  # type: ignore[no-untyped-def]
            obs, rewards, dones, infos = super().step_wait()
            return obs, rewards, np.ones_like(dones), [{} for _ in infos]

    reward = load_reward(pendulum_reward)
    venv = LearnedRewardVecEnvWrapper(Ends([lambda: gym.make("Pendulum-v1")]), reward, shaped=True)
    obs = venv.reset()
    next_obs, rewards, _, _ = venv.step(np.zeros((1, 1), np.float32))
    expected = reward.f(obs, None, next_obs, np.ones(1, bool)) + reward.absorbing_value
    np.testing.assert_allclose(rewards, expected, rtol=1e-6)
