"""AIRL quickstart: learn a reward from demonstrations, save it, and train a fresh policy on it.

    python examples/quickstart.py            # the full demo (`make demo`), a few minutes
    python examples/quickstart.py --quick    # a smoke run of the same pipeline

Steps, on Pendulum-v1 with expert demonstrations shipped in the package:
1. TRPO + AIRLCallback learns a state-only reward g(s) from the demonstrations.
2. The reward is saved to a small, safe file.
3. A fresh TRPO trains on LearnedRewardWrapper(Pendulum-v1) - it never sees the true reward.
4. All policies are scored on the true reward, next to the expert and a random policy.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from sb3_contrib import TRPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy

from airl_wrappers import AIRLCallback, Demonstrations, LearnedRewardWrapper
from airl_wrappers.data import demos_path

ENV_ID = "Pendulum-v1"
# TRPO settings for Pendulum (short horizon discount, state-dependent exploration).
TRPO_KWARGS: dict[str, Any] = {
    "n_steps": 512,
    "batch_size": 512,
    "gamma": 0.9,
    "gae_lambda": 0.95,
    "use_sde": True,
    "sde_sample_freq": 4,
    "learning_rate": 1e-3,
    "n_critic_updates": 10,
    "target_kl": 0.05,
}
N_ENVS = 4


def true_return(model: Any, episodes: int, seed: int) -> tuple[float, float]:
    """Mean and std of the undiscounted true return of ``model`` (deterministic actions)."""
    env = gym.make(ENV_ID)
    env.reset(seed=seed)
    mean, std = evaluate_policy(model, env, n_eval_episodes=episodes, deterministic=True)
    return float(mean), float(std)


class RandomPolicy:
    def __init__(self, seed: int) -> None:
        self.space = gym.make(ENV_ID).action_space
        self.space.seed(seed)

    def predict(
        self,
        obs: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, None]:
        return np.stack([self.space.sample() for _ in range(len(obs))]), None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--airl-steps", type=int, default=200_000)
    parser.add_argument("--transfer-steps", type=int, default=200_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("runs/quickstart"))
    parser.add_argument("--quick", action="store_true", help="tiny budgets, for CI")
    args = parser.parse_args()
    if args.quick:
        args.airl_steps = args.transfer_steps = 4 * N_ENVS * TRPO_KWARGS["n_steps"]
    episodes = 3 if args.quick else 20
    start = time.time()
    # The networks are tiny: one thread avoids oversubscribing a small machine.
    torch.set_num_threads(1)

    # 1. Learn a reward: plain TRPO, plus the AIRL callback.
    demos = Demonstrations.load(demos_path(ENV_ID))
    airl = AIRLCallback(
        demos,
        state_only=True,  # g(s): the disentangled reward that survives a change of dynamics
        replay_iterations=20,  # negatives from the last 20 rollouts (App. D)
        # α in g − α·log π: the package default 0.1 (App. D), with which the AIRL policy
        # itself imitates; α = 1 pays a free entropy bonus under SB3's action clipping.
        entropy_weight=0.1,
        # Train this policy on g − α·log π rather than f − α·log π: the same optimum (f − g is
        # potential-based shaping by h), but the critic need not chase h, which the
        # discriminator changes every rollout. With "f", TRPO makes no progress here.
        policy_reward="g",
        seed=args.seed,
    )
    env = make_vec_env(ENV_ID, n_envs=N_ENVS, seed=args.seed)
    learner = TRPO("MlpPolicy", env, seed=args.seed, **TRPO_KWARGS)
    learner.learn(args.airl_steps, callback=airl, progress_bar=True)

    # 2. Save the reward: tensors + JSON metadata + checksum, no pickle.
    reward_path = airl.save_reward(args.out / "reward.airl")
    print(f"saved the learned reward to {reward_path} ({reward_path.stat().st_size} bytes)")

    # 3. Train a fresh policy on the learned reward alone.
    wrapped = make_vec_env(
        ENV_ID,
        n_envs=N_ENVS,
        seed=args.seed + 1,
        wrapper_class=LearnedRewardWrapper,
        wrapper_kwargs={"reward": str(reward_path)},
    )
    fresh = TRPO("MlpPolicy", wrapped, seed=args.seed + 1, **TRPO_KWARGS)
    fresh.learn(args.transfer_steps, progress_bar=True)

    # 4. Score everything on the true reward.
    expert = demos.returns()
    rows = {
        "expert (demonstrations)": (float(expert.mean()), float(expert.std())),
        "AIRL policy (TRPO + AIRLCallback)": true_return(learner, episodes, args.seed + 10),
        "re-optimised on learned reward": true_return(fresh, episodes, args.seed + 10),
        "random policy": true_return(RandomPolicy(args.seed), episodes, args.seed + 10),
    }
    print(
        f"\nTrue return on {ENV_ID} over {episodes} episodes ({time.time() - start:.0f} s in all):"
    )
    for name, (mean, std) in rows.items():
        print(f"  {name:36s} {mean:9.1f} ± {std:6.1f}")
    # Say what happened, from the numbers: expert-normalised, 1 = the expert, 0 = random.
    low, high = rows["random policy"][0], rows["expert (demonstrations)"][0]
    scores = {
        name: (rows[name][0] - low) / (high - low)
        for name in ("AIRL policy (TRPO + AIRLCallback)", "re-optimised on learned reward")
    }
    for name, score in scores.items():
        print(f"  {name}: {score:.2f} of the way from random to the expert")
    if scores["re-optimised on learned reward"] < 0.9:
        # Say plainly what the numbers mean rather than leave a user to find it in the FAQ.
        print(
            "  The fresh learner did not reach the expert on this reward. A fresh TRPO can "
            "stall on\n  Pendulum rewards (4 of 5 seeds measured reached 0.9); SB3's default "
            "SAC re-optimised\n  every reward it was tried on, in 20k steps (docs/faq.md). "
            "Try:\n"
            f"  airl-wrappers transfer {reward_path} {ENV_ID} --algo sac --steps 20000 "
            f"--out {args.out / 'sac'}"
        )


if __name__ == "__main__":
    main()
