"""LearnedRewardVecEnvWrapper: the learned reward for all envs of an SB3 VecEnv in one pass."""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecNormalize
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn

from airl_wrappers.wrappers import RewardSource, check_reward_fits, resolve_reward, step_rewards


class LearnedRewardVecEnvWrapper(VecEnvWrapper):
    """Batched `LearnedRewardWrapper`: rewards g(s_t[, a_t]) (plus the absorbing-state value
    at true terminations), env rewards in infos.

    Wrap the raw VecEnv and put any VecNormalize on top: the reward takes original
    observations. ``shaped`` pays f instead of g, as in `LearnedRewardWrapper`.
    """

    def __init__(
        self, venv: VecEnv, reward: RewardSource, check_spaces: bool = True, shaped: bool = False
    ) -> None:
        if isinstance(venv, VecNormalize):
            raise ValueError(
                "LearnedRewardVecEnvWrapper got a VecNormalize: the reward needs original "
                "observations. Wrap the raw VecEnv first, then apply VecNormalize on top."
            )
        super().__init__(venv)
        self.reward = resolve_reward(reward)
        if check_spaces:
            check_reward_fits(self.reward, venv.observation_space, venv.action_space)
        self.shaped = shaped
        self._obs: np.ndarray | None = None
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        obs = self.venv.reset()
        if not isinstance(obs, np.ndarray):
            raise TypeError(
                "LearnedRewardVecEnvWrapper got dict observations, which a learned reward does "
                "not take: flatten them first (gymnasium's FlattenObservation)."
            )
        self._obs = obs
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        if self._obs is None:  # before the envs step: no state to pay a reward for
            raise RuntimeError("call reset() before step()")
        self._actions = actions
        self.venv.step_async(actions)

    def step_wait(self) -> VecEnvStepReturn:
        obs, env_rewards, dones, infos = self.venv.step_wait()
        assert self._obs is not None  # step_async checked it
        acts = None if self.reward.state_only else self._actions
        truncated = [info.get("TimeLimit.truncated") for info in infos]
        terminated = np.asarray(dones, dtype=bool) & ~np.asarray(truncated, dtype=bool)
        next_obs = None
        if self.shaped:
            next_obs = np.array(obs, copy=True)
            for i in np.flatnonzero(dones):  # s' of a finished episode, not the next start
                next_obs[i] = infos[i].get("terminal_observation", next_obs[i])
        rewards = step_rewards(self.reward, self._obs, acts, next_obs, terminated, self.shaped)
        for info, env_reward in zip(infos, env_rewards, strict=True):
            info["env_reward"] = float(env_reward)
        # Auto-reset already replaced finished envs' obs with the next episode's first one.
        self._obs = np.asarray(obs)
        return obs, rewards.astype(np.float32), dones, infos
