"""Demonstrations too large to ship, generated on first use from a shipped expert.

The manifest entry of such an env names an ``expert_file`` (a `GaussianExpert`, under
``data/experts/``) instead of a ``file``. Its demonstrations are rolled out once, from the
entry's fixed ``demo_seed``, into a local cache (``$AIRL_WRAPPERS_CACHE``, default
``~/.cache/airl_wrappers``), and checked like shipped ones: the episode count and the mean
return the manifest recorded when the expert was exported. Nothing is downloaded.
"""

from __future__ import annotations

import hashlib
import os
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from airl_wrappers.data import demo_file_name, env_id_of
from airl_wrappers.demonstrations import Demonstrations
from airl_wrappers.errors import DemonstrationsError

EXPERTS_DIR = Path(__file__).parent / "experts"


def cache_dir() -> Path:
    """Where generated demonstrations go: ``$AIRL_WRAPPERS_CACHE`` or ``~/.cache/airl_wrappers``."""
    root = os.environ.get("AIRL_WRAPPERS_CACHE")
    return Path(root) if root else Path.home() / ".cache" / "airl_wrappers"


def cached_path(key: str, entry: dict[str, Any], expert: Path) -> Path:
    """The cache file of one expert's demonstrations: named by env, expert content and seed,
    so a new expert or seed never reuses an old set."""
    digest = hashlib.sha256(expert.read_bytes()).hexdigest()[:12]
    stem = demo_file_name(key).removesuffix(".npz")
    return cache_dir() / f"{stem}-{digest}-seed{entry['demo_seed']}-{entry['episodes']}ep.npz"


def check_generated(path: Path, entry: dict[str, Any]) -> None:
    """The generated set against what the manifest recorded at export. The same machine
    regenerates it exactly; elsewhere MuJoCo's chaos can change single episodes, so the mean
    return gets four standard errors of slack."""
    demos = Demonstrations.load(path)
    returns = demos.returns()
    slack = 4 * entry["demo_return_std"] / np.sqrt(entry["episodes"]) + 1e-6
    if len(demos) != entry["episodes"] or abs(returns.mean() - entry["demo_return_mean"]) > slack:
        raise DemonstrationsError(
            f"demonstrations generated into {path}: {len(demos)} episodes returning "
            f"{returns.mean():.1f}, but the manifest recorded {entry['episodes']} returning "
            f"{entry['demo_return_mean']:.1f} ± {entry['demo_return_std']:.1f}. The env or its "
            "simulator differs from the one the expert was exported with (compare the "
            "manifest's versions with yours); delete the file to regenerate it"
        )


def with_float32_obs(demos: Demonstrations) -> Demonstrations:
    """The same episodes with float32 observations: half the size of a MuJoCo env's float64."""
    episodes = [replace(ep, obs=ep.obs.astype(np.float32)) for ep in demos.episodes]
    return Demonstrations(episodes, demos.metadata)


def roll_out_expert(
    env_id: str, expert_file: Path, episodes: int, seed: int, float32_obs: bool = False
) -> Demonstrations:
    """Sampled-action episodes of a `GaussianExpert` file, from a fixed seed: what the cache
    holds, and what ``benchmarks.train_experts --ship-expert`` records in the manifest."""
    import gymnasium as gym

    import airl_wrappers.envs  # noqa: F401  (registers our env ids)
    from airl_wrappers.collection import collect_demonstrations
    from airl_wrappers.expert_policy import GaussianExpert

    expert = GaussianExpert.load(expert_file, seed=seed)
    demos = collect_demonstrations(
        expert, gym.make(env_id), episodes, deterministic=False, seed=seed
    )
    if float32_obs:
        demos = with_float32_obs(demos)
    demos.metadata |= {"expert_file": expert_file.name, "generated": True}
    return demos


def generated_demos(key: str, entry: dict[str, Any]) -> Path:
    """The cached demonstrations of a manifest key's shipped expert, generating them if
    needed."""
    env_id = env_id_of(key)
    expert_file = EXPERTS_DIR / entry["expert_file"]
    if not expert_file.is_file():
        raise DemonstrationsError(
            f"the manifest names the expert {expert_file} for {env_id}, and it is missing: "
            "reinstall airl-wrappers"
        )
    path = cached_path(key, entry, expert_file)
    if not path.is_file():
        print(
            f"airl-wrappers: generating {entry['episodes']} demonstrations of {env_id} from "
            f"the shipped expert into {path} (once)",
            file=sys.stderr,
        )
        float32_obs = entry.get("obs_dtype") == "float32"
        demos = roll_out_expert(
            env_id, expert_file, entry["episodes"], entry["demo_seed"], float32_obs
        )
        path.parent.mkdir(parents=True, exist_ok=True)
        demos.save(path)
    check_generated(path, entry)
    return path
