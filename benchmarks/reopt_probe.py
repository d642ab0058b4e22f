"""Diagnostic: re-optimise one saved reward (a snapshot, say) as a transfer task's learner does.

    python -m benchmarks.reopt_probe REWARD.airl --task ant-validation --steps 500000 --workdir W

A fresh learner with the task's settings (``benchmarks.transfer``'s TRPO, rollout and
observation normalisation) on ``LearnedRewardWrapper(test env, REWARD)``, scored by true return
on the test env (deterministic actions), as ``transfer`` scores its ``airl_*`` methods.
``--env`` re-optimises on another env instead (the training env, to tell a reward that does not
transfer from one that does not re-optimise at all). ``--imitation ENV`` takes the learner of
``benchmarks.imitation``'s ENV instead of a task's, on ENV itself (Table 2's rewards).
``--shaped`` pays f = g + γ·h(s′) − h(s) instead of g (``LearnedRewardWrapper(shaped=True)``):
potential-based shaping by the learned h, which leaves g's optimal policy unchanged on any body.
``--entropy-weight α`` trains the learner on the learned reward − α·log π (``EntropyBonus``), as
the authors' transfer script did (inverse_rl's ``scripts/ant_transfer_disabled.py``: 0.1).
Resumable: the same command continues from the last checkpoint.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from benchmarks.common import positive_int
from benchmarks.entropy_bonus import entropy_bonus_callbacks
from benchmarks.imitation import ENVS
from benchmarks.phases import Phase, train_phase, true_return
from benchmarks.transfer_tasks import TASKS


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.reopt_probe")
    parser.add_argument("reward", type=Path)
    which = parser.add_mutually_exclusive_group(required=True)
    which.add_argument("--task", choices=sorted(TASKS))
    which.add_argument("--imitation", choices=sorted(ENVS), help="an imitation env's learner")
    parser.add_argument("--env", help="re-optimise on this env (default: the task's test env)")
    parser.add_argument("--steps", type=positive_int, help="default: the task's transfer steps")
    parser.add_argument("--seed", type=int, default=1, help="the learner's (transfer: seed + 1)")
    parser.add_argument(
        "--norm-reward",
        action="store_true",
        help="VecNormalize the learned reward too (the learner's observations are normalised)",
    )
    parser.add_argument(
        "--shaped", action="store_true", help="pay f = g + γ·h(s') − h(s), not g alone"
    )
    parser.add_argument(
        "--entropy-weight",
        type=float,
        help="re-optimise the learned reward − α·log π (clipped log π; benchmarks.entropy_bonus)",
    )
    parser.add_argument("--eval-episodes", type=positive_int, default=20)
    parser.add_argument("--workdir", type=Path, required=True)
    args = parser.parse_args(argv)
    if args.imitation is not None:
        if args.env not in (None, args.imitation):
            parser.error("--imitation re-optimises on its own env; leave --env out")
        env_id, config = args.imitation, ENVS[args.imitation]
        learner = (config.steps, config.n_envs, config.trpo, config.normalize)
    else:
        task = TASKS[args.task]
        env_id = args.env or task.test_id
        learner = (task.transfer_steps, task.n_envs, task.trpo, task.normalize)
    default_steps, n_envs, trpo, normalize = learner
    if args.norm_reward and not normalize:
        parser.error("--norm-reward: the learners of this task or env do not VecNormalize")
    if not args.reward.is_file():
        parser.error(f"no reward file {args.reward}")
    phase = Phase(
        env_id,
        args.steps or default_steps,
        n_envs,
        trpo,
        normalize=normalize,
        norm_reward=args.norm_reward,
        reward=args.reward,
        shaped=args.shaped,
        callbacks=entropy_bonus_callbacks(args.entropy_weight),
        progress=False,
    )
    torch.set_num_threads(1)
    policy = train_phase(args.workdir / "reopt", phase, args.seed)
    mean, std = true_return(policy, env_id, args.eval_episodes, args.seed - 1)
    print(f"{args.reward} on {env_id}: re-optimised true return {mean:.1f} ± {std:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
