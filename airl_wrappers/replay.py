"""Policy samples of the last K rollouts, mixed as negatives for the discriminator (App. D)."""

from __future__ import annotations

from collections import deque

import numpy as np
import torch

Rollout = dict[str, np.ndarray]


class RolloutReplay:
    """A first-in first-out store of whole rollouts; sampling is uniform over their rows."""

    def __init__(self, capacity: int = 20) -> None:
        if capacity < 1:
            raise ValueError(f"replay_iterations must be at least 1, got {capacity}")
        self.capacity = capacity
        self.rollouts: deque[Rollout] = deque(maxlen=capacity)
        self._joined: Rollout | None = None

    def add(self, rollout: Rollout) -> None:
        lengths = {len(v) for v in rollout.values()}
        if len(lengths) != 1:
            raise ValueError(f"rollout columns differ in length: {lengths}")
        self.rollouts.append(rollout)
        self._joined = None

    def __len__(self) -> int:
        return sum(len(next(iter(r.values()))) for r in self.rollouts)

    def joined(self) -> Rollout:
        """All stored rows, oldest first (cached until the next ``add``)."""
        if self._joined is None:
            keys = self.rollouts[0].keys()
            self._joined = {k: np.concatenate([r[k] for r in self.rollouts]) for k in keys}
        return self._joined

    def sample(self, n: int, generator: torch.Generator) -> Rollout:
        rows = self.joined()
        idx = torch.randint(len(self), (n,), generator=generator).numpy()
        return {k: v[idx] for k, v in rows.items()}

    def state_dict(self) -> dict[str, object]:
        return {
            "capacity": self.capacity,
            "rollouts": [
                {k: torch.from_numpy(v.copy()) for k, v in r.items()} for r in self.rollouts
            ],
        }

    def load_state_dict(self, state: dict[str, object]) -> None:
        capacity = state["capacity"]
        rollouts = state["rollouts"]
        assert isinstance(capacity, int) and isinstance(rollouts, list)
        self.capacity = capacity
        self.rollouts = deque(
            ({k: v.numpy() for k, v in r.items()} for r in rollouts), maxlen=capacity
        )
        self._joined = None
