"""What the benchmark scripts share: App. D's learner settings, the flags every grid takes, the
AIRL keyword arguments they build, and atomic JSON output. Resumable training phases and
true-return evaluation are in ``benchmarks.phases``."""

from __future__ import annotations

import argparse
import inspect
import json
import re
from pathlib import Path
from typing import Any

from sb3_contrib import TRPO
from stable_baselines3 import A2C, PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from torch import nn

from airl_wrappers import AIRLCallback, average_rewards, load_reward, snapshot_path
from airl_wrappers.atomic import atomic_write_bytes
from airl_wrappers.callback_lag import DISC_WORKERS
from airl_wrappers.cli_parser import positive_int
from airl_wrappers.obs_scaling import OBS_SCALINGS
from airl_wrappers.replay import REPLAYS

Record = dict[str, Any]  # one finished (method, seed): "return", "steps", ...
# App. D: a two-layer, 32-unit ReLU Gaussian policy for every method (it gives no critic).
POLICY_KWARGS: dict[str, Any] = {
    "net_arch": {"pi": [32, 32], "vf": [64, 64]},
    "activation_fn": nn.ReLU,
}
# App. D's TRPO batch of 10000 steps on MuJoCo. The paper gives no critic settings: 20 passes
# in minibatches of 1000, and SB3's defaults otherwise (KL step 0.01, as rllab's TRPO).
MUJOCO_TRPO: dict[str, Any] = {
    "n_steps": 10_000,
    "batch_size": 1000,
    "gamma": 0.99,
    "gae_lambda": 0.95,
    "n_critic_updates": 20,
    "policy_kwargs": POLICY_KWARGS,
}
# rl-zoo3's tuned PPO for Pendulum-v1 (hyperparams/ppo.yml): (envs, keyword arguments). It
# is the PPO row's learner in both phases; SB3's default PPO does not swing Pendulum up.
ZOO_PPO: dict[str, tuple[int, dict[str, Any]]] = {
    "Pendulum-v1": (
        4,
        {
            "n_steps": 1024,
            "gae_lambda": 0.95,
            "gamma": 0.9,
            "n_epochs": 10,
            "ent_coef": 0.0,
            "learning_rate": 1e-3,
            "clip_range": 0.2,
            "use_sde": True,
            "sde_sample_freq": 4,
        },
    ),
}
# The learners a phase can use: the on-policy algorithms AIRLCallback works with.
# SAC only re-optimises a learned reward (Rethinking-AIRL's finding: an entropy-regularised
# off-policy learner transfers AIRL rewards better); its replay buffer is not checkpointed,
# so a resumed SAC phase starts with an empty one.
LEARNERS: dict[str, type[BaseAlgorithm]] = {"trpo": TRPO, "ppo": PPO, "a2c": A2C, "sac": SAC}


def hidden_sizes(text: str) -> tuple[int, ...]:
    """argparse type: ``"32,32"`` -> (32, 32); ``"linear"`` or ``""`` -> () (a linear g)."""
    if text.strip().lower() in ("", "linear"):
        return ()
    try:
        return tuple(positive_int(part) for part in text.split(","))
    except (ValueError, argparse.ArgumentTypeError) as err:
        raise argparse.ArgumentTypeError(f"expected widths like 32,32, got {text!r}") from err


def add_common_flags(parser: argparse.ArgumentParser) -> None:
    """Flags both benchmarks take; ``None`` means the per-env default of the script's table."""
    add = parser.add_argument
    add("--policy-reward", choices=("f", "g"), help="AIRL policy reward: f or g, minus α log π")
    add("--entropy-weight", type=float, help="α in f − α log π (App. D: 0.1, point mass 1.0)")
    add("--g-hidden", type=hidden_sizes, help="widths of g, e.g. 32,32, or linear (App. D)")
    add("--disc-weight-decay", type=float, help="L2 penalty on g and h (default 0)")
    add("--obs-scaling", choices=OBS_SCALINGS, help="how the reward model scales observations")
    add("--disc-updates", type=disc_updates, help="steps per rollout, or auto (from the ratio)")
    add("--disc-sample-ratio", type=float, help="with --disc-updates auto: samples per env step")
    add("--disc-batch-size", type=positive_int, help="expert and policy rows per step, each")
    add("--disc-grad-penalty", type=float, help="λ of the gradient penalty on the logit")
    add("--disc-grad-penalty-every", type=positive_int, help="the penalty on every k-th step")
    add("--disc-log-pi-floor", type=float, help="lowest log π a dimension in the logit")
    add("--replay-current-share", type=float, help="share of each batch from the newest rollout")
    add("--replay", choices=REPLAYS, help="last K rollouts, or a uniform sample")
    add("--replay-iterations", type=positive_int, help="rollouts the replay holds (K)")
    add("--log-pi", choices=("clipped", "sampled"), help="log π of the executed or sampled action")
    add("--absorbing-weight", choices=("episode", "horizon"), help="weight of absorbing rows")
    add("--absorbing-log-pi", choices=("zero", "mean"), help="log π of the absorbing action")
    add("--absorbing-lr-scale", type=float, help="r_abs's learning rate over disc_lr")
    add("--disc-worker", choices=DISC_WORKERS, help="fit, then relabel (off), or one round behind")
    add(
        "--average-reward",
        type=on_off,
        metavar="{on,off}",
        help="save the mean of every round's reward model (on, the default) or the last (off)",
    )
    add("--n-steps", type=positive_int, help="TRPO steps per env per update (batch / envs)")
    add(
        "--snapshot-every",
        type=positive_int,
        metavar="N",
        help="also save the reward every N rounds (reward-roundNNNNN.airl beside reward.airl)",
    )
    add("--eval-episodes", type=positive_int, default=20, help="episodes per final score")
    add("--checkpoints", type=positive_int, default=10, help="checkpoints per training phase")
    add("--out", type=Path, default=Path("docs/results"), help="summary, curves and figure")
    add("--workdir", type=Path, help="checkpoints (default runs/benchmarks/<name>-<hash>)")
    add("--threads", type=positive_int, default=1, help="torch threads (small nets: 1)")
    add("--no-progress", action="store_true", help="no SB3 progress bars")


