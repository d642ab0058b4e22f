"""Diagnostic: re-optimise one saved reward (a snapshot, say) as a transfer task's learner does.

    python -m benchmarks.reopt_probe REWARD.airl --task ant-validation --steps 500000 --workdir W

A fresh learner with the task's settings (``benchmarks.transfer``'s TRPO, rollout and
observation normalisation) on ``LearnedRewardWrapper(test env, REWARD)``, scored by true return
on the test env (deterministic actions), as ``transfer`` scores its ``airl_*`` methods.
``--env`` re-optimises on another env instead (the training env, to tell a reward that does not
transfer from one that does not re-optimise at all).
Resumable: the same command continues from the last checkpoint.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from benchmarks.common import Phase, positive_int, train_phase, true_return
from benchmarks.transfer import TASKS


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.reopt_probe")
    parser.add_argument("reward", type=Path)
    parser.add_argument("--task", required=True, choices=sorted(TASKS))
    parser.add_argument("--env", help="re-optimise on this env (default: the task's test env)")
    parser.add_argument("--steps", type=positive_int, help="default: the task's transfer steps")
    parser.add_argument("--seed", type=int, default=1, help="the learner's (transfer: seed + 1)")
    parser.add_argument("--eval-episodes", type=positive_int, default=20)
    parser.add_argument("--workdir", type=Path, required=True)
    args = parser.parse_args(argv)
    if not args.reward.is_file():
        parser.error(f"no reward file {args.reward}")
    task = TASKS[args.task]
    env_id = args.env or task.test_id
    phase = Phase(
        env_id,
        args.steps or task.transfer_steps,
        task.n_envs,
        task.trpo,
        normalize=task.normalize,
        reward=args.reward,
        progress=False,
    )
    torch.set_num_threads(1)
    policy = train_phase(args.workdir / "reopt", phase, args.seed)
    mean, std = true_return(policy, env_id, args.eval_episodes, args.seed - 1)
    print(f"{args.reward} on {env_id}: re-optimised true return {mean:.1f} ± {std:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
