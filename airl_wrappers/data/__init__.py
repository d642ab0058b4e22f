"""Expert demonstrations shipped with the package, made by ``benchmarks/train_experts.py``:
as files, or (where a set is too large to ship) as an expert that generates them on first use
(`airl_wrappers.data.cache`)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

DEMOS_DIR = Path(__file__).parent / "demos"
MANIFEST = DEMOS_DIR / "manifest.json"


SAMPLED = ":sampled"  # manifest-key suffix of an extra set of sampled actions


def demo_file_name(key: str) -> str:
    """File name of a manifest key's demonstrations: ``ns/X-v0`` -> ``ns__X-v0.npz``, and
    ``X-v1:sampled`` -> ``X-v1.sampled.npz``."""
    return key.replace("/", "__").replace(":", ".") + ".npz"


def env_id_of(key: str) -> str:
    """The env id of a manifest key: ``X-v1:sampled`` -> ``X-v1``."""
    return key.partition(":")[0]


def manifest() -> dict[str, Any]:
    """Per set (keyed by env id, or ``env_id:sampled``): expert algorithm, steps, seed,
    versions, demo and random-policy returns."""
    if not MANIFEST.is_file():
        return {}
    data: dict[str, Any] = json.loads(MANIFEST.read_text())
    return data


def demos_key(env_id: str, sampled: bool = False) -> str:
    """The manifest key of ``env_id``'s set: its default, or with ``sampled`` one recorded
    with sampled actions (the default itself where that was recorded so)."""
    if not sampled:  # no manifest read: demos_path returns a shipped file without one
        return env_id
    entries = manifest()
    if env_id + SAMPLED in entries:
        return env_id + SAMPLED
    if env_id not in entries or entries[env_id].get("stochastic_actions"):
        return env_id  # with none shipped, demos_path's error lists what is
    raise FileNotFoundError(
        f"no shipped demonstrations of sampled actions for {env_id!r}: its shipped set is "
        "of deterministic actions. Use sampled=False for it, or record your own with "
        "airl_wrappers.collect_demonstrations(..., deterministic=False)"
    )


def demos_path(env_id: str, sampled: bool = False) -> Path:
    """Path of the shipped demonstrations for ``env_id``; a clear error lists what exists.

    ``sampled=True`` asks for a set of sampled actions from an entropy-regularised expert,
    as the paper's were, where the default set is deterministic (Pendulum, the point maze:
    the package defaults were chosen on those). ``env_id`` may also be any manifest key, such
    as ``HalfCheetah-v5:strong`` (a stronger expert's set, for Table 2's harder row). Where
    the package ships the env's expert instead of its demonstrations, they are generated once
    into a local cache (see `airl_wrappers.data.cache`) and that file is returned."""
    key = demos_key(env_id, sampled)
    path = DEMOS_DIR / demo_file_name(key)
    if path.is_file():
        return path
    entries = manifest()  # read only where no file is shipped
    if "expert_file" in entries.get(key, {}):
        from airl_wrappers.data.cache import generated_demos

        return generated_demos(key, entries[key])
    shipped = sorted(entries) or ["none"]
    raise FileNotFoundError(
        f"no shipped demonstrations for {env_id!r}; shipped: {', '.join(shipped)}. "
        f"Record your own from a trained SB3 expert: airl-wrappers collect EXPERT.zip "
        f"{env_id} --algo ALGO --out demos.npz (or airl_wrappers.collect_demonstrations), "
        "and pass that file instead"
    )
