"""What `LearnedRewardWrapper` adds to an env step: bare and wrapped steps timed side by side.

    python -m benchmarks.wrapper_overhead --env Pendulum-v1 HalfCheetah-v5 --steps 5000

For each env, a reward with a 2×32 state-only g, as `AIRLCallback` builds by default (fresh
weights: the cost does not depend on their values), is saved and loaded as a user would, and
the same random actions are stepped through the bare env and the wrapped one, alternating in
``--repeats`` blocks so that load on the machine hits both alike. Prints µs per step and the
ratio bare / wrapped (1.0: the wrapper is free). This is the per-step cost a re-optimisation
with one env pays; `LearnedRewardVecEnvWrapper` shares one forward pass across a VecEnv's envs.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

import airl_wrappers.envs  # noqa: F401  (registers the package's envs)
from airl_wrappers import LearnedRewardWrapper, RewardNet, RewardNetConfig, load_reward
from airl_wrappers.reward_file import save_reward_file
from airl_wrappers.spaces import action_dim, obs_dim
from benchmarks.common import package_defaults, write_json


def per_step_seconds(env: gym.Env[Any, Any], actions: list[Any]) -> float:
    """Mean wall time of one ``env.step`` over ``actions``, resetting at episode ends."""
    env.reset(seed=0)
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return (time.perf_counter() - start) / len(actions)


def measure(env_id: str, steps: int, repeats: int, directory: Path) -> dict[str, float]:
    """µs per bare and wrapped step of ``env_id``, and their ratio."""
    bare = gym.make(env_id)
    config = RewardNetConfig(
        obs_dim=obs_dim(bare.observation_space),
        act_dim=action_dim(bare.action_space),
        g_hidden=tuple(package_defaults()["g_hidden"]),
    )
    path = save_reward_file(
        directory / f"{env_id.replace('/', '_')}.airl",
        RewardNet(config),
        bare.observation_space,
        bare.action_space,
    )
    wrapped = LearnedRewardWrapper(gym.make(env_id), load_reward(path))
    bare.action_space.seed(0)
    actions = [bare.action_space.sample() for _ in range(steps)]
    times: dict[str, list[float]] = {"bare": [], "wrapped": []}
    for _ in range(repeats):
        times["bare"].append(per_step_seconds(bare, actions))
        times["wrapped"].append(per_step_seconds(wrapped, actions))
    bare.close()
    wrapped.close()
    bare_s, wrapped_s = (float(np.median(times[k])) for k in ("bare", "wrapped"))
    return {
        "bare_us": round(bare_s * 1e6, 1),
        "wrapped_us": round(wrapped_s * 1e6, 1),
        "ratio": round(bare_s / wrapped_s, 3),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.wrapper_overhead")
    parser.add_argument("--env", nargs="+", default=["Pendulum-v1", "HalfCheetah-v5"])
    parser.add_argument("--steps", type=int, default=5000, help="steps per timed block")
    parser.add_argument("--repeats", type=int, default=5, help="alternating blocks per env")
    parser.add_argument("--threads", type=int, default=1, help="torch threads")
    parser.add_argument("--out", type=Path, help="also write the numbers there as JSON")
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for env_id in args.env:
            results[env_id] = measure(env_id, args.steps, args.repeats, Path(tmp))
            row = results[env_id]
            print(
                f"{env_id}: bare {row['bare_us']} us/step, wrapped {row['wrapped_us']} us/step, "
                f"ratio {row['ratio']}",
                flush=True,
            )
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        write_json(args.out, results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
