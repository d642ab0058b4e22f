"""The reward file: a safetensors file of the reward model's tensors plus JSON metadata.

Loading parses JSON and raw tensor bytes only, so it never executes code. A SHA-256 of the
whole file, stored in the metadata, catches a changed byte anywhere: it is computed with the
digest field filled with zeros, then written into that field.
"""

from __future__ import annotations

import hashlib
import json
import os
import struct
from pathlib import Path
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from safetensors.numpy import load as st_load
from safetensors.numpy import save as st_save

from airl_wrappers.atomic import atomic_write_bytes
from airl_wrappers.errors import RewardFileError, require_finite
from airl_wrappers.reward_net import RewardNet, RewardNetConfig
from airl_wrappers.spaces import (
    encode_actions,
    flatten_obs,
    space_from_dict,
    space_to_dict,
)

FORMAT = "airl-wrappers-reward"
FORMAT_VERSION = 1
_BLANK_DIGEST = "0" * 64
_META_KEY = "airl_wrappers"


def _package_version() -> str:
    from airl_wrappers import __version__

    return __version__


def save_reward_file(
    path: str | os.PathLike[str],
    net: RewardNet,
    observation_space: spaces.Space[Any],
    action_space: spaces.Space[Any],
    extra: dict[str, Any] | None = None,
) -> Path:
    """Write ``net`` and its spaces to ``path`` atomically; returns the path."""
    tensors = {k: v.detach().cpu().numpy() for k, v in net.state_dict().items()}
    for name, tensor in tensors.items():
        require_finite(
            tensor,
            f"not writing {path}: the reward model's {name}",
            "A diverged discriminator writes such a file; save an earlier snapshot instead.",
        )
    metadata = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "package_version": _package_version(),
        "config": net.config.to_dict(),
        "observation_space": space_to_dict(observation_space),
        "action_space": space_to_dict(action_space),
        "extra": extra or {},
        "sha256": _BLANK_DIGEST,
    }
    # One sorted JSON string: safetensors stores metadata as an unordered map, and a single
    # key keeps the bytes (and so the checksum) the same for the same reward.
    header_meta = {_META_KEY: json.dumps(metadata, sort_keys=True)}
    blob = st_save(tensors, metadata=header_meta)
    header_end = 8 + struct.unpack("<Q", blob[:8])[0]
    digest = hashlib.sha256(blob).hexdigest()
    at = blob.index(_BLANK_DIGEST.encode(), 0, header_end)
    blob = blob[:at] + digest.encode() + blob[at + 64 :]
    return atomic_write_bytes(path, blob)


def _fail(path: Path, problem: str, fix: str) -> RewardFileError:
    return RewardFileError(f"reward file {path}: {problem}. {fix}")


