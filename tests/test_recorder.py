"""RolloutRecorder by hand: s and s′ across episode ends, termination vs truncation, lengths."""

from __future__ import annotations

import warnings
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

from airl_wrappers.recorder import RolloutRecorder


def step_locals(
    new_obs: list[float], dones: list[bool], infos: list[dict[str, Any]], t: int
) -> dict[str, Any]:
    n = len(dones)
    return {
        "new_obs": np.array(new_obs, np.float32).reshape(n, 1),
        "dones": np.array(dones),
        "infos": infos,
        "clipped_actions": np.full((n, 1), 0.1 * t, np.float32),
        "rewards": np.full(n, float(t), np.float32),
    }


def terminal(obs: float, truncated: bool = False) -> dict[str, Any]:
    return {"terminal_observation": np.array([obs], np.float32), "TimeLimit.truncated": truncated}


def test_two_envs_through_a_termination_and_a_truncation() -> None:
    # Observations count up per env (env 0: 0, 1, ...; env 1: 10, 11, ...); env 0 terminates
    # on step 1 (terminal obs 2, reset to 100), env 1 is truncated on step 2 (terminal obs
    # 13, reset to 200).
    rec = RolloutRecorder(4, 2, 1, (1,), None)
    rec.start(np.array([[0.0], [10.0]], np.float32))
    steps = [
        ([1.0, 11.0], [False, False], [{}, {}]),
        ([100.0, 12.0], [True, False], [terminal(2.0), {}]),
        ([101.0, 200.0], [False, True], [{}, terminal(13.0, truncated=True)]),
        ([102.0, 201.0], [False, False], [{}, {}]),
    ]
    flags = [rec.step(step_locals(*s, t=t)) for t, s in enumerate(steps)]
    assert flags == [False, True, False, False]
    np.testing.assert_array_equal(rec.obs[..., 0], [[0, 10], [1, 11], [100, 12], [101, 200]])
    np.testing.assert_array_equal(rec.next_obs[..., 0], [[1, 11], [2, 12], [101, 13], [102, 201]])
    np.testing.assert_array_equal(rec.terminated, [[0, 0], [1, 0], [0, 0], [0, 0]])
    assert rec.terminated_lengths == [2]
    np.testing.assert_allclose(rec.acts[:, 0, 0], [0.0, 0.1, 0.2, 0.3])
    np.testing.assert_array_equal(rec.env_rewards[:, 1], [0, 1, 2, 3])
    assert rec.t == 4


def test_episode_lengths_count_across_rollouts_and_flags_reset() -> None:
    rec = RolloutRecorder(2, 1, 1, (1,), None)
    rec.start(np.zeros((1, 1), np.float32))
    rec.step(step_locals([1.0], [False], [{}], 0))
    assert rec.step(step_locals([50.0], [True], [terminal(2.0)], 1))  # a 2-step episode
    rec.start(np.array([[50.0]], np.float32))
    assert rec.terminated.sum() == 0 and rec.terminated_lengths == []
    rec.step(step_locals([51.0], [False], [{}], 0))
    rec.step(step_locals([52.0], [False], [{}], 1))
    rec.start(np.array([[52.0]], np.float32))
    rec.step(step_locals([53.0], [False], [{}], 0))
    assert rec.step(step_locals([60.0], [True], [terminal(54.0)], 1))
    assert rec.terminated_lengths == [4]  # 50 -> 54 spans two rollouts
    np.testing.assert_array_equal(rec.obs[:, 0, 0], [52, 53])
    np.testing.assert_array_equal(rec.next_obs[:, 0, 0], [53, 54])


def test_dict_observations_are_refused() -> None:
    rec = RolloutRecorder(2, 1, 1, (1,), None)
    with pytest.raises(TypeError, match="^AIRLCallback does not support dict observations$"):
        rec.start({"x": np.zeros((1, 1))})


