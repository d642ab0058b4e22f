"""GAE(λ) (Schulman et al., 2016) over a rollout, as SB3's ``RolloutBuffer`` computes it.

The callback recomputes the advantages after every relabelling. SB3's own loop runs numpy on
each step's row of ``n_envs`` values, about 20 µs a step, which is a measurable share of the
callback's cost; the same recursion over plain floats costs about a hundredth of that.
"""

from __future__ import annotations

import numpy as np


def gae_advantages(
    rewards: np.ndarray,
    values: np.ndarray,
    episode_starts: np.ndarray,
    last_values: np.ndarray,
    last_dones: np.ndarray,
    gamma: float,
    gae_lambda: float,
) -> np.ndarray:
    """Advantages Â_t = δ_t + γλ·(1 − start_{t+1})·Â_{t+1} (GAE's Eq. 16), where
    δ_t = r_t + γ·(1 − start_{t+1})·V_{t+1} − V_t.

    Arrays are (n_steps, n_envs), as in SB3's buffer; after the last step, ``last_values``
    and ``last_dones`` (n_envs,) stand for V and the episode start. Returns float32 advantages;
    the λ-returns are advantages + values. Sums are taken in double precision, so results
    agree with SB3's float32 loop to float32 rounding.
    """
    n_steps, n_envs = rewards.shape
    next_values = np.concatenate([values[1:], np.reshape(last_values, (1, n_envs))])
    next_starts = np.concatenate([episode_starts[1:], np.reshape(last_dones, (1, n_envs))])
    keep = 1.0 - next_starts.astype(np.float64)
    delta = rewards + gamma * next_values * keep - values
    decay = gamma * gae_lambda * keep
    advantages = np.empty((n_steps, n_envs), np.float64)
    # One env at a time over Python floats: the recursion is sequential in time.
    for env in range(n_envs):
        d, c = delta[:, env].tolist(), decay[:, env].tolist()
        out, running = [0.0] * n_steps, 0.0
        for t in range(n_steps - 1, -1, -1):
            running = d[t] + c[t] * running
            out[t] = running
        advantages[:, env] = out
    return advantages.astype(np.float32)
