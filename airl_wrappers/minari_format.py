"""Read Minari datasets (>= 0.5) into `Demonstrations`, without importing Minari.

``<dataset>/data/metadata.json``'s ``data_format`` is ``hdf5`` (the default:
``data/main_data.hdf5``, groups ``episode_<id>`` holding ``observations`` (T+1), ``actions``,
``rewards``, ``terminations``, ``truncations``) or ``arrow``/``parquet`` (``data/<id>/part-0.arrow``
in IPC *file* format, or ``.parquet``: one row per observation, Box rows flattened, actions,
rewards and flags padded with one last row), as minari 0.5.4's ``hdf5_storage.py`` and
``arrow_storage.py`` write them.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from airl_wrappers.arrow_columns import NO_DICT, arrow_to_numpy, optional_module
from airl_wrappers.demonstrations import Demonstrations, Episode
from airl_wrappers.errors import DemonstrationsError

MINARI_KEYS = ("observations", "actions", "rewards", "terminations", "truncations")


def minari_dirs(root: Path) -> tuple[Path, dict[str, Any]] | None:
    """(data folder, metadata) of a Minari dataset at ``root`` (or its data folder)."""
    for meta_file in (root / "data" / "metadata.json", root / "metadata.json"):
        try:
            meta = json.loads(meta_file.read_text())
        except (OSError, ValueError):
            continue
        if isinstance(meta, dict) and "data_format" in meta:
            return (root / "data" if (root / "data").is_dir() else root), meta
    return None


def _fit(arr: np.ndarray, space: Mapping[str, Any], what: str) -> np.ndarray:
    """Reshape flat Box rows to the space's shape; reject what does not fit."""
    shape = {"Box": space.get("shape"), "Discrete": ()}.get(str(space.get("type")))
    if shape is None or arr.shape[1:] == tuple(shape):
        return arr
    if arr.ndim == 2 and arr.shape[1] == int(np.prod(shape)):
        return arr.reshape(len(arr), *shape)
    raise DemonstrationsError(
        f"{what} have shape {arr.shape[1:]}, the space {space.get('type')}{list(shape)} "
        "(JPEG-encoded images are not supported: record with jpeg_encoding=False)"
    )


def load_minari(path_or_dataset_dir: str | os.PathLike[str]) -> Demonstrations:
    """Read a local Minari dataset folder, or a dataset id under ``$MINARI_DATASETS_PATH``
    (default ``~/.minari/datasets``). HDF5 needs ``h5py``; arrow/parquet need ``pyarrow``."""
    root = Path(path_or_dataset_dir)
    home = Path(os.environ.get("MINARI_DATASETS_PATH", Path.home() / ".minari" / "datasets"))
    if not root.exists() and not root.is_absolute() and (home / root).exists():
        root = home / root
    found = minari_dirs(root)
    if found is None:
        raise DemonstrationsError(f"{root} is not a Minari dataset (no data/metadata.json)")
    data_dir, meta = found
    try:
        obs_space, act_space = (
            dict(json.loads(meta.get(k, "{}"))) for k in ("observation_space", "action_space")
        )
    except (TypeError, ValueError):
        raise DemonstrationsError(f"{root}: unreadable spaces in metadata.json") from None
    if {obs_space.get("type"), act_space.get("type")} & {"Dict", "Tuple"}:
        raise DemonstrationsError(f"{root}: {NO_DICT}")
    fmt = meta["data_format"]
    if fmt not in ("hdf5", "arrow", "parquet"):
        raise DemonstrationsError(f"{root}: unknown Minari data_format {fmt!r}")
    raw = _read_hdf5(data_dir) if fmt == "hdf5" else _read_arrow(data_dir, fmt)
    if not raw:
        raise DemonstrationsError(f"{root}: the Minari dataset holds no episodes")
    episodes = []
    for i, (obs, acts, rews, terms, truncs) in enumerate(raw):
        end = bool(len(terms) and terms[-1])
        cut = bool(len(truncs) and truncs[-1]) and not end
        obs = _fit(obs, obs_space, f"{root} episode {i}: observations")
        acts = _fit(acts, act_space, f"{root} episode {i}: actions")
        episodes.append(Episode(obs, acts, rews.astype(np.float64), end, cut))
    try:
        env_id = json.loads(meta["env_spec"])["id"] if "env_spec" in meta else None
    except (ValueError, KeyError, TypeError):
        env_id = None
    info = {"source": "minari", "dataset_id": meta.get("dataset_id"), "env_id": env_id}
    return Demonstrations(episodes, info)


def _read_hdf5(data_dir: Path) -> list[tuple[np.ndarray, ...]]:
    h5py = optional_module("h5py", "Minari HDF5 datasets")
    file = data_dir / "main_data.hdf5"
    if not file.is_file():
        raise DemonstrationsError(f"Minari HDF5 file {file} does not exist")
    out = []
    with h5py.File(file, "r") as f:
        names = [k for k in f if k.startswith("episode_") and k[8:].isdigit()]
        for name in sorted(names, key=lambda k: int(k[8:])):
            group = f[name]
            if any(k not in group for k in MINARI_KEYS):
                raise DemonstrationsError(f"{file}: {name} lacks one of {MINARI_KEYS}")
            if any(isinstance(group[k], h5py.Group) for k in MINARI_KEYS[:2]):
                raise DemonstrationsError(f"{file}: {name}: {NO_DICT}")
            out.append(tuple(np.asarray(group[k][()]) for k in MINARI_KEYS))
    return out


def _read_arrow(data_dir: Path, fmt: str) -> list[tuple[np.ndarray, ...]]:
    pa = optional_module("pyarrow", "Minari arrow/parquet datasets")
    pq = optional_module("pyarrow.parquet", "Minari parquet datasets")
    out = []
    ep_dirs = [d for d in data_dir.iterdir() if d.is_dir() and d.name.isdigit()]
    for ep_dir in sorted(ep_dirs, key=lambda d: int(d.name)):
        parts = sorted(ep_dir.glob(f"*.{fmt}"))
        read = pq.read_table if fmt == "parquet" else lambda p: pa.ipc.open_file(p).read_all()
        table = pa.concat_tables([read(p) for p in parts]) if parts else None
        if table is None or any(k not in table.column_names for k in MINARI_KEYS):
            raise DemonstrationsError(f"{ep_dir}: no .{fmt} file with columns {MINARI_KEYS}")
        arrays = [arrow_to_numpy(table[k].combine_chunks(), f"{ep_dir} {k}") for k in MINARI_KEYS]
        out.append((arrays[0], *(a[:-1] for a in arrays[1:])))  # drop the padding row
    return out
