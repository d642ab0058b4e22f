"""Choose the maze's AIRL settings on the validation mazes only, never on the test maze.

    python -m benchmarks.maze_sweep --settings raw expert --seeds 2      # run (resumable)
    python -m benchmarks.maze_sweep --settings raw expert --seeds 2 --summary-only

Each named setting (``SETTINGS`` below: AIRLCallback keyword arguments on top of the maze
task of ``benchmarks.transfer``) learns a state-only reward on the training maze, then a
fresh TRPO re-optimises it on every validation maze (``VALIDATION``: gaps at both ends, and a
single gap right of the goal that closes the training route). The oracle (TRPO on the true
reward) and a random policy set each validation maze's scale, per seed, once for all settings.

**The selection rule, fixed before any of these runs:** a setting's score is its normalised
return, (R − R_random) / (R_oracle − R_random), averaged over the validation mazes and the
seeds run. Stage 1 screens every setting on seed 0 (single-seed scores, and reported so); the
two best get seed 1, and the higher two-seed mean wins. A setting that adds an option must
beat the one without it by more than 0.05 to be preferred (otherwise the simpler one stays),
and options that each won against "raw" may be combined in a stage 2, scored the same way.
The re-optimised reward is the final one; snapshots are written every ``SNAPSHOT_EVERY``
rounds and their reward metrics are reported, not used to choose. The test maze is not
touched here.

Reward metrics (no policy involved) of each final g and each snapshot: Pearson r with the
true reward over the arena, EPIC distance to it, and the largest dip of g along the route
through each validation maze's gap (``benchmarks.maze_metrics``). Writes
``OUT/maze_sweep.json`` (per setting: score, per maze and seed, metrics) and prints a table.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

import airl_wrappers.envs  # noqa: F401  (registers the mazes)
from airl_wrappers import snapshot_path
from airl_wrappers.data import demos_path
from benchmarks.common import Record, average_of_snapshots, positive_int, write_json
from benchmarks.entropy_bonus import EntropyBonus
from benchmarks.grid import NO_AIRL, Grid
from benchmarks.maze_metrics import reward_metrics
from benchmarks.phases import Phase, RandomPolicy, train_phase, true_return
from benchmarks.transfer_tasks import TASKS

TRAIN = "airl_wrappers/PointMazeTrain-v0"
# Short name (the maze's variant) -> env id.
VALIDATION = {
    "validation": "airl_wrappers/PointMazeValidation-v0",
    "validation-middle": "airl_wrappers/PointMazeValidationMiddle-v0",
}
SNAPSHOT_EVERY = 25  # rounds of 2048 steps: about every 51k steps
# The maze task's AIRL arguments as benchmarks.transfer passes them, with every option that a
# setting may change spelled out, so that no result depends on the library's defaults.
BASE: dict[str, Any] = {
    "state_only": True,
    "entropy_weight": 1.0,
    "policy_reward": "f",
    "g_hidden": (32, 32),
    "replay_iterations": 20,
    "obs_scaling": "expert",
    "disc_updates": 32,
    "disc_batch_size": 256,
    "disc_grad_penalty": 0.0,
    "replay_current_share": None,
    "log_pi": "sampled",
    # Every setting here re-optimised the last round's reward (the option came in session 33);
    # "alpha0.1-average" averages its snapshots afterwards, which is what average_reward does.
    "average_reward": False,
}
RAW = {"obs_scaling": "none"}
CHOSEN = RAW | {"disc_grad_penalty": 0.001}  # the setting chosen on these mazes
CHOSEN_G_BOUNDS = CHOSEN | {"policy_reward": "g", "obs_scaling": "bounds"}  # session 5's defaults
# Session 7's choice, the package defaults since.
PACKAGE_DEFAULTS = CHOSEN_G_BOUNDS | {"entropy_weight": 0.1}
# One hypothesis per row of issue 11; the first stage changes one thing against "raw" (the
# strongest lead), the second combines what won.
SETTINGS: dict[str, dict[str, Any]] = {
    "expert": {},  # today's benchmark: observations standardised by the expert's statistics
    "raw": RAW,  # H1: the authors' raw observations
    "bounds": {"obs_scaling": "bounds"},  # H1: the observation space's bounds onto [-1, 1]
    "running": {"obs_scaling": "running"},  # H1: expert and policy running statistics
    # H2: a budget near the authors' scale, per env step (0.5 samples/step: 16 x 64 a rollout)
    "raw-ratio": RAW | {"disc_updates": None, "disc_sample_ratio": 0.5, "disc_batch_size": 64},
    "raw-gp": RAW | {"disc_grad_penalty": 0.01},  # H3: a gradient penalty
    "raw-share": RAW | {"replay_current_share": 0.5},  # H4: half of each batch current
    "raw-clip": RAW | {"log_pi": "clipped"},  # H5: entropy that is not free under clipping
    # Stage 2, written after stage 1's validation scores (never a test score) were seen:
    "raw-r25": {"snapshot_of": "raw", "round": 25},  # H6: raw's reward after 51k steps
    # Re-optimised by SAC with SB3's defaults (one env), not TRPO: the defaults' final reward.
    "chosen-g-bounds-sac": {"snapshot_of": "chosen-g-bounds", "round": None, "reopt_algo": "sac"},
    "raw-gp-clip": RAW | {"disc_grad_penalty": 0.01, "log_pi": "clipped"},
    "raw-gp-ratio": RAW
    | {"disc_grad_penalty": 0.01, "disc_updates": None}
    | {"disc_sample_ratio": 0.5, "disc_batch_size": 64},
    "raw-gp1e-3": RAW | {"disc_grad_penalty": 0.001},
    # The maze check of the Pendulum defaults search (docs/results.md, "Package defaults on
    # Pendulum and the maze"): the chosen setting with a Pendulum candidate's changes.
    "chosen-g": CHOSEN | {"policy_reward": "g"},
    "chosen-g-clip": CHOSEN | {"policy_reward": "g", "log_pi": "clipped"},
    "chosen-g-bounds": CHOSEN_G_BOUNDS,
    # Session 7's Pendulum candidate E1 on top of the defaults (chosen-g-bounds).
    "chosen-g-bounds-clip-reservoir": CHOSEN_G_BOUNDS
    | {"log_pi": "clipped", "replay": "reservoir"},
    # ... and its candidate E3: the defaults with App. D's alpha = 0.1.
    "chosen-g-bounds-alpha0.1": PACKAGE_DEFAULTS,
    # Session 9's E6: the defaults' final rewards (alpha = 0.1), re-optimised as f, not g.
    "alpha0.1-shaped": {"snapshot_of": "chosen-g-bounds-alpha0.1", "round": None}
    | {"reopt_shaped": True},
    # ... E5: their round-25 snapshots (51k steps), re-optimised as g by TRPO.
    "alpha0.1-r25": {"snapshot_of": "chosen-g-bounds-alpha0.1", "round": 25},
    # ... E7: their final rewards, re-optimised by SB3's default SAC for 30k steps a maze.
    "alpha0.1-sac30k": {"snapshot_of": "chosen-g-bounds-alpha0.1", "round": None}
    | {"reopt_algo": "sac", "reopt_steps": 30_000},
    # ... and E4: the defaults with the reservoir replay.
    "chosen-g-bounds-alpha0.1-reservoir": PACKAGE_DEFAULTS | {"replay": "reservoir"},
    # Session 10's D1: the defaults with a quarter of the discriminator budget (1 sample per
    # env step: 8 x 256 a rollout), for the overhead target.
    "alpha0.1-ratio1": PACKAGE_DEFAULTS | {"disc_updates": None, "disc_sample_ratio": 1.0},
    # Session 15's E8: the defaults' final rewards, re-optimised by TRPO on g − 0.1·log π.
    "alpha0.1-reopt-entropy": {"snapshot_of": "chosen-g-bounds-alpha0.1", "round": None}
    | {"reopt_entropy_weight": 0.1},
    # Session 20's N: the defaults without the gradient penalty (it stalls Swimmer's AIRL),
    # and M, a tenth of it; scored on these mazes, Pendulum's selection seeds and the ant.
    "alpha0.1-gp0": PACKAGE_DEFAULTS | {"disc_grad_penalty": 0.0},
    "alpha0.1-gp1e-4": PACKAGE_DEFAULTS | {"disc_grad_penalty": 1e-4},
    # Session 21's F: the defaults with log π floored at −5 a dimension in the logit.
    "alpha0.1-floor5": PACKAGE_DEFAULTS | {"disc_log_pi_floor": -5.0},
    # Session 33's E8: the defaults, every round saved, and the parameter average of them all
    # re-optimised (airl_wrappers.average_rewards), not the final reward.
    "alpha0.1-average": PACKAGE_DEFAULTS | {"snapshot_every": 1, "reopt_average": True},
    # ... and the same runs' final rewards: the defaults at today's code, at re-optimising cost.
    "alpha0.1-average-final": {"snapshot_of": "alpha0.1-average", "round": None},
    # Session 42's E17: session 10's D1 (a quarter of the budget) at E8's averaged reward.
    "alpha0.1-average-ratio1": PACKAGE_DEFAULTS
    | {"snapshot_every": 1, "reopt_average": True}
    | {"disc_updates": None, "disc_sample_ratio": 1.0},
    # Session 43's E19: E8's averaged default, relabelled one round behind the fit.
    "alpha0.1-average-lag": PACKAGE_DEFAULTS
    | {"snapshot_every": 1, "reopt_average": True}
    | {"disc_worker": "inline"},
}
# Keys of a setting that the sweep reads, never passed to AIRLCallback.
SWEEP_KEYS = ("snapshot_every", "reopt_average")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.maze_sweep", description=__doc__)
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    add = parser.add_argument
    add("--settings", nargs="+", choices=sorted(SETTINGS), required=True)
    add("--seeds", type=positive_int, default=2, help="seeds 0..N-1")
    add("--steps", type=positive_int, default=300_000, help="AIRL steps on the training maze")
    add("--reopt-steps", type=positive_int, default=150_000, help="per validation maze")
    add("--eval-episodes", type=positive_int, default=20)
    add("--workdir", type=Path, default=Path("runs/maze_sweep"))
    add("--out", type=Path, default=Path("docs/results/maze_sweep"))
    add("--summary-only", action="store_true", help="only summarise the finished runs")
    add("--no-progress", action="store_true")
    return parser


def scale_runs() -> list[tuple[str, str, str]]:
    """(method name, kind, maze) of the runs that fix each validation maze's scale: an oracle
    and a random policy, neither of which builds an AIRLCallback."""
    return [(f"{kind}-{maze}", kind, maze) for maze in VALIDATION for kind in ("oracle", "random")]


def make_methods(args: argparse.Namespace, workdir: Path) -> dict[str, Any]:
    task = TASKS["pointmaze"]
    common: dict[str, Any] = {"n_envs": task.n_envs, "trpo": task.trpo, "normalize": False}
    common |= {"progress": not args.no_progress}
    episodes = args.eval_episodes

    def airl(name: str) -> Any:
        def run(seed: int) -> Record:
            root, setting = workdir / name / f"seed{seed}", SETTINGS[name]
            policy, reward = None, reward_file(workdir, name, seed)
            if "snapshot_of" in setting:  # an earlier reward of another setting's run
                wait_for(reward)
            else:
                own = {k: v for k, v in setting.items() if k not in SWEEP_KEYS}
                kwargs = BASE | own | {"seed": seed, "demonstrations": str(demos_path(TRAIN))}
                final = root / "reward.airl"
                every = setting.get("snapshot_every", SNAPSHOT_EVERY)
                kwargs |= {"save_reward_path": str(final), "save_reward_every": every}
                phase = Phase(TRAIN, args.steps, airl=kwargs, **common)
                policy = train_phase(root / "irl", phase, seed)
                if setting.get("reopt_average"):
                    average_of_snapshots(final, every)  # writes `reward`, reward-average.airl
            returns = {}
            for maze, env_id in VALIDATION.items():
                shaped = setting.get("reopt_shaped", False)
                steps = setting.get("reopt_steps", args.reopt_steps)
                phase = Phase(env_id, steps, reward=reward, shaped=shaped, **common)
                if "reopt_entropy_weight" in setting:
                    phase.callbacks = [EntropyBonus(setting["reopt_entropy_weight"])]
                if setting.get("reopt_algo", "trpo") != "trpo":  # that learner's own defaults
                    phase = replace(phase, algo=setting["reopt_algo"], n_envs=1, trpo={})
                trained = train_phase(root / f"reopt-{maze}", phase, seed + 1)
                returns[maze] = true_return(trained, env_id, episodes, seed)[0]
            train_return = None if policy is None else true_return(policy, TRAIN, episodes, seed)[0]
            return {"return": float(np.mean(list(returns.values()))), "returns": returns} | {
                "train_return": train_return
            }

        return run

    def scale(kind: str, maze: str) -> Any:
        env_id = VALIDATION[maze]

        def run(seed: int) -> Record:
            if kind == "random":
                policy: Any = RandomPolicy(gym.make(env_id).action_space, seed)
            else:
                phase = Phase(env_id, args.reopt_steps, **common)
                policy = train_phase(workdir / f"oracle-{maze}" / f"seed{seed}" / "rl", phase, seed)
            return {"return": true_return(policy, env_id, episodes, seed)[0]}

        return run

    methods = {name: scale(kind, maze) for name, kind, maze in scale_runs()}
    return methods | {name: airl(name) for name in args.settings}


def reward_file(workdir: Path, name: str, seed: int) -> Path:
    """The reward a setting re-optimises: its run's final one (or the average of its
    snapshots), or another run's snapshot."""
    setting = SETTINGS[name]
    if "snapshot_of" in setting:
        source = workdir / setting["snapshot_of"] / f"seed{seed}" / "reward.airl"
        return source if setting["round"] is None else snapshot_path(source, setting["round"])
    root = workdir / name / f"seed{seed}"
    return root / ("reward-average.airl" if setting.get("reopt_average") else "reward.airl")


