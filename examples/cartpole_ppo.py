"""AIRL on an env that terminates: CartPole-v1 with PPO, absorbing states on (the default).

    python examples/cartpole_ppo.py            # 100k + 100k steps, a few minutes on one core
    python examples/cartpole_ppo.py --quick    # a smoke run of the same pipeline

CartPole ends when the pole falls. Without absorbing states a learned reward's constant
offset decides whether falling pays; with them (``AIRLCallback(absorbing=True)``, the
default) each fall leads to an absorbing state whose reward the discriminator learns, and the
wrapper adds its discounted tail at a fall. Measured (docs/results.md, seeds 0-2): the AIRL
policy and a fresh PPO on the saved reward both reach 500 of 500; with ``absorbing=False``
the fresh PPO reaches 206.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy

from airl_wrappers import AIRLCallback, LearnedRewardWrapper, load_reward
from airl_wrappers.data import demos_path

ENV_ID = "CartPole-v1"
# rl-zoo3's tuned PPO for CartPole; the shipped expert was trained with these.
PPO_KWARGS = {
    "n_steps": 32,
    "batch_size": 256,
    "gae_lambda": 0.8,
    "gamma": 0.98,
    "n_epochs": 20,
    "learning_rate": 1e-3,
}
N_ENVS = 8


def score(model: PPO, seed: int, episodes: int) -> float:
    """Mean true return, deterministic actions."""
    env = gym.make(ENV_ID)
    env.reset(seed=seed)
    mean, _ = evaluate_policy(model, env, n_eval_episodes=episodes, deterministic=True)
    return float(mean)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=100_000, help="each of the two phases")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-absorbing", action="store_true", help="for contrast")
    parser.add_argument("--out", type=Path, default=Path("runs/cartpole"))
    parser.add_argument("--quick", action="store_true", help="tiny budgets, for CI")
    args = parser.parse_args()
    steps = 4 * N_ENVS * PPO_KWARGS["n_steps"] if args.quick else args.steps
    episodes = 3 if args.quick else 20
    torch.set_num_threads(1)

    # 1. Learn a reward from the shipped demonstrations (50 episodes of a PPO expert, 500 each).
    # α = 1, the default when the numbers above were measured (it is 0.1 since session 7).
    demos = str(demos_path(ENV_ID))
    airl = AIRLCallback(demos, entropy_weight=1.0, absorbing=not args.no_absorbing, seed=args.seed)
    env = make_vec_env(ENV_ID, n_envs=N_ENVS, seed=args.seed)
    learner = PPO("MlpPolicy", env, seed=args.seed, **PPO_KWARGS)
    learner.learn(steps, callback=airl)
    reward_path = airl.save_reward(args.out / "reward.airl")
    tail = load_reward(reward_path).absorbing_value
    print(f"saved {reward_path}; a fall earns the absorbing tail γ·r_abs/(1 − γ) = {tail:.1f}")

    # 2. A fresh PPO that never sees the true reward.
    wrapped = make_vec_env(
        ENV_ID,
        n_envs=N_ENVS,
        seed=args.seed + 1,
        wrapper_class=LearnedRewardWrapper,
        wrapper_kwargs={"reward": str(reward_path)},
    )
    fresh = PPO("MlpPolicy", wrapped, seed=args.seed + 1, **PPO_KWARGS)
    fresh.learn(steps)

    # 3. Both on the true reward (the expert scores 500, a random policy about 24).
    print(f"AIRL policy (PPO + AIRLCallback):     {score(learner, 100, episodes):6.1f} of 500")
    print(f"fresh PPO on the learned reward only: {score(fresh, 100, episodes):6.1f} of 500")


if __name__ == "__main__":
    main()
