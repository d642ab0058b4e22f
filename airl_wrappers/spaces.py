"""Spaces: which ones AIRL supports, how observations and actions become network inputs,
and how spaces are stored in and checked against a reward file."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium import spaces

from airl_wrappers.errors import SpaceMismatchError

SUPPORTED = "a Box observation space and a Box or Discrete action space"


def check_supported(observation_space: spaces.Space[Any], action_space: spaces.Space[Any]) -> None:
    """Raise a clear error for spaces the reward networks cannot take."""
    if not isinstance(observation_space, spaces.Box):
        raise SpaceMismatchError(
            f"AIRL needs {SUPPORTED}; got observation space {observation_space}. "
            "Flatten Dict/Tuple observations first (gymnasium.wrappers.FlattenObservation)."
        )
    if not isinstance(action_space, spaces.Box | spaces.Discrete):
        raise SpaceMismatchError(f"AIRL needs {SUPPORTED}; got action space {action_space}.")


def obs_dim(space: spaces.Space[Any]) -> int:
    """Width of a flattened observation."""
    assert isinstance(space, spaces.Box)
    return math.prod(space.shape)  # not np.prod: this runs on every wrapped env step


def action_dim(space: spaces.Space[Any]) -> int:
    """Width of an encoded action: the flattened Box, or the one-hot Discrete."""
    if isinstance(space, spaces.Discrete):
        return int(space.n)
    assert isinstance(space, spaces.Box)
    return math.prod(space.shape)


def action_factors(space: spaces.Space[Any]) -> int:
    """How many independent factors log π(a|s) sums over: 1 for Discrete, a Box's width."""
    return 1 if isinstance(space, spaces.Discrete) else action_dim(space)


def flatten_obs(space: spaces.Space[Any], obs: np.ndarray) -> np.ndarray:
    """Observations as a float32 matrix (N, obs_dim)."""
    return np.asarray(obs, dtype=np.float32).reshape(-1, obs_dim(space))


def encode_actions(space: spaces.Space[Any], acts: np.ndarray) -> np.ndarray:
    """Actions as float32 (N, action_dim) for g(s, a).

    Box actions are clipped to the bounds: g sees the action the environment executed, which
    is also what demonstrations hold. Discrete actions become one-hot rows.
    """
    if isinstance(space, spaces.Discrete):
        idx = np.asarray(acts).reshape(-1).astype(np.int64) - int(space.start)
        if idx.size and (idx.min() < 0 or idx.max() >= space.n):
            raise SpaceMismatchError(f"discrete actions outside {space}: {np.unique(idx)}")
        return np.eye(int(space.n), dtype=np.float32)[idx]
    assert isinstance(space, spaces.Box)
    flat = np.asarray(acts, dtype=np.float32).reshape(-1, action_dim(space))
    low = np.broadcast_to(space.low, space.shape).reshape(-1)
    high = np.broadcast_to(space.high, space.shape).reshape(-1)
    return np.clip(flat, low, high).astype(np.float32, copy=False)


def _floats(values: np.ndarray) -> list[float | str]:
    # JSON has no infinity; unbounded Box limits are stored as strings.
    return [v if math.isfinite(v) else str(v) for v in np.asarray(values, float).ravel().tolist()]


def space_to_dict(space: spaces.Space[Any]) -> dict[str, Any]:
    """A JSON-safe description of a Box or Discrete space."""
    if isinstance(space, spaces.Discrete):
        return {"type": "Discrete", "n": int(space.n), "start": int(space.start)}
    if isinstance(space, spaces.Box):
        return {
            "type": "Box",
            "shape": list(space.shape),
            "dtype": str(space.dtype),
            "low": _floats(space.low),
            "high": _floats(space.high),
        }
    raise SpaceMismatchError(f"cannot store space {space}; AIRL needs {SUPPORTED}.")


def space_from_dict(data: dict[str, Any]) -> spaces.Space[Any]:
    """Inverse of `space_to_dict`."""
    if data["type"] == "Discrete":
        return spaces.Discrete(int(data["n"]), start=int(data.get("start", 0)))
    if data["type"] == "Box":
        shape = tuple(int(d) for d in data["shape"])
        dtype = np.dtype(data["dtype"])
        low = np.array([float(v) for v in data["low"]], dtype=dtype).reshape(shape)
        high = np.array([float(v) for v in data["high"]], dtype=dtype).reshape(shape)
        return spaces.Box(low, high, shape=shape, dtype=dtype)
    raise ValueError(f"unknown space type {data['type']!r}")


def spaces_differ(expected: spaces.Space[Any], actual: spaces.Space[Any]) -> str | None:
    """Why two spaces are incompatible, or None when a reward for one serves the other."""
    if type(expected) is not type(actual):
        return f"{type(actual).__name__} instead of {type(expected).__name__}"
    if isinstance(expected, spaces.Discrete):
        assert isinstance(actual, spaces.Discrete)
        if (expected.n, expected.start) != (actual.n, actual.start):
            return f"{actual} instead of {expected}"
        return None
    assert isinstance(expected, spaces.Box) and isinstance(actual, spaces.Box)
    # dtype is not compared: the reward model reads every observation as float32, so a reward
    # learned on float64 observations serves float32 ones (and the reverse) unchanged.
    if expected.shape != actual.shape:
        return f"shape {actual.shape} instead of {expected.shape}"
    if not (
        np.array_equal(expected.low, actual.low) and np.array_equal(expected.high, actual.high)
    ):
        return f"bounds {actual} instead of {expected}"
    return None


def check_spaces_match(
    what: str,
    expected: tuple[spaces.Space[Any], spaces.Space[Any]],
    actual: tuple[spaces.Space[Any], spaces.Space[Any]],
    fix: str,
) -> None:
    """Raise `SpaceMismatchError` naming the space that differs and how to fix it."""
    for name, exp, act in zip(("observation", "action"), expected, actual, strict=True):
        why = spaces_differ(exp, act)
        if why is not None:
            raise SpaceMismatchError(f"{what}: the {name} space differs: {why}. {fix}")