def read_reward_file(path: str | os.PathLike[str]) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Check and parse a reward file into (metadata, tensors); raise RewardFileError if bad."""
    path = Path(path)
    resave = "Re-save it with AIRLCallback.save_reward()."
    if not path.is_file():
        raise _fail(path, "no such file", "Check the path.")
    blob = path.read_bytes()
    if len(blob) < 8:
        raise _fail(path, f"only {len(blob)} bytes, the file is truncated", resave)
    header_len = struct.unpack("<Q", blob[:8])[0]
    if not blob[8:9] == b"{":
        # Every safetensors header is a JSON object; anything else is another kind of file.
        raise _fail(
            path,
            "not an airl-wrappers reward file (no safetensors header)",
            "Pass a file written by AIRLCallback.save_reward().",
        )
    if header_len > len(blob) - 8:
        raise _fail(
            path,
            f"the file is truncated ({len(blob)} bytes, header alone needs {8 + header_len})",
            resave,
        )
    try:
        header = json.loads(blob[8 : 8 + header_len])
        meta = json.loads(header["__metadata__"][_META_KEY])
        assert isinstance(meta, dict)
    except Exception as exc:
        raise _fail(
            path,
            f"not an airl-wrappers reward file (unreadable header: {exc})",
            "Pass a file written by AIRLCallback.save_reward().",
        ) from None
    if meta.get("format") != FORMAT:
        raise _fail(
            path,
            f"not an airl-wrappers reward file (format {meta.get('format')!r})",
            "Pass a file written by AIRLCallback.save_reward().",
        )
    stored = str(meta.get("sha256", ""))
    at = blob.find(stored.encode(), 8, 8 + header_len) if len(stored) == 64 else -1
    if at < 0:
        raise _fail(path, "its checksum is missing", resave)
    blank = blob[:at] + _BLANK_DIGEST.encode() + blob[at + 64 :]
    if hashlib.sha256(blank).hexdigest() != stored:
        raise _fail(
            path,
            "checksum mismatch: the file was truncated, corrupted or edited after it was written",
            resave,
        )
    version = int(meta.get("format_version", -1))
    if version != FORMAT_VERSION:
        raise _fail(
            path,
            f"format version {version}, written by airl-wrappers "
            f"{meta.get('package_version')}; this airl-wrappers "
            f"({_package_version()}) reads format version {FORMAT_VERSION}",
            "Install the airl-wrappers version that wrote it.",
        )
    tensors = st_load(blob)
    bad = [name for name, t in tensors.items() if t.dtype.kind == "f" and not np.isfinite(t).all()]
    if bad:
        raise _fail(
            path,
            f"its weights hold NaN or infinity ({', '.join(sorted(bad))}): the discriminator "
            "that wrote it had diverged",
            "Use an earlier snapshot, or retrain with a lower disc_lr.",
        )
    return meta, tensors


class LearnedReward:
    """A frozen AIRL reward loaded from a file: ``reward(obs, acts, next_obs) -> np.ndarray``.

    The reward is g(s) (state-only) or g(s, a), the disentangled reward of §6, evaluated at the
    state the action was taken in. Inputs are original, unnormalised observations.
    """

    def __init__(
        self,
        net: RewardNet,
        observation_space: spaces.Space[Any],
        action_space: spaces.Space[Any],
        metadata: dict[str, Any] | None = None,
    ) -> None:
        self.net = net.eval().cpu()
        for p in self.net.parameters():
            p.requires_grad_(False)
        self.observation_space = observation_space
        self.action_space = action_space
        self.metadata = metadata or {}

    @property
    def state_only(self) -> bool:
        return self.net.config.state_only

    @property
    def gamma(self) -> float:
        return self.net.gamma

    def _obs(self, obs: np.ndarray) -> tuple[torch.Tensor, bool]:
        arr = np.asarray(obs)
        shape = self.observation_space.shape
        assert shape is not None
        single = arr.shape == tuple(shape)
        if not single and arr.shape[1:] != tuple(shape):
            raise ValueError(
                f"observations of shape {arr.shape} do not fit the reward's "
                f"observation space {self.observation_space} (one or a batch)"
            )
        return torch.from_numpy(flatten_obs(self.observation_space, arr)), single

    def _acts(self, acts: np.ndarray | None, n: int) -> torch.Tensor | None:
        if self.state_only:
            return None
        if acts is None:
            raise ValueError("this reward is state-action: pass the actions too")
        enc = encode_actions(self.action_space, np.asarray(acts))
        if len(enc) != n:
            raise ValueError(f"{len(enc)} actions for {n} observations")
        return torch.from_numpy(enc)

    @property
    def absorbing_value(self) -> float:
        """γ·r_abs / (1 − γ): the learned reward of the absorbing state, summed over its
        discounted infinite tail, which a true termination earns (0 without absorbing states).
        The wrappers add it to the reward of a terminating step."""
        with torch.inference_mode():  # cheaper per call than no_grad
            return float(self.net.absorbing_value())

    def g(self, obs: np.ndarray, acts: np.ndarray | None = None) -> np.ndarray:
        """g(s) or g(s, a) of Eq. (4): the learned, disentangled reward."""
        o, single = self._obs(obs)
        with torch.inference_mode():
            out = self.net.g(o, self._acts(acts, len(o))).numpy()
        return out[0] if single else out

    def h(self, obs: np.ndarray) -> np.ndarray:
        """h(s) of Eq. (4): the learned shaping potential (≈ V*(s) + const)."""
        o, single = self._obs(obs)
        with torch.inference_mode():
            out = self.net.h(o).numpy()
        return out[0] if single else out

    def f(
        self,
        obs: np.ndarray,
        acts: np.ndarray | None,
        next_obs: np.ndarray,
        terminated: np.ndarray,
    ) -> np.ndarray:
        """f(s, a, s′) of Eq. (4): g plus γ·h(s′) − h(s), with h(s′) zeroed where terminated."""
        o, single = self._obs(obs)
        o_next, _ = self._obs(next_obs)
        done = torch.as_tensor(np.asarray(terminated, dtype=np.float32).reshape(-1))
        with torch.inference_mode():
            out = self.net.f(o, self._acts(acts, len(o)), o_next, done).numpy()
        return out[0] if single else out

    def __call__(
        self, obs: np.ndarray, acts: np.ndarray | None = None, next_obs: np.ndarray | None = None
    ) -> np.ndarray:
        """The reward of taking ``acts`` in ``obs``; ``next_obs`` is accepted for symmetry with
        f(s, a, s') but the disentangled reward g does not use it."""
        return self.g(obs, acts)


def load_reward(path: str | os.PathLike[str]) -> LearnedReward:
    """Load a reward file written by `AIRLCallback.save_reward`; never executes code."""
    meta, tensors = read_reward_file(path)
    try:
        config = RewardNetConfig.from_dict(meta["config"])
        net = RewardNet(config)
        net.load_state_dict({k: torch.from_numpy(v) for k, v in tensors.items()}, strict=True)
        obs_space = space_from_dict(meta["observation_space"])
        act_space = space_from_dict(meta["action_space"])
    except Exception as exc:
        raise _fail(
            Path(path),
            f"its contents do not form a reward model ({exc})",
            "Re-save it with AIRLCallback.save_reward().",
        ) from None
    return LearnedReward(net, obs_space, act_space, meta)