def test_vector_observations_keep_their_terminal_observation_whole() -> None:
    # obs_dim 3 and two envs: env 1 ends on step 0 with terminal obs (7, 8, 9) and resets to
    # (-1, -2, -3); every other row is its env's running count.
    rec = RolloutRecorder(2, 2, 3, (1,), None)
    rec.start(np.array([[0, 1, 2], [10, 11, 12]], np.float32))
    ends = [{}, {"terminal_observation": np.array([7, 8, 9], np.float32)}]
    first = step_locals([0.0, 0.0], [False, True], ends, 0) | {
        "new_obs": np.array([[3, 4, 5], [-1, -2, -3]], np.float32)
    }
    assert rec.step(first)  # no TimeLimit.truncated in its info: a true termination
    second = step_locals([0.0, 0.0], [False, False], [{}, {}], 1) | {
        "new_obs": np.array([[6, 7, 8], [-4, -5, -6]], np.float32)
    }
    assert not rec.step(second)
    np.testing.assert_array_equal(rec.obs, [[[0, 1, 2], [10, 11, 12]], [[3, 4, 5], [-1, -2, -3]]])
    np.testing.assert_array_equal(rec.next_obs, [[[3, 4, 5], [7, 8, 9]], [[6, 7, 8], [-4, -5, -6]]])
    np.testing.assert_array_equal(rec.terminated, [[0, 1], [0, 0]])
    assert rec.terminated_lengths == [1]


class FakeVecNormalize:
    """What the recorder uses of VecNormalize: buffers hold obs / 10, the env emitted obs."""

    norm_obs = True
    clip_obs = 10.0  # VecNormalize's default

    def __init__(self) -> None:
        self.raw = np.zeros((1, 1), np.float64)

    def get_original_obs(self) -> np.ndarray:
        return self.raw

    def unnormalize_obs(self, obs: np.ndarray) -> np.ndarray:
        return obs * 10.0


def test_under_vec_normalize_it_records_the_original_observations() -> None:
    norm = FakeVecNormalize()
    rec = RolloutRecorder(2, 1, 1, (1,), norm)  # type: ignore[arg-type]
    norm.raw = np.array([[1.0]])
    rec.start(np.array([[0.1]], np.float32))  # the algorithm's normalised _last_obs
    norm.raw = np.array([[2.0]])
    rec.step(step_locals([0.2], [False], [{}], 0))
    norm.raw = np.array([[7.0]])  # the reset observation; the terminal one arrives normalised
    rec.step(step_locals([0.7], [True], [terminal(0.3)], 1))
    np.testing.assert_allclose(rec.obs[:, 0, 0], [1.0, 2.0])
    np.testing.assert_allclose(rec.next_obs[:, 0, 0], [2.0, 3.0])
    for name in ("obs", "next_obs", "acts", "env_rewards", "terminated"):
        assert getattr(rec, name).dtype == np.float32, name


def test_matrix_observations_are_recorded_flat() -> None:
    # A (2, 2) Box observation is recorded as 4 numbers, row-major, the start, each step and
    # the terminal observation alike.
    rec = RolloutRecorder(1, 1, 4, (1,), None)
    rec.start(np.arange(4, dtype=np.float32).reshape(1, 2, 2))
    end = {"terminal_observation": np.array([[5, 6], [7, 8]], np.float32)}
    step = step_locals([0.0], [True], [end], 0) | {"new_obs": np.full((1, 2, 2), 9, np.float32)}
    assert rec.step(step)
    np.testing.assert_array_equal(rec.obs, [[[0, 1, 2, 3]]])
    np.testing.assert_array_equal(rec.next_obs, [[[5, 6, 7, 8]]])
    np.testing.assert_array_equal(rec.returned, [[[9, 9, 9, 9]]])


