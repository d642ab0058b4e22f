"""Tests for airl_wrappers.metrics: Pearson correlation and the EPIC distance, against hand
computations and the invariances EPIC is defined by (Gleave et al., ICLR 2021)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from gymnasium import spaces

import airl_wrappers
from airl_wrappers import tabular
from airl_wrappers.metrics import auc, canonicalize, epic_distance, pearson

GAMMA = 0.9


def continuous_coverage(n: int = 400, seed: int = 0) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    obs = rng.normal(size=(n, 3))
    return obs, rng.normal(size=(n, 2)), obs + 0.3 * rng.normal(size=(n, 3))


def reward(obs: np.ndarray, acts: np.ndarray, next_obs: np.ndarray) -> np.ndarray:
    return np.sin(obs @ [1.0, 2.0, -1.0]) + (acts**2).sum(axis=1) * next_obs[:, 0]


def potential(obs: np.ndarray) -> np.ndarray:
    return 20.0 * np.cos(obs.sum(axis=1)) + 5.0 * (obs**2).sum(axis=1)


# --- pearson ------------------------------------------------------------------------------


def test_pearson_hand_example() -> None:
    # Centred: x -> (-1, 0, 1), y -> (-1, 1, 0); covariance sum 1, squared norms 2 and 2.
    assert pearson(np.array([1.0, 2.0, 3.0]), np.array([1.0, 3.0, 2.0])) == pytest.approx(0.5)
    assert pearson(np.array([[1.0, 2.0], [3.0, 4.0]]), np.array([8.0, 6.0, 4.0, 2.0])) == (
        pytest.approx(-1.0)
    )


def test_pearson_of_a_constant_array_is_nan_as_before_the_move() -> None:
    with np.errstate(invalid="ignore", divide="ignore"):
        assert math.isnan(pearson(np.ones(4), np.arange(4.0)))


def test_pearson_is_still_importable_from_tabular_and_the_package() -> None:
    assert tabular.pearson is pearson
    assert airl_wrappers.pearson is pearson
    assert airl_wrappers.epic_distance is epic_distance


# --- auc ----------------------------------------------------------------------------------


def test_auc_counts_the_pairs_ranked_right_with_ties_as_half() -> None:
    # pairs (p, n): 3 > 1, 3 > 2, 3 = 3 (half), 0 < all three -> (1 + 1 + 0.5 + 0) / 6
    assert auc([3.0, 0.0], [1.0, 2.0, 3.0]) == pytest.approx(2.5 / 6)
    assert auc([5.0, 6.0], [1.0, 2.0]) == 1.0
    assert auc([1.0, 2.0], [5.0, 6.0]) == 0.0
    with pytest.raises(ValueError, match="each class"):
        auc([], [1.0])


# --- the hand-computed example ------------------------------------------------------------

# Three states 0, 1, 2 (1-D observations), actions 0 and 1, gamma = 1/2, and the transitions
# (s, a, s') = (0, 1, 1), (1, 0, 2), (2, 1, 0). D_S is uniform over the six obs and next_obs
# rows, {0, 1, 2} twice each: E[S] = 1, E[S^2] = 5/3. D_A is uniform over (1, 0, 1): E[A] = 2/3.
HAND_OBS, HAND_ACTS, HAND_NEXT = (
    np.array([0.0, 1.0, 2.0]),
    np.array([1, 0, 1]),
    np.array([1.0, 2.0, 0.0]),
)


def hand_a(obs: np.ndarray, acts: np.ndarray, next_obs: np.ndarray) -> np.ndarray:
    # R_a = a s' + s. With A, S' independent, E[R_a(s, A, S')] = E[A] E[S'] + s = 2/3 + s, so
    # C = a s' + s + (1/2)(2/3 + s') - (2/3 + s) - (1/2)(2/3 + 1) = a s' + s'/2 - 7/6:
    # (1 + 1/2 - 7/6, 0 + 1 - 7/6, 0 + 0 - 7/6) = (1/3, -1/6, -7/6).
    return acts * next_obs + obs


def hand_b(obs: np.ndarray, acts: np.ndarray, next_obs: np.ndarray) -> np.ndarray:
    # R_b = s^2: E[R_b(s, A, S')] = s^2, so C = s^2 + (1/2) s'^2 - s^2 - (1/2)(5/3)
    # = (s'^2 - 5/3) / 2: (-1/3, 7/6, -5/6).
    return obs**2


def test_canonical_rewards_match_the_hand_computation() -> None:
    canon_a, canon_b = (
        canonicalize(r, HAND_OBS, HAND_ACTS, HAND_NEXT, gamma=0.5, n_samples="exhaustive")
        for r in (hand_a, hand_b)
    )
    np.testing.assert_allclose(canon_a, [1 / 3, -1 / 6, -7 / 6], rtol=0, atol=1e-12)
    np.testing.assert_allclose(canon_b, [-1 / 3, 7 / 6, -5 / 6], rtol=0, atol=1e-12)


def test_epic_matches_the_hand_computation() -> None:
    # C_a = (2, -1, -7)/6 has mean -2/6, so centred it is (4, 1, -5)/6; C_b = (-2, 7, -5)/6
    # has mean 0. Covariance sum (-8 + 7 + 25)/36 = 24/36, squared norms 42/36 and 78/36, so
    # rho = 24 / sqrt(42 * 78) = 24 / (6 sqrt(91)) = 4 / sqrt(91) = 0.41931...
    # and EPIC = sqrt((1 - rho) / 2) = 0.538834...
    got = epic_distance(
        hand_a, hand_b, HAND_OBS, HAND_ACTS, HAND_NEXT, gamma=0.5, n_samples="exhaustive"
    )
    assert got == pytest.approx(math.sqrt((1 - 4 / math.sqrt(91)) / 2), rel=1e-12)
    assert got == pytest.approx(0.538834884408588, rel=1e-12)


def test_sampled_estimate_converges_to_the_exhaustive_one() -> None:
    # At M = 4000 the sampled E[A S'] (variance 2/3) has standard error sqrt(2/3 / M) = 0.013
    # and the sampled E[S] in the last term adds 0.006 after the factor 1/2: 0.08 is over 5
    # standard errors. Drawing A and S' from one coverage row instead of independently would
    # give E[A S'] = 1/3, not 2/3, and move every C by 1/3.
    sampled = canonicalize(hand_a, HAND_OBS, HAND_ACTS, HAND_NEXT, gamma=0.5, n_samples=4000)
    np.testing.assert_allclose(sampled, [1 / 3, -1 / 6, -7 / 6], rtol=0, atol=0.08)


def test_state_distribution_pools_the_obs_and_next_obs_rows() -> None:
    # R = s + s' gives E[R(s, A, S')] = s + E[S], so with gamma = 1/2
    # C = s + s' + (s' + E[S])/2 - (s + E[S]) - (E[S] + E[S])/2 = 3/2 (s' - E[S]). With obs
    # (0, 0, 1) and next_obs (1, 2, 2), the six pooled rows give E[S] = 1: C = (0, 3/2, 3/2).
    # (next_obs alone would give E[S] = 5/3, obs alone 1/3.)
    got = canonicalize(
        lambda o, a, n: o + n,
        np.array([0.0, 0.0, 1.0]),
        np.zeros(3),
        np.array([1.0, 2.0, 2.0]),
        gamma=0.5,
        n_samples="exhaustive",
    )
    np.testing.assert_allclose(got, [0.0, 1.5, 1.5], rtol=0, atol=1e-12)


def test_samples_are_seeded() -> None:
    def draw(seed: int) -> np.ndarray:
        return canonicalize(
            hand_a, HAND_OBS, HAND_ACTS, HAND_NEXT, gamma=0.5, n_samples=8, seed=seed
        )

    np.testing.assert_array_equal(draw(0), draw(0))
    assert not np.array_equal(draw(0), draw(1))


# --- invariances --------------------------------------------------------------------------


def test_shaped_and_rescaled_reward_is_at_distance_zero() -> None:
    obs, acts, next_obs = continuous_coverage()

    def shaped(o: np.ndarray, a: np.ndarray, n: np.ndarray) -> np.ndarray:
        return 2.5 * reward(o, a, n) + GAMMA * potential(n) - potential(o)

    # The shaping is large: without canonicalisation the two look far apart ...
    raw_rho = pearson(reward(obs, acts, next_obs), shaped(obs, acts, next_obs))
    assert math.sqrt((1 - raw_rho) / 2) > 0.3
    # ... but both rewards see the same draws and C is linear in R, so the shaping cancels
    # exactly up to rounding: 1 - rho ~ 1e-15 gives EPIC ~ 1e-8.
    assert epic_distance(reward, shaped, obs, acts, next_obs, gamma=GAMMA) < 1e-6
    # Shaped with the wrong discount, it is not equivalent any more.
    assert epic_distance(reward, shaped, obs, acts, next_obs, gamma=0.5) > 0.1


def test_negated_reward_is_at_distance_one() -> None:
    obs, acts, next_obs = continuous_coverage()
    negated = epic_distance(
        reward, lambda o, a, n: -reward(o, a, n), obs, acts, next_obs, gamma=GAMMA
    )
    assert negated == pytest.approx(1.0, abs=1e-9)


def test_independent_random_rewards_are_at_distance_sqrt_half() -> None:
    # Random tables over 30 states x 3 actions: rho ~ 0 with standard deviation ~ 1/sqrt(1400
    # distinct transitions), so EPIC ~ 0.707 +- 0.008 (measured over 40 seeds); 0.04 is 5 sd.
    rng = np.random.default_rng(3)
    table_a, table_b = rng.normal(size=(2, 30, 3, 30))
    obs, acts, next_obs = (
        rng.integers(30, size=2000),
        rng.integers(3, size=2000),
        rng.integers(30, size=2000),
    )
    got = epic_distance(
        lambda o, a, n: table_a[o, a, n],
        lambda o, a, n: table_b[o, a, n],
        obs,
        acts,
        next_obs,
        gamma=GAMMA,
    )
    assert got == pytest.approx(math.sqrt(0.5), abs=0.04)


def test_airl_f_and_its_disentangled_g_are_at_distance_zero() -> None:
    # f(s, a, s') = g(s, a) + gamma h(s') - h(s) is a shaping of g, so EPIC(g, f) = 0 up to
    # the float32 rounding of the network.
    torch = pytest.importorskip("torch")
    from airl_wrappers.reward_file import LearnedReward
    from airl_wrappers.reward_net import RewardNet, RewardNetConfig

    torch.manual_seed(0)
    net = RewardNet(RewardNetConfig(obs_dim=3, act_dim=1, state_only=False, g_hidden=(8,)))
    obs_space = spaces.Box(-np.inf, np.inf, (3,), np.float32)
    learned = LearnedReward(net, obs_space, spaces.Box(-2.0, 2.0, (1,), np.float32))
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(200, 3)).astype(np.float32)
    acts = rng.uniform(-2, 2, size=(200, 1)).astype(np.float32)
    next_obs = (obs + rng.normal(size=(200, 3))).astype(np.float32)

    def f(o: np.ndarray, a: np.ndarray, n: np.ndarray) -> np.ndarray:
        return learned(o, a) + 0.95 * learned.h(n) - learned.h(o)

    assert epic_distance(learned, f, obs, acts, next_obs, gamma=0.95, n_samples=64) < 1e-2
    assert epic_distance(learned, f, obs, acts, next_obs, gamma=0.5, n_samples=64) > 0.05


# --- errors -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"acts": np.zeros((5, 2))}, "rows: pass one per transition"),
        (
            {"obs": np.zeros((0, 3)), "acts": np.zeros((0, 2)), "next_obs": np.zeros((0, 3))},
            "needs 2",
        ),
        ({"next_obs": np.zeros((400, 4))}, "make them match"),
        ({"obs": np.float64(1.0)}, "must be batches"),
        ({"gamma": 1.5}, r"in \[0, 1\]"),
        ({"gamma": -0.1}, r"in \[0, 1\]"),
        ({"gamma": float("nan")}, r"in \[0, 1\]"),
        ({"n_samples": 0}, "positive int or 'exhaustive'"),
        ({"n_samples": "all"}, "positive int or 'exhaustive'"),
    ],
)
def test_bad_inputs_are_named(change: dict[str, object], message: str) -> None:
    obs, acts, next_obs = continuous_coverage()
    kwargs: dict[str, object] = {"obs": obs, "acts": acts, "next_obs": next_obs, "gamma": GAMMA}
    kwargs.update(change)
    with pytest.raises(ValueError, match=message):
        epic_distance(reward, reward, **kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "bad",
    [lambda o, a, n: reward(o, a, n)[:, None], lambda o, a, n: np.float64(1.0)],
    ids=["column", "scalar"],
)
def test_reward_of_the_wrong_shape_is_named(bad: object) -> None:
    obs, acts, next_obs = continuous_coverage()
    with pytest.raises(ValueError, match=r"reward_b returned shape .* shape \(\d+,\)"):
        epic_distance(reward, bad, obs, acts, next_obs, gamma=GAMMA)  # type: ignore[arg-type]


def test_non_finite_reward_is_named() -> None:
    obs, acts, next_obs = continuous_coverage()
    with pytest.raises(ValueError, match="reward_a returned nan or inf"):
        epic_distance(
            lambda o, a, n: np.full(len(o), np.nan), reward, obs, acts, next_obs, gamma=GAMMA
        )


@pytest.mark.parametrize(
    "constant",
    [lambda o, a, n: np.zeros(len(o)), lambda o, a, n: GAMMA * potential(n) - potential(o)],
    ids=["zero", "shaped-zero"],
)
def test_constant_canonical_reward_is_refused(constant: object) -> None:
    # A shaped constant canonicalises to a constant, whose correlation is undefined (0/0).
    obs, acts, next_obs = continuous_coverage()
    with pytest.raises(ValueError, match="reward_b is constant after canonicalisation"):
        epic_distance(reward, constant, obs, acts, next_obs, gamma=GAMMA)  # type: ignore[arg-type]
