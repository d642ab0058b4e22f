"""benchmarks.gait_probe: one episode's return, forward velocity and torso angle."""

from __future__ import annotations

from pathlib import Path

import pytest
from sb3_contrib import TRPO

from benchmarks.gait_probe import gait, main


def test_gait_of_a_saved_policy_matches_its_episode(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    TRPO("MlpPolicy", "HalfCheetah-v5", seed=0).save(tmp_path / "model.zip")
    first, again = gait(tmp_path), gait(tmp_path)
    assert first == again  # deterministic actions, a fixed reset seed
    # An untrained policy stays near where it started: upright, and about still.
    assert abs(first["angle"]) < 1.0 and abs(first["x_velocity"]) < 1.0
    assert abs(first["return"]) < 100  # mean actions near 0: little motion, little cost
    main([str(tmp_path)])
    assert f"return {first['return']:.1f}" in capsys.readouterr().out
