"""benchmarks.checkpoint_reward: an AIRL checkpoint as the reward file the run would have saved."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from airl_wrappers import load_reward
from airl_wrappers.data import demos_path
from benchmarks.checkpoint_reward import main
from benchmarks.phases import Phase, train_phase


def test_checkpoint_gives_the_reward_the_run_saved(tmp_path: Path) -> None:
    trpo = {"n_steps": 256, "batch_size": 256}
    kinds = {"airl": tmp_path / "saved.airl", "gail": None}
    for kind, saved in kinds.items():
        airl = {"demonstrations": str(demos_path("Pendulum-v1")), "discriminator": kind}
        airl |= {"save_reward_path": str(saved)} if saved else {}
        phase = Phase("Pendulum-v1", 512, 1, trpo, normalize=False, airl=airl, progress=False)
        train_phase(tmp_path / kind, phase, seed=0)
    out = tmp_path / "from_checkpoint.airl"
    assert (
        main([str(tmp_path / "airl" / "airl-512.pt"), "--env", "Pendulum-v1", "--out", str(out)])
        == 0
    )
    saved, rebuilt = load_reward(kinds["airl"]), load_reward(out)
    obs = np.random.default_rng(0).uniform(-1, 1, (50, 3)).astype(np.float32)
    np.testing.assert_array_equal(rebuilt.g(obs), saved.g(obs))
    np.testing.assert_array_equal(rebuilt.h(obs), saved.h(obs))
    assert rebuilt.metadata["extra"]["averaged_rounds"] == 2  # the average, as the run saved
    # a run without the average: the last round's model, as that run saved
    airl = {"demonstrations": str(demos_path("Pendulum-v1")), "average_reward": False}
    airl |= {"save_reward_path": str(tmp_path / "last.airl")}
    phase = Phase("Pendulum-v1", 512, 1, trpo, normalize=False, airl=airl, progress=False)
    train_phase(tmp_path / "last", phase, seed=0)
    main([str(tmp_path / "last" / "airl-512.pt"), "--env", "Pendulum-v1", "--out", str(out)])
    rebuilt, saved = load_reward(out), load_reward(tmp_path / "last.airl")
    np.testing.assert_array_equal(rebuilt.g(obs), saved.g(obs))
    assert "averaged_rounds" not in rebuilt.metadata["extra"]
    with pytest.raises(SystemExit, match="gail run's: its discriminator is no reward"):
        main([str(tmp_path / "gail" / "airl-512.pt"), "--env", "Pendulum-v1", "--out", str(out)])
