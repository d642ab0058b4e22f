"""benchmarks.feature_probe: per observation dimension, each state set's level and r(g, it)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from airl_wrappers import Demonstrations, Episode, load_reward
from benchmarks.feature_probe import feature_rows, main
from benchmarks.snapshot_probe import expert_states, visited_states
from tests.conftest import linear_pendulum_reward


def test_feature_rows_match_the_states_by_hand(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = linear_pendulum_reward(tmp_path / "r.airl", [1.0, 0.0, 2.0])  # g = cos θ + 2 θ̇
    upright = np.tile([1.0, 0.0, 0.5], (6, 1)).astype(np.float32)
    demos = Demonstrations([Episode(upright, np.zeros((5, 1), np.float32), np.ones(5))])
    demos_file = demos.save(tmp_path / "demos.npz")
    expert = expert_states(demos_file)
    assert expert is not None
    rand = visited_states("Pendulum-v1", 2, 0)
    rows = feature_rows(load_reward(path), {"expert": expert, "random": rand})
    assert [row["feature"] for row in rows] == ["obs[0]", "obs[1]", "obs[2]", "g", "true reward"]
    assert rows[2]["expert_mean"] == pytest.approx(0.5) and rows[2]["expert_std"] == 0.0
    assert rows[0]["random_mean"] == pytest.approx(rand.obs[:, 0].mean(), abs=1e-6)
    g = np.concatenate([np.full(5, 2.0), rand.obs[:, 0] + 2 * rand.obs[:, 2]])
    for dim in range(3):
        pooled = np.concatenate([upright[:5, dim], rand.obs[:, dim]])
        assert rows[dim]["r_g"] == pytest.approx(np.corrcoef(g, pooled)[0, 1], abs=1e-5)
    assert rows[3]["expert_mean"] == pytest.approx(2.0, abs=1e-6)  # g on the expert's steps
    assert rows[4]["expert_mean"] == 1.0 and rows[4]["random_mean"] == pytest.approx(
        rand.rewards.mean()
    )
    assert main([str(path), "--env", "Pendulum-v1", "--demos", str(demos_file)]) == 0
    out = capsys.readouterr().out
    assert "obs[2]" in out and "true reward" in out and "learner" not in out
