"""Tests for airl_wrappers.tabular: soft VI, the AIRL discriminator, the generator, transfer."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from airl_wrappers import tabular as tb
from airl_wrappers import tabular_mdp as tm

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "tabular_mdp.py"


def switch_mdp(gamma: float = 0.5) -> tm.TabularMDP:
    """Two states, action 0 stays and action 1 switches; reward 1 in state 0, start in 1."""
    transitions = np.zeros((2, 2, 2))
    transitions[0, 0, 0] = transitions[1, 0, 1] = 1.0
    transitions[0, 1, 1] = transitions[1, 1, 0] = 1.0
    reward = np.array([[1.0, 1.0], [0.0, 0.0]])
    return tm.TabularMDP(transitions, reward, np.array([0.0, 1.0]), gamma)


def deterministic_mdp(n_states: int, n_actions: int, seed: int) -> tm.TabularMDP:
    """Action 0 stays, action 1 walks a cycle, the others jump at random: App. C's setting."""
    nxt = np.random.default_rng(seed).integers(0, n_states, size=(n_states, n_actions))
    nxt[:, 0], nxt[:, 1] = np.arange(n_states), (np.arange(n_states) + 1) % n_states
    transitions = np.zeros((n_states, n_actions, n_states))
    transitions[np.arange(n_states)[:, None], np.arange(n_actions)[None, :], nxt] = 1.0
    base = tm.random_mdp(n_states, n_actions, seed=seed)
    return dataclasses.replace(base, transitions=transitions)


# --- soft value iteration and visitations -------------------------------------------------


def test_soft_vi_matches_closed_form_on_switch_mdp() -> None:
    gamma = 0.5
    result = tm.soft_value_iteration(switch_mdp(gamma).transitions, switch_mdp().reward, gamma)
    # By symmetry of the two actions, V(0) = 1 + V(1) and V(1) = gamma V(1) + log(1 + e^gamma).
    v1 = math.log(1.0 + math.exp(gamma)) / (1.0 - gamma)
    np.testing.assert_allclose(result.v, [1.0 + v1, v1], atol=1e-8)
    # Staying in 0 / switching out of 1 is worth gamma more, so both have prob e^g / (1 + e^g).
    p = math.exp(gamma) / (1.0 + math.exp(gamma))
    np.testing.assert_allclose(result.policy, [[p, 1 - p], [1 - p, p]], atol=1e-8)
    np.testing.assert_allclose(result.q[1], [gamma * v1, gamma * (v1 + 1.0)], atol=1e-8)


def test_soft_vi_finite_horizon_backups_by_hand() -> None:
    mdp = switch_mdp(0.5)
    zero = tm.soft_value_iteration(mdp.transitions, mdp.reward, mdp.gamma, n_iters=0)
    np.testing.assert_allclose(zero.policy, 0.5)
    one = tm.soft_value_iteration(mdp.transitions, mdp.reward, mdp.gamma, n_iters=1)
    np.testing.assert_allclose(one.v, [1.0 + math.log(2.0), math.log(2.0)])
    two = tm.soft_value_iteration(mdp.transitions, mdp.reward, mdp.gamma, n_iters=2)
    v0 = math.log(math.exp(1.0 + 0.5 * (1.0 + math.log(2.0))) + math.exp(1.0 + 0.5 * math.log(2)))
    assert two.v[0] == pytest.approx(v0)


def test_soft_vi_entropy_weight_rescales() -> None:
    # alpha-soft VI on r equals alpha times 1-soft VI on r / alpha, with the same policy.
    mdp = tm.random_mdp(5, 3, seed=3)
    alpha = 0.3
    hot = tm.soft_value_iteration(mdp.transitions, mdp.reward, mdp.gamma, ent_coef=alpha)
    cold = tm.soft_value_iteration(mdp.transitions, mdp.reward / alpha, mdp.gamma)
    np.testing.assert_allclose(hot.v, alpha * cold.v, atol=1e-8)
    np.testing.assert_allclose(hot.policy, cold.policy, atol=1e-8)


