"""Table 2 of the AIRL paper: AIRL and GAIL as imitation learners on the shipped demonstrations.

    python -m benchmarks.imitation --env HalfCheetah-v5 --seeds 3
    python -m benchmarks.imitation --env Pendulum-v1 --seeds 3 --policy-reward f

Methods ``airl_state_only``, ``airl_state_action`` and ``gail`` each train TRPO + AIRLCallback
on the env's shipped demonstrations, and are scored by the TRUE return of the final policy
(deterministic actions, ``--eval-episodes`` episodes). ``trpo`` is the same TRPO on the true
reward with the same budget: what the budget allows at all. ``expert`` and ``random`` are the
manifest's demonstration and random-policy returns (``benchmarks/train_experts.py``), and
normalized = (R − R_random) / (R_expert − R_random). Writes
``OUT/imitation_<env id, / as __>.json``, the settings beside it, the learning curves (CSV) and
their figure (PNG); reruns skip finished (method, seed) pairs and resume the rest. Started
once per core, the copies share the grid out; the last one to finish writes the summary.

Defaults per env (``ENVS`` below; --steps, --policy-reward, --entropy-weight and --g-hidden
override them). They are the paper's where it gives them: Alg. 1's policy reward f − α log π,
a linear g (App. D), α and the TRPO batch of App. D. The paper gives no budget and no α for
Pendulum (α = 1 is Alg. 1's log D − log(1 − D)).

==============  ======  =====  ===  ======  ==============================================
env             steps   batch  α    g       notes
==============  ======  =====  ===  ======  ==============================================
Pendulum-v1     200k    2000   1.0  linear  quickstart's TRPO (γ 0.9, gSDE); ~2 min a run.
                                            docs/results.md: with "f" TRPO made no progress
                                            here; ``--policy-reward g --entropy-weight 0.1
                                            --g-hidden 32,32`` imitated best (−194)
HalfCheetah-v5  1M      10000  0.1  linear  ~15 min a run, ~2.5 h for 3 seeds × 3 methods
Swimmer-v5      1M      10000  0.1  linear  γ 0.9999, as its expert needed
Ant-v5          1M      10000  0.1  linear  Ant-v5 ends episodes early: the callback warns
                                            that the reward's offset acts as a survival bonus
==============  ======  =====  ===  ======  ==============================================

Batch is TRPO steps per update (``n_steps`` × envs); on MuJoCo 1M steps is 100 updates, what
2 cores run in a few hours. Times are for 2 cores shared with other training (~1000-1200
steps/s per run). MuJoCo policies see VecNormalize'd observations (the reward model normalises
its own), as SB3/rl-zoo3's TRPO needs there.
"""

from __future__ import annotations

import argparse
import hashlib
import sys
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import torch

import airl_wrappers.envs  # noqa: F401  (registers our envs)
from airl_wrappers.data import demos_key, demos_path, env_id_of, manifest
from airl_wrappers.demonstrations import Demonstrations, DemonstrationsError
from benchmarks.common import (
    FIXED_AIRL_KWARGS,
    MUJOCO_TRPO,
    POLICY_KWARGS,
    Record,
    add_common_flags,
    add_sampled_demos_flag,
    no_demos_message,
    optional_airl_kwargs,
    positive_int,
    snapshot_kwargs,
    with_n_steps,
)
from benchmarks.grid import METHOD_OPTIONS, Grid, report, summarize
from benchmarks.phases import Phase, train_phase, true_return


@dataclass
class EnvConfig:
    """Budget and hyper-parameters of one imitation benchmark."""

    steps: int
    n_envs: int
    trpo: dict[str, Any]
    entropy_weight: float
    policy_reward: str
    g_hidden: tuple[int, ...]
    normalize: bool


