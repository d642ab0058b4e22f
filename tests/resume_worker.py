"""Training process for tests/test_resume.py: TRPO + AIRLCallback on Pendulum-v1 that writes a
checkpoint after every round (rollout + discriminator + policy update), atomically.

    python tests/resume_worker.py OUT --rounds N [--resume DIR --round R [--plain]] [--sde]
        [--disc-worker off|inline|process]

Round r's checkpoint is written at the start of rollout r + 1 (and at the end of training),
the one point of SB3's loop where the policy update of rollout r is done and nothing of rollout
r + 1 has happened yet. It is four files in OUT, each replaced atomically, then ``LATEST``:

- ``airl-RRR.ckpt``: ``AIRLCallback.save_checkpoint`` (reward model, Adam, replay, sampler,
  episode clock);
- ``model-RRR.zip``: ``model.save`` (policy, value optimizer, ``_last_obs``, timestep count);
- ``extra-RRR.pkl``: what SB3's format leaves out: the global RNG states (torch, numpy,
  python), the environments (physics state, time-limit counters, their reset RNGs) and, with
  gSDE, the exploration matrices sampled for the coming rollout;
- ``LATEST``: the number of the last complete round, written last.

``--plain`` resumes from SB3's format alone (``TRPO.load`` with its defaults, fresh envs, no
RNG states), to show what that loses.
"""

from __future__ import annotations

import argparse
import pickle
import random
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from sb3_contrib import TRPO
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.distributions import StateDependentNoiseDistribution
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

from airl_wrappers import AIRLCallback
from airl_wrappers.atomic import atomic_write
from airl_wrappers.data import demos_path

N_ENVS = 2
N_STEPS = 32
STEPS_PER_ROUND = N_ENVS * N_STEPS
EPISODE_STEPS = 50  # episodes end (by time limit) inside rollouts, before and after a resume


def names(round_: int) -> dict[str, str]:
    return {
        "airl": f"airl-{round_:03d}.ckpt",
        "model": f"model-{round_:03d}.zip",
        "extra": f"extra-{round_:03d}.pkl",
    }


def make_airl(disc_worker: str = "off") -> AIRLCallback:
    return AIRLCallback(
        demos_path("Pendulum-v1"),
        seed=0,
        disc_updates=4,
        disc_batch_size=32,
        replay_iterations=20,
        disc_worker=disc_worker,  # type: ignore[arg-type]
    )


def sde_noise(model: OnPolicyAlgorithm) -> StateDependentNoiseDistribution | None:
    dist = model.policy.action_dist
    return dist if isinstance(dist, StateDependentNoiseDistribution) else None


class Checkpointer(BaseCallback):
    """Writes a checkpoint after every round; on a resume, first restores ``extra``.

    The restore happens at the first rollout start, not before ``learn``: with gSDE, SB3 samples
    the rollout's exploration matrices just before ``on_rollout_start``, from RNG state that
    ``TRPO.load`` re-seeded; the uninterrupted run drew them before it saved, so they and the
    RNG state after that draw are what must be put back.
    """

    def __init__(self, airl: AIRLCallback, out: Path, restore: dict[str, Any] | None) -> None:
        super().__init__()
        self.airl, self.out, self.restore = airl, out, restore
        self.first = True

    def _on_step(self) -> bool:
        return True

    def _on_rollout_start(self) -> None:
        if self.restore is not None:
            assert isinstance(self.model, OnPolicyAlgorithm)
            apply_extra(self.restore, self.model)
            self.restore = None
        if self.first:  # nothing new since the state this learn() call started from
            self.first = False
            return
        self.save()

    def _on_training_end(self) -> None:
        self.save()

    def save(self) -> None:
        assert isinstance(self.model, TRPO)
        self.airl.settle()  # a lagged fit in flight counts once collected
        files = names(self.airl.n_rounds)
        self.airl.save_checkpoint(self.out / files["airl"])
        atomic_write(self.out / files["model"], self.model.save)
        extra = capture_extra(self.model)
        atomic_write(self.out / files["extra"], lambda f: pickle.dump(extra, f))
        data = str(self.airl.n_rounds).encode()
        atomic_write(self.out / "LATEST", lambda f: f.write(data))


def capture_extra(model: OnPolicyAlgorithm) -> dict[str, Any]:
    env = model.get_env()
    assert isinstance(env, DummyVecEnv)
    noise = sde_noise(model)
    return {
        "torch_rng": torch.get_rng_state(),
        "numpy_rng": np.random.get_state(),  # noqa: NPY002 - the RNG SB3 draws from
        "python_rng": random.getstate(),
        "envs": env.envs,
        "sde": None
        if noise is None
        else (noise.exploration_mat.detach().clone(), noise.exploration_matrices.detach().clone()),
    }


def apply_extra(extra: dict[str, Any], model: OnPolicyAlgorithm) -> None:
    torch.set_rng_state(extra["torch_rng"])
    np.random.set_state(extra["numpy_rng"])  # noqa: NPY002
    random.setstate(extra["python_rng"])
    noise = sde_noise(model)
    if noise is not None:
        noise.exploration_mat, noise.exploration_matrices = extra["sde"]


def returning(env: gym.Env[Any, Any]) -> Callable[[], gym.Env[Any, Any]]:
    return lambda: env


def fresh_env() -> VecEnv:
    return make_vec_env(
        "Pendulum-v1", n_envs=N_ENVS, seed=0, env_kwargs={"max_episode_steps": EPISODE_STEPS}
    )


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("out", type=Path)
    parser.add_argument("--rounds", type=int, required=True, help="train until this many rounds")
    parser.add_argument("--resume", type=Path, help="folder of a checkpoint to resume from")
    parser.add_argument("--round", type=int, help="which round of --resume")
    parser.add_argument("--plain", action="store_true", help="resume from SB3's format only")
    parser.add_argument("--sde", action="store_true", help="gSDE exploration")
    parser.add_argument("--disc-worker", default="off", help="AIRLCallback's disc_worker")
    args = parser.parse_args()
    torch.set_num_threads(1)
    args.out.mkdir(parents=True, exist_ok=True)
    airl = make_airl(args.disc_worker)
    restore: dict[str, Any] | None = None
    if args.resume is None:
        model = TRPO(
            "MlpPolicy",
            fresh_env(),
            n_steps=N_STEPS,
            batch_size=STEPS_PER_ROUND,
            n_critic_updates=3,
            cg_max_steps=5,
            use_sde=args.sde,
            seed=0,
            device="cpu",
        )
        done = 0
    else:
        files = names(args.round)
        if args.plain:  # SB3's defaults: fresh envs, reset on load, RNGs re-seeded
            model = TRPO.load(args.resume / files["model"], env=fresh_env(), device="cpu")
        else:
            with open(args.resume / files["extra"], "rb") as handle:
                restore = pickle.load(handle)
            assert restore is not None
            env = DummyVecEnv([returning(e) for e in restore["envs"]])
            model = TRPO.load(
                args.resume / files["model"], env=env, force_reset=False, device="cpu"
            )
        airl.load_checkpoint(args.resume / files["airl"])
        done = args.round
    callback = CallbackList([airl, Checkpointer(airl, args.out, restore)])
    model.learn(
        (args.rounds - done) * STEPS_PER_ROUND,
        callback=callback,
        reset_num_timesteps=args.resume is None,
    )


if __name__ == "__main__":
    main()