def test_visitation_by_hand() -> None:
    mdp = switch_mdp(0.5)
    uniform = np.full((2, 2), 0.5)
    # From state 1 the uniform policy is at (1/2, 1/2) from t = 1 on: d = e_1 + (g / (1-g)) / 2.
    np.testing.assert_allclose(tm.visitation(mdp, uniform).sum(1), [0.5, 1.5])
    np.testing.assert_allclose(tm.visitation(mdp, uniform, horizon=2).sum(1), [0.25, 1.25])
    assert tm.expected_return(mdp, uniform) == pytest.approx(0.5)
    weights = tm.transition_weights(mdp, uniform)
    assert weights.sum() == pytest.approx(1.0)
    assert weights[1, 1, 0] == pytest.approx(1.5 * 0.5 / 2.0)  # d(1) pi(switch|1) T(0|1,switch)


def test_finite_horizon_visitation_tends_to_discounted() -> None:
    mdp = tm.random_mdp(6, 2, seed=1)
    policy = tm.soft_value_iteration(mdp.transitions, mdp.reward, mdp.gamma).policy
    long = tm.visitation(mdp, policy, horizon=400)
    np.testing.assert_allclose(long, tm.visitation(mdp, policy), atol=1e-10)
    assert long.sum() == pytest.approx(1.0 / (1.0 - mdp.gamma))


# --- the discriminator ------------------------------------------------------------------


def test_f_and_logit_by_hand() -> None:
    transitions = np.zeros((2, 2, 2))
    transitions[0, :] = [0.25, 0.75]
    transitions[1, :] = [1.0, 0.0]
    g, h, gamma = np.array([1.0, -1.0]), np.array([2.0, 4.0]), 0.5
    f = tb.airl_f(g, h, transitions, gamma, "sample")
    # f(s, a, s') = g(s) + gamma h(s') - h(s)
    np.testing.assert_allclose(f[0, 0], [1 + 1 - 2, 1 + 2 - 2])
    np.testing.assert_allclose(f[1, 1], [-1 + 1 - 4, -1 + 2 - 4])
    expected = tb.airl_f(g, h, transitions, gamma, "expected")
    np.testing.assert_allclose(expected[0, 1], 1 + 0.5 * (0.25 * 2 + 0.75 * 4) - 2)
    np.testing.assert_allclose(expected[1, 0], -1 + 0.5 * 2 - 4)
    policy = np.array([[0.25, 0.75], [0.5, 0.5]])
    logit = tb.discriminator_logit(f, policy)
    assert logit[0, 0, 1] == pytest.approx(1.0 - math.log(0.25))
    d = math.exp(1.0) / (math.exp(1.0) + 0.25)  # D = exp(f) / (exp(f) + pi)
    assert 1.0 / (1.0 + math.exp(-logit[0, 0, 1])) == pytest.approx(d)
    g_sa = np.array([[1.0, 3.0], [0.0, -2.0]])
    assert tb.airl_f(g_sa, h, transitions, gamma, "sample")[0, 1, 0] == pytest.approx(3 + 1 - 2)


def test_shaping_modes_agree_on_deterministic_dynamics() -> None:
    mdp = deterministic_mdp(5, 3, seed=0)
    g, h = np.arange(5.0), np.sin(np.arange(5.0))
    sample = tb.airl_f(g, h, mdp.transitions, 0.9, "sample")
    expected = tb.airl_f(g, h, mdp.transitions, 0.9, "expected")
    reached = mdp.transitions > 0
    np.testing.assert_allclose(sample[reached], expected[reached])


@pytest.mark.parametrize("shaping", ["expected", "sample"])
@pytest.mark.parametrize("state_only", [True, False])
def test_loss_gradient_matches_finite_differences(shaping: tb.Shaping, state_only: bool) -> None:
    mdp = tm.random_mdp(4, 3, seed=2)
    rng = np.random.default_rng(0)
    expert = tm.transition_weights(
        mdp, tm.soft_value_iteration(mdp.transitions, mdp.reward, mdp.gamma).policy
    )
    policy = rng.dirichlet(np.ones(3), size=4)
    generated = tm.transition_weights(mdp, policy)
    g = rng.normal(size=4 if state_only else (4, 3))
    h = rng.normal(size=4)

    def loss(g_: np.ndarray, h_: np.ndarray) -> float:
        return tb.airl_loss_and_grads(g_, h_, policy, expert, generated, mdp, shaping)[0]

    _, d_g, d_h = tb.airl_loss_and_grads(g, h, policy, expert, generated, mdp, shaping)
    eps = 1e-6
    for array, grad, is_g in ((g, d_g, True), (h, d_h, False)):
        for idx in np.ndindex(array.shape):
            bump = np.zeros_like(array)
            bump[idx] = eps
            args_up = (g + bump, h) if is_g else (g, h + bump)
            args_dn = (g - bump, h) if is_g else (g, h - bump)
            numeric = (loss(*args_up) - loss(*args_dn)) / (2 * eps)
            assert grad[idx] == pytest.approx(numeric, abs=1e-7)