# examples/quickstart.py's TRPO for Pendulum (γ 0.9, gSDE), at App. D's batch of 2000.
PENDULUM_TRPO: dict[str, Any] = {
    "n_steps": 500,
    "batch_size": 500,
    "gamma": 0.9,
    "gae_lambda": 0.95,
    "use_sde": True,
    "sde_sample_freq": 4,
    "learning_rate": 1e-3,
    "n_critic_updates": 10,
    "target_kl": 0.05,
    "policy_kwargs": POLICY_KWARGS,
}
# main() copies an env's config before it sets anything, so the swimmers can share one.
SWIMMER = EnvConfig(1_000_000, 1, MUJOCO_TRPO | {"gamma": 0.9999}, 0.1, "f", (), True)
ENVS: dict[str, EnvConfig] = {
    "Pendulum-v1": EnvConfig(200_000, 4, PENDULUM_TRPO, 1.0, "f", (), False),
    "HalfCheetah-v5": EnvConfig(1_000_000, 1, MUJOCO_TRPO, 0.1, "f", (), True),
    "Swimmer-v5": SWIMMER,
    "Ant-v5": EnvConfig(1_000_000, 1, MUJOCO_TRPO, 0.1, "f", (), True),
    # Selection envs for swimmers (no table): Swimmer-v5's settings on other bodies.
    "airl_wrappers/ValidationSwimmer-v0": SWIMMER,
    "airl_wrappers/ValidationSwimmerShort-v0": SWIMMER,
    # A selection env for absorbing-state settings (no table): its demonstrations come from
    # ``benchmarks.terminating_ant`` through --demos-file, and its budget is Ant-v5's.
    "airl_wrappers/TerminatingAnt-v0": EnvConfig(1_000_000, 1, MUJOCO_TRPO, 0.1, "f", (), True),
}
# An env with no shipped set of its own takes its random level from this one's. A random
# policy never jumps out of the terminating ant's range (tests/test_envs.py), so it plays Ant-v0.
RANDOM_LEVEL_FROM = {"airl_wrappers/TerminatingAnt-v0": "airl_wrappers/Ant-v0"}
METHODS = ("airl_state_only", "airl_state_action", "gail", "trpo")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.imitation",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Defaults per env: "
        + "; ".join(
            f"{env}: {c.steps} steps, alpha {c.entropy_weight}, policy reward {c.policy_reward}"
            for env, c in ENVS.items()
        ),
    )
    parser.add_argument("--env", required=True, choices=sorted(ENVS))
    parser.add_argument("--seeds", type=positive_int, default=3, help="seeds 0..N-1")
    parser.add_argument("--steps", type=positive_int, help="TRPO steps per run")
    parser.add_argument("--methods", nargs="+", choices=METHODS, default=list(METHODS))
    demos = parser.add_mutually_exclusive_group()
    add_sampled_demos_flag(demos)
    demos.add_argument(
        "--demos-set",
        metavar="NAME",
        help="the shipped set ENV:NAME instead of the default (e.g. strong: HalfCheetah's "
        "harder row); outputs are named imitation_<env>_NAME",
    )
    demos.add_argument(
        "--demos-file",
        type=Path,
        metavar="PATH",
        help="a demonstrations file of your own (an old set from git history, say), its mean "
        "return as the expert's; outputs are named imitation_<env>_file-<stem>",
    )
    add_common_flags(parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    command = "python -m benchmarks.imitation " + " ".join(sys.argv[1:] if argv is None else argv)
    config = replace(ENVS[args.env])
    for name in ("steps", "policy_reward", "entropy_weight", "g_hidden"):
        if getattr(args, name) is not None:
            setattr(config, name, getattr(args, name))
    config.trpo = with_n_steps(config.trpo, args.n_steps, config.n_envs)
    named = f"{args.env}:{args.demos_set}" if args.demos_set else None
    shipped = manifest()
    if args.demos_file is not None:
        return run_grid(args, command, config, *file_reference(parser, args, shipped))
    if named and named not in shipped:
        sets = ", ".join(k for k in shipped if env_id_of(k) == args.env) or "none"
        parser.error(
            f"--demos-set {args.demos_set}: no shipped set {named!r} (shipped for {args.env}: "
            f"{sets}); benchmarks/train_all_experts.sh makes every set"
        )
    try:  # fail before any training
        demos_set = named or demos_key(args.env, args.sampled_demos)
        demos = demos_path(demos_set)  # a manifest key names its set whichever flag chose it
        ref = shipped[demos_set]
    except (FileNotFoundError, KeyError) as err:
        missing = isinstance(err, FileNotFoundError)
        parser.error(
            no_demos_message(err, args.env, args.sampled_demos)
            if missing
            else f"{err} not in manifest"
        )
    # Other demonstrations are another grid: the set's key and the return it was shipped with.
    which = {"key": demos_set, "return": ref["demo_return_mean"]}
    return run_grid(args, command, config, demos, ref, which, f"_{args.demos_set}" if named else "")


def file_reference(
    parser: argparse.ArgumentParser, args: argparse.Namespace, shipped: dict[str, Any]
) -> tuple[Path, dict[str, Any], dict[str, Any], str]:
    """--demos-file: the file, its own return as the expert's beside the env's random level,
    what names its grid (the file's checksum) and the outputs' suffix."""
    path: Path = args.demos_file
    try:
        returns = Demonstrations.load(path).returns()
    except (OSError, DemonstrationsError) as err:
        parser.error(f"--demos-file {path}: {err}")
    default = shipped.get(demos_key(RANDOM_LEVEL_FROM.get(args.env, args.env), False))
    if default is None:
        parser.error(f"--demos-file: no shipped set for {args.env} gives its random level")
    ref = {k: v for k, v in default.items() if k.startswith("random_return")}
    ref |= {"demo_return_mean": float(returns.mean()), "demo_return_std": float(returns.std())}
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    which = {"file": path.name, "sha256": digest, "return": ref["demo_return_mean"]}
    return path, ref, which, f"_file-{path.stem}"


def run_grid(
    args: argparse.Namespace,
    command: str,
    config: EnvConfig,
    demos: Path,
    ref: dict[str, Any],
    named_by: dict[str, Any],
    suffix: str,
) -> int:
    """Train the requested (method, seed) pairs on ``demos`` and report them against ``ref``'s
    expert and random returns; ``named_by`` names the demonstrations in the grid's settings."""
    settings = asdict(config) | {"env": args.env, "eval_episodes": args.eval_episodes}
    settings["demonstrations"] = named_by
    settings |= optional_airl_kwargs(args)
    torch.set_num_threads(args.threads)  # tiny networks: more threads only contend
    name = f"imitation_{args.env.replace('/', '__')}"
    grid = Grid(
        args.workdir,
        name,
        settings,
        name + suffix,
        method_options=METHOD_OPTIONS,
    )

    def method(key: str, **airl: Any) -> Callable[[int], Record]:
        def run(seed: int) -> Record:
            airl_kwargs = None  # "trpo": the true reward
            if key != "trpo":
                airl_kwargs = airl | {"demonstrations": str(demos), "seed": seed}
                airl_kwargs |= {"entropy_weight": config.entropy_weight} | FIXED_AIRL_KWARGS
                airl_kwargs |= optional_airl_kwargs(args)
                if key != "gail":  # GAIL learns no reward
                    # The final reward is kept for probes (it costs one small file a run).
                    reward = grid.workdir / key / f"seed{seed}" / "reward.airl"
                    airl_kwargs |= {"save_reward_path": str(reward)}
                    airl_kwargs |= snapshot_kwargs(args, reward)
            phase = Phase(
                args.env,
                config.steps,
                config.n_envs,
                config.trpo,
                normalize=config.normalize,
                airl=airl_kwargs,
                checkpoints=args.checkpoints,
                progress=not args.no_progress,
            )
            policy = train_phase(grid.workdir / key / f"seed{seed}" / "train", phase, seed)
            mean, std = true_return(policy, args.env, args.eval_episodes, seed)
            return {"return": mean, "return_std": std, "steps": config.steps}

        return run

    airl = {"policy_reward": config.policy_reward, "g_hidden": config.g_hidden}
    methods = {
        "airl_state_only": method("airl_state_only", state_only=True, **airl),
        "airl_state_action": method("airl_state_action", state_only=False, **airl),
        "gail": method("gail", discriminator="gail"),
        "trpo": method("trpo"),
    }
    records = grid.run({key: methods[key] for key in METHODS if key in args.methods}, args.seeds)
    if records is None:  # other processes are still running part of the grid
        return 0
    low, high = float(ref["random_return_mean"]), float(ref["demo_return_mean"])
    summary = summarize(records, low, high)
    series = [(key, "train") for key in records]
    for key, which in (("expert", "demo"), ("random", "random")):
        mean = float(ref[f"{which}_return_mean"])
        summary[key] = {
            "mean": mean,
            "std": float(ref[f"{which}_return_std"]),  # over the manifest's episodes, not seeds
            "normalized": (mean - low) / (high - low),
            "seeds": 0,
            "steps": int(ref.get("expert_steps", 0)) if key == "expert" else 0,  # its training
            "per_seed": [],
            "source": "file" if key == "expert" and "file" in named_by else "manifest",
        }
    levels = {"expert (demonstrations)": high, "random": low}
    panels = [(f"imitation on {args.env}", series, levels)]
    report(grid, summary, args.out, command, panels, args.seeds)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
