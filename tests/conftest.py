"""Shared fixtures: small demonstration sets made on the spot (no expert needed)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from airl_wrappers import Demonstrations, collect_demonstrations


def pendulum_controller(obs: np.ndarray) -> np.ndarray:
    """A crude energy-pumping swing-up: good enough to differ from a random policy."""
    cos, sin, vel = obs
    return np.array([np.clip(-2.0 * sin - 0.5 * vel if cos > 0.5 else 2.0 * np.sign(vel), -2, 2)])


@pytest.fixture(scope="session")
def pendulum_demos() -> Demonstrations:
    return collect_demonstrations(pendulum_controller, gym.make("Pendulum-v1"), 4, seed=0)


@pytest.fixture(scope="session")
def cartpole_demos() -> Demonstrations:
    def policy(obs: np.ndarray) -> int:
        return int(obs[2] + 0.5 * obs[3] > 0)

    env = gym.make("CartPole-v1", max_episode_steps=60)
    return collect_demonstrations(policy, env, 4, seed=0)
