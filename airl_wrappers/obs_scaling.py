"""How the reward model scales observations before g and h see them. Plain numpy.

The scale matters off the data: standardising by the *expert's* statistics puts a state the
expert never visits many σ away (on the point maze the expert's x-std is 0.037, so the arena
spans about 19 σ), and an MLP g extrapolates wildly there. Every other choice keeps unseen
states at the scale of the states that were seen.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from gymnasium import spaces

ObsScaling = Literal["none", "bounds", "running", "auto", "shrink", "expert"]
OBS_SCALINGS: tuple[str, ...] = ("none", "bounds", "running", "auto", "shrink", "expert")
# Below this a dimension counts as constant: dividing by its std would only amplify noise.
MIN_STD = 1e-6


def check_obs_scaling(value: str) -> str:
    """``value`` if it names a scaling, else a ValueError that lists them."""
    if value not in OBS_SCALINGS:
        raise ValueError(f"obs_scaling must be one of {OBS_SCALINGS}, got {value!r}")
    return value


def _flat_bounds(space: spaces.Box) -> tuple[np.ndarray, np.ndarray]:
    low = np.broadcast_to(space.low, space.shape).reshape(-1).astype(np.float64)
    return low, np.broadcast_to(space.high, space.shape).reshape(-1).astype(np.float64)


def _finite(low: np.ndarray, high: np.ndarray) -> np.ndarray:
    return np.isfinite(low) & np.isfinite(high) & (high > low)


def bounded_dims(space: spaces.Box) -> np.ndarray:
    """Which dimensions of ``space`` (flattened) have finite bounds of positive width."""
    return _finite(*_flat_bounds(space))


def bounds_scale(space: spaces.Box) -> tuple[np.ndarray, np.ndarray]:
    """Centre and half-width of each finite dimension of ``space`` (maps it onto [−1, 1]);
    dimensions with an infinite or zero-width bound are left as they are (0 and 1)."""
    low, high = _flat_bounds(space)
    finite = _finite(low, high)
    low, high = np.where(finite, low, -1.0), np.where(finite, high, 1.0)  # (0, 1) elsewhere
    return (low + high) / 2, (high - low) / 2


def running_dims(scaling: str, space: spaces.Box) -> np.ndarray | None:
    """The dimensions whose scale follows `RunningMoments` under ``scaling``: all of them for
    ``"running"``, those `bounds_scale` leaves alone for ``"auto"`` and ``"shrink"``; None if
    there are none."""
    if scaling == "running":
        return np.ones(int(np.prod(space.shape)), bool)
    unbounded = ~bounded_dims(space)
    return unbounded if scaling in ("auto", "shrink") and unbounded.any() else None


def divisor(scaling: str, std: np.ndarray) -> np.ndarray:
    """What a running dimension is divided by: its std, or under ``"shrink"`` at least 1, so
    that a dimension is only ever shrunk. A contact force that is almost always 0 has a tiny
    std, and dividing by it turns one rare contact into hundreds of units."""
    return np.maximum(std, 1.0) if scaling == "shrink" else std


class RunningMoments:
    """Mean and std of every observation seen so far (expert and policy alike), merged batch
    by batch with Chan et al.'s parallel update, as imitation's ``RunningNorm`` keeps them."""

    def __init__(self, dim: int) -> None:
        self.count = 0.0
        self.mean = np.zeros(dim)
        self.m2 = np.zeros(dim)

    def update(self, obs: np.ndarray) -> None:
        if not len(obs):
            return
        batch = np.asarray(obs, np.float64).reshape(len(obs), -1)
        n, mean = float(len(batch)), batch.mean(0)
        delta, total = mean - self.mean, self.count + n
        self.m2 += ((batch - mean) ** 2).sum(0) + delta**2 * self.count * n / total
        self.mean += delta * n / total
        self.count = total

    @property
    def std(self) -> np.ndarray:
        return np.maximum(np.sqrt(self.m2 / max(self.count, 1.0)), MIN_STD)

    def state_dict(self) -> dict[str, Any]:
        return {"count": self.count, "mean": self.mean.copy(), "m2": self.m2.copy()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.count = float(state["count"])
        self.mean = np.asarray(state["mean"], np.float64)
        self.m2 = np.asarray(state["m2"], np.float64)


def initial_scale(
    scaling: str, space: spaces.Box, expert_obs: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(mean, std) the reward model starts with; ``"running"`` starts from the expert's and
    is then updated with every rollout (see `RunningMoments`), and ``"auto"`` is ``"bounds"``
    on the bounded dimensions and ``"running"`` on the others; ``"shrink"`` is ``"auto"``
    with no divisor below 1 (`divisor`)."""
    dim = int(np.prod(space.shape))
    if scaling == "none":
        return np.zeros(dim), np.ones(dim)
    if scaling == "bounds":
        return bounds_scale(space)
    obs = np.asarray(expert_obs, np.float64).reshape(len(expert_obs), -1)
    mean, std = obs.mean(0), np.maximum(obs.std(0), MIN_STD)
    if scaling in ("auto", "shrink"):
        finite = bounded_dims(space)
        centre, half_width = bounds_scale(space)
        return np.where(finite, centre, mean), np.where(finite, half_width, divisor(scaling, std))
    return mean, std
