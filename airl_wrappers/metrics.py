"""Reward-fidelity metrics: Pearson correlation and EPIC (Gleave et al., ICLR 2021).

EPIC compares two rewards up to potential shaping and positive scaling, the changes that never
alter the optimal policy, so a learned AIRL reward can be scored against the true one without
training a policy on it. Plain numpy: a reward is any `reward(obs, acts, next_obs) -> (N,)`
callable, such as the `LearnedReward` that `load_reward` returns.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
Reward = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]
Samples = int | Literal["exhaustive"]

# Reward evaluations per call while estimating expectations; bounds the memory of the repeated
# observation batches, which dwarf the rewards themselves.
_BATCH = 2**16
# A canonical reward whose spread is below this fraction of the reward's own magnitude is
# constant up to rounding (a shaped constant reward), and then Pearson correlation is undefined.
_CONSTANT_RTOL = 1e-9


def pearson(x: npt.ArrayLike, y: npt.ArrayLike) -> float:
    """Pearson correlation of two arrays of the same size, flattened; `nan` if either is constant
    (numpy warns), as `np.corrcoef` gives."""
    return float(np.corrcoef(np.ravel(x), np.ravel(y))[0, 1])


Transitions = tuple[np.ndarray, np.ndarray, np.ndarray]
Draws = tuple[np.ndarray, np.ndarray, np.ndarray | None]


def auc(positive: npt.ArrayLike, negative: npt.ArrayLike) -> float:
    """The chance that a random ``positive`` score lies above a random ``negative`` one (ties
    count half): the area under the ROC curve of a classifier that says "positive" above a
    threshold. 1 separates perfectly, 0.5 not at all, below 0.5 ranks the classes backwards."""
    pos, neg = np.asarray(positive, np.float64).ravel(), np.asarray(negative, np.float64).ravel()
    if not (len(pos) and len(neg)):
        raise ValueError("auc needs at least one score in each class")
    order = np.sort(neg)
    below = np.searchsorted(order, pos, side="left")
    ties = np.searchsorted(order, pos, side="right") - below
    return float((below + 0.5 * ties).sum() / (len(pos) * len(neg)))


def _tile(x: np.ndarray, k: int) -> np.ndarray:
    return np.tile(x, (k,) + (1,) * (x.ndim - 1))


def _prepare(
    obs: np.ndarray,
    acts: np.ndarray,
    next_obs: np.ndarray,
    gamma: float,
    n_samples: Samples,
    seed: int | np.random.Generator,
) -> tuple[Transitions, Draws]:
    """Checked transitions; pairs (A_j, S'_j) ~ D_A x D_S; the states S_j of the constant term.

    D_S is uniform over the obs and next_obs rows, D_A over the acts rows. `"exhaustive"` pairs
    every action with every state, and its S_j (`None`) are the D_S rows themselves.
    """
    obs, acts, next_obs = np.asarray(obs), np.asarray(acts), np.asarray(next_obs)
    if min(obs.ndim, acts.ndim, next_obs.ndim) == 0:
        raise ValueError("obs, acts and next_obs must be batches, one row per transition")
    lengths = (len(obs), len(acts), len(next_obs))
    if len(set(lengths)) != 1:
        raise ValueError(f"obs, acts, next_obs have {lengths} rows: pass one per transition")
    if lengths[0] < 2:
        raise ValueError(f"{lengths[0]} transitions: a correlation needs 2 or more, pass more")
    if obs.shape != next_obs.shape:
        raise ValueError(f"obs has shape {obs.shape}, next_obs {next_obs.shape}: make them match")
    if not 0.0 <= gamma <= 1.0:  # also rejects nan
        raise ValueError(f"gamma={gamma}: pass the discount of the rewards' MDP, in [0, 1]")
    pool = np.concatenate([obs, next_obs])
    if n_samples == "exhaustive":
        return (obs, acts, next_obs), (_tile(acts, len(pool)), np.repeat(pool, len(acts), 0), None)
    if isinstance(n_samples, bool) or not isinstance(n_samples, int | np.integer) or n_samples < 1:
        raise ValueError(f"n_samples={n_samples!r}: pass a positive int or 'exhaustive'")
    rng = np.random.default_rng(seed)
    # A and S' are drawn independently, as Def. 4.1 asks, not as the (a, s') of one row.
    states = pool[rng.integers(len(pool), size=n_samples)]
    return (obs, acts, next_obs), (acts[rng.integers(len(acts), size=n_samples)], states, states)


def _evaluate(
    reward: Reward, name: str, obs: np.ndarray, acts: np.ndarray, nxt: np.ndarray
) -> FloatArray:
    out = np.asarray(reward(obs, acts, nxt), dtype=np.float64)
    if out.shape != (len(obs),):
        raise ValueError(
            f"{name} returned shape {out.shape} for {len(obs)} transitions: it must return "
            f"one reward per transition, shape ({len(obs)},) (flatten an (N, 1) output)"
        )
    if not np.isfinite(out).all():
        raise ValueError(f"{name} returned nan or inf rewards: EPIC needs finite rewards")
    return out


def _canonical(
    reward: Reward, name: str, transitions: Transitions, gamma: float, draws: Draws
) -> tuple[FloatArray, float]:
    """C(R) at the coverage transitions, and the magnitude of the rewards it was built from."""
    obs, acts, next_obs = transitions
    d_acts, d_next, d_states = draws
    n, m = len(obs), len(d_acts)
    # mean(s) = E[R(s, A, S')] for every s that Def. 4.1 needs, in batches of about _BATCH.
    states = np.concatenate([obs, next_obs] + ([] if d_states is None else [d_states]))
    mean, rows = np.empty(len(states)), max(1, _BATCH // m)
    for i in range(0, len(states), rows):
        block = np.repeat(states[i : i + rows], m, 0)
        k = len(block) // m
        r = _evaluate(reward, name, block, _tile(d_acts, k), _tile(d_next, k))
        mean[i : i + k] = r.reshape(k, m).mean(axis=1)
    total = mean.mean() if d_states is None else mean[2 * n :].mean()
    raw = _evaluate(reward, name, obs, acts, next_obs)
    canon = raw + gamma * mean[n : 2 * n] - mean[:n] - gamma * total
    return canon, float(max(np.abs(raw).max(), np.abs(mean).max()))


def canonicalize(
    reward: Reward,
    obs: np.ndarray,
    acts: np.ndarray,
    next_obs: np.ndarray,
    *,
    gamma: float,
    n_samples: Samples = 256,
    seed: int | np.random.Generator = 0,
) -> FloatArray:
    """Canonically shaped reward of Def. 4.1 at each coverage transition (s, a, s'):
    `C(R)(s, a, s') = R(s, a, s') + E[γ R(s', A, S') − R(s, A, S') − γ R(S, A, S')]`.

    S, S' ~ D_S (the obs and next_obs rows) and A ~ D_A (the acts rows), independent. The
    expectations average over `n_samples` seeded draws of (A, S'), the paper's sample-based
    estimate (2N·M + M² reward evaluations), or with `n_samples="exhaustive"` over every
    combination, exact for these D_S and D_A (4N³ evaluations: for small coverage sets).
    """
    transitions, draws = _prepare(obs, acts, next_obs, gamma, n_samples, seed)
    return _canonical(reward, "reward", transitions, gamma, draws)[0]


def epic_distance(
    reward_a: Reward,
    reward_b: Reward,
    obs: np.ndarray,
    acts: np.ndarray,
    next_obs: np.ndarray,
    *,
    gamma: float,
    n_samples: Samples = 256,
    seed: int | np.random.Generator = 0,
) -> float:
    """EPIC pseudometric of §4: the Pearson distance `sqrt((1 − ρ) / 2)` in [0, 1], ρ the
    correlation of `C(R_a)` and `C(R_b)` (see `canonicalize`) over the coverage transitions.

    Both rewards see the same draws, so shaping and positive scaling cancel exactly (up to
    rounding), not only in expectation. Raises `ValueError` if either canonical reward is
    constant, e.g. a shaped zero reward: ρ, and so EPIC, is undefined for it.
    """
    transitions, draws = _prepare(obs, acts, next_obs, gamma, n_samples, seed)
    canon = []
    for name, reward in (("reward_a", reward_a), ("reward_b", reward_b)):
        c, scale = _canonical(reward, name, transitions, gamma, draws)
        if c.std() <= _CONSTANT_RTOL * scale:
            raise ValueError(
                f"{name} is constant after canonicalisation (a shaped constant reward), so "
                "EPIC is undefined: compare a reward that varies on these transitions"
            )
        canon.append(c)
    rho = np.clip(pearson(canon[0], canon[1]), -1.0, 1.0)
    return float(np.sqrt((1.0 - rho) / 2.0))