# --- the generator ----------------------------------------------------------------------


def test_generator_properties() -> None:
    mdp = tm.random_mdp(16, 4, gamma=0.8, seed=7)
    transitions = mdp.transitions
    assert transitions.shape == (16, 4, 16) and mdp.gamma == 0.8
    np.testing.assert_allclose(transitions.sum(axis=-1), 1.0)
    assert (transitions >= 0).all()
    diag = np.arange(16)
    assert (transitions[diag, :, diag] > 0).all()  # self-transitions everywhere
    off_diagonal = np.broadcast_to(~np.eye(16, dtype=bool)[:, None, :], transitions.shape)
    assert (transitions[off_diagonal] == 0).mean() == pytest.approx(0.8, abs=0.05)
    # exp(U[0, 1]) weights: within a row no kept entry is more than e times another.
    for row in transitions.reshape(-1, 16):
        kept = row[row > 0]
        assert kept.max() / kept.min() <= math.e + 1e-12
    assert (mdp.reward[0] == 1.0).all() and (mdp.reward[1:] == 0.0).all()
    np.testing.assert_array_equal(mdp.initial, np.eye(16)[1])
    assert tm.is_decomposable(transitions) and tm.is_strongly_connected(transitions)


def test_generator_is_deterministic_under_seed() -> None:
    a = tm.random_mdp(16, 4, seed=11).transitions
    np.testing.assert_array_equal(a, tm.random_mdp(16, 4, seed=11).transitions)
    assert not np.array_equal(a, tm.random_mdp(16, 4, seed=12).transitions)
    rng_a, rng_b = np.random.default_rng(5), np.random.default_rng(5)
    np.testing.assert_array_equal(
        tm.random_transitions(6, 2, seed=rng_a), tm.random_transitions(6, 2, seed=rng_b)
    )


def test_decomposability_needs_the_self_transitions() -> None:
    # The pure switch (0 -> 1 -> 0) links no pair of states; a self-loop links them.
    switch = np.zeros((2, 1, 2))
    switch[0, 0, 1] = switch[1, 0, 0] = 1.0
    assert tm.is_strongly_connected(switch) and not tm.is_decomposable(switch)
    assert tm.is_decomposable(switch_mdp().transitions)
    # Two separate self-looping islands are neither connected nor decomposable.
    islands = np.zeros((2, 1, 2))
    islands[0, 0, 0] = islands[1, 0, 1] = 1.0
    assert not tm.is_decomposable(islands) and not tm.is_strongly_connected(islands)


# --- transfer ----------------------------------------------------------------------------


def test_transfer_score_bounds() -> None:
    mdp = tm.random_mdp(8, 3, seed=4)
    uniform = np.full((8, 3), 1.0 / 3.0)
    r_uniform = tm.expected_return(mdp, uniform)
    optimal = tm.soft_value_iteration(mdp.transitions, mdp.reward, mdp.gamma).policy
    r_optimal = tm.expected_return(mdp, optimal)
    assert r_optimal > r_uniform
    assert tb.normalised_score(r_uniform, r_uniform, r_optimal) == 0.0
    assert tb.normalised_score(r_optimal, r_uniform, r_optimal) == 1.0
    # A constant reward induces the uniform policy (score 0); a shifted true reward the optimum.
    const = tm.soft_value_iteration(mdp.transitions, np.full((8, 3), 2.0), mdp.gamma).policy
    score = tb.normalised_score(tm.expected_return(mdp, const), r_uniform, r_optimal)
    assert score == pytest.approx(0.0, abs=1e-9)
    shifted = tm.soft_value_iteration(mdp.transitions, mdp.reward - 3.0, mdp.gamma).policy
    score = tb.normalised_score(tm.expected_return(mdp, shifted), r_uniform, r_optimal)
    assert score == pytest.approx(1.0, abs=1e-9)


