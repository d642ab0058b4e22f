"""The ``airl-wrappers`` argument parser: its subcommands, their options and defaults.

`cli` binds each subcommand to the function that runs it; this module only describes them.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from sb3_contrib import TRPO
from stable_baselines3 import A2C, PPO, SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm

from airl_wrappers import __version__

ALGOS: dict[str, type[BaseAlgorithm]] = {
    "trpo": TRPO,
    "ppo": PPO,
    "sac": SAC,
    "a2c": A2C,
    "td3": TD3,
}
# AIRLCallback relabels an on-policy rollout buffer; these are the ones the CLI exposes.
AIRL_ALGOS = ("trpo", "ppo", "a2c")  # the on-policy ones: the callback relabels rollouts


DEFAULT = " (default: %(default)s)"


def positive_int(text: str) -> int:
    """argparse type: an integer ≥ 1."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def _run_options(p: argparse.ArgumentParser, algos: Sequence[str], progress: bool = True) -> None:
    p.add_argument("--algo", choices=algos, default="trpo", help="SB3 algorithm" + DEFAULT)
    p.add_argument("--seed", type=int, default=0, help="seeds envs, networks, sampling" + DEFAULT)
    p.add_argument(
        "--threads", type=positive_int, help="torch threads (tiny networks: 1 is often fastest)"
    )
    if progress:
        bool_flag = argparse.BooleanOptionalAction
        p.add_argument("--progress", action=bool_flag, default=True, help="progress bar" + DEFAULT)


def _learn_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--steps", type=positive_int, default=200_000, help="environment steps" + DEFAULT
    )
    p.add_argument("--n-envs", type=positive_int, default=1, help="parallel envs" + DEFAULT)
    p.add_argument(
        "--algo-kwargs",
        default="{}",
        metavar="JSON",
        help="""algorithm hyper-parameters, e.g. '{"n_steps": 512, "gamma": 0.9}'""",
    )
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    p.add_argument("--tensorboard", type=Path, metavar="DIR", help="also log to TensorBoard")


def build_parser(
    commands: Mapping[str, Callable[[argparse.Namespace], int]],
) -> argparse.ArgumentParser:
    """The ``airl-wrappers`` argument parser, one sub-parser per subcommand, each bound to
    ``commands[name]`` (the function that runs it)."""
    from airl_wrappers import cli_plot

    parser = argparse.ArgumentParser(
        prog="airl-wrappers", description="AIRL with Stable-Baselines3, step by step."
    )
    parser.add_argument("--version", action="version", version=f"airl-wrappers {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def add(name: str, what: str) -> Any:
        p = sub.add_parser(name, help=what, description=what)
        p.set_defaults(func=commands[name])
        return p

    p = add("collect", "roll out an SB3 model and save its demonstrations (.npz)")
    p.add_argument("model", type=Path, help="SB3 model zip")
    p.add_argument("env", help="Gymnasium env id")
    _run_options(p, tuple(ALGOS))
    p.add_argument("--episodes", type=positive_int, default=50, help="episodes to record" + DEFAULT)
    p.add_argument("--stochastic", action="store_true", help="sample actions, not the mean")
    p.add_argument("--out", type=Path, default=Path("demos.npz"), help="output file" + DEFAULT)

    p = add("train", "learn an AIRL reward (and a policy) from demonstrations")
    p.add_argument("env", help="Gymnasium env id")
    p.add_argument("demos", type=Path, help="demonstrations (.npz, imitation or Minari)")
    _run_options(p, AIRL_ALGOS)
    _learn_options(p)
    group = p.add_mutually_exclusive_group()
    group.add_argument(
        "--state-only", dest="state_only", action="store_true", help="g(s) (default)"
    )
    group.add_argument("--state-action", dest="state_only", action="store_false", help="g(s, a)")
    p.set_defaults(state_only=True)  # the disentangled reward, the one that transfers
    p.add_argument("--entropy-weight", type=float, default=0.1, help="α of f − α·log π" + DEFAULT)
    p.add_argument(
        "--policy-reward",
        choices=("f", "g"),
        help="policy reward f − α·log π (Alg. 1) or g − α·log π (default: AIRLCallback's, g)",
    )
    p.add_argument(
        "--save-reward-every",
        type=positive_int,
        metavar="N",
        help="also save the reward every N rounds (reward-roundNNNNN.airl in --out): an early "
        "one can re-optimise better (docs/faq.md)",
    )
    p.add_argument(
        "--airl-kwargs",
        default="{}",
        metavar="JSON",
        help="""more AIRLCallback arguments, e.g. '{"replay_iterations": 20}'""",
    )

    p = add("transfer", "train a new policy on a learned reward, score it truly")
    p.add_argument("reward", type=Path, help="reward file (reward.airl)")
    p.add_argument("env", help="Gymnasium env id (may differ from the reward's)")
    _run_options(p, tuple(ALGOS))
    _learn_options(p)
    p.add_argument(
        "--eval-episodes", type=positive_int, default=20, help="true-return episodes" + DEFAULT
    )

    p = add("evaluate", "score a policy on an env's true reward")
    p.add_argument("policy", type=Path, help="SB3 model zip")
    p.add_argument("env", help="Gymnasium env id")
    _run_options(p, tuple(ALGOS), progress=False)
    p.add_argument("--episodes", type=positive_int, default=20, help="episodes" + DEFAULT)
    p.add_argument("--stochastic", action="store_true", help="sample actions, not the mean")
    p.add_argument("--json", action="store_true", help="print one JSON object")

    cli_plot.add_arguments(add("plot", cli_plot.SUMMARY))

    p = add("inspect", "print a reward file's metadata and check its checksum")
    p.add_argument("reward", type=Path, help="reward file (reward.airl)")
    p.add_argument("--json", action="store_true", help="print the metadata as JSON")
    p.add_argument("--reference", type=Path, help="another reward file to compare with (EPIC)")
    p.add_argument("--coverage", type=Path, help="demonstrations whose transitions they meet on")
    return parser
