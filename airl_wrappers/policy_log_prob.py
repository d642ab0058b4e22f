"""log π(a|s) of an SB3 policy for rows of the replay or of the demonstrations.

Which action's log π: the one the env *executed* under the Gaussian clipped to the bounds
(`clipped_gaussian_log_prob`), or the one the policy *sampled*, as SB3 stores it. Only a
diagonal Gaussian policy on a Box space (gSDE's included) has a difference to make; every
other policy uses SB3's own log π.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.distributions import (
    DiagGaussianDistribution,
    StateDependentNoiseDistribution,
)
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.vec_env import VecNormalize

from airl_wrappers.policy_density import clipped_gaussian_log_prob

Rows = dict[str, np.ndarray]


def uses_clipped_log_pi(
    policy: ActorCriticPolicy, act_space: spaces.Space[Any], log_pi: str
) -> bool:
    """Whether ``log_pi="clipped"`` applies: a diagonal Gaussian policy on a Box space, or
    gSDE's (per step a diagonal Gaussian too) unless it squashes its actions into the bounds."""
    dist = policy.action_dist
    gaussian = isinstance(dist, DiagGaussianDistribution) or (
        isinstance(dist, StateDependentNoiseDistribution) and dist.bijector is None
    )
    return log_pi == "clipped" and gaussian and isinstance(act_space, spaces.Box)


def policy_log_prob(
    policy: ActorCriticPolicy,
    rows: Rows,
    obs_space: spaces.Space[Any],
    act_space: spaces.Space[Any],
    vec_normalize: VecNormalize | None,
    clipped: bool,
    policy_obs: np.ndarray | None = None,
) -> torch.Tensor:
    """log π(a|s) of each row (N,), with the policy's own observation normalisation applied.

    ``clipped``: of the executed action ``rows["g_acts"]`` under the clipped Gaussian;
    otherwise of the sampled action ``rows["pi_acts"]``. ``policy_obs``: the rows' observations
    as the policy saw them (SB3's buffer's), instead of ``rows["obs"]`` normalised by today's
    statistics, which VecNormalize has moved on from since it sampled them.
    """
    if policy_obs is not None:
        obs = np.asarray(policy_obs, np.float32).reshape((-1, *(obs_space.shape or ())))
    else:
        obs = rows["obs"].reshape((-1, *(obs_space.shape or ())))
        if vec_normalize is not None:
            obs = np.asarray(vec_normalize.normalize_obs(obs), np.float32)
    device = policy.device
    with torch.no_grad():
        dist = policy.get_distribution(torch.as_tensor(obs, device=device))
        if clipped:
            assert isinstance(act_space, spaces.Box)
            executed = torch.as_tensor(rows["g_acts"], device=device)
            low, high = (
                torch.as_tensor(b, device=device).reshape(-1).float()
                for b in (act_space.low, act_space.high)
            )
            normal = dist.distribution
            assert isinstance(normal, torch.distributions.Normal)
            mean, std = normal.mean.reshape(executed.shape), normal.stddev.reshape(executed.shape)
            return clipped_gaussian_log_prob(mean, std, executed, low, high)
        acts = torch.as_tensor(rows["pi_acts"], device=device)
        if act_space.shape == ():
            acts = acts.reshape(-1).long()
        else:
            acts = acts.reshape((-1, *(act_space.shape or ())))
        return dist.log_prob(acts)
