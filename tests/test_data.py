"""Shipped demonstrations: the manifest tells the truth about every file."""

from __future__ import annotations

import gymnasium as gym
import pytest

import airl_wrappers.envs  # noqa: F401  (registers our env ids)
from airl_wrappers import Demonstrations
from airl_wrappers.data import demos_path, manifest

ENTRIES = manifest()


def test_something_is_shipped() -> None:
    assert "Pendulum-v1" in ENTRIES


@pytest.mark.parametrize("env_id", sorted(ENTRIES))
def test_manifest_matches_the_demonstrations(env_id: str) -> None:
    entry = ENTRIES[env_id]
    demos = Demonstrations.load(demos_path(env_id))
    returns = demos.returns()
    assert len(demos) == entry["episodes"]
    assert demos.n_transitions == entry["transitions"]
    assert returns.mean() == pytest.approx(entry["demo_return_mean"], rel=1e-9)
    assert returns.std() == pytest.approx(entry["demo_return_std"], rel=1e-9)
    assert entry["random_return_mean"] < entry["demo_return_mean"]
    env = gym.make(env_id)
    demos.validate(env.observation_space, env.action_space)


def test_unknown_env_names_what_is_shipped() -> None:
    with pytest.raises(FileNotFoundError, match="shipped: .*Pendulum-v1"):
        demos_path("NoSuchEnv-v0")
