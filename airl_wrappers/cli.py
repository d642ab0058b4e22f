"""``airl-wrappers``: the quickstart pipeline from the shell, one subcommand per step.

    airl-wrappers collect expert.zip Pendulum-v1 --algo sac --out demos.npz
    airl-wrappers train Pendulum-v1 demos.npz --out runs/airl
    airl-wrappers transfer runs/airl/reward.airl Pendulum-v1 --out runs/transfer
    airl-wrappers evaluate runs/transfer/policy.zip Pendulum-v1
    airl-wrappers plot runs/airl runs/transfer --out curves.png
    airl-wrappers inspect runs/airl/reward.airl

Each subcommand is a thin layer over the package API. Bad input ends with one line on stderr
and exit status 2; ``inspect`` exits 1 when a reward file fails its checks.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from importlib.util import find_spec
from pathlib import Path
from typing import Any, cast

import gymnasium as gym
import torch
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.logger import Logger, configure, make_output_format
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.utils import get_latest_run_id
from stable_baselines3.common.vec_env import DummyVecEnv

import airl_wrappers.envs  # noqa: F401  (registers the airl_wrappers/... env ids)
from airl_wrappers import (
    AIRLCallback,
    AIRLError,
    LearnedReward,
    LearnedRewardWrapper,
    RewardFileError,
    cli_parser,
    collect_demonstrations,
    epic_distance,
    load_demonstrations,
    load_reward,
    pearson,
)
from airl_wrappers.cli_parser import ALGOS
from airl_wrappers.spaces import check_spaces_match


class CLIError(Exception):
    """Bad command-line input that the package itself does not check (exit status 2)."""


# --- helpers shared by the subcommands -------------------------------------------------------
def _json_dict(text: str, option: str) -> dict[str, Any]:
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise CLIError(f"{option} is not valid JSON ({exc}): {text!r}") from None
    if not isinstance(value, dict):
        raise CLIError(f"{option} must be a JSON object such as '{{\"n_steps\": 512}}'")
    return value


def _existing(path: Path, what: str) -> Path:
    if not path.exists():
        raise FileNotFoundError(f"{what} {path} does not exist")
    return path


def _make_model(algo: str, env: Any, seed: int, kwargs: dict[str, Any]) -> BaseAlgorithm:
    try:
        return ALGOS[algo]("MlpPolicy", env, seed=seed, **kwargs)
    except TypeError as exc:  # an unknown or mistyped --algo-kwargs entry
        raise CLIError(f"--algo-kwargs rejected by {ALGOS[algo].__name__}: {exc}") from None


def _load_model(algo: str, path: Path, env_id: str) -> BaseAlgorithm:
    """Load an SB3 zip and check that it acts in ``env_id``'s spaces."""
    cls = ALGOS[algo]
    _existing(path, "model file")
    try:
        model = cls.load(path)
    except Exception as exc:  # a zip of another algorithm fails in many different ways
        raise CLIError(
            f"cannot load {path} as a {cls.__name__} model ({type(exc).__name__}: {exc}); "
            "is --algo right?"
        ) from None
    env = gym.make(env_id)
    check_spaces_match(
        f"model {path} does not fit {env_id}",
        (model.observation_space, model.action_space),
        (env.observation_space, env.action_space),
        "Pass the env id the model was trained on.",
    )
    return model


def _logger(out: Path, tensorboard: Path | None, algo: str) -> Logger:
    """SB3's stdout + CSV logger writing ``out/progress.csv`` (what ``plot`` reads)."""
    if tensorboard is not None and find_spec("tensorboard") is None:
        raise CLIError("--tensorboard needs the tensorboard package: pip install tensorboard")
    logger = configure(str(out), ["stdout", "csv"])
    if tensorboard is not None:
        # One sub-folder per run, named as SB3's own tensorboard_log names them.
        name = ALGOS[algo].__name__
        run = tensorboard / f"{name}_{get_latest_run_id(str(tensorboard), name) + 1}"
        logger.output_formats.append(make_output_format("tensorboard", str(run)))
    return logger


