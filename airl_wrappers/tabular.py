"""Tabular AIRL on random MDPs (paper §7.1, Fig. 1 and Fig. 2), in plain numpy.

Everything is exact: soft value iteration, discounted visitations and the discriminator's
expected logistic loss are computed from the known transition matrix, so the experiment has no
sampling noise unless sampled demonstrations are asked for. Plots live in ``tabular_plots``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from airl_wrappers.metrics import pearson  # noqa: F401 (moved to metrics; still importable here)
from airl_wrappers.tabular_mdp import (  # the MDP side, one namespace for the experiment
    FloatArray,
    TabularMDP,
    expected_return,
    soft_value_iteration,
    transition_weights,
)

Shaping = Literal["expected", "sample"]


def airl_f(
    g: FloatArray, h: FloatArray, transitions: FloatArray, gamma: float, shaping: Shaping
) -> FloatArray:
    """f[s, a, s'] = g(s[, a]) + gamma h(s') - h(s), as an (S, A, S) array.

    ``shaping="sample"`` is the paper's single-sample form. ``"expected"`` replaces h(s') by its
    mean under T(.|s, a), i.e. f(s, a) = E_{s'}[f(s, a, s')], broadcast over s'. The optimal
    logit log d_E(s, a) / d_pi(s, a) does not depend on s' (T cancels), so under stochastic T
    the sample form fits noise with h and biases g; see docs/tabular.md.
    """
    g_sa = reward_table(g, transitions.shape[1])
    if shaping == "expected":
        next_h = np.broadcast_to((transitions @ h)[:, :, None], transitions.shape)
    else:
        next_h = np.broadcast_to(h[None, None, :], transitions.shape)
    return g_sa[:, :, None] + gamma * next_h - h[:, None, None]


def discriminator_logit(f: FloatArray, policy: FloatArray) -> FloatArray:
    """logit D = log(exp(f) / (exp(f) + pi)) - log(pi / (exp(f) + pi)) = f - log pi(a|s)."""
    return f - np.log(policy)[:, :, None]


@dataclass(frozen=True)
class AIRLConfig:
    """Hyper-parameters of ``train_airl``; the defaults are the ones in docs/tabular.md."""

    state_only: bool = True  # g(s), else g(s, a)
    shaping: Shaping = "expected"  # "sample" is biased under stochastic T: see docs/tabular.md
    n_iters: int = 300  # discriminator/policy rounds of Algorithm 1
    disc_steps: int = 5  # Adam steps on the exact expected loss per round
    lr: float = 0.05  # initial Adam step size, decayed linearly to zero over the rounds
    horizon: int | None = None  # policy visitation weighting; must match the expert data's


@dataclass
class AIRLResult:
    """Learned reward g, shaping h, the final policy and the discriminator loss per round."""

    g: FloatArray  # (S,) for state-only, (S, A) for state-action
    h: FloatArray
    policy: FloatArray
    losses: list[float] = field(default_factory=list)

    def reward(self) -> FloatArray:
        """The learned reward g as an (S, A) table, ready for soft value iteration."""
        return reward_table(self.g, self.policy.shape[1])


def reward_table(g: FloatArray, n_actions: int) -> FloatArray:
    """A state-only g(s) broadcast over actions; a state-action g(s, a) is returned as is."""
    return np.repeat(g[:, None], n_actions, axis=1) if g.ndim == 1 else g


def airl_loss_and_grads(
    g: FloatArray,
    h: FloatArray,
    policy: FloatArray,
    expert: FloatArray,
    generated: FloatArray,
    mdp: TabularMDP,
    shaping: Shaping,
) -> tuple[float, FloatArray, FloatArray]:
    """Expected logistic loss, expert = 1 vs policy = 0, and its gradients w.r.t. g and h."""
    logit = discriminator_logit(airl_f(g, h, mdp.transitions, mdp.gamma, shaping), policy)
    loss = (expert * np.logaddexp(0.0, -logit) + generated * np.logaddexp(0.0, logit)).sum()
    p_expert = 0.5 * (1.0 + np.tanh(0.5 * logit))  # D, an overflow-free sigmoid
    d_logit = generated * p_expert - expert * (1.0 - p_expert)
    d_sa = d_logit.sum(axis=2)
    d_g = d_sa.sum(axis=1) if g.ndim == 1 else d_sa
    if shaping == "expected":
        d_next = np.einsum("sa,sat->t", d_sa, mdp.transitions)
    else:
        d_next = d_logit.sum(axis=(0, 1))
    return float(loss), d_g, mdp.gamma * d_next - d_sa.sum(axis=1)


def train_airl(mdp: TabularMDP, expert: FloatArray, config: AIRLConfig) -> AIRLResult:
    """Algorithm 1 with exact policy visitations and soft VI as the policy optimiser.

    The policy maximises E_pi[sum_t gamma^t (log D - log(1 - D))] = E_pi[sum_t gamma^t (f - log
    pi)], i.e. soft RL on reward f with entropy weight 1. Since E[f | s, a] = g + gamma E[h(s')]
    - h(s) is g plus potential shaping by h, its soft Q is that of g minus h(s), so soft VI on g
    alone gives the same policy; that is the update used here.
    """
    n_s, n_a = mdp.n_states, mdp.n_actions
    g_shape = (n_s,) if config.state_only else (n_s, n_a)
    n_g = int(np.prod(g_shape))
    theta = np.zeros(n_g + n_s)  # g and h side by side; zero g, h gives f = 0
    policy = np.full((n_s, n_a), 1.0 / n_a)
    v, m, s2 = np.zeros(n_s), np.zeros_like(theta), np.zeros_like(theta)
    losses: list[float] = []
    loss, step = float("nan"), 0
    for it in range(config.n_iters):
        # Adam's step does not shrink with the gradient, so at a constant rate the game keeps
        # circling its fixed point; decaying the rate linearly to zero lets it settle.
        lr = config.lr * (1.0 - it / config.n_iters)
        generated = transition_weights(mdp, policy, config.horizon)
        for _ in range(config.disc_steps):
            g: FloatArray = theta[:n_g].reshape(g_shape)
            loss, d_g, d_h = airl_loss_and_grads(
                g, theta[n_g:], policy, expert, generated, mdp, config.shaping
            )
            grad = np.concatenate([d_g.ravel(), d_h])
            step += 1  # Adam, written out to keep the module numpy-only
            m = 0.9 * m + 0.1 * grad
            s2 = 0.999 * s2 + 0.001 * grad**2
            m_hat, s2_hat = m / (1 - 0.9**step), s2 / (1 - 0.999**step)
            theta = theta - lr * m_hat / (np.sqrt(s2_hat) + 1e-8)
        losses.append(loss)
        reward = reward_table(theta[:n_g].reshape(g_shape), n_a)
        _, v, policy = soft_value_iteration(mdp.transitions, reward, mdp.gamma, v_init=v)
    return AIRLResult(theta[:n_g].reshape(g_shape), theta[n_g:], policy, losses)


def normalised_score(value: float, uniform: float, optimal: float) -> float:
    """(R - R_uniform) / (R_optimal - R_uniform): 0 for the uniform policy, 1 for the optimum."""
    return (value - uniform) / (optimal - uniform)


def transfer_curve(mdp: TabularMDP, reward: FloatArray, n_steps: int) -> FloatArray:
    """True return (under ``mdp.reward``) of the soft-VI policy for ``reward`` after k backups.

    Entry k uses k soft Bellman backups from V = 0, so entry 0 is the uniform policy (Fig. 2).
    """
    returns, v = np.zeros(n_steps + 1), np.zeros(mdp.n_states)
    for k in range(n_steps + 1):
        # One more backup from the previous V is the same as k backups from zero, but O(1).
        _, v_k, policy = soft_value_iteration(
            mdp.transitions, reward, mdp.gamma, n_iters=min(k, 1), v_init=v
        )
        v = v_k if k > 0 else v
        returns[k] = expected_return(mdp, policy)
    return returns
