"""What SB3's rollout buffer lacks, recorded step by step during a rollout."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper, VecNormalize
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn

# Where `RawTerminalObservations` keeps a terminal observation as the env emitted it.
RAW_TERMINAL = "airl_raw_terminal_observation"
# Without it, SB3's VecNormalize hands on only the clipped, normalised terminal observation.
CLIPPED_TERMINAL = (
    "VecNormalize clipped a terminal observation to its clip_obs={clip}, so s' of that step is "
    "not what the env emitted, and g and h see it wrong at time-limit truncations: pass "
    "VecNormalize(..., clip_obs=...) a bound the observations stay inside."
)


class RawTerminalObservations(VecEnvWrapper):
    """Copies each terminal observation into its info under ``RAW_TERMINAL`` before a
    VecNormalize above replaces ``terminal_observation`` by its normalised value, clipped at
    ``clip_obs``, which cannot be undone (a contact force almost always 0 crosses it)."""

    def reset(self) -> Any:
        return self.venv.reset()

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, dones, infos = self.venv.step_wait()
        for i in np.flatnonzero(dones):
            if "terminal_observation" in infos[i]:
                infos[i][RAW_TERMINAL] = infos[i]["terminal_observation"]
        return obs, rewards, dones, infos


def keep_raw_terminal_observations(vec_normalize: VecNormalize) -> None:
    """Put `RawTerminalObservations` right beneath ``vec_normalize``, once."""
    if not isinstance(vec_normalize.venv, RawTerminalObservations):
        vec_normalize.venv = RawTerminalObservations(vec_normalize.venv)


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
        self.obs_dim = obs_dim
        # Per step only what the VecEnv returned is copied (the new observation, the executed
        # action, the reward): a step's s is the previous step's return, and episode ends are
        # patched in afterwards, since the per-step numpy calls are a measurable share of the
        # callback's cost.
        self.returned = np.zeros((n_steps, n_envs, obs_dim), np.float32)
        self.acts = np.zeros((n_steps, n_envs, *act_shape), np.float32)
        self.env_rewards = np.zeros((n_steps, n_envs), np.float32)
        self.terminated = np.zeros((n_steps, n_envs), np.float32)
        self._first = np.zeros((n_envs, obs_dim), np.float32)  # s of the rollout's first step
        self._returned_as_emitted = self.returned  # `start` reshapes it to the VecEnv's obs
        # The step (counted across rollouts) at which each env's current episode began, and
        # at each termination the length of the episode it ended (for absorbing states).
        self._steps_so_far = 0
        self._episode_start = [0] * n_envs
        self._clear()

    def _clear(self) -> None:
        """Forget the last rollout's steps, ends and terminations (not episode starts)."""
        self.t = 0
        self.terminated_lengths: list[int] = []
        self._ends: list[tuple[int, int, np.ndarray]] = []  # (step, env, terminal obs)
        self.terminated[:] = 0.0

    def _terminal(self, info: dict[str, Any]) -> np.ndarray:
        """A terminal observation as the environment emitted it (before VecNormalize)."""
        if RAW_TERMINAL in info:
            return np.asarray(info[RAW_TERMINAL]).reshape(self.obs_dim)
        vec, obs = self.vec_normalize, info["terminal_observation"]
        if vec is None:
            return np.asarray(obs).reshape(self.obs_dim)
        if vec.norm_obs and np.any(np.abs(obs) >= vec.clip_obs):
            warnings.warn(CLIPPED_TERMINAL.format(clip=vec.clip_obs), stacklevel=2)
        return np.asarray(vec.unnormalize_obs(obs)).reshape(self.obs_dim)

    @property
    def obs(self) -> np.ndarray:
        """s of each recorded step, shape (n_steps, n_envs, obs_dim)."""
        return np.concatenate([self._first[None], self.returned[:-1]])

    @property
    def next_obs(self) -> np.ndarray:
        """s' of each recorded step: at an episode end the terminal observation."""
        next_obs = self.returned.copy()
        for t, i, terminal in self._ends:
            next_obs[t, i] = terminal
        return next_obs

    def clock(self) -> dict[str, Any]:
        """The episode clock (steps so far, each env's episode start), for checkpoints."""
        return {"steps": self._steps_so_far, "episode_start": list(self._episode_start)}

    def set_clock(self, clock: dict[str, Any]) -> None:
        """Restore `clock`'s numbers; episode starts only for as many envs as this has."""
        self._steps_so_far = int(clock["steps"])
        starts = [int(k) for k in clock["episode_start"]]
        if len(starts) == len(self._episode_start):
            self._episode_start = starts

    def start(self, last_obs: Any, episode_starts: Any = None) -> None:
        """Begin a rollout from the algorithm's ``_last_obs``. ``episode_starts``: its
        ``_last_episode_starts``, which marks the envs whose episode begins now: after a reset,
        such as a resumed run's fresh envs, an episode's length counts from here."""
        self._clear()
        if episode_starts is not None:
            for i in np.flatnonzero(np.asarray(episode_starts)):
                self._episode_start[i] = self._steps_so_far
        raw = last_obs if self.vec_normalize is None else self.vec_normalize.get_original_obs()
        if not isinstance(raw, np.ndarray):
            raise TypeError("AIRLCallback does not support dict observations")
        self._first[:] = raw.reshape(self._first.shape)
        # `returned` in the VecEnv's own observation shape (a view, as `returned` is
        # contiguous), so that a step writes its observation without reshaping it.
        self._returned_as_emitted = self.returned.reshape(len(self.returned), *raw.shape)

    def step(self, locals_: dict[str, Any]) -> bool:
        """Record one VecEnv step from SB3's ``locals``; True if an episode truly terminated."""
        t, dones = self.t, locals_["dones"]
        if self.vec_normalize is not None:
            new_obs = np.asarray(self.vec_normalize.get_original_obs())
        else:
            new_obs = locals_["new_obs"]
        self._returned_as_emitted[t] = new_obs
        self.acts[t] = locals_["clipped_actions"]
        self.env_rewards[t] = locals_["rewards"]
        self._steps_so_far += 1
        any_terminated = False
        if np.count_nonzero(dones):  # a third of ``dones.any()``'s cost on a few envs
            infos = locals_["infos"]
            for i in np.flatnonzero(dones):
                self._ends.append((t, int(i), self._terminal(infos[i])))
                if not infos[i].get("TimeLimit.truncated"):
                    self.terminated[t, i] = 1.0
                    self.terminated_lengths.append(self._steps_so_far - self._episode_start[i])
                    any_terminated = True
                self._episode_start[i] = self._steps_so_far
        self.t += 1
        return any_terminated