def test_a_terminal_observation_clipped_by_vec_normalize_is_warned_about() -> None:
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    real = VecNormalize(make_vec_env("Pendulum-v1", seed=0))
    assert {"norm_obs", "clip_obs"} <= vars(real).keys()  # what the fake stands in for
    norm = FakeVecNormalize()
    norm.clip_obs = 0.5
    rec = RolloutRecorder(3, 1, 1, (1,), norm)  # type: ignore[arg-type]
    rec.start(np.array([[0.1]], np.float32))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rec.step(step_locals([0.2], [True], [terminal(0.3)], 0))  # inside the bound: silent
    with pytest.warns(UserWarning, match=r"clipped a terminal observation to its clip_obs=0\.5"):
        rec.step(step_locals([0.2], [True], [terminal(-0.5)], 1))
    np.testing.assert_allclose(rec.next_obs[:2, 0, 0], [3.0, -5.0])  # what it can: obs × 10


def test_the_episode_clock_survives_a_checkpoint_and_restarts_at_a_reset() -> None:
    # At the checkpoint (step 100) env 0's episode began at step 40 and env 1's at 90. The
    # resumed run restored env 0 as it was but reset env 1 (SB3's _last_episode_starts), so
    # 5 steps on their terminations end episodes of 65 and 5 steps.
    rec = RolloutRecorder(5, 2, 1, (1,), None)
    rec.set_clock({"steps": 100, "episode_start": [40, 90]})
    rec.start(np.zeros((2, 1), np.float32), episode_starts=np.array([False, True]))
    assert rec.clock() == {"steps": 100, "episode_start": [40, 100]}
    for t in range(4):
        rec.step(step_locals([0.0, 0.0], [False, False], [{}, {}], t))
    rec.step(step_locals([0.0, 0.0], [True, True], [terminal(1.0), terminal(1.0)], 4))
    assert rec.terminated_lengths == [65, 5]
    assert rec.clock() == {"steps": 105, "episode_start": [105, 105]}
    other = RolloutRecorder(5, 3, 1, (1,), None)  # another number of envs: only the steps
    other.set_clock(rec.clock())
    assert other.clock() == {"steps": 105, "episode_start": [0, 0, 0]}


class Counter(gym.Env[np.ndarray, np.ndarray]):
    """Observes its own step count, unbounded, ends at step 5 (a truncation)."""

    observation_space = gym.spaces.Box(-np.inf, np.inf, (1,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, *, seed: int | None = None, options: Any = None) -> Any:
        super().reset(seed=seed)
        self.t = 0
        return np.zeros(1, np.float32), {}

    def step(self, action: np.ndarray) -> Any:
        self.t += 1
        return np.array([self.t], np.float32), 0.0, False, self.t == 5, {}


def test_under_vec_normalize_the_terminal_observation_is_the_envs_own() -> None:
    # VecNormalize(clip_obs=0.5) clips every count beyond half a σ, and so the terminal
    # observation 5 it hands on; the callback keeps the env's own beneath it.
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from airl_wrappers import AIRLCallback, Demonstrations, Episode
    from airl_wrappers.recorder import RawTerminalObservations

    counts = np.arange(6, dtype=np.float32).reshape(6, 1)
    episode = Episode(counts, np.zeros((5, 1), np.float32), np.zeros(5), False, True)
    demos = Demonstrations([episode] * 4, {"env_id": "Counter"})
    env = VecNormalize(DummyVecEnv([Counter]), norm_reward=False, clip_obs=0.5)
    model = PPO("MlpPolicy", env, n_steps=16, batch_size=16, seed=0)
    airl = AIRLCallback(demos, seed=0, disc_batch_size=8)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        model.learn(16, callback=airl)
    ends = np.flatnonzero(np.arange(16) % 5 == 4)  # steps 4, 9, 14 end an episode
    np.testing.assert_array_equal(airl.recorder.next_obs[ends, 0, 0], [5.0, 5.0, 5.0])
    np.testing.assert_array_equal(airl.recorder.obs[ends, 0, 0], [4.0, 4.0, 4.0])
    model.learn(16, callback=airl, reset_num_timesteps=False)  # set up again: wrapped once
    assert isinstance(env.venv, RawTerminalObservations)
    assert not isinstance(env.venv.venv, RawTerminalObservations)
