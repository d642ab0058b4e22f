"""Diagnostic: re-optimise a saved reward with its absorbing reward r_abs overwritten.

    python -m benchmarks.absorbing_probe REWARD.airl --r-abs -3 --workdir runs/probe

Isolates r_abs: the same g, another value of the absorbing state's reward, a fresh learner of
the env's shipped expert (as `benchmarks.terminating` re-optimises), scored by true return.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from airl_wrappers import load_reward
from airl_wrappers.reward_file import save_reward_file
from benchmarks.expert_configs import EXPERTS
from benchmarks.phases import Phase, train_phase, true_return


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.absorbing_probe")
    parser.add_argument("reward", type=Path)
    parser.add_argument("--r-abs", type=float, required=True, help="the absorbing reward to set")
    parser.add_argument("--env", default="CartPole-v1", choices=sorted(EXPERTS))
    parser.add_argument("--steps", type=int, help="re-optimisation steps (default: the expert's)")
    parser.add_argument("--seed", type=int, default=11, help="the learner's seed")
    parser.add_argument("--workdir", type=Path, required=True)
    args = parser.parse_args(argv)
    reward = load_reward(args.reward)
    if reward.net.absorbing_logit is None:
        parser.error(f"{args.reward} has no absorbing state (it was learned with absorbing=False)")
    with torch.no_grad():
        reward.net.absorbing_logit.fill_(args.r_abs)
    args.workdir.mkdir(parents=True, exist_ok=True)
    path = save_reward_file(
        args.workdir / "reward.airl", reward.net, reward.observation_space, reward.action_space
    )
    expert = EXPERTS[args.env]
    phase = Phase(
        args.env,
        args.steps or expert.steps,
        expert.n_envs,
        expert.hyperparams,
        normalize=expert.normalize,
        reward=path,
        progress=False,
        algo=expert.algo,
    )
    torch.set_num_threads(1)
    policy = train_phase(args.workdir / "reopt", phase, args.seed)
    mean, std = true_return(policy, args.env, 20, args.seed - 1)
    print(f"r_abs {args.r_abs}: re-optimised true return {mean:.1f} ± {std:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
