"""What a user gets with nothing set: ``AIRLCallback(demos)`` inside SB3's default TRPO.

    python -m benchmarks.defaults --env Pendulum-v1 --seeds 3 --steps 500000
    python -m benchmarks.defaults --env Pendulum-v1 --algo ppo   # rl-zoo3's tuned PPO instead

Per seed: ``TRPO("MlpPolicy", env)`` with every SB3 default, plus ``AIRLCallback(demos,
seed=seed)`` with every package default, on the env's shipped demonstrations; the reward it
saves is then re-optimised from scratch by another default TRPO on
``LearnedRewardWrapper(env)``. Both policies are scored by their true return (deterministic
actions) and expert-normalised against the manifest's demonstration and random returns:
(R − R_random) / (R_expert − R_random). Writes ``OUT/defaults_<env>.json``; resumable like
the other benchmarks. Flags such as ``--policy-reward g`` override one default, for
comparison (they enter the settings, so such a grid has its own work directory).
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

import torch

from airl_wrappers.data import demos_key, demos_path, manifest
from benchmarks.common import (
    ZOO_PPO,
    Record,
    add_common_flags,
    add_reopt_round,
    add_sampled_demos_flag,
    check_reopt_round,
    override_kwargs,
    package_defaults,
    positive_int,
    reopt_reward,
    snapshot_kwargs,
)
from benchmarks.entropy_bonus import entropy_bonus_callbacks
from benchmarks.grid import Grid, report, summarize
from benchmarks.phases import Phase, learned_return, train_phase, true_return


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.defaults", description=__doc__)
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("--env", default="Pendulum-v1")
    parser.add_argument("--seeds", type=positive_int, default=3)
    parser.add_argument(
        "--first-seed", type=int, default=0, help="seeds FIRST..FIRST+N-1 (selection runs: 10)"
    )
    parser.add_argument("--steps", type=positive_int, default=500_000, help="each phase")
    parser.add_argument(
        "--reopt-shaped",
        action="store_true",
        help="re-optimise f = g + γ·h(s') − h(s) (LearnedRewardWrapper(shaped=True)), not g",
    )
    parser.add_argument(
        "--algo",
        choices=("trpo", "ppo"),
        default="trpo",
        help="the learner of both phases: SB3's default TRPO, or rl-zoo3's tuned PPO",
    )
    parser.add_argument(
        "--reopt-algo", choices=("trpo", "ppo", "sac"), help="the re-optimising learner (--algo)"
    )
    parser.add_argument("--reopt-steps", type=positive_int, help="re-optimisation steps (--steps)")
    parser.add_argument(
        "--reopt-entropy-weight",
        type=float,
        help="re-optimise g − α·log π (clipped log π; benchmarks.entropy_bonus); on-policy only",
    )
    parser.add_argument(
        "--irl-learner-kwargs",
        type=json.loads,
        help="JSON: the learner's settings to change in the AIRL phase only",
    )
    parser.add_argument(
        "--reopt-learners",
        type=positive_int,
        default=1,
        help="re-optimise with this many fresh learners (seeds apart) and score the one whose "
        "return under the learned reward is highest: a choice that needs no true reward",
    )
    add_sampled_demos_flag(parser)
    add_reopt_round(parser)
    add_common_flags(parser)
    args = parser.parse_args(argv)
    check_reopt_round(parser, args)
    if args.algo == "ppo" and args.env not in ZOO_PPO:
        parser.error(f"--algo ppo has tuned settings for {', '.join(ZOO_PPO)} only")
    args.reopt_algo = args.reopt_algo or args.algo
    if args.reopt_entropy_weight and args.reopt_algo == "sac":
        parser.error("--reopt-entropy-weight is for on-policy learners; SAC has its own entropy")
    demos_set = demos_key(args.env, args.sampled_demos)
    demos, ref = demos_path(demos_set), manifest()[demos_set]
    torch.set_num_threads(args.threads)
    # Flags given override a package default (and are part of the settings); none is the point.
    overrides = override_kwargs(args)
    settings = {"env": args.env, "steps": args.steps, "eval_episodes": args.eval_episodes}
    # The defaults themselves are part of the settings: when a default changes, the runs made
    # with the old one are in another work directory, never resumed or skipped as if current.
    settings |= {"package_defaults": package_defaults()}
    settings |= {"overrides": overrides} if overrides else {}
    settings |= {"first_seed": args.first_seed} if args.first_seed else {}
    settings |= {"reopt_shaped": True} if args.reopt_shaped else {}
    settings |= {"reopt_round": args.reopt_round} if args.reopt_round else {}
    settings |= {"reopt_average": True} if args.reopt_average else {}
    settings |= {"algo": args.algo} if args.algo != "trpo" else {}
    settings |= {"reopt_algo": args.reopt_algo} if args.reopt_algo != args.algo else {}
    settings |= {"reopt_steps": args.reopt_steps} if args.reopt_steps else {}
    learners = args.reopt_learners
    settings |= {"reopt_learners": learners} if learners > 1 else {}
    settings |= {"demos": demos_set} if args.sampled_demos else {}
    alpha = args.reopt_entropy_weight
    settings |= {"reopt_entropy_weight": alpha} if alpha else {}
    irl_kwargs = args.irl_learner_kwargs or {}
    settings |= {"irl_learner_kwargs": irl_kwargs} if irl_kwargs else {}
    name = f"defaults_{args.env.replace('/', '__')}"
    tag = "".join(f"_{key}-{value}" for key, value in overrides.items()).replace(" ", "")
    tag += f"_seeds{args.first_seed}+" if args.first_seed else ""
    tag += "_reopt-shaped" if args.reopt_shaped else ""
    tag += f"_reopt-round{args.reopt_round}" if args.reopt_round else ""
    tag += "_reopt-average" if args.reopt_average else ""
    tag += f"_{args.algo}" if args.algo != "trpo" else ""
    tag += f"_reopt-{args.reopt_algo}" if args.reopt_algo != args.algo else ""
    tag += f"_reopt-steps{args.reopt_steps}" if args.reopt_steps else ""
    tag += f"_reopt-learners{learners}" if learners > 1 else ""
    tag += "_sampled" if args.sampled_demos else ""
    tag += f"_reopt-entropy{alpha}" if alpha else ""
    tag += "".join(f"_irl-{k}{v}" for k, v in irl_kwargs.items())
    grid = Grid(args.workdir, name, settings, name + tag)
    n_envs, learner = ZOO_PPO[args.env] if args.algo == "ppo" else (1, {})
    common: dict[str, Any] = {"n_envs": n_envs, "checkpoints": args.checkpoints}
    common |= {"progress": not args.no_progress}

    def run(index: int) -> Record:
        seed = args.first_seed + index
        root = grid.workdir / "airl" / f"seed{seed}"
        reward = root / "reward.airl"
        kwargs = {"demonstrations": str(demos), "seed": seed} | overrides
        kwargs |= snapshot_kwargs(args, reward)
        phase = Phase(
            args.env,
            args.steps,
            trpo=learner | irl_kwargs,
            algo=args.algo,
            airl=kwargs,
            reward_out=reward,
            **common,
        )
        policy = train_phase(root / "irl", phase, seed)
        mean, std = true_return(policy, args.env, args.eval_episodes, seed)
        reward = reopt_reward(args, reward)
        steps = args.reopt_steps or args.steps
        # The same learner re-optimises with the same settings; SAC with its own defaults.
        same = args.reopt_algo == args.algo
        phase = Phase(
            args.env,
            steps,
            trpo=learner if same else {},
            algo=args.reopt_algo,
            reward=reward,
            shaped=args.reopt_shaped,
            callbacks=entropy_bonus_callbacks(alpha),
            **(common if same else common | {"n_envs": 1}),
        )
        tried = []
        for j in range(learners):  # the first is the single-learner run's, files and seed
            learner_seed = seed + 1 + 1000 * j
            reopt = train_phase(root / ("reopt" if j == 0 else f"reopt{j}"), phase, learner_seed)
            true_mean, true_std = true_return(reopt, args.env, args.eval_episodes, seed)
            row = {"seed": learner_seed, "return": true_mean, "return_std": true_std}
            if learners > 1:  # one learner needs no ranking, nor its evaluation
                row["learned_return"] = learned_return(
                    reopt, args.env, reward, args.eval_episodes, seed
                )[0]
            tried.append(row)
        chosen = max(tried, key=lambda t: t.get("learned_return", 0.0))
        record = {"return": mean, "return_std": std, "steps": args.steps, "seed": seed}
        record |= {"reopt_return": chosen["return"], "reopt_return_std": chosen["return_std"]}
        return record | ({"reopt_learners": tried} if learners > 1 else {})

    done = grid.run({"airl": run}, args.seeds)
    if done is None:
        return 0
    reopt = [row | {"return": row["reopt_return"]} for row in done["airl"]]
    records = {"airl": done["airl"], "reopt": reopt}
    low, high = float(ref["random_return_mean"]), float(ref["demo_return_mean"])
    summary = summarize(records, low, high)
    command = "python -m benchmarks.defaults " + " ".join(sys.argv[1:] if argv is None else argv)
    panels = [(f"defaults on {args.env}", [("airl", "irl"), ("airl", "reopt")], {"expert": high})]
    report(grid, summary, args.out, command, panels, args.seeds, args.first_seed)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
