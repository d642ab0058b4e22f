"""Train experts on the true reward and ship their demonstrations.

    python -m benchmarks.train_experts --env Pendulum-v1 --seed 0

Training checkpoints every ``--chunks``-th of the budget under ``--workdir`` and resumes from
the last checkpoint when run again. Then it records demonstrations with
``collect_demonstrations``, writes them to ``airl_wrappers/data/demos/`` and updates the
manifest with the expert's settings, package versions, and demo and random-policy returns.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import platform
from dataclasses import replace
from importlib.metadata import version
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from sb3_contrib import TRPO
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecNormalize
from tqdm.auto import tqdm

import airl_wrappers.envs  # noqa: F401  (registers our envs)
from airl_wrappers import collect_demonstrations
from airl_wrappers.atomic import atomic_write_bytes
from airl_wrappers.data import DEMOS_DIR, MANIFEST, demo_file_name, env_id_of
from airl_wrappers.data.cache import EXPERTS_DIR, roll_out_expert, with_float32_obs
from airl_wrappers.expert_policy import GaussianExpert
from benchmarks.entropy_bonus import EntropyBonus
from benchmarks.expert_configs import EXPERTS, ExpertConfig

ALGOS: dict[str, type[BaseAlgorithm]] = {"ppo": PPO, "sac": SAC, "trpo": TRPO}


class NormalizedPolicy:
    """An expert trained under VecNormalize, acting on raw observations."""

    def __init__(self, model: BaseAlgorithm, vec_normalize: VecNormalize) -> None:
        self.model, self.vec_normalize = model, vec_normalize

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, Any]:
        return self.model.predict(
            self.vec_normalize.normalize_obs(obs), deterministic=deterministic
        )


def save_stats(vec_normalize: VecNormalize, path: Path) -> None:
    """VecNormalize statistics as a pickle-free .npz, written atomically."""
    arrays = {
        f"{name}_{k}": np.asarray(getattr(getattr(vec_normalize, name), k))
        for name in ("obs_rms", "ret_rms")
        for k in ("mean", "var", "count")
    }
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)  # type: ignore[arg-type]
    atomic_write_bytes(path, buffer.getvalue())


def load_stats(vec_normalize: VecNormalize, path: Path) -> None:
    with np.load(path, allow_pickle=False) as data:
        for name in ("obs_rms", "ret_rms"):
            rms = getattr(vec_normalize, name)
            rms.mean, rms.var, rms.count = (data[f"{name}_{k}"] for k in ("mean", "var", "count"))


def train(key: str, cfg: ExpertConfig, seed: int, workdir: Path, chunks: int) -> Any:
    """Train (or resume) the expert of a manifest key (an env id, or ``env_id:sampled``); the
    checkpoint is the model zip (+ normalisation stats)."""
    env_id = env_id_of(key)
    # No dot in the name: with_suffix below would take ".sampled-seed0" for the suffix.
    ckpt = workdir / f"{demo_file_name(key).removesuffix('.npz').replace('.', '_')}-seed{seed}"
    stats = ckpt.with_suffix(".stats.npz")
    # Monitor files beside the checkpoint: the training curve (a resumed run starts new ones).
    monitor = f"{ckpt}.monitor"
    env: Any = make_vec_env(env_id, n_envs=cfg.n_envs, seed=seed, monitor_dir=monitor)
    if cfg.normalize:
        norm_reward = cfg.entropy_weight == 0
        env = VecNormalize(env, norm_reward=norm_reward, gamma=cfg.hyperparams.get("gamma", 0.99))
        if stats.is_file():
            load_stats(env, stats)
    algo = ALGOS[cfg.algo]
    if ckpt.with_suffix(".zip").is_file():
        model = algo.load(ckpt.with_suffix(".zip"), env=env)
        print(f"resuming {env_id} from {model.num_timesteps} steps")
    else:
        model = algo("MlpPolicy", env, seed=seed, **cfg.hyperparams)
    chunk = cfg.steps // chunks
    bonus = EntropyBonus(cfg.entropy_weight) if cfg.entropy_weight else None
    with tqdm(total=cfg.steps, initial=model.num_timesteps, desc=f"expert {env_id}") as bar:
        while model.num_timesteps < cfg.steps:
            before = model.num_timesteps
            model.learn(min(chunk, cfg.steps - before), bonus, reset_num_timesteps=False)
            tmp = ckpt.with_name(ckpt.name + ".tmp.zip")
            model.save(tmp)
            if cfg.normalize:
                save_stats(env, stats)
            os.replace(tmp, ckpt.with_suffix(".zip"))
            bar.update(model.num_timesteps - before)
    if cfg.normalize:
        env.training = False
        return NormalizedPolicy(model, env)
    return model


def random_return(env_id: str, episodes: int, seed: int) -> tuple[float, float]:
    env = gym.make(env_id)
    env.action_space.seed(seed)
    demos = collect_demonstrations(lambda obs: env.action_space.sample(), env, episodes, seed=seed)
    returns = demos.returns()
    return float(returns.mean()), float(returns.std())


def manifest_table(path: Path) -> str:
    """The manifest as the Markdown table docs/results.md shows."""
    head = "| set | expert | entropy | steps | actions | shipped as | episodes | demo return "
    rows = [head + "| random return |", "|---|---|---|---|---|---|---|---|---|"]
    for key, e in json.loads(path.read_text()).items():
        actions = "sampled" if e.get("stochastic_actions") else "deterministic"
        shipped = "actor" if "expert_file" in e else "set"
        # PPO's ent_coef, SAC's own (tuned) temperature, or −α·log π added to the reward
        ent_coef = e.get("expert_hyperparams", {}).get("ent_coef")
        if ent_coef:
            alpha = f"ent_coef {float(ent_coef):.1g}"
        elif e["expert_algo"] == "sac":
            alpha = "SAC's"
        else:
            alpha = f"α {e['entropy_weight']}" if e.get("entropy_weight") else "none"
        rows.append(
            f"| {key} | {e['expert_algo'].upper()} | {alpha} | {e['expert_steps']:,} "
            f"| {actions} | {shipped} | {e['episodes']} "
            f"| {e['demo_return_mean']:.1f} ± {e['demo_return_std']:.1f} "
            f"| {e['random_return_mean']:.1f} ± {e['random_return_std']:.1f} |"
        )
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument(
        "--env", choices=sorted(EXPERTS), help="an env id, or env_id:sampled for an extra set"
    )
    parser.add_argument("--table", action="store_true", help="print the manifest as Markdown")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--steps", type=int, help="override the training budget")
    parser.add_argument("--episodes", type=int, help="override the number of demo episodes")
    parser.add_argument("--chunks", type=int, default=10, help="checkpoints per run")
    parser.add_argument(
        "--algo", choices=sorted(ALGOS), help="another algorithm, with its SB3 defaults"
    )
    parser.add_argument(
        "--stochastic",
        action="store_true",
        help="record sampled actions, as a soft-optimal (MaxEnt) expert acts",
    )
    parser.add_argument(
        "--ship-expert",
        action="store_true",
        help="ship the expert's actor (data/experts/) instead of its demonstrations: they are "
        "generated on first use into a local cache, for sets too large to ship; implies "
        "--stochastic",
    )
    parser.add_argument("--workdir", type=Path, default=Path("runs/experts"))
    parser.add_argument("--out", type=Path, default=DEMOS_DIR)
    args = parser.parse_args(argv)
    if args.table:
        print(manifest_table(args.out / MANIFEST.name))
        return
    if args.env is None:
        parser.error("--env is required (or --table)")
    cfg = EXPERTS[args.env]
    env_id = env_id_of(args.env)
    if args.steps:
        cfg.steps = args.steps
    if args.episodes:
        cfg.n_episodes = args.episodes
    if args.algo and args.algo != cfg.algo:
        cfg = replace(cfg, algo=args.algo, hyperparams={})
    args.workdir.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)  # small networks: one thread avoids oversubscribing the machine
    model = train(args.env, cfg, args.seed, args.workdir, args.chunks)
    args.stochastic |= args.ship_expert
    if args.ship_expert:  # the set the cache will generate, from the same file and seed
        sb3_model, vec_normalize = (
            (model.model, model.vec_normalize) if cfg.normalize else (model, None)
        )
        experts_dir = args.out.parent / EXPERTS_DIR.name
        expert_file = experts_dir / demo_file_name(args.env)
        GaussianExpert.from_sb3(sb3_model, vec_normalize).save(expert_file)
        demos = roll_out_expert(
            env_id, expert_file, cfg.n_episodes, args.seed + 1000, cfg.float32_obs
        )
        path = expert_file
        # a shipped set would shadow the expert (demos_path prefers files): it goes
        (args.out / demo_file_name(args.env)).unlink(missing_ok=True)
    else:
        torch.manual_seed(args.seed + 1000)  # sampled actions: the same demos from the same expert
        demos = collect_demonstrations(
            model,
            gym.make(env_id),
            cfg.n_episodes,
            deterministic=not args.stochastic,
            seed=args.seed + 1000,
            progress_bar=True,
        )
        if cfg.float32_obs:
            demos = with_float32_obs(demos)
        demos.metadata.update({"expert_algo": cfg.algo, "expert_steps": cfg.steps})
        demos.metadata["stochastic_actions"] = args.stochastic
        path = demos.save(args.out / demo_file_name(args.env))
    returns = demos.returns()
    rand_mean, rand_std = random_return(env_id, 20, args.seed + 2000)
    manifest_path = args.out / MANIFEST.name
    manifest = json.loads(manifest_path.read_text()) if manifest_path.is_file() else {}
    manifest[args.env] = {
        ("expert_file" if args.ship_expert else "file"): path.name,
        "expert_algo": cfg.algo,
        "expert_steps": cfg.steps,
        "expert_hyperparams": json.loads(json.dumps(cfg.hyperparams, default=str)),
        "normalize": cfg.normalize,
        "entropy_weight": cfg.entropy_weight,
        "obs_dtype": "float32" if cfg.float32_obs else "as the env's",
        "stochastic_actions": args.stochastic,
        "n_envs": cfg.n_envs,
        "seed": args.seed,
        "demo_seed": args.seed + 1000,  # of the recorded episodes, and of the cache's roll-out
        "episodes": len(demos),
        "transitions": demos.n_transitions,
        "demo_return_mean": float(returns.mean()),
        "demo_return_std": float(returns.std()),
        "random_return_mean": rand_mean,
        "random_return_std": rand_std,
        "command": f"python -m benchmarks.train_experts --env {args.env} --seed {args.seed}"
        + (f" --steps {args.steps}" if args.steps else "")
        + (f" --episodes {args.episodes}" if args.episodes else "")
        + (f" --algo {args.algo}" if args.algo else "")
        + (" --ship-expert" if args.ship_expert else " --stochastic" if args.stochastic else ""),
        "versions": {
            p: version(p)
            for p in (
                "airl-wrappers",
                "stable-baselines3",
                "sb3-contrib",
                "gymnasium",
                "torch",
                "numpy",
            )
        }
        | {"python": platform.python_version()},
    }
    text = json.dumps(dict(sorted(manifest.items())), indent=2) + "\n"
    atomic_write_bytes(manifest_path, text.encode())
    print(
        f"{args.env}: demos {returns.mean():.1f} ± {returns.std():.1f} "
        f"(random {rand_mean:.1f}) -> {path}"
    )


if __name__ == "__main__":
    main()
