"""Table 1 of the AIRL paper: learn a reward in one environment, re-optimise it in another.

    python -m benchmarks.transfer --task pointmaze --seeds 5
    python -m benchmarks.transfer --task ant --seeds 5 --steps 500000 --transfer-steps 500000
    python -m benchmarks.transfer --task ant-gymnasium --seeds 3   # the earlier, Ant-v5 pair
    python -m benchmarks.transfer --task pointmaze-validation --seeds 2 --disc-weight-decay 1e-3
    python -m benchmarks.transfer --task ant-validation --seeds 1   # the validation ant
    python -m benchmarks.transfer --task pointmaze --seeds 5 --algo ppo   # PPO in every phase

Methods, each scored by the TRUE return of its final policy on the test env (deterministic
actions, ``--eval-episodes`` episodes):

- ``airl_state_only`` / ``airl_state_action``: TRPO + AIRLCallback on the training env with the
  shipped demonstrations; save the reward; a fresh TRPO on LearnedRewardWrapper(test env).
- ``gail``: TRPO + AIRLCallback(discriminator="gail") on the training env; that policy is run
  on the test env as it is (GAIL learns no reward to transfer). ``--gail-steps`` gives it a
  budget of its own, where ``--steps`` is an early AIRL reward snapshot's (the ant's 40k).
- ``oracle``: TRPO on the test env's true reward, with the re-optimisation budget.
- ``random``: uniform random actions on the test env.

``--reopt-shaped`` re-optimises f = g + γ·h(s′) − h(s) instead of g (session 38's E13).
``--reopt-entropy-weight α`` re-optimises the learned reward − α·log π (``EntropyBonus``), as
the authors' transfer script did with α = 0.1 (session 42's E18).

``--algo ppo`` makes every learner above, the oracle's included, SB3's PPO instead of TRPO.

Defaults (``TASKS`` below) are the paper's where it gives them: Alg. 1's policy reward f − α
log π, a linear g (an MLP on the point mass, see ``TASKS``), α = 1.0 on the point mass and 0.1
on the ant, and TRPO batches of 10000 on the ant (App. D). On Pendulum, docs/results.md found
that TRPO made no progress on f while g − α log π gave a reward that re-optimises (with α = 1);
``--policy-reward g`` (and ``--entropy-weight``, ``--g-hidden``) try that here.

normalized = (R − R_random) / (R_oracle − R_random). Nothing is selected on the test env's
score. One exception is on record: the maze's MLP g replaced a linear g after one seed of the
linear one had been scored (docs/results.md, "what we tried"). Writes
``OUT/transfer_<task>.json``, the settings beside it, the learning curves (CSV) and a figure of
them (PNG); for the maze, also seed 0's state-only reward as a heat-map
(``transfer_pointmaze_reward.png``, like the paper's Fig. 4) and each seed's Pearson r of g
with the true reward (``true_reward_correlation``), with its EPIC distance and route dip
(``reward_metrics``, see ``benchmarks.maze_metrics``). ``--task pointmaze-validation`` re-optimises
on a third maze instead (``PointMazeValidation-v0``), for choosing settings such as
``--disc-weight-decay`` without the test maze. Runs checkpoint under
``--workdir``; rerunning the same command skips finished (method, seed) pairs and resumes the
others from their last checkpoint. Started once per core, the copies share the grid out (each
takes a pair no live copy holds); the last one to finish writes the summary. ``--scale-from
OUT/transfer_<task>`` takes the oracle's and random's finished runs from another grid whose
settings differ only in what those two never read (``--steps``, ``--gail-steps``,
``--reopt-shaped``, ``--reopt-entropy-weight``, the demonstrations, and the reward's and
discriminator's flags), so a row of its own reruns neither.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

import airl_wrappers.envs  # noqa: F401  (registers the maze and ant envs)
from airl_wrappers.data import demos_key, demos_path
from benchmarks.common import (
    AIRL_FLAGS,
    FIXED_AIRL_KWARGS,
    Record,
    add_common_flags,
    add_sampled_demos_flag,
    no_demos_message,
    optional_airl_kwargs,
    positive_int,
    snapshot_kwargs,
    with_n_steps,
)
from benchmarks.curves import Panel
from benchmarks.entropy_bonus import entropy_bonus_callbacks
from benchmarks.grid import METHOD_OPTIONS, Grid, report, summarize
from benchmarks.maze_figure import plot_maze_reward
from benchmarks.maze_metrics import reward_metrics
from benchmarks.phases import Phase, RandomPolicy, train_phase, true_return
from benchmarks.regrid import adopt
from benchmarks.transfer_tasks import TASKS, Task

METHODS = ("airl_state_only", "airl_state_action", "gail", "oracle", "random")


# The settings that the oracle and random runs never read, so --scale-from may share them
# between grids that differ in these alone: the reward-learning phases' budget, reward and
# discriminator, the demonstrations and how a learned reward is paid.
SCALE_UNREAD = frozenset(
    {"steps", "gail_steps", "reopt_shaped", "reopt_entropy_weight", "demos"}
    | {"policy_reward", "entropy_weight", "g_hidden", *AIRL_FLAGS}
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.transfer",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Defaults per task: "
        + "; ".join(
            f"{name}: {t.steps} + {t.transfer_steps} steps, alpha {t.entropy_weight}"
            for name, t in TASKS.items()
        ),
    )
    parser.add_argument("--task", required=True, choices=sorted(TASKS))
    parser.add_argument("--seeds", type=positive_int, default=5, help="seeds 0..N-1")
    parser.add_argument("--steps", type=positive_int, help="AIRL/GAIL steps on the train env")
    parser.add_argument(
        "--transfer-steps", type=positive_int, help="re-optimisation and oracle steps"
    )
    parser.add_argument(
        "--methods",
        nargs="+",
        choices=METHODS,
        default=list(METHODS),
        help="oracle and random always run: they are the ends of the normalised scale",
    )
    parser.add_argument(
        "--gail-steps",
        type=positive_int,
        help="GAIL's own budget on the train env (default --steps): its policy is what transfers, "
        "so it needs the steps that teach it to imitate, where --steps may be an AIRL reward "
        "snapshot's",
    )
    parser.add_argument(
        "--scale-from",
        type=Path,
        metavar="PREFIX",
        help="take the oracle's and random's finished runs from another transfer grid's outputs "
        "(OUT/transfer_<task>, as it wrote them) instead of running them again; its settings "
        "must differ from these in nothing they read (the AIRL and GAIL budgets, "
        "--reopt-shaped, --reopt-entropy-weight, the demonstrations and the reward's and "
        "discriminator's flags may)",
    )
    demos = parser.add_mutually_exclusive_group()
    demos.add_argument(
        "--demos", type=Path, help="other demonstrations of the train env than the shipped ones"
    )
    add_sampled_demos_flag(demos)
    parser.add_argument(
        "--algo",
        choices=("trpo", "ppo"),
        default="trpo",
        help="every method's learner: TRPO, or SB3's PPO with the task's rollout, discount and "
        "networks (its own defaults otherwise)",
    )
    parser.add_argument(
        "--reopt-shaped",
        action="store_true",
        help="the AIRL methods re-optimise f = g + γ·h(s') − h(s), not g: the learned h as "
        "potential-based shaping, which leaves g's optimal policy unchanged on any body",
    )
    parser.add_argument(
        "--reopt-entropy-weight",
        type=float,
        metavar="ALPHA",
        help="the AIRL methods re-optimise the learned reward − α·log π (clipped log π; "
        "benchmarks.entropy_bonus), as the authors' transfer script did with 0.1",
    )
    add_common_flags(parser)
    return parser


def settings_of(args: argparse.Namespace) -> tuple[Task, dict[str, Any]]:
    """The task with the flags applied, and everything that changes a run's result (not which
    methods, or how many seeds)."""
    task = replace(TASKS[args.task])
    for name in ("steps", "transfer_steps", "policy_reward", "entropy_weight", "g_hidden"):
        if getattr(args, name) is not None:
            setattr(task, name, getattr(args, name))
    task.trpo = with_n_steps(task.trpo, args.n_steps, task.n_envs)
    if args.algo == "ppo":
        task.trpo = ppo_kwargs(task.trpo)
    settings = asdict(task) | {"task": args.task, "eval_episodes": args.eval_episodes}
    if args.gail_steps is not None:  # only when given, like --demos
        settings["gail_steps"] = args.gail_steps
    if args.algo != "trpo":
        settings["algo"] = args.algo
    # Only when given, so that the grids run without them keep their hash.
    if args.reopt_shaped:
        settings["reopt_shaped"] = True
    if args.reopt_entropy_weight:
        settings["reopt_entropy_weight"] = args.reopt_entropy_weight
    if args.demos is not None:
        settings["demos"] = str(args.demos)
    if args.sampled_demos:
        settings["demos"] = demos_key(task.train_id, sampled=True)
    settings |= optional_airl_kwargs(args)
    return task, json.loads(json.dumps(settings, default=str))


# TRPO's trust-region settings; PPO's target_kl is another thing (an early stop), so it goes too.
TRPO_ONLY = frozenset(
    {"n_critic_updates", "cg_max_steps", "cg_damping", "line_search_shrinking_factor"}
    | {"line_search_max_iter", "sub_sampling_factor", "target_kl"}
)


def ppo_kwargs(trpo: dict[str, Any]) -> dict[str, Any]:
    """A task's TRPO keyword arguments as PPO's: the same rollout, discount, GAE and networks."""
    return {key: value for key, value in trpo.items() if key not in TRPO_ONLY}


def make_methods(
    task: Task, workdir: Path, args: argparse.Namespace
) -> dict[str, Callable[[int], Record]]:
    """The benchmark's methods, each ``seed -> result record``."""
    common: dict[str, Any] = {"n_envs": task.n_envs, "trpo": task.trpo, "normalize": task.normalize}
    common |= {"algo": args.algo}
    common |= {"checkpoints": args.checkpoints, "progress": not args.no_progress}
    episodes = args.eval_episodes

    def irl(method: str, seed: int, steps: int | None = None, **airl: Any) -> Any:
        run = workdir / method / f"seed{seed}"
        demos = args.demos or demos_path(task.train_id, args.sampled_demos)
        airl |= {"demonstrations": str(demos), "seed": seed}
        airl |= {"entropy_weight": task.entropy_weight} | FIXED_AIRL_KWARGS
        airl |= optional_airl_kwargs(args)
        reward_out = None if airl.get("discriminator") == "gail" else run / "reward.airl"
        if reward_out is not None:
            airl |= snapshot_kwargs(args, reward_out)
        steps = steps or task.steps
        phase = Phase(task.train_id, steps, airl=airl, reward_out=reward_out, **common)
        policy = train_phase(run / "irl", phase, seed)
        train_mean, _ = true_return(policy, task.train_id, episodes, seed)
        return policy, run, train_mean

    def airl(state_only: bool) -> Callable[[int], Record]:
        method = "airl_state_only" if state_only else "airl_state_action"

        def run_method(seed: int) -> Record:
            _, run, train_mean = irl(
                method,
                seed,
                state_only=state_only,
                policy_reward=task.policy_reward,
                g_hidden=task.g_hidden,
            )
            reward, shaped = run / "reward.airl", args.reopt_shaped
            bonus = entropy_bonus_callbacks(args.reopt_entropy_weight)
            reopt = Phase(
                task.test_id,
                task.transfer_steps,
                reward=reward,
                shaped=shaped,
                callbacks=bonus,
                **common,
            )
            policy = train_phase(run / "reopt", reopt, seed + 1)  # fresh policy, other seed
            mean, std = true_return(policy, task.test_id, episodes, seed)
            steps = task.steps + task.transfer_steps
            return {"return": mean, "return_std": std, "train_return": train_mean, "steps": steps}

        return run_method

    def gail(seed: int) -> Record:
        steps = args.gail_steps or task.steps
        policy, _, train_mean = irl("gail", seed, steps, discriminator="gail")
        mean, std = true_return(policy, task.test_id, episodes, seed)
        return {"return": mean, "return_std": std, "train_return": train_mean, "steps": steps}

    def oracle(seed: int) -> Record:
        phase = Phase(task.test_id, task.transfer_steps, **common)
        policy = train_phase(workdir / "oracle" / f"seed{seed}" / "rl", phase, seed)
        mean, std = true_return(policy, task.test_id, episodes, seed)
        return {"return": mean, "return_std": std, "steps": task.transfer_steps}

    def random(seed: int) -> Record:
        policy = RandomPolicy(gym.make(task.test_id).action_space, seed)
        mean, std = true_return(policy, task.test_id, episodes, seed)
        return {"return": mean, "return_std": std, "steps": 0}

    methods = {"airl_state_only": airl(True), "airl_state_action": airl(False)}
    methods |= {"gail": gail, "oracle": oracle, "random": random}
    return {name: methods[name] for name in METHODS if name in args.methods}


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    task, settings = settings_of(args)
    if args.demos is not None and not args.demos.is_file():
        parser.error(f"--demos {args.demos}: no such file")
    if args.demos is None and set(args.methods) & {"airl_state_only", "airl_state_action", "gail"}:
        try:
            demos_path(task.train_id, args.sampled_demos)  # fail before any training
        except FileNotFoundError as err:
            parser.error(no_demos_message(err, task.train_id, args.sampled_demos))
    args.methods = list(dict.fromkeys([*args.methods, "oracle", "random"]))  # the scale's ends
    torch.set_num_threads(args.threads)  # tiny networks: more threads only contend
    name = f"transfer_{args.task}"
    # Other demonstrations: outputs beside, not over, the shipped demos' table.
    out_name = name if args.demos is None else f"{name}_{args.demos.parent.name}"
    out_name += "_sampled" if args.sampled_demos else ""
    out_name += f"_{args.algo}" if args.algo != "trpo" else ""
    grid = Grid(
        args.workdir,
        name,
        settings,
        out_name,
        method_options=METHOD_OPTIONS,
    )
    if args.scale_from is not None:
        scale = [f"{m}/seed{k}" for m in ("oracle", "random") for k in range(args.seeds)]
        adopt(grid, args.scale_from, scale, unread=SCALE_UNREAD)
    records = grid.run(make_methods(task, grid.workdir, args), args.seeds)
    if records is None:  # other processes are still running part of the grid
        return 0
    low = float(np.mean([row["return"] for row in records["random"]]))
    high = float(np.mean([row["return"] for row in records["oracle"]]))
    summary = summarize(records, low, high)
    # The maze envs are registered with the barrier's variant; the ants have none.
    maze_variant = gym.spec(task.test_id).kwargs.get("variant")
    if maze_variant is not None:  # how close each state-only g is to the true reward
        rewards = [
            grid.workdir / "airl_state_only" / f"seed{k}" / "reward.airl" for k in range(args.seeds)
        ]
        if "airl_state_only" in summary and all(r.is_file() for r in rewards):
            row = summary["airl_state_only"]
            # Pearson, EPIC and the route dip on the training and the scored maze, per seed
            row["reward_metrics"] = [reward_metrics(r, ["train", maze_variant]) for r in rewards]
            row["true_reward_correlation"] = [round(m["pearson"], 4) for m in row["reward_metrics"]]
    irl = [(m, "irl") for m in ("airl_state_only", "airl_state_action", "gail") if m in records]
    test = [(m, "reopt") for m in ("airl_state_only", "airl_state_action") if m in records]
    levels = {"random": low}
    if "gail" in summary:
        levels["gail (policy transfer)"] = summary["gail"]["mean"]
    panels: list[Panel] = [
        (f"IRL on {task.train_id}", irl, {}),
        (f"re-optimised on {task.test_id}", [*test, ("oracle", "rl")], levels),
    ]
    command = "python -m benchmarks.transfer " + " ".join(sys.argv[1:] if argv is None else argv)
    report(grid, summary, args.out, command, panels, args.seeds)
    reward = grid.workdir / "airl_state_only" / "seed0" / "reward.airl"
    if maze_variant is not None and reward.is_file():  # Fig. 4: the learned reward itself
        figure = plot_maze_reward(
            reward, args.out / f"{grid.name}_reward.png", test_variant=maze_variant
        )
        print(f"maze reward -> {figure}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
