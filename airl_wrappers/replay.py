"""Policy samples of past rollouts, mixed as negatives for the discriminator (App. D)."""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np
import torch
from gymnasium import spaces

from airl_wrappers.errors import one_of
from airl_wrappers.spaces import encode_actions

Rollout = dict[str, np.ndarray]
# Which rollouts a replay keeps (AIRLCallback's ``replay``); see RolloutReplay.
REPLAYS = ("recent", "reservoir")


def rollout_rows(
    act_space: spaces.Space[Any],
    obs: np.ndarray,
    next_obs: np.ndarray,
    terminated: np.ndarray,
    executed: np.ndarray,
    sampled: np.ndarray,
) -> Rollout:
    """Transitions as flat rows (copies) in the columns the discriminator reads.

    g sees the executed action, encoded (Box actions clipped to the bounds, as demonstrations
    hold them); log π sees the action the policy sampled, which SB3's buffer stores unclipped.
    """
    n = np.asarray(terminated).size
    return {
        "obs": np.array(obs, dtype=np.float32).reshape(n, -1),
        "next_obs": np.array(next_obs, dtype=np.float32).reshape(n, -1),
        "terminated": np.array(terminated).reshape(n),
        "g_acts": encode_actions(act_space, np.asarray(executed).reshape(n, -1)),
        "pi_acts": np.array(sampled, dtype=np.float32).reshape(n, -1),
        "absorbing": np.zeros(n, np.float32),
        "weight": np.ones(n, np.float32),
    }


def with_absorbing_rows(rows: Rollout, weights: np.ndarray | None = None) -> Rollout:
    """``rows`` and, after them, one absorbing-state row per true termination among them.

    As in Kostrikov et al. (2019), each episode that terminates visits the absorbing state in
    the data, for expert and policy alike, so the discriminator learns whether ending there
    is expert-like. ``weights`` (one per termination, in row order; default 1) say how many
    absorbing steps each row stands for: rows are drawn in proportion to their weight. The
    absorbing rows' other columns are zeros (unused).
    """
    n = int(np.count_nonzero(rows["terminated"]))
    if n == 0:
        return rows
    extra = {k: np.zeros((n, *v.shape[1:]), v.dtype) for k, v in rows.items()}
    extra["absorbing"][:] = 1.0
    extra["weight"][:] = 1.0 if weights is None else weights
    return {k: np.concatenate([v, extra[k]]) for k, v in rows.items()}


def draw(n_rows: int, n: int, generator: torch.Generator, weights: np.ndarray | None) -> np.ndarray:
    """``n`` row indices with replacement: uniform, or in proportion to ``weights`` where
    they are not all 1 (the uniform draw is kept then, so unweighted runs do not change)."""
    if weights is None or np.all(weights == 1.0):
        return torch.randint(n_rows, (n,), generator=generator).numpy()
    p = torch.as_tensor(weights, dtype=torch.float64)
    return torch.multinomial(p, n, replacement=True, generator=generator).numpy()


class RolloutReplay:
    """Whole rollouts as negatives; sampling is uniform over their rows.

    ``keep="recent"``: the last ``capacity`` rollouts, first in first out (App. D).
    ``keep="reservoir"``: the newest rollout and a uniform sample (reservoir sampling) of
    ``capacity − 1`` of all earlier ones, so early, broad policies stay among the negatives
    for the whole run, as the authors' replay keeps old paths ("eviction favours older ones").
    """

    def __init__(self, capacity: int = 20, keep: str = "recent") -> None:
        if capacity < 1:
            raise ValueError(f"replay_iterations must be at least 1, got {capacity}")
        one_of("replay", keep, REPLAYS)
        if keep == "reservoir" and capacity < 2:
            raise ValueError("a reservoir replay needs replay_iterations ≥ 2 (newest + older)")
        self.capacity = capacity
        self.keep = keep
        self.seen = 0  # rollouts added so far
        self.rollouts: deque[Rollout] = deque(maxlen=capacity)
        self._joined: Rollout | None = None

    def add(self, rollout: Rollout, generator: torch.Generator | None = None) -> None:
        """Store ``rollout`` as the newest; a reservoir replay draws from ``generator``."""
        lengths = {len(v) for v in rollout.values()}
        if len(lengths) != 1:
            raise ValueError(f"rollout columns differ in length: {lengths}")
        if self.keep == "reservoir" and len(self.rollouts) == self.capacity:
            # Algorithm R: the previous newest, the seen-th older rollout, enters the reservoir
            # (slots 0..K-2) with probability (K − 1) / seen, replacing a random slot.
            previous = self.rollouts.pop()
            slot = int(torch.randint(self.seen, (1,), generator=generator))
            if slot < self.capacity - 1:
                self.rollouts[slot] = previous
        self.rollouts.append(rollout)
        self.seen += 1
        self._joined = None

    def __len__(self) -> int:
        return sum(len(next(iter(r.values()))) for r in self.rollouts)

    def joined(self) -> Rollout:
        """All stored rows, oldest first (cached until the next ``add``)."""
        if self._joined is None:
            keys = self.rollouts[0].keys()
            self._joined = {k: np.concatenate([r[k] for r in self.rollouts]) for k in keys}
        return self._joined

    def sample(
        self, n: int, generator: torch.Generator, current_share: float | None = None
    ) -> Rollout:
        """``n`` rows: uniform over all stored rows, or, with ``current_share`` s, ⌊s·n⌉ rows
        from the newest rollout and the rest uniform over all (the authors' replay gives
        each fit about half current samples)."""
        rows = self.joined()
        idx = draw(len(self), n, generator, rows.get("weight"))
        if current_share is not None:
            newest = len(next(iter(self.rollouts[-1].values())))
            n_current = int(round(current_share * n))
            weights = self.rollouts[-1].get("weight")
            current = draw(newest, n_current, generator, weights)
            idx[:n_current] = len(self) - newest + current  # the newest is joined last
            # Shuffled, so that every minibatch cut from these rows holds the same share.
            idx = idx[torch.randperm(n, generator=generator).numpy()]
        return {k: v[idx] for k, v in rows.items()}

    def state_dict(self) -> dict[str, object]:
        return {
            "capacity": self.capacity,
            "keep": self.keep,
            "seen": self.seen,
            "rollouts": [
                {k: torch.from_numpy(v.copy()) for k, v in r.items()} for r in self.rollouts
            ],
        }

    def load_state_dict(self, state: dict[str, object]) -> None:
        capacity = state["capacity"]
        rollouts = state["rollouts"]
        assert isinstance(capacity, int) and isinstance(rollouts, list)
        self.capacity = capacity
        self.keep = str(state.get("keep", "recent"))
        self.seen = int(state.get("seen", len(rollouts)))  # type: ignore[call-overload]
        self.rollouts = deque((_with_flags(r) for r in rollouts), maxlen=capacity)
        self._joined = None


def _with_flags(stored: dict[str, torch.Tensor]) -> Rollout:
    """A stored rollout as arrays; checkpoints from before absorbing states lack the flag."""
    rows = {k: v.numpy() for k, v in stored.items()}
    rows.setdefault("absorbing", np.zeros(len(rows["terminated"]), np.float32))
    rows.setdefault("weight", np.ones(len(rows["terminated"]), np.float32))
    return rows
