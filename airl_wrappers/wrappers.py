"""LearnedRewardWrapper: train any policy on a saved AIRL reward instead of the env's own."""

from __future__ import annotations

import os
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from airl_wrappers.reward_file import LearnedReward, load_reward
from airl_wrappers.spaces import check_spaces_match

RewardSource = LearnedReward | str | os.PathLike[str]


def resolve_reward(reward: RewardSource) -> LearnedReward:
    """A loaded reward from a path or a `LearnedReward`."""
    return reward if isinstance(reward, LearnedReward) else load_reward(reward)


def check_reward_fits(reward: LearnedReward, observation_space: Any, action_space: Any) -> None:
    """Raise `SpaceMismatchError` if the env's spaces are not the reward's."""
    check_spaces_match(
        "this reward does not fit the environment",
        (reward.observation_space, reward.action_space),
        (observation_space, action_space),
        "Wrap an environment with the spaces the reward was learned on, or pass "
        "check_spaces=False if the difference (e.g. action bounds) is intended.",
    )


class LearnedRewardWrapper(gym.Wrapper[Any, Any, Any, Any], gym.utils.RecordConstructorArgs):
    """Replace the reward by the learned g(s_t) (or g(s_t, a_t)) of the state acted in.

    The environment's own reward stays available as ``info["env_reward"]``. Episode ends are
    unchanged. Apply it to the raw environment, below any observation normalisation.
    """

    def __init__(
        self, env: gym.Env[Any, Any], reward: RewardSource, check_spaces: bool = True
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self,
            reward=reward if not isinstance(reward, LearnedReward) else "<LearnedReward>",
            check_spaces=check_spaces,
        )
        gym.Wrapper.__init__(self, env)
        self.reward = resolve_reward(reward)
        if check_spaces:
            check_reward_fits(self.reward, env.observation_space, env.action_space)
        self._obs: Any = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        self._obs = obs
        return obs, info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        if self._obs is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        obs, env_reward, terminated, truncated, info = self.env.step(action)
        acts = None if self.reward.state_only else np.asarray(action)[None]
        learned = float(self.reward.g(np.asarray(self._obs)[None], acts)[0])
        self._obs = obs
        info["env_reward"] = env_reward
        return obs, learned, terminated, truncated, info
