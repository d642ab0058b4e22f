"""Expert demonstrations shipped with the package, made by ``benchmarks/train_experts.py``:
as files, or (where a set is too large to ship) as an expert that generates them on first use
(`airl_wrappers.data.cache`)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

DEMOS_DIR = Path(__file__).parent / "demos"
MANIFEST = DEMOS_DIR / "manifest.json"


def demo_file_name(env_id: str) -> str:
    """File name of an env's demonstrations: ``ns/X-v0`` -> ``ns__X-v0.npz``."""
    return env_id.replace("/", "__") + ".npz"


def manifest() -> dict[str, Any]:
    """Per env: expert algorithm, steps, seed, versions, demo and random-policy returns."""
    if not MANIFEST.is_file():
        return {}
    data: dict[str, Any] = json.loads(MANIFEST.read_text())
    return data


def demos_path(env_id: str) -> Path:
    """Path of the shipped demonstrations for ``env_id``; a clear error lists what exists.

    Where the package ships the env's expert instead of its demonstrations, they are generated
    once into a local cache (see `airl_wrappers.data.cache`) and that file is returned."""
    path = DEMOS_DIR / demo_file_name(env_id)
    if path.is_file():
        return path
    entries = manifest()  # read only where no file is shipped
    if "expert_file" in entries.get(env_id, {}):
        from airl_wrappers.data.cache import generated_demos

        return generated_demos(env_id, entries[env_id])
    shipped = sorted(entries) or ["none"]
    raise FileNotFoundError(
        f"no shipped demonstrations for {env_id!r}; shipped: {', '.join(shipped)}. "
        f"Record your own from a trained SB3 expert: airl-wrappers collect EXPERT.zip "
        f"{env_id} --algo ALGO --out demos.npz (or airl_wrappers.collect_demonstrations), "
        "and pass that file instead"
    )
