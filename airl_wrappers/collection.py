"""Record demonstrations by rolling out a policy: an SB3 model, anything with ``predict``, or a
plain function of the observation."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from airl_wrappers.demonstrations import Demonstrations, Episode
from airl_wrappers.errors import DemonstrationsError


class PredictPolicy(Protocol):
    # deterministic is keyword-only so SB3's predict(obs, state, episode_start, deterministic)
    # matches.
    def predict(self, observation: Any, *, deterministic: bool = ...) -> tuple[Any, Any]: ...


def collect_demonstrations(
    policy: PredictPolicy | Callable[[np.ndarray], Any],
    env: gym.Env[Any, Any] | str,
    n_episodes: int = 50,
    deterministic: bool = True,
    seed: int | None = None,
    progress_bar: bool = False,
) -> Demonstrations:
    """Roll out ``policy`` (an SB3 model, anything with ``predict``, or obs -> action) in ``env``.

    The recorded actions are the executed ones: Box actions are clipped to the bounds before
    stepping, as SB3 does. ``seed`` seeds the first reset and the action space.
    """
    from tqdm.auto import tqdm

    if n_episodes < 1:
        raise DemonstrationsError(f"n_episodes must be at least 1, got {n_episodes}")
    env = gym.make(env) if isinstance(env, str) else env
    act_space = env.action_space

    def act(obs: np.ndarray) -> np.ndarray:
        if hasattr(policy, "predict"):
            action, _ = policy.predict(obs, deterministic=deterministic)
        else:
            action = policy(obs)
        action = np.asarray(action)
        if isinstance(act_space, spaces.Box):
            action = np.clip(action, act_space.low, act_space.high).astype(act_space.dtype)
        return action

    episodes = []
    for i in tqdm(range(n_episodes), desc="collecting demonstrations", disable=not progress_bar):
        obs, _ = env.reset(seed=seed if i == 0 else None)
        if i == 0 and seed is not None:
            act_space.seed(seed)
        all_obs, acts, rews = [obs], [], []
        terminated = truncated = False
        while not (terminated or truncated):
            action = act(obs)
            obs, reward, terminated, truncated, _ = env.step(action)
            all_obs.append(obs)
            acts.append(action)
            rews.append(float(reward))
        episodes.append(
            Episode(
                np.asarray(all_obs),
                np.asarray(acts),
                np.asarray(rews, dtype=np.float64),
                bool(terminated),
                bool(truncated and not terminated),
            )
        )
    env_id = env.spec.id if env.spec is not None else None
    return Demonstrations(
        episodes, {"env_id": env_id, "deterministic": deterministic, "seed": seed}
    )
