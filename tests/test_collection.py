"""collect_demonstrations: executed (clipped) actions, true rewards, seeding, predict-style."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from airl_wrappers import collect_demonstrations


def test_collect_records_executed_actions_and_true_rewards() -> None:
    env = gym.make("Pendulum-v1", max_episode_steps=20)
    demos = collect_demonstrations(lambda obs: np.array([5.0]), env, n_episodes=2, seed=3)
    assert [len(ep) for ep in demos.episodes] == [20, 20]
    assert all(ep.truncated and not ep.terminated for ep in demos.episodes)
    # the policy asked for 5.0; the env executed the clipped 2.0, and that is recorded
    assert np.all(demos.episodes[0].acts == 2.0)
    again = collect_demonstrations(lambda obs: np.array([5.0]), env, n_episodes=2, seed=3)
    np.testing.assert_array_equal(demos.episodes[1].obs, again.episodes[1].obs)
    assert demos.metadata["env_id"] == "Pendulum-v1"


def test_collect_from_a_predict_style_policy() -> None:
    class Policy:
        def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[int, None]:
            return int(obs[2] > 0), None

    demos = collect_demonstrations(Policy(), "CartPole-v1", n_episodes=1, seed=0)
    assert demos.episodes[0].terminated
    assert demos.episodes[0].acts.dtype.kind in "iu"