# What every imitation and transfer AIRL run passes besides its grid's settings: App. D's
# replay of 20 rollouts (its flag, where given, overrides it).
FIXED_AIRL_KWARGS: dict[str, Any] = {"replay_iterations": 20}

# AIRLCallback arguments that the benchmarks take as flags (see add_common_flags).
AIRL_FLAGS = (
    "disc_weight_decay",
    "obs_scaling",
    "disc_updates",
    "disc_sample_ratio",
    "disc_batch_size",
    "disc_grad_penalty",
    "disc_grad_penalty_every",
    "disc_log_pi_floor",
    "replay_current_share",
    "replay",
    "replay_iterations",
    "log_pi",
    "absorbing_weight",
    "absorbing_log_pi",
    "absorbing_lr_scale",
    "average_reward",
    "disc_worker",
)


def optional_airl_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """AIRLCallback arguments of the discriminator flags given on the command line.

    They go into a grid's settings and into every AIRL run alike. A flag left out is left out
    of both, so the grids run before it existed keep their settings hash.
    """
    given = {name: getattr(args, name, None) for name in AIRL_FLAGS}
    # --disc-updates auto is None inside the callback: spelled out here, so that "not given"
    # stays None. (obs_scaling's "auto" is a value of the callback's own.)
    return {
        key: (None if key == "disc_updates" and v == "auto" else v)
        for key, v in given.items()
        if v is not None
    }


def override_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """For scripts that run the package defaults: every AIRLCallback flag given, discriminator
    and policy-reward flags alike, each overriding one default (none given: the defaults)."""
    overrides = optional_airl_kwargs(args)
    for name in ("policy_reward", "entropy_weight", "g_hidden"):
        if getattr(args, name) is not None:
            overrides[name] = getattr(args, name)
    return overrides


def snapshot_kwargs(args: argparse.Namespace, reward: Path) -> dict[str, Any]:
    """AIRLCallback arguments that save ``reward``'s snapshots every ``--snapshot-every`` rounds.
    Saving changes nothing a run computes, so they are no setting of a grid."""
    if not args.snapshot_every:
        return {}
    return {"save_reward_every": args.snapshot_every, "save_reward_path": str(reward)}


def add_reopt_round(parser: argparse.ArgumentParser) -> None:
    """``--reopt-round R``, for scripts that re-optimise in the same run: the snapshot of round R
    (saved by ``--snapshot-every``), not the final reward; or ``--reopt-average``: the parameter
    average of every snapshot saved. ``check_reopt_round`` checks them."""
    which = parser.add_mutually_exclusive_group()
    which.add_argument(
        "--reopt-round",
        type=positive_int,
        help="re-optimise the reward snapshot of this round, not the final reward "
        "(a multiple of --snapshot-every)",
    )
    which.add_argument(
        "--reopt-average",
        action="store_true",
        help="re-optimise the uniform parameter average of the snapshots that --snapshot-every "
        "saved (airl_wrappers.average_rewards; every round with --snapshot-every 1, as "
        "average_reward=True does in the run), not the final reward",
    )


