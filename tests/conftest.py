"""Shared fixtures: small demonstration sets made on the spot (no expert needed)."""

from __future__ import annotations

import subprocess
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import settings

from airl_wrappers import AIRLCallback, Demonstrations, collect_demonstrations

ROOT = Path(__file__).resolve().parents[1]
# Hypothesis keeps no example database: no .hypothesis/ in the checkout, and no test whose
# outcome depends on what an earlier run found.
settings.register_profile("airl-wrappers", database=None)
settings.load_profile("airl-wrappers")
# Paths that tools write into the working directory on their own: Hypothesis keeps its
# constants cache in .hypothesis/ even without a database, and MuJoCo logs a deprecation in
# Gymnasium's own half_cheetah.xml to MUJOCO_LOG.TXT. Both are gitignored; a fresh clone has
# neither, so they must not count as files a test wrote.
CACHES = (
    ".pytest_cache/",
    ".mypy_cache/",
    ".ruff_cache/",
    "__pycache__/",
    ".hypothesis/",
    "MUJOCO_LOG.TXT",
)


def untracked() -> set[str] | None:
    """Untracked paths of the checkout (folders collapsed), or None outside a git checkout."""
    try:
        out = subprocess.run(
            ["git", "ls-files", "--others", "--directory", "--no-empty-directory"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        ).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    return {line for line in out.splitlines() if not line.endswith(CACHES)}


def pytest_sessionstart(session: pytest.Session) -> None:
    session.config.stash[UNTRACKED] = untracked()


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    """Fail the run if the tests left new files in the checkout (they belong in tmp_path)."""
    before, after = session.config.stash.get(UNTRACKED, None), untracked()
    if before is None or after is None or not (new := sorted(after - before)):
        return
    print(f"\ntests wrote into the checkout (use tmp_path): {', '.join(new)}")
    session.exitstatus = pytest.ExitCode.TESTS_FAILED


UNTRACKED = pytest.StashKey[set[str] | None]()


def constant_pendulum_reward(path: Path, value: float) -> Path:
    """A Pendulum reward file whose g is ``value`` everywhere (h is 0)."""
    import torch

    from airl_wrappers.reward_file import save_reward_file
    from airl_wrappers.reward_net import RewardNet, RewardNetConfig

    env = gym.make("Pendulum-v1")
    net = RewardNet(RewardNetConfig(3, 1, state_only=True))
    with torch.no_grad():
        for p in net.parameters():
            p.zero_()
        last = net.g_net[-1]
        assert isinstance(last, torch.nn.Linear)
        last.bias.fill_(value)
    path.parent.mkdir(parents=True, exist_ok=True)
    return save_reward_file(path, net, env.observation_space, env.action_space)


def linear_pendulum_reward(
    path: Path, weights: list[float], extra: dict[str, Any] | None = None
) -> Path:
    """A Pendulum reward file whose g is ``weights`` · s (3 weights, state-only) or
    ``weights`` · (s, a) (4 weights, state-action), with no bias; h keeps its initial weights;
    ``extra`` is its metadata's, as the callback's ``rounds``."""
    import torch

    from airl_wrappers.reward_file import save_reward_file
    from airl_wrappers.reward_net import RewardNet, RewardNetConfig

    env = gym.make("Pendulum-v1")
    config = RewardNetConfig(3, 1, state_only=len(weights) == 3, g_hidden=())
    net = RewardNet(config)
    with torch.no_grad():
        layer = net.g_net[0]
        assert isinstance(layer, torch.nn.Linear)
        layer.weight.copy_(torch.tensor([weights]))
        layer.bias.zero_()
    path.parent.mkdir(parents=True, exist_ok=True)
    return save_reward_file(path, net, env.observation_space, env.action_space, extra)


class StopPhase(Exception):
    """Raised by `capture_phases`'s stand-in for train_phase once it has seen its phase."""


def capture_phases(
    monkeypatch: pytest.MonkeyPatch, *modules: Any, stop: Callable[[Any], bool] = lambda _: True
) -> list[Any]:
    """Replace ``train_phase`` in ``modules`` by a stand-in that records each phase and raises
    `StopPhase` at the first one ``stop`` accepts (by default the first of all); the phases it
    lets pass return None, as if trained."""
    phases: list[Any] = []

    def capture(workdir: Path, phase: Any, seed: int) -> Any:
        phases.append(phase)
        if stop(phase):
            raise StopPhase

    for module in modules:
        monkeypatch.setattr(module, "train_phase", capture)
    return phases


def resumed_callback(
    demonstrations: Demonstrations, state: dict[str, Any], model: Any, **kwargs: Any
) -> AIRLCallback:
    """``AIRLCallback(demonstrations, **kwargs)`` given ``state`` before ``model`` sets it up,
    as a resumed run's callback is (the state is applied at set-up)."""
    callback = AIRLCallback(demonstrations, **kwargs)
    callback.load_state_dict(state)
    callback.init_callback(model)
    return callback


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