def wait_for(path: Path, timeout_s: float = 3 * 3600) -> None:
    """Wait for another process (sharing the grid) to write ``path``."""
    start = time.monotonic()
    while not path.is_file():
        if time.monotonic() - start > timeout_s:
            raise SystemExit(f"{path} did not appear: run its setting first")
        time.sleep(10)


def summarize(args: argparse.Namespace, grid: Grid) -> dict[str, Any]:
    results = grid.results
    seeds = range(args.seeds)
    summary: dict[str, Any] = {"rule": "mean normalised return over validation mazes and seeds"}
    for name in args.settings:
        keys = [f"{name}/seed{s}" for s in seeds]
        if not all(k in results for k in keys):
            continue
        per: dict[str, list[float]] = {}
        for maze in VALIDATION:
            for s, key in zip(seeds, keys, strict=True):
                low = results[f"random-{maze}/seed{s}"]["return"]
                high = results[f"oracle-{maze}/seed{s}"]["return"]
                per.setdefault(maze, []).append(
                    (results[key]["returns"][maze] - low) / (high - low)
                )
        root = grid.workdir / name
        rewards = [reward_file(grid.workdir, name, s) for s in seeds]
        metrics = [reward_metrics(path, VALIDATION) for path in rewards]
        snapshots: dict[str, list[dict[str, Any]]] = {}
        for s in seeds:
            for path in sorted((root / f"seed{s}").glob("reward-round*.airl")):
                if int(path.stem.rsplit("round", 1)[1]) % SNAPSHOT_EVERY == 0:  # comparable rows
                    snapshots.setdefault(path.stem, []).append(reward_metrics(path, VALIDATION))
        summary[name] = {
            "score": float(np.mean([v for vals in per.values() for v in vals])),
            "normalized": per,
            "train_return": [results[k]["train_return"] for k in keys],
            "kwargs": SETTINGS[name],
            "reward_metrics": metrics,
            "snapshot_metrics": snapshots,
        }
    return summary


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    torch.set_num_threads(1)
    budgets = {"base": BASE, "steps": args.steps, "reopt_steps": args.reopt_steps}
    budgets |= {"eval_episodes": args.eval_episodes, "snapshot_every": SNAPSHOT_EVERY}
    scales = [name for name, _, _ in scale_runs()]
    grid = Grid(args.workdir, "maze_sweep", budgets, method_options={s: NO_AIRL for s in scales})
    if not args.summary_only:
        grid.run(make_methods(args, grid.workdir), args.seeds)
    with grid.locked():
        pass  # refresh results from disk
    summary = summarize(args, grid)
    write_json(args.out / "maze_sweep.json", summary | {"settings_of_grid": grid.settings})
    print(f"\nvalidation score (mean normalised over {len(VALIDATION)} mazes x {args.seeds} seeds)")
    for name, row in summary.items():
        if isinstance(row, dict):
            per = {m: np.round(v, 2).tolist() for m, v in row["normalized"].items()}
            r = [round(m["pearson"], 2) for m in row["reward_metrics"]]
            train = [None if r is None else round(r, 1) for r in row["train_return"]]
            print(f"  {name:12s} {row['score']:6.3f}  {per}  train {train}  r {r}")
    print(json.dumps({"out": str(args.out / "maze_sweep.json")}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
