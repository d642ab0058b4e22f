"""benchmarks.logit_probe: g, shaping and −log π of each class, and what separates them."""

from __future__ import annotations

import json
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
from sb3_contrib import TRPO

from airl_wrappers import Demonstrations, Episode
from benchmarks import logit_probe
from benchmarks.phases import load_finished
from tests.conftest import linear_pendulum_reward


@pytest.fixture
def saved_run(tmp_path: Path) -> tuple[Path, Path, Path]:
    """g = cos θ, an untrained TRPO (std 1), and an expert that stands upright at torque 2."""
    reward = linear_pendulum_reward(tmp_path / "reward.airl", [1.0, 0.0, 0.0])
    learner = tmp_path / "learner"
    learner.mkdir()
    TRPO("MlpPolicy", gym.make("Pendulum-v1"), seed=0).save(learner / "model.zip")
    upright = np.tile([1.0, 0.0, 0.0], (6, 1)).astype(np.float32)
    episode = Episode(upright, np.full((5, 1), 2.0, np.float32), np.zeros(5))
    demos = Demonstrations([episode, episode]).save(tmp_path / "demos.npz")
    return reward, learner, demos


def test_each_term_is_what_its_formula_gives_by_hand(saved_run: tuple[Path, Path, Path]) -> None:
    reward, learner, demos = saved_run
    policy = load_finished(learner, "Pendulum-v1")
    with torch.no_grad():  # the policy's Gaussian at the upright state, for the hand numbers
        dist = policy.model.policy.get_distribution(torch.tensor([[1.0, 0.0, 0.0]]))
    mu, std = float(dist.distribution.mean), float(dist.distribution.stddev)
    assert std == pytest.approx(1.0)  # SB3's initial log std is 0
    by_hand = 0.5 * math.log(2 * math.pi) + math.log(std) + (2.0 - mu) ** 2 / (2 * std**2)
    expert = Demonstrations.load(demos).transitions()
    learner_rows = logit_probe.sampled_transitions("Pendulum-v1", policy, 300, seed=3)
    row = logit_probe.decompose(reward, policy, expert, learner_rows)
    assert row["expert_g"] == pytest.approx(1.0, abs=1e-6)  # cos θ of upright states
    assert row["expert_neg_log_pi"] == pytest.approx(by_hand, rel=1e-5)
    assert row["learner_g"] == pytest.approx(learner_rows.obs[:, 0].mean(), abs=1e-5)
    assert 0.0 <= row["auc_f"] <= 1.0 and 0.0 <= row["auc_logit"] <= 1.0
    # a floor above every expert row's log π: each counts as exactly −floor nats
    floored = logit_probe.decompose(reward, policy, expert, learner_rows, floor=-(by_hand - 0.5))
    assert floored["expert_neg_log_pi"] == pytest.approx(by_hand - 0.5, rel=1e-6)
    assert floored["expert_g"] == row["expert_g"]


def test_the_learners_rows_are_unclipped_samples_and_consecutive_steps(
    saved_run: tuple[Path, Path, Path],
) -> None:
    _, learner, _ = saved_run
    rows = logit_probe.sampled_transitions(
        "Pendulum-v1", load_finished(learner, "Pendulum-v1"), 300, seed=3
    )
    assert len(rows) == 300 and (np.abs(rows.acts) > 2.0).any()  # std 1: some beyond ±2
    inside = np.arange(299) != 199  # Pendulum's 200-step limit resets between 199 and 200
    np.testing.assert_array_equal(rows.next_obs[:-1][inside], rows.obs[1:][inside])
    assert not rows.terminated.any()  # a time limit is not a termination


def test_main_prints_and_writes_the_row(
    saved_run: tuple[Path, Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    reward, learner, demos = saved_run
    out = tmp_path / "row.json"
    argv = [str(reward), "--learner", str(learner), "--env", "Pendulum-v1", "--demos", str(demos)]
    assert logit_probe.main([*argv, "--steps", "50", "--out", str(out)]) == 0
    written = json.loads(out.read_text())
    assert set(written) >= {"expert_neg_log_pi", "learner_neg_log_pi", "auc_f", "auc_logit"}
    assert "auc_logit" in capsys.readouterr().out
