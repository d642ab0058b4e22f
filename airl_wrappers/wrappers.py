"""LearnedRewardWrapper: train any policy on a saved AIRL reward instead of the env's own."""

from __future__ import annotations

import os
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from airl_wrappers.errors import require_finite
from airl_wrappers.reward_file import LearnedReward, load_reward
from airl_wrappers.spaces import check_spaces_match

RewardSource = LearnedReward | str | os.PathLike[str]


def resolve_reward(reward: RewardSource) -> LearnedReward:
    """A loaded reward from a path or a `LearnedReward`."""
    return reward if isinstance(reward, LearnedReward) else load_reward(reward)


def checked_rewards(rewards: np.ndarray, obs: np.ndarray) -> np.ndarray:
    """``rewards``, or `NonFiniteError` naming the observation that gave a NaN or infinite one."""
    if not np.all(np.isfinite(rewards)):
        first = int(np.flatnonzero(~np.isfinite(np.asarray(rewards).reshape(-1)))[0])
        require_finite(
            rewards,
            f"the learned reward at observation {np.asarray(obs)[first].tolist()}",
            "Check the env's observations for NaN or huge values (the reward file itself is "
            "finite: it was checked when loaded).",
        )
    return rewards


def step_rewards(
    reward: LearnedReward,
    obs: np.ndarray,
    acts: np.ndarray | None,
    next_obs: np.ndarray | None,
    terminated: np.ndarray,
    shaped: bool,
) -> np.ndarray:
    """The wrappers' reward of a batch of steps: g(s[, a]), or with ``shaped`` f of Eq. (4),
    g + γ·h(s′) − h(s) with h(s′) zeroed at a true termination; plus the absorbing-state
    value at a true termination. ``next_obs`` is needed only when ``shaped``."""
    terminated = np.asarray(terminated, dtype=bool).reshape(-1)
    if shaped:
        assert next_obs is not None, "a shaped reward needs the next observations"
        values = reward.f(obs, acts, next_obs, terminated)
    else:
        values = reward.g(obs, acts)
    learned = np.asarray(values, dtype=np.float64).reshape(-1)
    if terminated.any():  # the absorbing value is a forward pass: only where it is paid
        learned = learned + np.where(terminated, reward.absorbing_value, 0.0)
    return checked_rewards(learned, obs)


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

    At a true termination (not a time limit) the step also earns the reward's absorbing-state
    value γ·r_abs / (1 − γ) (`LearnedReward.absorbing_value`, 0 if it has none): the return
    the absorbing state would have paid had the episode gone on in it. The environment's own
    reward stays available as ``info["env_reward"]``. Episode ends are unchanged. Apply it to
    the raw environment, below any observation normalisation.

    Args:
        env: the environment to train on, with the spaces the reward was learned on.
        reward: a reward file's path or a loaded `LearnedReward`.
        check_spaces: raise if the env's spaces are not the reward's.
        shaped: pay f = g(s) + γ·h(s′) − h(s) of Eq. (4) instead of g: g plus a
            potential-based shaping term, which leaves g's optimal policy unchanged under any
            dynamics (Ng et al., 1999) when the learner discounts by the reward's γ. On
            Pendulum it did not help a fresh TRPO (0.92 and 0.00 of the expert against g's
            0.93 and 0.07; docs/results.md, session 9), so the default stays g.
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        reward: RewardSource,
        check_spaces: bool = True,
        shaped: bool = False,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self,
            reward=reward if not isinstance(reward, LearnedReward) else "<LearnedReward>",
            check_spaces=check_spaces,
            shaped=shaped,
        )
        self.shaped = shaped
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
        obs_row, next_row = np.asarray(self._obs)[None], np.asarray(obs)[None]
        ended = np.array([terminated])
        learned = float(step_rewards(self.reward, obs_row, acts, next_row, ended, self.shaped)[0])
        self._obs = obs
        info["env_reward"] = env_reward
        return obs, learned, terminated, truncated, info
