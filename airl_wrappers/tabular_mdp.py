"""Random MDPs and exact soft RL on them, in plain numpy: the MDP, its generator (with the
connectivity checks of §7.1), soft value iteration, discounted visitations and returns, and the
exact or sampled (s, a, s') distributions that the tabular AIRL of ``tabular`` trains on.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class TabularMDP:
    """Dynamics T[s, a, s'], reward r[s, a], initial distribution rho0[s] and discount."""

    transitions: FloatArray
    reward: FloatArray
    initial: FloatArray
    gamma: float

    @property
    def n_states(self) -> int:
        return int(self.transitions.shape[0])

    @property
    def n_actions(self) -> int:
        return int(self.transitions.shape[1])


def _reachability(adjacency: npt.NDArray[np.bool_]) -> npt.NDArray[np.bool_]:
    """Transitive closure (reflexive) of a boolean adjacency matrix by repeated squaring."""
    reach = adjacency | np.eye(adjacency.shape[0], dtype=bool)
    while True:
        nxt = (reach.astype(np.int64) @ reach.astype(np.int64)) > 0
        if (nxt == reach).all():
            return reach
        reach = nxt


def is_strongly_connected(transitions: FloatArray) -> bool:
    """Every state reaches every other state under some sequence of actions."""
    return bool(_reachability(transitions.sum(axis=1) > 0).all())


def is_decomposable(transitions: FloatArray) -> bool:
    """Decomposability condition of App. B: all states are linked with all other states.

    Two states are 1-step linked when a common predecessor reaches both in one step (any
    actions); linking is closed under transitivity, so this is connectivity of the graph that
    joins each state's successors together.
    """
    succ = transitions.sum(axis=1) > 0  # succ[s, s']: s' reachable from s in one step
    co_successor = (succ.T.astype(np.int64) @ succ.astype(np.int64)) > 0
    return bool(_reachability(co_successor).all())


def random_transitions(
    n_states: int, n_actions: int, sparsity: float = 0.8, seed: int | np.random.Generator = 0
) -> FloatArray:
    """T(s'|s,a) proportional to exp(U[0,1]) on a random support, plus a self-transition.

    Each entry is dropped with probability ``sparsity``. The self-transition in every (s, a)
    row keeps rows non-empty and, together with strong connectivity (redrawn until it holds),
    gives the decomposability condition of App. B: a state with a self-loop is linked with each
    of its successors, and connectivity chains those links over all states.
    """
    rng = np.random.default_rng(seed)
    diag = np.arange(n_states)
    for _ in range(1000):
        support = rng.uniform(size=(n_states, n_actions, n_states)) >= sparsity
        support[diag, :, diag] = True
        weights = np.exp(rng.uniform(size=support.shape)) * support
        transitions = weights / weights.sum(axis=-1, keepdims=True)
        if is_strongly_connected(transitions) and is_decomposable(transitions):
            return transitions
    raise RuntimeError("could not draw a strongly connected MDP; lower the sparsity")


def random_mdp(
    n_states: int = 16,
    n_actions: int = 4,
    gamma: float = 0.9,
    sparsity: float = 0.8,
    seed: int | np.random.Generator = 0,
) -> TabularMDP:
    """The paper's task: reward 1 for any action in state 0, episodes always start in state 1."""
    reward = np.zeros((n_states, n_actions))
    reward[0] = 1.0
    initial = np.zeros(n_states)
    initial[1 % n_states] = 1.0
    transitions = random_transitions(n_states, n_actions, sparsity, seed)
    return TabularMDP(transitions, reward, initial, gamma)


def logsumexp(x: FloatArray, axis: int) -> FloatArray:
    """Stable log-sum-exp along ``axis`` (scipy is not a dependency)."""
    peak = x.max(axis=axis, keepdims=True)
    return np.squeeze(peak + np.log(np.exp(x - peak).sum(axis=axis, keepdims=True)), axis=axis)


class SoftVI(NamedTuple):
    """Soft Q[s, a], soft V[s] and the MaxEnt policy pi[s, a] = exp((Q - V) / alpha)."""

    q: FloatArray
    v: FloatArray
    policy: FloatArray


def soft_value_iteration(
    transitions: FloatArray,
    reward: FloatArray,
    gamma: float,
    ent_coef: float = 1.0,
    n_iters: int | None = None,
    tol: float = 1e-10,
    v_init: FloatArray | None = None,
) -> SoftVI:
    """Soft Bellman backups Q = r + gamma T V, V = alpha logsumexp(Q / alpha), pi = exp((Q-V)/a).

    With ``n_iters`` exactly that many backups are done from ``v_init`` (zero by default), i.e.
    the soft Q of an n-step horizon; otherwise backups run until V moves less than ``tol``.
    Returns the last Q, V = alpha logsumexp(Q / alpha) and the policy it induces.
    """
    v = np.zeros(transitions.shape[0]) if v_init is None else v_init.copy()
    q = np.zeros_like(reward)  # zero backups: Q = 0, the uniform policy
    done = 0
    while done < (n_iters if n_iters is not None else 100_000):
        q = reward + gamma * transitions @ v
        v_new = ent_coef * logsumexp(q / ent_coef, axis=1)
        converged = bool(np.abs(v_new - v).max() < tol)
        v, done = v_new, done + 1
        if n_iters is None and converged:
            break
    v = ent_coef * logsumexp(q / ent_coef, axis=1)
    return SoftVI(q, v, np.exp((q - v[:, None]) / ent_coef))


def visitation(mdp: TabularMDP, policy: FloatArray, horizon: int | None = None) -> FloatArray:
    """Unnormalised discounted state-action visitation sum_t gamma^t P(s_t = s, a_t = a).

    Infinite horizon by a linear solve of d = rho0 + gamma P_pi^T d, or a sum over t < horizon.
    """
    p_pi = np.einsum("sa,sat->st", policy, mdp.transitions)
    if horizon is None:
        state = np.linalg.solve(np.eye(mdp.n_states) - mdp.gamma * p_pi.T, mdp.initial)
    else:
        state, occupancy = np.zeros(mdp.n_states), mdp.initial.copy()
        for t in range(horizon):
            state += mdp.gamma**t * occupancy
            occupancy = occupancy @ p_pi
    return state[:, None] * policy


def expected_return(mdp: TabularMDP, policy: FloatArray, reward: FloatArray | None = None) -> float:
    """True discounted return of ``policy`` (no entropy bonus), under ``mdp.reward`` by default."""
    reward = mdp.reward if reward is None else reward
    return float((visitation(mdp, policy) * reward).sum())


def transition_weights(
    mdp: TabularMDP, policy: FloatArray, horizon: int | None = None
) -> FloatArray:
    """Exact distribution over (s, a, s'): normalised visitation(s, a) * T(s'|s, a)."""
    occupancy = visitation(mdp, policy, horizon)
    weights = occupancy[:, :, None] * mdp.transitions
    return weights / weights.sum()


def sample_transition_weights(
    mdp: TabularMDP,
    policy: FloatArray,
    n_trajectories: int,
    horizon: int,
    seed: int | np.random.Generator = 0,
) -> FloatArray:
    """Empirical (s, a, s') distribution of sampled demonstrations, discounted like visitation."""
    rng = np.random.default_rng(seed)
    counts = np.zeros_like(mdp.transitions)
    states = rng.choice(mdp.n_states, size=n_trajectories, p=mdp.initial)
    for t in range(horizon):
        # Inverse-CDF sampling vectorised over trajectories.
        actions = (rng.uniform(size=(n_trajectories, 1)) > policy[states].cumsum(1)).sum(1)
        actions = np.minimum(actions, mdp.n_actions - 1)  # guards cumsum round-off below 1
        cdf = mdp.transitions[states, actions].cumsum(1)
        nxt = np.minimum((rng.uniform(size=(n_trajectories, 1)) > cdf).sum(1), mdp.n_states - 1)
        np.add.at(counts, (states, actions, nxt), mdp.gamma**t)
        states = nxt
    return counts / counts.sum()
