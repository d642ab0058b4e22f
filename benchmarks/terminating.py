"""Absorbing states on envs whose episodes truly terminate: AIRL with and without them.

    python -m benchmarks.terminating --env CartPole-v1 --seeds 3

Per env, the learner is the one its shipped expert was trained with (`benchmarks.train_experts`:
algorithm, hyper-parameters, number of envs, observation normalisation), so AIRL gets settings
known to solve the task on its true reward. Per seed and method:

- ``absorbing``: ``AIRLCallback(demos, seed=seed)``, every package default (absorbing states
  on);
- ``no_absorbing``: the same with ``absorbing=False``, for contrast;

``--cut-expert-falls K`` (an experiment for experts that fail at the end, like Hopper's,
which falls in every demonstration) drops the last K steps of each demonstration that truly
terminates and marks it truncated (`Demonstrations.cut_falls`), so no expert data reaches
the absorbing state or the fall before it; the cut demonstrations are written into the work
directory.

Each trains that learner for ``--steps``, and a fresh one (another seed) is then trained for
``--steps`` on ``LearnedRewardWrapper(env, reward)``: the final reward, or with
``--reopt-round R`` (and ``--snapshot-every``) the snapshot saved after round R. Both
policies are scored by true return (deterministic actions), expert-normalised against the
manifest's demonstration and random returns. Writes ``OUT/terminating_<env>.json``;
resumable like the other benchmarks.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

import torch

from airl_wrappers import load_demonstrations
from airl_wrappers.data import demos_path, manifest
from benchmarks.common import (
    Record,
    add_common_flags,
    add_reopt_round,
    check_reopt_round,
    no_demos_message,
    override_kwargs,
    package_defaults,
    positive_int,
    reopt_reward,
    snapshot_kwargs,
)
from benchmarks.expert_configs import EXPERTS
from benchmarks.grid import Grid, report, summarize
from benchmarks.phases import Phase, train_phase, true_return

METHODS: dict[str, dict[str, Any]] = {"absorbing": {}, "no_absorbing": {"absorbing": False}}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.terminating", description=__doc__)
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("--env", default="CartPole-v1", choices=sorted(EXPERTS))
    parser.add_argument("--seeds", type=positive_int, default=3)
    parser.add_argument("--first-seed", type=int, default=0, help="seeds FIRST..FIRST+N-1")
    parser.add_argument("--steps", type=positive_int, help="each phase (default: the expert's)")
    parser.add_argument("--methods", nargs="+", choices=sorted(METHODS), default=list(METHODS))
    parser.add_argument(
        "--cut-expert-falls",
        type=positive_int,
        metavar="K",
        help="drop the last K steps of each terminated demonstration, and mark it truncated",
    )
    add_reopt_round(parser)
    add_common_flags(parser)
    args = parser.parse_args(argv)
    check_reopt_round(parser, args)
    try:
        demos, ref = demos_path(args.env), manifest()[args.env]
    except FileNotFoundError as err:
        parser.error(no_demos_message(err, args.env))
    torch.set_num_threads(args.threads)
    expert = EXPERTS[args.env]
    steps = args.steps or expert.steps
    overrides = override_kwargs(args)
    settings = {"env": args.env, "steps": steps, "eval_episodes": args.eval_episodes}
    settings |= {"learner": expert.algo, "learner_kwargs": repr(expert.hyperparams)}
    settings |= {"overrides": overrides} if overrides else {}
    settings |= {"first_seed": args.first_seed} if args.first_seed else {}
    settings |= {"cut_expert_falls": args.cut_expert_falls} if args.cut_expert_falls else {}
    settings |= {"reopt_round": args.reopt_round} if args.reopt_round else {}
    settings |= {"reopt_average": True} if args.reopt_average else {}
    settings |= {"package_defaults": package_defaults()}  # a changed default: a new directory
    name = f"terminating_{args.env.replace('/', '__')}"
    own = {method: tuple(kwargs) for method, kwargs in METHODS.items()}
    grid = Grid(args.workdir, name, settings, method_options=own)
    if args.cut_expert_falls:
        cut = load_demonstrations(demos).cut_falls(args.cut_expert_falls)
        demos = cut.save(grid.workdir / f"demos_cut{args.cut_expert_falls}.npz")
    common: dict[str, Any] = {"n_envs": expert.n_envs, "trpo": expert.hyperparams}
    common |= {"algo": expert.algo, "normalize": expert.normalize}
    common |= {"checkpoints": args.checkpoints, "progress": not args.no_progress}

    def runner(method: str) -> Any:
        def run(index: int) -> Record:
            seed = args.first_seed + index
            root = grid.workdir / method / f"seed{seed}"
            kwargs = {"demonstrations": str(demos), "seed": seed} | METHODS[method] | overrides
            reward = root / "reward.airl"
            kwargs |= snapshot_kwargs(args, reward)
            phase = Phase(args.env, steps, airl=kwargs, reward_out=reward, **common)
            policy = train_phase(root / "irl", phase, seed)
            mean, std = true_return(policy, args.env, args.eval_episodes, seed)
            reward = reopt_reward(args, reward)
            reopt = train_phase(
                root / "reopt", Phase(args.env, steps, reward=reward, **common), seed + 1
            )
            reopt_mean, reopt_std = true_return(reopt, args.env, args.eval_episodes, seed)
            return {"return": mean, "return_std": std, "steps": steps, "seed": seed} | {
                "reopt_return": reopt_mean,
                "reopt_return_std": reopt_std,
            }

        return run

    done = grid.run({method: runner(method) for method in args.methods}, args.seeds)
    if done is None:
        return 0
    records: dict[str, list[Record]] = {}
    for method in args.methods:
        records[method] = done[method]
        records[f"{method}_reopt"] = [row | {"return": row["reopt_return"]} for row in done[method]]
    low, high = float(ref["random_return_mean"]), float(ref["demo_return_mean"])
    summary = summarize(records, low, high)
    command = "python -m benchmarks.terminating " + " ".join(sys.argv[1:] if argv is None else argv)
    pairs = [(method, phase) for method in args.methods for phase in ("irl", "reopt")]
    panels = [(f"absorbing states on {args.env}", pairs, {"expert": high})]
    report(grid, summary, args.out, command, panels, args.seeds, args.first_seed)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
