"""Observation scaling inside the reward model: what each choice does off the data."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from gymnasium import spaces

from airl_wrappers.obs_scaling import (
    RunningMoments,
    bounds_scale,
    check_obs_scaling,
    initial_scale,
    running_dims,
)
from airl_wrappers.reward_net import RewardNet, RewardNetConfig

ARENA = spaces.Box(np.array([-0.1, -0.1]), np.array([0.6, 0.6]), dtype=np.float64)
pytestmark = pytest.mark.filterwarnings("ignore:.*precision lowered")


def test_bounds_map_the_box_onto_minus_one_one_and_leave_infinite_dims() -> None:
    mean, std = bounds_scale(ARENA)
    np.testing.assert_allclose(mean, [0.25, 0.25])
    np.testing.assert_allclose(std, [0.35, 0.35])
    np.testing.assert_allclose((np.array([-0.1, 0.6]) - mean) / std, [-1.0, 1.0])
    half_open = spaces.Box(np.array([0.0, -np.inf, 2.0]), np.array([4.0, np.inf, 2.0]))
    mean, std = bounds_scale(half_open)
    np.testing.assert_allclose(mean, [2.0, 0.0, 0.0])  # zero width: left alone too
    np.testing.assert_allclose(std, [2.0, 1.0, 1.0])


def test_auto_is_bounds_where_finite_and_the_experts_statistics_elsewhere() -> None:
    half_open = spaces.Box(np.array([0.0, -np.inf, 2.0]), np.array([4.0, np.inf, 2.0]))
    expert = np.array([[1.0, 10.0, 2.0], [3.0, 14.0, 2.0]])  # dim 1: mean 12, std 2
    mean, std = initial_scale("auto", half_open, expert)
    np.testing.assert_allclose(mean, [2.0, 12.0, 2.0])  # dim 2 has zero width: the expert's
    np.testing.assert_allclose(std, [2.0, 2.0, 1e-6])
    np.testing.assert_array_equal(running_dims("auto", half_open), [False, True, True])
    np.testing.assert_array_equal(running_dims("running", ARENA), [True, True])
    assert running_dims("auto", ARENA) is None and running_dims("bounds", half_open) is None


def test_shrink_is_auto_that_never_divides_by_less_than_one() -> None:
    # dim 1 spreads wide (std 2: divided by 2), dim 2 is an almost constant contact (std
    # 0.005: divided by 1, where "auto" divides by 0.005 and makes 0.01 two whole units).
    space = spaces.Box(np.array([0.0, -np.inf, -np.inf]), np.array([4.0, np.inf, np.inf]))
    expert = np.array([[1.0, 10.0, 0.0], [3.0, 14.0, 0.01]])
    mean, std = initial_scale("shrink", space, expert)
    np.testing.assert_allclose(mean, [2.0, 12.0, 0.005])
    np.testing.assert_allclose(std, [2.0, 2.0, 1.0])
    np.testing.assert_allclose(initial_scale("auto", space, expert)[1], [2.0, 2.0, 0.005])
    np.testing.assert_array_equal(running_dims("shrink", space), [False, True, True])


def test_running_moments_equal_the_statistics_of_everything_seen() -> None:
    rng = np.random.default_rng(0)
    shapes = [(0, 1, 5), (4, 0.1, 50), (-2, 3, 1)]
    batches = [rng.normal(loc, scale, size=(n, 3)) for loc, scale, n in shapes]
    moments = RunningMoments(3)
    for batch in batches:
        moments.update(batch)
    moments.update(np.zeros((0, 3)))  # an empty batch changes nothing
    everything = np.concatenate(batches)
    np.testing.assert_allclose(moments.mean, everything.mean(0), rtol=1e-12)
    np.testing.assert_allclose(moments.std, everything.std(0), rtol=1e-12)
    restored = RunningMoments(3)
    restored.load_state_dict(moments.state_dict())
    np.testing.assert_array_equal(restored.std, moments.std)


@pytest.mark.parametrize("scaling", ["none", "bounds", "running"])
def test_a_state_far_outside_the_demonstrations_gives_a_bounded_g(scaling: str) -> None:
    # Demonstrations in a narrow band, as a near-deterministic expert's are (x-std 0.001).
    rng = np.random.default_rng(0)
    expert = np.column_stack([0.3 + 0.001 * rng.standard_normal(500), rng.uniform(0, 0.5, 500)])
    far = np.array([[0.3 + 100 * 0.0035, 0.25]])  # 100x the band's width away, in the arena
    config = RewardNetConfig(2, 2, g_hidden=(32, 32))

    def g_at_far_state(how: str) -> float:
        mean, std = initial_scale(how, ARENA, expert)
        if how == "running":  # the callback adds every rollout's policy observations
            moments = RunningMoments(2)
            for batch in (expert, rng.uniform(-0.1, 0.6, size=(2048, 2))):
                moments.update(batch)
            mean, std = moments.mean, moments.std
        torch.manual_seed(0)
        net = RewardNet(config, mean, std)
        with torch.no_grad():
            return float(net.g(torch.as_tensor(far, dtype=torch.float32)).abs().max())

    assert np.isfinite(g_at_far_state(scaling)) and g_at_far_state(scaling) < 5.0
    # The expert's statistics put that state ~350 σ out, and an (untrained) g follows.
    assert g_at_far_state("expert") > 20 * g_at_far_state(scaling)


def test_unknown_scaling_is_named() -> None:
    with pytest.raises(ValueError, match="obs_scaling must be one of"):
        check_obs_scaling("standard")
