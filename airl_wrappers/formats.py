"""Read other libraries' demonstration formats into `Demonstrations`.

Nothing here imports imitation or Minari. The layouts, checked against imitation's
``data/serialize.py`` and ``data/huggingface_utils.py`` and datasets 5.2 ``save_to_disk``:

* imitation's old ``.npz``: ``obs`` (T+1 rows per trajectory), ``acts`` and optional ``rews``
  concatenated, one ``terminal`` flag per trajectory, ``indices`` = cumulative lengths
  without the last (``np.split(acts, indices)``; obs split at ``indices + arange(n - 1) + 1``).
  Its ``infos`` are pickled and never read.
* imitation >= 1.0 (``datasets.Dataset.save_to_disk``): a folder with ``state.json``
  (``_data_files`` names the shards), ``dataset_info.json`` and ``data-0000i-of-0000N.arrow``
  shards in Arrow IPC *stream* format, one row per trajectory: list columns ``obs``,
  ``acts``, ``infos`` (jsonpickled strings), ``rews`` if saved, and a bool ``terminal``.
* Minari >= 0.5: a dataset folder, read by `airl_wrappers.minari_format`.

imitation's ``terminal`` maps to ``terminated`` (else ``truncated``), except that its
rollouts mark time-limit truncations terminal too: where the last step's info survives
(Trajectory objects, the HuggingFace format) SB3's ``TimeLimit.truncated`` is honoured.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from airl_wrappers.arrow_columns import NO_DICT, arrow_to_numpy, optional_module
from airl_wrappers.demonstrations import Demonstrations, Episode
from airl_wrappers.errors import DemonstrationsError
from airl_wrappers.minari_format import load_minari, minari_dirs

__all__ = [
    "FORMATS",
    "from_trajectories",
    "load_demonstrations",
    "load_imitation",
    "load_minari",
    "resolve_time_limits",
]

PathLike = str | os.PathLike[str]
FORMATS = (
    "airl_wrappers .npz (Demonstrations.save)",
    "imitation .npz (keys obs, acts, indices, terminal)",
    "imitation HuggingFace-datasets folder (state.json, dataset_info.json, data-*.arrow)",
    "Minari dataset folder (data/metadata.json with data_format)",
)


def _ended(terminal: Any, last_info: Any) -> bool:
    """True when imitation's ``terminal`` flag is set and SB3 did not record a time limit."""
    if isinstance(last_info, str):  # jsonpickle output is JSON: no unpickling needed
        try:
            last_info = json.loads(last_info)
        except ValueError:
            last_info = None
    cut = isinstance(last_info, Mapping) and bool(last_info.get("TimeLimit.truncated"))
    return bool(terminal) and not cut


def _says_time_limit(last_info: Any) -> bool:
    """Whether a last step's info records SB3's TimeLimit.truncated either way."""
    if isinstance(last_info, str):
        try:
            last_info = json.loads(last_info)
        except ValueError:
            return False
    return isinstance(last_info, Mapping) and "TimeLimit.truncated" in last_info


def _flags(unsure: list[int]) -> dict[str, Any]:
    """Metadata naming the episodes whose end flag came from imitation's ``terminal`` alone."""
    if not unsure:
        return {"end_flags": "recorded"}
    return {"end_flags": "terminal only", "unsure_ends": unsure}


def resolve_time_limits(demos: Demonstrations, max_episode_steps: int | None) -> Demonstrations:
    """Episodes whose end flag was a guess and that last ``max_episode_steps``: truncated.

    imitation stores ``terminal=True`` at every episode end, time limits included, and its
    saved infos are often empty, so its files cannot tell a termination from a truncation.
    Left alone, AIRL would zero h(s') at every time limit. An episode that reaches the env's
    step limit was cut by it. Call it yourself to override (``None`` leaves the flags).
    """
    unsure = demos.metadata.get("unsure_ends", [])
    if max_episode_steps is None or not unsure:
        return demos
    episodes = list(demos.episodes)
    cut = [i for i in unsure if len(episodes[i]) == max_episode_steps]
    for i in cut:
        ep = episodes[i]
        episodes[i] = Episode(ep.obs, ep.acts, ep.rewards, False, True)
    left = [i for i in unsure if i not in cut]
    meta = dict(demos.metadata) | {"unsure_ends": left}
    meta["end_flags"] = f"resolved against max_episode_steps={max_episode_steps}"
    meta["truncated_by_time_limit"] = len(cut)
    return Demonstrations(episodes, meta)


def from_trajectories(
    trajs: Iterable[Any], metadata: Mapping[str, Any] | None = None
) -> Demonstrations:
    """Convert imitation ``Trajectory``/``TrajectoryWithRew``-like objects (duck-typed)."""
    episodes, unsure = [], []
    for i, traj in enumerate(trajs):
        if not all(hasattr(traj, name) for name in ("obs", "acts", "terminal")):
            raise DemonstrationsError(
                f"trajectory {i} ({type(traj).__name__}) lacks .obs, .acts or .terminal; "
                "expected imitation Trajectory objects"
            )
        if isinstance(traj.obs, Mapping) or type(traj.obs).__name__ == "DictObs":
            raise DemonstrationsError(f"trajectory {i}: {NO_DICT}")
        rews, infos = getattr(traj, "rews", None), getattr(traj, "infos", None)
        last = infos[-1] if infos is not None and len(infos) else None
        end = _ended(traj.terminal, last)
        if end and not _says_time_limit(last):
            unsure.append(i)
        rews = None if rews is None else np.asarray(rews)
        episodes.append(Episode(np.asarray(traj.obs), np.asarray(traj.acts), rews, end, not end))
    return Demonstrations(episodes, {"source": "imitation", **(metadata or {})} | _flags(unsure))


