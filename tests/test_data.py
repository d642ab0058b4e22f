"""Shipped demonstrations: the manifest tells the truth about every file."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import PPO

import airl_wrappers.data
import airl_wrappers.envs  # noqa: F401  (registers our env ids)
from airl_wrappers import Demonstrations, DemonstrationsError
from airl_wrappers.data import cache, demo_file_name, demos_key, demos_path, manifest
from airl_wrappers.data.cache import roll_out_expert
from airl_wrappers.expert_policy import GaussianExpert

ENTRIES = manifest()


def test_something_is_shipped() -> None:
    assert "Pendulum-v1" in ENTRIES


@pytest.mark.parametrize("key", sorted(ENTRIES))
def test_manifest_matches_the_demonstrations(key: str) -> None:
    entry = ENTRIES[key]
    env_id, _, variant = key.partition(":")
    demos = Demonstrations.load(demos_path(key))  # any key: HalfCheetah-v5:strong's too
    if variant == "sampled":
        assert demos_path(env_id, sampled=True) == demos_path(key)
    returns = demos.returns()
    assert len(demos) == entry["episodes"]
    assert entry["random_return_mean"] < entry["demo_return_mean"]
    if variant:
        assert entry["stochastic_actions"] and all(ep.acts.std() > 0 for ep in demos.episodes)
    if "expert_file" in entry:  # generated here: another machine's MuJoCo may differ a little
        slack = 4 * entry["demo_return_std"] / np.sqrt(entry["episodes"])
        assert returns.mean() == pytest.approx(entry["demo_return_mean"], abs=slack)
    else:
        assert demos.n_transitions == entry["transitions"]
        assert returns.mean() == pytest.approx(entry["demo_return_mean"], rel=1e-9)
        assert returns.std() == pytest.approx(entry["demo_return_std"], rel=1e-9)
    env = gym.make(env_id)
    demos.validate(env.observation_space, env.action_space)


def test_sampled_sets_sit_beside_the_default_under_their_own_key(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    entries = {
        "A-v0": {"stochastic_actions": False},
        "A-v0:sampled": {"stochastic_actions": True},
        "B-v0": {"stochastic_actions": True},
        "C-v0": {"stochastic_actions": False},
    }
    monkeypatch.setattr(airl_wrappers.data, "manifest", lambda: entries)
    assert demos_key("A-v0") == "A-v0" and demos_key("A-v0", sampled=True) == "A-v0:sampled"
    assert demos_key("B-v0", sampled=True) == "B-v0"  # its only set is of sampled actions
    with pytest.raises(FileNotFoundError, match="'C-v0'.*deterministic actions.*sampled=False"):
        demos_key("C-v0", sampled=True)
    assert demos_key("D-v0", sampled=True) == "D-v0"  # none at all: demos_path's own error
    assert demo_file_name("ns/A-v0:sampled") == "ns__A-v0.sampled.npz"


def test_unknown_env_names_what_is_shipped() -> None:
    with pytest.raises(FileNotFoundError, match="shipped: .*Pendulum-v1"):
        demos_path("NoSuchEnv-v0")


def test_an_expert_shipped_instead_of_demonstrations_generates_them_once(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    env_id = "MountainCarContinuous-v0"  # nothing shipped for it
    experts = tmp_path / "experts"
    experts.mkdir()
    model = PPO("MlpPolicy", gym.make(env_id), seed=0)
    expert_file = GaussianExpert.from_sb3(model).save(experts / "car.npz")
    reference = roll_out_expert(env_id, expert_file, 2, seed=5)
    returns = reference.returns()
    entry = {"expert_file": "car.npz", "demo_seed": 5, "episodes": 2}
    entry |= {"demo_return_mean": returns.mean(), "demo_return_std": returns.std()}
    monkeypatch.setattr(airl_wrappers.data, "manifest", lambda: {env_id: entry})
    monkeypatch.setattr(cache, "EXPERTS_DIR", experts)
    monkeypatch.setenv("AIRL_WRAPPERS_CACHE", str(tmp_path / "cache"))
    path = demos_path(env_id)
    assert (
        path.parent == tmp_path / "cache"
        and "generating 2 demonstrations" in capsys.readouterr().err
    )
    demos = Demonstrations.load(path)
    np.testing.assert_array_equal(demos.returns(), returns)  # the seed fixes every episode
    assert all(ep.acts.std() > 0 for ep in demos.episodes)  # sampled, not the mean action
    stamp = path.stat().st_mtime_ns
    assert demos_path(env_id) == path and capsys.readouterr().err == ""  # once
    assert path.stat().st_mtime_ns == stamp
    # a set that does not return what the manifest recorded is refused, naming the cause
    entry["demo_return_mean"] = returns.mean() + 1000
    with pytest.raises(DemonstrationsError, match="simulator differs"):
        demos_path(env_id)
    # another expert gets another cache file, never the old set
    GaussianExpert.from_sb3(PPO("MlpPolicy", gym.make(env_id), seed=1)).save(expert_file)
    entry["demo_return_mean"] = roll_out_expert(env_id, expert_file, 2, seed=5).returns().mean()
    assert demos_path(env_id) != path
    expert_file.unlink()
    with pytest.raises(
        DemonstrationsError, match="car.npz for MountainCarContinuous-v0, and it is missing"
    ):
        demos_path(env_id)