def check_reopt_round(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """A usage error unless ``--reopt-round`` names a round that ``--snapshot-every`` saves."""
    if args.reopt_round and (not args.snapshot_every or args.reopt_round % args.snapshot_every):
        parser.error("--reopt-round needs a --snapshot-every that divides it")
    if args.reopt_average and not args.snapshot_every:
        parser.error("--reopt-average needs --snapshot-every: it averages the snapshots saved")


def reopt_reward(args: argparse.Namespace, reward: Path) -> Path:
    """The file to re-optimise: ``reward``, its snapshot of ``--reopt-round``, or (with
    ``--reopt-average``) ``reward-average.airl`` beside it, the mean of every snapshot."""
    if args.reopt_round:
        return snapshot_path(reward, args.reopt_round)
    return average_of_snapshots(reward, args.snapshot_every) if args.reopt_average else reward


def average_of_snapshots(reward: Path, every: int) -> Path:
    """``reward-average.airl`` beside ``reward``: the parameter mean of its run's snapshots
    (``reward-round*.airl``, one every ``every`` rounds; see `airl_wrappers.average_rewards`).

    A folder reused by a longer or differently-snapshotted run keeps that run's files, so the
    snapshots must be exactly rounds ``every``, 2·``every``, ... up to the rounds ``reward``
    records."""
    name = re.compile(rf"{re.escape(reward.stem)}-round(\d+){re.escape(reward.suffix)}")
    found: dict[int, list[Path]] = {}
    for path in reward.parent.glob(f"{reward.stem}-round*{reward.suffix}"):
        if match := name.fullmatch(path.name):
            found.setdefault(int(match[1]), []).append(path)
    if not found:
        raise SystemExit(
            f"--reopt-average: no {reward.stem}-round*{reward.suffix} snapshots in "
            f"{reward.parent}; the AIRL phase must run with --snapshot-every"
        )
    rounds = load_reward(reward).metadata["extra"].get("rounds")
    if not isinstance(rounds, int):
        raise SystemExit(
            f"--reopt-average: {reward} does not record how many rounds its run had, so its "
            "snapshots cannot be checked; average them with airl_wrappers.average_rewards"
        )
    expected = set(range(every, rounds + 1, every))
    extra, missing = sorted(set(found) - expected), sorted(expected - set(found))
    twice = sorted(r for r, paths in found.items() if len(paths) > 1)
    if extra or missing or twice:
        raise SystemExit(
            f"--reopt-average: {reward.parent} should hold one snapshot every {every} rounds up "
            f"to round {rounds} ({reward.name}'s run), but has extra rounds {extra[:5]}, lacks "
            f"rounds {missing[:5]} and has rounds {twice[:5]} under two names: delete the "
            "snapshots that are not this run's and rerun"
        )
    snapshots = [found[r][0] for r in sorted(found)]
    return average_rewards(snapshots, reward.with_name(f"{reward.stem}-average{reward.suffix}"))


def package_defaults() -> dict[str, Any]:
    """AIRLCallback's keyword defaults (those that shape training; not paths or logging)."""
    skip = {"demonstrations", "seed", "save_reward_path", "save_reward_every", "verbose"}
    params = inspect.signature(AIRLCallback.__init__).parameters.values()
    return {p.name: p.default for p in params if p.name not in skip and p.default is not p.empty}


def on_off(text: str) -> bool:
    """argparse type: ``on`` or ``off``."""
    if text not in ("on", "off"):
        raise argparse.ArgumentTypeError(f"expected on or off, got {text!r}")
    return text == "on"


def disc_updates(text: str) -> int | str:
    """argparse type: a positive number of discriminator steps per rollout, or ``auto``."""
    return "auto" if text == "auto" else positive_int(text)


def with_n_steps(trpo: dict[str, Any], n_steps: int | None, n_envs: int) -> dict[str, Any]:
    """TRPO keyword arguments with another rollout length (``None``: unchanged)."""
    if n_steps is None:
        return trpo
    # SB3 takes the critic's minibatch from the rollout: it must not be the larger.
    return trpo | {
        "n_steps": n_steps,
        "batch_size": min(trpo.get("batch_size", 128), n_steps * n_envs),
    }


def add_sampled_demos_flag(parser: Any) -> None:
    """``--sampled-demos`` on a parser (or a group of one): the shipped set of sampled actions."""
    parser.add_argument(
        "--sampled-demos",
        action="store_true",
        help="the env's shipped set of sampled actions (ENV:sampled), and its return as the "
        "expert's, where the default set is deterministic",
    )


def no_demos_message(err: Exception, env_id: str, sampled: bool = False) -> str:
    """demos_path's error, plus how this checkout makes the demonstrations it lacks."""
    target = env_id + (":sampled --stochastic" if sampled else "")
    return f"{err}; in this checkout: python -m benchmarks.train_experts --env {target}"


def write_json(path: Path, data: Any) -> Path:
    """Write ``data`` as indented JSON, atomically (a crash never leaves half a file)."""
    return atomic_write_bytes(path, (json.dumps(data, indent=2, default=str) + "\n").encode())
