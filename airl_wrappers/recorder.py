"""What SB3's rollout buffer lacks, recorded step by step during a rollout."""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecNormalize


class RolloutRecorder:
    """Original observations s and s', terminated vs truncated, executed actions, env rewards.

    At an episode end s' is the terminal observation (the VecEnv already returned the reset
    one); only a true termination, not a time limit, sets ``terminated``. The env reward is
    copied before SB3 adds γ·V(terminal obs) to truncated steps in place, so the difference
    with the buffer's reward is exactly that bootstrap term.
    """

    def __init__(
        self,
        n_steps: int,
        n_envs: int,
        obs_dim: int,
        act_shape: tuple[int, ...],
        vec_normalize: VecNormalize | None,
    ) -> None:
        self.vec_normalize = vec_normalize
        self.obs = np.zeros((n_steps, n_envs, obs_dim), np.float32)
        self.next_obs = np.zeros((n_steps, n_envs, obs_dim), np.float32)
        self.terminated = np.zeros((n_steps, n_envs), np.float32)
        self.acts = np.zeros((n_steps, n_envs, *act_shape), np.float32)
        self.env_rewards = np.zeros((n_steps, n_envs), np.float32)
        # Steps of each env's current episode, across rollouts, and at each termination the
        # length of the episode it ended (for absorbing states' weights).
        self.episode_steps = np.zeros(n_envs, np.int64)
        self.terminated_lengths: list[int] = []
        self.t = 0
        self._current = np.zeros((n_envs, obs_dim), np.float32)

    def original(self, obs: np.ndarray) -> np.ndarray:
        """Observations as the environment emitted them (before VecNormalize)."""
        raw = obs if self.vec_normalize is None else self.vec_normalize.unnormalize_obs(obs)
        return np.asarray(raw, np.float32).reshape(len(obs), -1)

    def start(self, last_obs: Any) -> None:
        """Begin a rollout from the algorithm's ``_last_obs``."""
        self.t = 0
        self.terminated_lengths = []
        raw = last_obs if self.vec_normalize is None else self.vec_normalize.get_original_obs()
        if not isinstance(raw, np.ndarray):
            raise TypeError("AIRLCallback does not support dict observations")
        self._current = np.asarray(raw, np.float32).reshape(len(self._current), -1).copy()

    def step(self, locals_: dict[str, Any]) -> bool:
        """Record one VecEnv step from SB3's ``locals``; True if an episode truly terminated."""
        t, infos, dones = self.t, locals_["infos"], locals_["dones"]
        if self.vec_normalize is not None:
            new_obs = np.asarray(self.vec_normalize.get_original_obs(), np.float32)
        else:
            new_obs = np.asarray(locals_["new_obs"], np.float32)
        new_obs = new_obs.reshape(len(dones), -1)
        self.obs[t] = self._current
        self.next_obs[t] = new_obs
        self.terminated[t] = 0.0
        self.episode_steps += 1
        for i in np.flatnonzero(dones):
            self.next_obs[t, i] = self.original(infos[i]["terminal_observation"][None])[0]
            if not infos[i].get("TimeLimit.truncated", False):
                self.terminated[t, i] = 1.0
                self.terminated_lengths.append(int(self.episode_steps[i]))
            self.episode_steps[i] = 0
        self.acts[t] = locals_["clipped_actions"]
        self.env_rewards[t] = locals_["rewards"]
        self._current = new_obs
        self.t += 1
        return bool(self.terminated[t].any())