def test_transfer_curve_starts_uniform_and_converges() -> None:
    mdp = tm.random_mdp(8, 3, seed=4)
    curve = tb.transfer_curve(mdp, mdp.reward, n_steps=80)
    assert curve[0] == pytest.approx(tm.expected_return(mdp, np.full((8, 3), 1.0 / 3.0)))
    optimal = tm.soft_value_iteration(mdp.transitions, mdp.reward, mdp.gamma).policy
    assert curve[-1] == pytest.approx(tm.expected_return(mdp, optimal), rel=1e-3)
    k = 5
    direct = tm.soft_value_iteration(mdp.transitions, mdp.reward, mdp.gamma, n_iters=k).policy
    assert curve[k] == pytest.approx(tm.expected_return(mdp, direct))


def test_sampled_demonstrations_approach_exact_weights() -> None:
    mdp = tm.random_mdp(6, 2, seed=0)
    policy = tm.soft_value_iteration(mdp.transitions, mdp.reward, mdp.gamma).policy
    sampled = tm.sample_transition_weights(mdp, policy, 4000, horizon=60, seed=0)
    assert sampled.sum() == pytest.approx(1.0)
    assert (sampled[mdp.transitions == 0] == 0).all()
    assert 0.5 * np.abs(sampled - tm.transition_weights(mdp, policy)).sum() < 0.05


# --- AIRL end to end ---------------------------------------------------------------------


def test_airl_recovers_reward_and_value_on_one_seed() -> None:
    """The 1-seed experiment in-process: App. C's g = r + c, h = V* + c and the transfer gap."""
    rng = np.random.default_rng(0)
    mdp = tm.random_mdp(16, 4, seed=rng)
    test = dataclasses.replace(mdp, transitions=tm.random_transitions(16, 4, seed=rng))
    expert = tm.soft_value_iteration(mdp.transitions, mdp.reward, mdp.gamma)
    demos = tm.transition_weights(mdp, expert.policy)
    state_only = tb.train_airl(mdp, demos, tb.AIRLConfig(state_only=True))
    state_action = tb.train_airl(mdp, demos, tb.AIRLConfig(state_only=False))
    assert tb.pearson(state_only.g, mdp.reward[:, 0]) >= 0.99
    assert tb.pearson(state_only.h, expert.v) >= 0.99
    np.testing.assert_allclose(state_only.policy, expert.policy, atol=1e-3)
    # Right up to a constant, and not only correlated: the gap g(0) - g(s) is r(0) - r(s) = 1.
    np.testing.assert_allclose(state_only.g[0] - state_only.g[1:], 1.0, atol=0.02)

    uniform = tm.expected_return(test, np.full((16, 4), 0.25))
    optimal_policy = tm.soft_value_iteration(test.transitions, test.reward, test.gamma).policy
    optimal = tm.expected_return(test, optimal_policy)

    def score(reward: np.ndarray) -> float:
        policy = tm.soft_value_iteration(test.transitions, reward, test.gamma).policy
        return tb.normalised_score(tm.expected_return(test, policy), uniform, optimal)

    assert score(state_only.reward()) >= 0.98
    assert score(state_action.reward()) < score(state_only.reward()) - 0.3


def test_sample_shaping_recovers_reward_with_deterministic_dynamics() -> None:
    # App. C's theorem is for deterministic T, where the single-sample f is exact.
    mdp = deterministic_mdp(8, 3, seed=1)
    expert = tm.soft_value_iteration(mdp.transitions, mdp.reward, mdp.gamma)
    demos = tm.transition_weights(mdp, expert.policy)
    result = tb.train_airl(mdp, demos, tb.AIRLConfig(shaping="sample"))
    assert tb.pearson(result.g, mdp.reward[:, 0]) >= 0.99
    assert tb.pearson(result.h, expert.v) >= 0.99


@pytest.mark.slow
@pytest.mark.parametrize("size", [(16, 4), (25, 5)])
def test_example_one_seed_meets_thresholds(tmp_path: Path, size: tuple[int, int]) -> None:
    out = tmp_path / "summary.json"
    cmd = [sys.executable, str(EXAMPLE), "--seeds", "1", "--json", str(out)]
    cmd += ["--n-states", str(size[0]), "--n-actions", str(size[1])]
    subprocess.run(cmd, check=True, capture_output=True, timeout=600)  # a busy CI machine
    summary = json.loads(out.read_text())
    for key in ("state_only_corr", "transfer_state_only"):
        assert summary[key] >= (0.99 if key.endswith("corr") else 0.98)
        assert min(summary["per_seed"][key]) == summary[key]
    assert summary["transfer_state_action"] < summary["transfer_state_only"] - 0.3
    assert summary["runtime_s"] > 0.0  # reported; how long it takes is benchmarks' business