def load_imitation(path: PathLike) -> Demonstrations:
    """Read imitation trajectories: an old ``.npz`` file or a HuggingFace-datasets folder."""
    path = Path(path)
    if path.is_dir():
        return _load_imitation_hf(path)
    if not path.is_file():
        raise DemonstrationsError(f"imitation trajectories {path} do not exist")
    try:
        with np.load(path, allow_pickle=False) as data:
            missing = {"obs", "acts", "indices", "terminal"} - set(data.files)
            if missing:
                raise DemonstrationsError(f"{path} lacks {sorted(missing)}: not imitation .npz")
            obs, acts, indices = data["obs"], data["acts"], data["indices"]
            terminal = data["terminal"].reshape(-1)
            rews = data["rews"] if "rews" in data.files else None
    except DemonstrationsError:
        raise
    except Exception as exc:  # a pickle, pickled (Dict) observations, not a zip, ...
        raise DemonstrationsError(
            f"{path} is not a readable imitation .npz ({exc}); pickled content (old .pkl "
            "trajectories, Dict observations) is refused: re-save with imitation >= 1.0"
        ) from None
    n = len(terminal)
    ok = indices.ndim == 1 and indices.dtype.kind in "iuf" and len(indices) == n - 1
    idx = indices.astype(np.int64) if ok and np.all(np.isfinite(indices)) else None
    if not (
        idx is not None
        and np.array_equal(idx, indices)
        and np.all(np.diff(np.concatenate([[0], idx, [len(acts)]])) > 0)
        and len(obs) == len(acts) + n
        and (rews is None or len(rews) == len(acts))
    ):
        raise DemonstrationsError(
            f"{path}: indices {indices.tolist()[:10]} do not split {len(acts)} actions and "
            f"{len(obs)} observations into {n} non-empty trajectories (one terminal flag each)"
        )
    rew_parts = [None] * n if rews is None else np.split(rews, idx)
    parts = zip(
        np.split(obs, idx + np.arange(n - 1) + 1),
        np.split(acts, idx),
        rew_parts,
        terminal,
        strict=True,
    )
    episodes = [Episode(o, a, r, bool(t), not t) for o, a, r, t in parts]
    unsure = [i for i, ep in enumerate(episodes) if ep.terminated]  # infos are not read here
    return Demonstrations(episodes, {"source": "imitation-npz", "path": str(path)} | _flags(unsure))


def _load_imitation_hf(path: Path) -> Demonstrations:
    pa = optional_module("pyarrow", "imitation HuggingFace-datasets trajectories")
    try:
        files = [
            path / f["filename"]
            for f in json.loads((path / "state.json").read_text())["_data_files"]
        ]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise DemonstrationsError(f"{path}: no readable datasets state.json ({exc})") from None
    if not files or not all(f.is_file() for f in files):
        raise DemonstrationsError(f"{path}: data-*.arrow shards are missing")
    tables = []
    for file in files:
        try:
            with pa.OSFile(str(file), "rb") as source:
                tables.append(pa.ipc.open_stream(source).read_all())
        except Exception as exc:
            raise DemonstrationsError(f"{file} is not an Arrow IPC stream ({exc})") from None
    table = pa.concat_tables(tables)
    missing = {"obs", "acts", "terminal"} - set(table.column_names)
    if missing:
        raise DemonstrationsError(f"{path} lacks columns {sorted(missing)}: not imitation data")
    cols = {k: table[k] for k in ("obs", "acts", "rews", "infos") if k in table.column_names}
    episodes, unsure = [], []
    for i, terminal in enumerate(table["terminal"].to_pylist()):
        row = {k: c[i].values for k, c in cols.items() if c[i].is_valid}
        if "obs" not in row or "acts" not in row:
            raise DemonstrationsError(f"{path}: trajectory {i} has no obs or acts")
        info = row.pop("infos", None)
        last = info[-1].as_py() if info is not None and len(info) else None
        end = _ended(terminal, last)
        if end and not _says_time_limit(last):
            unsure.append(i)
        arrays = {k: arrow_to_numpy(v, f"{path} trajectory {i} {k}") for k, v in row.items()}
        episodes.append(Episode(arrays["obs"], arrays["acts"], arrays.get("rews"), end, not end))
    return Demonstrations(episodes, {"source": "imitation-hf", "path": str(path)} | _flags(unsure))


def load_demonstrations(path: PathLike) -> Demonstrations:
    """Read demonstrations in any format of `FORMATS`, chosen by what is at ``path``."""
    path = Path(path)
    formats = "; ".join(FORMATS)
    if path.is_file():
        try:
            with np.load(path, allow_pickle=False) as data:
                keys = set(data.files)
        except Exception:
            keys = None
        if keys is not None and {"obs", "acts", "lengths"} <= keys:
            return Demonstrations.load(path)
        if keys is not None and {"obs", "acts", "indices", "terminal"} <= keys:
            return load_imitation(path)
        what = "not a readable .npz" if keys is None else f".npz keys {sorted(keys)}"
        raise DemonstrationsError(f"{path} ({what}) is in no recognised format: {formats}")
    if path.is_dir():
        if (path / "state.json").is_file() or (path / "dataset_info.json").is_file():
            return _load_imitation_hf(path)
        if minari_dirs(path) is not None:
            return load_minari(path)
        raise DemonstrationsError(f"folder {path} is in no recognised format: {formats}")
    raise DemonstrationsError(f"{path} does not exist; recognised formats: {formats}")
