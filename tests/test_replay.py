from __future__ import annotations

import numpy as np
import pytest
import torch

from airl_wrappers.replay import RolloutReplay


def rollout(tag: int, n: int = 4) -> dict[str, np.ndarray]:
    return {"obs": np.full((n, 2), tag, np.float32), "terminated": np.zeros(n, np.float32)}


def test_keeps_exactly_the_last_k_rollouts() -> None:
    replay = RolloutReplay(capacity=3)
    for tag in range(5):
        replay.add(rollout(tag))
    assert [int(r["obs"][0, 0]) for r in replay.rollouts] == [2, 3, 4]
    assert len(replay) == 12
    sampled = replay.sample(500, torch.Generator().manual_seed(0))["obs"][:, 0]
    assert set(np.unique(sampled).tolist()) == {2.0, 3.0, 4.0}


def test_state_dict_round_trip() -> None:
    replay = RolloutReplay(capacity=2)
    for tag in range(3):
        replay.add(rollout(tag))
    other = RolloutReplay(capacity=20)
    other.load_state_dict(replay.state_dict())
    assert other.capacity == 2
    for a, b in zip(replay.rollouts, other.rollouts, strict=True):
        np.testing.assert_array_equal(a["obs"], b["obs"])


def test_rejects_bad_capacity_and_ragged_rollouts() -> None:
    with pytest.raises(ValueError, match="at least 1"):
        RolloutReplay(0)
    with pytest.raises(ValueError, match="differ in length"):
        RolloutReplay(2).add({"obs": np.zeros((3, 1)), "terminated": np.zeros(2)})
