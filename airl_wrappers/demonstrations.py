"""Expert demonstrations: episodes of (obs, acts, rewards), their checks and their .npz file.

Recording them from a policy is `airl_wrappers.collection`.
"""

from __future__ import annotations

import io
import json
import os
import warnings
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces

from airl_wrappers.atomic import atomic_write_bytes
from airl_wrappers.errors import DemonstrationsError, require_count

FILE_FORMAT = "airl-wrappers-demos"
FILE_VERSION = 1


@dataclass
class Episode:
    """One episode: ``obs`` has T+1 rows (the last is the final or terminal observation),
    ``acts`` T rows of executed actions, ``rewards`` T true rewards when known."""

    obs: np.ndarray
    acts: np.ndarray
    rewards: np.ndarray | None = None
    terminated: bool = False
    truncated: bool = False

    def __len__(self) -> int:
        return len(self.acts)


@dataclass
class Transitions:
    """Demonstrations flattened to (s, a, s', terminated) rows."""

    obs: np.ndarray
    acts: np.ndarray
    next_obs: np.ndarray
    terminated: np.ndarray

    def __len__(self) -> int:
        return len(self.obs)


class Demonstrations:
    """A list of expert `Episode` s, with save/load and validation against spaces."""

    def __init__(self, episodes: Sequence[Episode], metadata: dict[str, Any] | None = None):
        self.episodes = list(episodes)
        self.metadata = dict(metadata or {})
        self.check()

    def __len__(self) -> int:
        return len(self.episodes)

    @property
    def n_transitions(self) -> int:
        return sum(len(ep) for ep in self.episodes)

    def returns(self) -> np.ndarray:
        """Undiscounted true return of each episode (needs rewards)."""
        if any(ep.rewards is None for ep in self.episodes):
            raise DemonstrationsError("these demonstrations hold no rewards, so no returns")
        return np.array([float(np.sum(ep.rewards)) for ep in self.episodes])  # type: ignore[arg-type]

    def cut_falls(self, steps: int) -> Demonstrations:
        """These demonstrations with each truly terminated episode cut ``steps`` steps before
        its end and marked truncated (one no longer than that is dropped), for an expert whose
        terminations are failures, such as a fall: then no expert row reaches the absorbing
        state, whose learned reward can otherwise sit above a poor imitator's live reward
        (docs/faq.md). An end whose kind the source could not tell (``unsure_ends``,
        imitation's files) is left alone: it may have been a time limit."""
        steps = require_count("steps", steps)
        unsure = set(self.metadata.get("unsure_ends", []))
        kept: list[Episode] = []
        still_unsure: list[int] = []
        left = 0  # terminated episodes kept whole because their end is unsure
        for i, ep in enumerate(self.episodes):
            if not ep.terminated or i in unsure:
                if i in unsure:
                    still_unsure.append(len(kept))
                    left += ep.terminated
                kept.append(ep)
            elif len(ep) > steps:
                t = len(ep) - steps
                rewards = None if ep.rewards is None else ep.rewards[:t]
                kept.append(Episode(ep.obs[: t + 1], ep.acts[:t], rewards, False, True))
        if not kept:
            raise DemonstrationsError(
                f"every demonstration terminates within {steps} steps: nothing is left; "
                "cut fewer steps"
            )
        if left:
            warnings.warn(
                f"cut_falls left {left} terminated episode(s) whole: their source could not "
                "tell a fall from a time limit (metadata 'unsure_ends', as in imitation's "
                "files). resolve_time_limits marks the ones a time limit ended; if the rest "
                "are falls, drop 'unsure_ends' from the metadata and cut again",
                stacklevel=2,
            )
        meta = self.metadata | {"cut_expert_falls": steps}
        if unsure:
            meta["unsure_ends"] = still_unsure  # indices into the episodes that are left
        return Demonstrations(kept, meta)

    def check(self) -> None:
        """Reject empty, ragged, wrong-length or non-finite data with a clear error."""
        if not self.episodes:
            raise DemonstrationsError("no episodes: collect some with collect_demonstrations()")
        for i, ep in enumerate(self.episodes):
            where = f"episode {i}"
            for name in ("obs", "acts", "rewards"):
                arr = getattr(ep, name)
                if arr is not None and (not isinstance(arr, np.ndarray) or arr.ndim == 0):
                    raise DemonstrationsError(
                        f"{where}: {name} must be a numpy array with one row per step, got "
                        f"{type(arr).__name__}{'' if not isinstance(arr, np.ndarray) else ' 0-d'}"
                    )
            if len(ep.acts) == 0:
                raise DemonstrationsError(f"{where} is empty (no actions); drop it")
            if len(ep.obs) != len(ep.acts) + 1:
                raise DemonstrationsError(
                    f"{where} has {len(ep.obs)} observations for {len(ep.acts)} actions; "
                    "it needs one more observation than actions (include the final one)"
                )
            if ep.rewards is not None and len(ep.rewards) != len(ep.acts):
                raise DemonstrationsError(
                    f"{where} has {len(ep.rewards)} rewards for {len(ep.acts)} actions"
                )
            for name in ("obs", "acts", "rewards"):
                arr = getattr(ep, name)
                if arr is None:
                    continue
                if arr.dtype.kind not in "biuf":
                    raise DemonstrationsError(f"{where}: {name} has dtype {arr.dtype}, not numeric")
                if arr.dtype.kind == "f" and not np.all(np.isfinite(arr)):
                    raise DemonstrationsError(
                        f"{where}: {name} contains NaN or infinite values; clean or drop it"
                    )
            if ep.terminated and ep.truncated:
                raise DemonstrationsError(f"{where} is marked both terminated and truncated")
        first = self.episodes[0]
        for i, ep in enumerate(self.episodes[1:], start=1):
            if (ep.obs.shape[1:], ep.acts.shape[1:]) != (first.obs.shape[1:], first.acts.shape[1:]):
                raise DemonstrationsError(
                    f"episode {i} has observations {ep.obs.shape[1:]} and actions "
                    f"{ep.acts.shape[1:]}, episode 0 {first.obs.shape[1:]} and "
                    f"{first.acts.shape[1:]}; all episodes need the same shapes"
                )
        if len({ep.rewards is None for ep in self.episodes}) > 1:
            raise DemonstrationsError(
                "some episodes have rewards and some do not; give rewards for all or for none"
            )

    def validate(
        self, observation_space: spaces.Space[Any], action_space: spaces.Space[Any]
    ) -> None:
        """Check every observation and action fits the given spaces."""
        obs_shape = tuple(observation_space.shape or ())
        for i, ep in enumerate(self.episodes):
            if ep.obs.shape[1:] != obs_shape:
                raise DemonstrationsError(
                    f"episode {i}: observations have shape {ep.obs.shape[1:]}, but the "
                    f"environment's observation space is {observation_space}; were these "
                    "demonstrations recorded on another environment?"
                )
            if isinstance(action_space, spaces.Discrete):
                acts = ep.acts.reshape(-1)
                if ep.acts.dtype.kind not in "iu" and not np.all(acts == np.round(acts)):
                    raise DemonstrationsError(
                        f"episode {i}: discrete actions must be integers, got {ep.acts.dtype}"
                    )
                lo, hi = int(action_space.start), int(action_space.start + action_space.n)
                if len(acts) != len(ep) or acts.min() < lo or acts.max() >= hi:
                    raise DemonstrationsError(
                        f"episode {i}: actions do not fit the action space {action_space}"
                    )
            elif ep.acts.shape[1:] != tuple(action_space.shape or ()):
                raise DemonstrationsError(
                    f"episode {i}: actions have shape {ep.acts.shape[1:]}, but the "
                    f"environment's action space is {action_space}"
                )
            elif isinstance(action_space, spaces.Box):
                _check_in_bounds(i, ep.acts, action_space)

    def transitions(self) -> Transitions:
        """(s, a, s', terminated) rows; only the last step of a terminated episode ends."""
        terminated = []
        for ep in self.episodes:
            flags = np.zeros(len(ep), dtype=np.float32)
            flags[-1] = float(ep.terminated)
            terminated.append(flags)
        return Transitions(
            obs=np.concatenate([ep.obs[:-1] for ep in self.episodes]),
            acts=np.concatenate([ep.acts for ep in self.episodes]),
            next_obs=np.concatenate([ep.obs[1:] for ep in self.episodes]),
            terminated=np.concatenate(terminated),
        )

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write a compressed .npz (no pickled objects) atomically."""
        has_rewards = all(ep.rewards is not None for ep in self.episodes)
        arrays: dict[str, np.ndarray] = {
            "obs": np.concatenate([ep.obs for ep in self.episodes]),
            "acts": np.concatenate([ep.acts for ep in self.episodes]),
            "lengths": np.array([len(ep) for ep in self.episodes], dtype=np.int64),
            "terminated": np.array([ep.terminated for ep in self.episodes]),
            "truncated": np.array([ep.truncated for ep in self.episodes]),
        }
        if has_rewards:
            arrays["rewards"] = np.concatenate([ep.rewards for ep in self.episodes])
        # Listing the members lets load() notice one lost from a damaged zip.
        header = {
            "format": FILE_FORMAT,
            "version": FILE_VERSION,
            "arrays": sorted(arrays),
            "metadata": self.metadata,
        }
        arrays["metadata"] = np.array(json.dumps(header))
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **arrays)  # type: ignore[arg-type]
        return atomic_write_bytes(path, buffer.getvalue())

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Demonstrations:
        """Read a file written by `save`; refuses pickled content."""
        path = Path(path)
        if not path.is_file():
            raise DemonstrationsError(f"demonstrations file {path} does not exist")
        if not zipfile.is_zipfile(path):
            raise DemonstrationsError(
                f"{path} is not an .npz (zip) file; write demonstrations with "
                "Demonstrations.save(), or read other formats with load_demonstrations()"
            )
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {k: data[k] for k in data.files}
        except Exception as exc:
            raise DemonstrationsError(
                f"{path} is not a readable demonstrations .npz ({exc}); "
                "write it with Demonstrations.save()"
            ) from None
        missing = {"obs", "acts", "lengths"} - arrays.keys()
        if missing:
            raise DemonstrationsError(
                f"{path} lacks {sorted(missing)}; is it an imitation or Minari file? "
                "Read those with airl_wrappers.load_demonstrations()"
            )
        header = json.loads(str(arrays["metadata"])) if "metadata" in arrays else {}
        lost = set(header.get("arrays", [])) - arrays.keys()
        if lost:
            raise DemonstrationsError(
                f"{path} lacks {sorted(lost)}, which it was written with; the file is damaged"
            )
        # Files from before user metadata was nested kept it beside format and version.
        legacy = {k: v for k, v in header.items() if k not in ("format", "version", "arrays")}
        meta = header.get("metadata", legacy)
        lengths = arrays["lengths"].astype(np.int64)
        if lengths.size == 0 or arrays["acts"].size == 0:
            raise DemonstrationsError(
                f"{path} is empty: it holds no episodes (no transitions). Record some with "
                "`airl-wrappers collect` or collect_demonstrations()"
            )
        if lengths.min() < 1 or (
            len(arrays["acts"]) != lengths.sum() or len(arrays["obs"]) != (lengths + 1).sum()
        ):
            raise DemonstrationsError(f"{path}: episode lengths do not match the arrays")
        n = len(lengths)
        flags = {
            k: arrays.get(k, np.zeros(n, bool)).astype(bool) for k in ("terminated", "truncated")
        }
        act_starts = np.concatenate([[0], np.cumsum(lengths)])
        episodes = []
        for i in range(n):
            a0, a1 = act_starts[i], act_starts[i + 1]
            o0 = a0 + i
            rewards = arrays["rewards"][a0:a1] if "rewards" in arrays else None
            episodes.append(
                Episode(
                    arrays["obs"][o0 : o0 + lengths[i] + 1],
                    arrays["acts"][a0:a1],
                    rewards,
                    bool(flags["terminated"][i]),
                    bool(flags["truncated"][i]),
                )
            )
        return cls(episodes, meta)


def _check_in_bounds(i: int, acts: np.ndarray, space: spaces.Box) -> None:
    """Box actions must be the executed ones: inside the bounds (up to float rounding)."""
    low, high = (
        np.broadcast_to(space.low, acts.shape[1:]),
        np.broadcast_to(space.high, acts.shape[1:]),
    )
    slack = 1e-5 * np.where(np.isfinite(high - low), high - low, 1.0)
    outside = (acts < low - slack) | (acts > high + slack)
    if outside.any():
        step = int(np.argwhere(outside)[0][0])
        raise DemonstrationsError(
            f"episode {i}, step {step}: action {acts[step].tolist()} lies outside the action "
            f"space's bounds [{space.low.min()}, {space.high.max()}] ({int(outside.sum())} "
            "values in this episode). Demonstrations hold the actions the env executed: were they "
            "recorded on an env with other bounds (a RescaleAction wrapper, say)? Wrap this env "
            "the same way, or clip them with np.clip(acts, low, high) if they are unclipped "
            "samples of a Gaussian policy."
        )