def true_return(
    model: BaseAlgorithm, env_id: str, episodes: int, seed: int, deterministic: bool = True
) -> tuple[float, float]:
    """Mean and std of the undiscounted true return, from a Monitor on the bare env."""
    venv = DummyVecEnv([lambda: Monitor(gym.make(env_id))])
    venv.seed(seed)
    result = evaluate_policy(model, venv, n_eval_episodes=episodes, deterministic=deterministic)
    mean, std = cast(tuple[float, float], result)  # the per-episode lists are not asked for
    return float(mean), float(std)


# --- subcommands --------------------------------------------------------------------------------
def cmd_collect(args: argparse.Namespace) -> int:
    model = _load_model(args.algo, args.model, args.env)
    demos = collect_demonstrations(
        model,
        args.env,
        n_episodes=args.episodes,
        deterministic=not args.stochastic,
        seed=args.seed,
        progress_bar=args.progress,
    )
    path = demos.save(args.out)
    returns = demos.returns()
    print(
        f"{len(demos)} episodes, {demos.n_transitions} transitions, true return "
        f"{returns.mean():.1f} ± {returns.std():.1f} -> {path}"
    )
    return 0


def _snapshots(args: argparse.Namespace) -> dict[str, Any]:
    """AIRLCallback's snapshot arguments for ``--save-reward-every`` (none without it)."""
    if not args.save_reward_every:
        return {}
    return {
        "save_reward_every": args.save_reward_every,
        "save_reward_path": args.out / "reward.airl",
    }


def cmd_train(args: argparse.Namespace) -> int:
    algo_kwargs = _json_dict(args.algo_kwargs, "--algo-kwargs")
    airl_kwargs = _json_dict(args.airl_kwargs, "--airl-kwargs")
    try:
        airl = AIRLCallback(
            _existing(args.demos, "demonstrations file"),
            state_only=args.state_only,
            entropy_weight=args.entropy_weight,
            seed=args.seed,
            # the package's default unless given, so the CLI and AIRLCallback(demos) agree
            **({"policy_reward": args.policy_reward} if args.policy_reward else {}),
            **_snapshots(args),
            **airl_kwargs,
        )
    except TypeError as exc:  # an unknown --airl-kwargs entry
        raise CLIError(f"--airl-kwargs rejected by AIRLCallback: {exc}") from None
    env = make_vec_env(args.env, n_envs=args.n_envs, seed=args.seed)
    model = _make_model(args.algo, env, args.seed, algo_kwargs)
    model.set_logger(_logger(args.out, args.tensorboard, args.algo))
    model.learn(args.steps, callback=airl, progress_bar=args.progress)
    reward_path = airl.save_reward(args.out / "reward.airl")
    model.save(args.out / "policy.zip")
    print(f"reward -> {reward_path}\npolicy -> {args.out / 'policy.zip'}")
    print(f"learning curves -> {args.out / 'progress.csv'}")
    return 0


def cmd_transfer(args: argparse.Namespace) -> int:
    load_reward(args.reward)  # fail before any env is built if the file is bad
    env = make_vec_env(
        args.env,
        n_envs=args.n_envs,
        seed=args.seed,
        wrapper_class=cast(Any, LearnedRewardWrapper),  # SB3 types it as a function
        wrapper_kwargs={"reward": str(args.reward)},
    )
    model = _make_model(args.algo, env, args.seed, _json_dict(args.algo_kwargs, "--algo-kwargs"))
    # Monitor sits below LearnedRewardWrapper, so rollout/ep_rew_mean is the TRUE return.
    model.set_logger(_logger(args.out, args.tensorboard, args.algo))
    model.learn(args.steps, progress_bar=args.progress)
    model.save(args.out / "policy.zip")
    # Evaluation episodes start from other seeds than the training resets.
    mean, std = true_return(model, args.env, args.eval_episodes, args.seed + 1000)
    print(f"policy -> {args.out / 'policy.zip'}")
    print(f"true return on {args.env} over {args.eval_episodes} episodes: {mean:.1f} ± {std:.1f}")
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    model = _load_model(args.algo, args.policy, args.env)
    mean, std = true_return(model, args.env, args.episodes, args.seed, not args.stochastic)
    if args.json:
        result = {"env": args.env, "episodes": args.episodes, "mean": mean, "std": std}
        print(json.dumps(result))
    else:
        print(f"true return on {args.env} over {args.episodes} episodes: {mean:.1f} ± {std:.1f}")
    return 0


