"""Where a saved Pendulum reward pays: g over θ at rest and spinning, and what it pays whole
episodes of the expert and of a run's policies.

    python -m benchmarks.pendulum_g ROOT --rewards reward-average.airl reward.airl

ROOT is one seed's folder of ``benchmarks.defaults`` (its ``reward*.airl`` files, ``irl/`` and
``reopt/``). For each reward: g(cos θ, sin θ, θ̇) at nine angles from −π to π (0 is upright)
for each ``--speeds`` θ̇, then the g-return of a 200-step episode, averaged, of the shipped
demonstrations (``--sampled-demos``: the set of sampled actions) and of the AIRL (``irl``) and
re-optimised (``reopt``) policies (deterministic actions, ``--episodes`` episodes from seed
100), beside their true returns and mean |θ̇|. It tells a reward that ranks a stuck learner
above the expert from a learner that stops at a local optimum of a reward that ranks them
right (docs/results.md, session 33).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm

from airl_wrappers import LearnedReward, load_demonstrations, load_reward
from airl_wrappers.data import demos_path
from benchmarks.common import LEARNERS, add_sampled_demos_flag, positive_int
from benchmarks.phases import walk_episodes


def g_over_theta(reward: LearnedReward, speed: float, n: int = 9) -> tuple[np.ndarray, np.ndarray]:
    """θ at ``n`` angles over [−π, π], and g there at angular velocity ``speed``."""
    theta = np.linspace(-np.pi, np.pi, n)
    obs = np.stack([np.cos(theta), np.sin(theta), np.full_like(theta, speed)], 1)
    return theta, reward.g(obs.astype(np.float32))


def demos_g_return(reward: LearnedReward, sampled: bool = False) -> float:
    """The mean g-return of the shipped Pendulum demonstrations (g of each step's state);
    ``sampled`` picks the set of sampled actions."""
    demos = load_demonstrations(demos_path("Pendulum-v1", sampled=sampled))
    return float(np.mean([reward.g(ep.obs[: len(ep.acts)]).sum() for ep in demos.episodes]))


def policy_g_return(
    reward: LearnedReward, model: BaseAlgorithm, episodes: int = 5
) -> tuple[float, float, float]:
    """(mean g-return, mean true return, mean |θ̇|) of ``model`` on Pendulum-v1."""
    walked = walk_episodes(model, gym.make("Pendulum-v1"), episodes, first_seed=100)
    g_returns = [reward.g(obs.astype(np.float32)).astype(np.float64).sum() for obs, _ in walked]
    true_returns = [sum(rewards.tolist()) for _, rewards in walked]
    speed = np.abs(np.concatenate([obs[:, 2] for obs, _ in walked])).mean()
    return float(np.mean(g_returns)), float(np.mean(true_returns)), float(speed)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.pendulum_g")
    parser.add_argument("root", type=Path, help="one seed's folder of benchmarks.defaults")
    parser.add_argument("--rewards", nargs="+", default=["reward.airl"], help="files in ROOT")
    parser.add_argument("--speeds", type=float, nargs="+", default=[0.0, 4.0])
    parser.add_argument("--algo", choices=sorted(LEARNERS), default="trpo")
    parser.add_argument("--episodes", type=positive_int, default=5)
    add_sampled_demos_flag(parser)
    args = parser.parse_args(argv)
    models = {
        name: LEARNERS[args.algo].load(args.root / name / "model.zip", device="cpu")
        for name in ("irl", "reopt")
        if (args.root / name / "model.zip").is_file()
    }
    for name in args.rewards:
        reward = load_reward(args.root / name)
        print(name)
        theta = g_over_theta(reward, 0.0)[0]
        print(f"  {'θ/π':13s}", " ".join(f"{t / np.pi:6.2f}" for t in theta))
        for speed in args.speeds:
            print(
                f"  g at θ̇ = {speed:<3g}",
                " ".join(f"{x:6.2f}" for x in g_over_theta(reward, speed)[1]),
            )
        which_set = "sampled" if args.sampled_demos else "deterministic"
        demos_g = demos_g_return(reward, args.sampled_demos)
        print(f"  expert demonstrations ({which_set}): g-return {demos_g:8.1f}")
        for which, model in models.items():
            g_ret, true_ret, speed = policy_g_return(reward, model, args.episodes)
            returns = f"g-return {g_ret:8.1f}, true {true_ret:8.1f}"
            print(f"  {which:>5s} policy: {returns}, |θ̇| {speed:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
