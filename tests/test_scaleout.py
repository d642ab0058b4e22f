"""Scale-out: AIRL with envs in subprocesses (SubprocVecEnv), and on the policy's device."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from sb3_contrib import TRPO
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv

from airl_wrappers import (
    AIRLCallback,
    Demonstrations,
    LearnedRewardVecEnvWrapper,
    LearnedRewardWrapper,
    load_reward,
)
from airl_wrappers.reward_file import save_reward_file
from airl_wrappers.reward_net import RewardNet, RewardNetConfig

N_ENVS, N_STEPS, ROLLOUTS, EPISODE = 2, 32, 3, 20
# The reward tests start their workers by fork: forkserver and spawn, SB3's default, re-import
# torch in every worker (seconds each on two shared cores). The training test keeps the default.
FORK = {"start_method": "fork"}


class StepRecorder(BaseCallback):
    """What the VecEnv handed SB3 at each step of each rollout."""

    def __init__(self) -> None:
        super().__init__()
        self.rollouts: list[dict[str, Any]] = []

    def _on_rollout_start(self) -> None:
        last_obs = self.model._last_obs
        assert isinstance(last_obs, np.ndarray)
        self.rollouts.append(
            {"first_obs": last_obs.copy(), "new_obs": [], "dones": [], "infos": []}
        )

    def _on_step(self) -> bool:
        current = self.rollouts[-1]
        current["new_obs"].append(self.locals["new_obs"].copy())
        current["dones"].append(self.locals["dones"].copy())
        current["infos"].append(copy.deepcopy(self.locals["infos"]))
        return True


def train(
    vec_env_cls: type[DummyVecEnv] | type[SubprocVecEnv], demos: Demonstrations
) -> tuple[AIRLCallback, StepRecorder]:
    env = make_vec_env(
        "Pendulum-v1",
        n_envs=N_ENVS,
        seed=0,
        vec_env_cls=vec_env_cls,
        env_kwargs={"max_episode_steps": EPISODE},
    )
    try:
        model = TRPO(
            "MlpPolicy", env, n_steps=N_STEPS, batch_size=N_STEPS * N_ENVS, seed=0, device="cpu"
        )
        airl = AIRLCallback(demos, seed=0, disc_updates=4, disc_batch_size=32)
        recorder = StepRecorder()
        model.learn(N_STEPS * N_ENVS * ROLLOUTS, callback=CallbackList([airl, recorder]))
    finally:
        env.close()
    return airl, recorder


@pytest.fixture(scope="module")
def subproc_run(pendulum_demos: Demonstrations) -> tuple[AIRLCallback, StepRecorder]:
    return train(SubprocVecEnv, pendulum_demos)


def test_subproc_records_terminal_observations(
    subproc_run: tuple[AIRLCallback, StepRecorder],
) -> None:
    airl, recorder = subproc_run
    assert airl.n_rounds == ROLLOUTS and len(airl.replay.rollouts) == ROLLOUTS
    n_done = 0
    for stored, seen in zip(airl.replay.rollouts, recorder.rollouts, strict=True):
        obs, next_obs = (stored[k].reshape(N_STEPS, N_ENVS, 3) for k in ("obs", "next_obs"))
        terminated = stored["terminated"].reshape(N_STEPS, N_ENVS)
        new_obs = np.asarray(seen["new_obs"], np.float32)
        np.testing.assert_array_equal(obs[0], seen["first_obs"])
        np.testing.assert_array_equal(obs[1:], new_obs[:-1])  # after a done: the reset obs
        for t in range(N_STEPS):
            for i in range(N_ENVS):
                info = seen["infos"][t][i]
                if not seen["dones"][t][i]:
                    np.testing.assert_array_equal(next_obs[t, i], new_obs[t, i])
                    continue
                n_done += 1
                terminal = np.asarray(info["terminal_observation"], np.float32)
                np.testing.assert_array_equal(next_obs[t, i], terminal)
                assert not np.array_equal(terminal, new_obs[t, i])  # not the reset obs
                assert info["TimeLimit.truncated"] and terminated[t, i] == 0.0
    assert n_done == N_ENVS * (N_STEPS * ROLLOUTS // EPISODE)


def test_subproc_training_equals_dummy_training(
    subproc_run: tuple[AIRLCallback, StepRecorder], pendulum_demos: Demonstrations
) -> None:
    sub, _ = subproc_run
    dummy, _ = train(DummyVecEnv, pendulum_demos)
    for a, b in zip(sub.replay.rollouts, dummy.replay.rollouts, strict=True):
        for key in a:
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert sub.reward_net is not None and dummy.reward_net is not None
    for (name, x), y in zip(
        sub.reward_net.state_dict().items(), dummy.reward_net.state_dict().values(), strict=True
    ):
        assert torch.equal(x, y), name


# ------------------------------------------------------------------ the reward over VecEnvs


def reward_file(path: Path, state_only: bool) -> Path:
    env = gym.make("Pendulum-v1")
    torch.manual_seed(0)
    net = RewardNet(RewardNetConfig(3, 1, state_only=state_only, g_hidden=(8,)))
    return save_reward_file(path, net, env.observation_space, env.action_space)


def rollout(venv: VecEnv, steps: int = 24) -> dict[str, np.ndarray]:
    """Seeded random actions; the results stacked per key."""
    venv.seed(5)
    out: dict[str, list[Any]] = {"obs": [venv.reset()], "actions": [], "rewards": []}
    out |= {"dones": [], "env": []}
    rng = np.random.default_rng(0)
    try:
        for _ in range(steps):  # crosses auto-resets at steps 7, 14 and 21
            action = rng.uniform(-2, 2, size=(venv.num_envs, 1)).astype(np.float32)
            obs, rewards, dones, infos = venv.step(action)
            out["actions"].append(action)
            out["obs"].append(obs)
            out["rewards"].append(rewards)
            out["dones"].append(dones)
            out["env"].append([i["env_reward"] for i in infos])
    finally:
        venv.close()
    return {k: np.asarray(v) for k, v in out.items()}


def thunks(n: int, wrap: Path | None = None) -> list[Any]:
    def make() -> gym.Env[Any, Any]:
        env = gym.make("Pendulum-v1", max_episode_steps=7)
        return env if wrap is None else LearnedRewardWrapper(env, wrap)

    return [make] * n


@pytest.mark.parametrize("state_only", [True, False], ids=["g(s)", "g(s,a)"])
def test_vec_wrapper_over_subproc_equals_over_dummy(tmp_path: Path, state_only: bool) -> None:
    path = reward_file(tmp_path / "r.airl", state_only)
    dummy = rollout(LearnedRewardVecEnvWrapper(DummyVecEnv(thunks(3)), path))
    sub = rollout(LearnedRewardVecEnvWrapper(SubprocVecEnv(thunks(3), **FORK), path))
    for key in ("obs", "actions", "rewards", "dones"):
        np.testing.assert_array_equal(sub[key], dummy[key], err_msg=key)
    # DummyVecEnv keeps the env's rewards in a float32 buffer, SubprocVecEnv in float64
    np.testing.assert_allclose(sub["env"], dummy["env"], rtol=1e-6)
    assert sub["dones"].sum() == 9
    # the rewards are g of the state each action was taken in (a reset one after a done), and
    # not the env's own
    reward = load_reward(path)
    obs, acts = sub["obs"][:-1].reshape(-1, 3), sub["actions"].reshape(-1, 1)
    expected = reward.g(obs, None if state_only else acts)
    np.testing.assert_allclose(sub["rewards"].reshape(-1), expected, rtol=1e-6, atol=1e-6)
    assert not np.allclose(sub["rewards"], sub["env"])
    # per-env wrappers inside the subprocesses give the same rewards as the batched wrapper
    inside = rollout(SubprocVecEnv(thunks(3, wrap=path), **FORK))
    np.testing.assert_allclose(inside["rewards"], sub["rewards"], rtol=1e-6, atol=1e-7)
    np.testing.assert_array_equal(inside["obs"], sub["obs"])


# ------------------------------------------------------------------ devices


# "cuda" is always a case, so a machine without it reports a skip instead of silently testing
# CPU against CPU only.
DEVICES = [
    "cpu",
    pytest.param(
        "cuda",
        marks=pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device"),
    ),
]


@pytest.mark.parametrize("device", DEVICES)
def test_reward_model_follows_the_policy_device(
    device: str, pendulum_demos: Demonstrations, tmp_path: Path
) -> None:
    env = make_vec_env("Pendulum-v1", n_envs=1, seed=0)
    model = TRPO("MlpPolicy", env, n_steps=32, batch_size=32, seed=0, device=device)
    airl = AIRLCallback(pendulum_demos, seed=0, disc_updates=2, disc_batch_size=16)
    model.learn(64, callback=airl)
    assert airl.reward_net is not None and airl.trainer is not None
    tensors = [*airl.reward_net.parameters(), *airl.reward_net.buffers()]
    for state in airl.trainer.optimizer.state.values():
        tensors += [v for v in state.values() if isinstance(v, torch.Tensor) and v.dim() > 0]
    assert tensors and {t.device.type for t in tensors} == {model.device.type}
    # what leaves the device is CPU data: the reward file and the checkpoint
    assert load_reward(airl.save_reward(tmp_path / "r.airl")).net.obs_mean.device.type == "cpu"
    resumed = AIRLCallback(pendulum_demos)
    resumed.load_checkpoint(airl.save_checkpoint(tmp_path / "a.ckpt"))
    resumed.init_callback(model)
    assert resumed.reward_net is not None
    assert {p.device.type for p in resumed.reward_net.parameters()} == {model.device.type}