def cmd_inspect(args: argparse.Namespace) -> int:
    _existing(args.reward, "reward file")
    try:
        reward = load_reward(args.reward)
    except RewardFileError as exc:
        print(f"FAILED: {exc}")
        return 1
    meta = reward.metadata
    if args.json:
        print(json.dumps(meta, indent=2, sort_keys=True))
        return 0
    rows = {
        "file": f"{args.reward} ({args.reward.stat().st_size} bytes)",
        "format": f"{meta['format']} version {meta['format_version']}",
        "written by": f"airl-wrappers {meta['package_version']}",
        "observation space": str(reward.observation_space),
        "action space": str(reward.action_space),
        "state_only": str(reward.state_only),
        "gamma": f"{reward.gamma:g}",
        "config": json.dumps(meta["config"], sort_keys=True),
        "extra": json.dumps(meta["extra"], sort_keys=True),
        "sha256": meta["sha256"],
    }
    if args.reference is not None:
        rows |= _compare(reward, args)
    for key, value in rows.items():
        print(f"{key + ':':19s}{value}")
    print("checksum OK")
    return 0


def _compare(reward: LearnedReward, args: argparse.Namespace) -> dict[str, str]:
    """EPIC distance and Pearson r of ``reward`` to ``--reference`` on ``--coverage``."""
    if args.coverage is None:
        raise CLIError("--reference needs --coverage DEMOS: the transitions to compare them on")
    reference = load_reward(_existing(args.reference, "reference reward file"))
    data = load_demonstrations(_existing(args.coverage, "coverage demonstrations")).transitions()
    if reference.observation_space.shape != reward.observation_space.shape:
        raise CLIError(f"{args.reference} is a reward of other observations than {args.reward}")
    obs, acts, next_obs = data.obs, data.acts, data.next_obs
    epic = epic_distance(reward, reference, obs, acts, next_obs, gamma=reward.gamma)
    r = pearson(reward(obs, acts, next_obs), reference(obs, acts, next_obs))
    where = f"over {len(obs)} transitions of {args.coverage}"
    return {"EPIC distance": f"{epic:.4f} to {args.reference} {where}", "Pearson r": f"{r:.4f}"}


def cmd_plot(args: argparse.Namespace) -> int:
    from airl_wrappers import cli_plot

    return cli_plot.run(args)


def build_parser() -> argparse.ArgumentParser:
    """The ``airl-wrappers`` argument parser, each subcommand bound to its ``cmd_*``."""
    commands = {
        "collect": cmd_collect,
        "train": cmd_train,
        "transfer": cmd_transfer,
        "evaluate": cmd_evaluate,
        "plot": cmd_plot,
        "inspect": cmd_inspect,
    }
    return cli_parser.build_parser(commands)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit status (0 ok, 1 failed check, 2 bad input)."""
    args = build_parser().parse_args(argv)
    if getattr(args, "threads", None):
        torch.set_num_threads(args.threads)
    try:
        status: int = args.func(args)
    except (AIRLError, CLIError, FileNotFoundError, gym.error.Error) as exc:
        message = " ".join(str(exc).split())  # one line, whatever the exception held
        print(f"airl-wrappers {args.command}: error: {message}", file=sys.stderr)
        return 2
    return status


if __name__ == "__main__":
    sys.exit(main())
