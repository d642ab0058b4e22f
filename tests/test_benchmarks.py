"""The benchmark entry points: arguments, resuming, and a tiny end-to-end run of each."""

from __future__ import annotations

import csv
import json
import math
import os
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from sb3_contrib import TRPO
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback

import airl_wrappers.data
import airl_wrappers.envs  # noqa: F401  (registers the maze)
from airl_wrappers import (
    AIRLCallback,
    Demonstrations,
    Episode,
    SpaceMismatchError,
    load_demonstrations,
    load_reward,
)
from airl_wrappers.data import demos_path, manifest
from airl_wrappers.envs import point_maze
from airl_wrappers.reward_file import save_reward_file
from airl_wrappers.reward_net import RewardNet, RewardNetConfig
from benchmarks import (
    absorbing_probe,
    defaults,
    imitation,
    maze_figure,
    reopt_probe,
    snapshot_probe,
    tables,
    terminating,
    terminating_ant,
    train_experts,
    transfer,
    wrapper_overhead,
)
from benchmarks.entropy_bonus import EntropyBonus
from benchmarks.grid import NO_AIRL, Grid, changed_defaults
from benchmarks.maze_metrics import arena, reward_metrics
from benchmarks.phases import Phase, read_curve, train_phase
from tests.conftest import StopPhase, capture_phases, linear_pendulum_reward

SUMMARY_KEYS = {"mean", "std", "normalized", "seeds", "steps"}


@pytest.mark.parametrize(
    ("main", "flags"),
    [(transfer.main, ["--transfer-steps", "--policy-reward"]), (imitation.main, ["--env"])],
)
def test_help(main: Any, flags: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["--help"])
    assert exit_info.value.code == 0
    text = capsys.readouterr().out
    assert all(flag in text for flag in [*flags, "--entropy-weight", "--seeds"])


@pytest.mark.parametrize(
    ("main", "argv"),
    [
        (transfer.main, ["--task", "maze"]),
        (transfer.main, ["--task", "pointmaze", "--seeds", "0"]),
        (transfer.main, ["--task", "pointmaze", "--g-hidden", "a,b"]),
        (transfer.main, ["--task", "pointmaze", "--methods", "gan_gcl"]),
        (transfer.main, ["--task", "pointmaze", "--demos", "no/such/demos.npz"]),
        (imitation.main, ["--env", "CartPole-v1"]),
        (imitation.main, ["--env", "Pendulum-v1", "--steps", "-5"]),
        (imitation.main, ["--env", "Pendulum-v1", "--policy-reward", "h"]),
    ],
)
def test_bad_arguments_exit_2(main: Any, argv: list[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2


def test_norm_reward_flag_refuses_a_learner_without_vecnormalize(
    capsys: pytest.CaptureFixture[str],
) -> None:
    with pytest.raises(SystemExit) as exit_info:
        reopt_probe.main(["r.airl", "--task", "pointmaze", "--norm-reward", "--workdir", "w"])
    assert exit_info.value.code == 2 and "do not VecNormalize" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("main", "argv", "env_id"),
    [
        (imitation.main, ["--env", "HalfCheetah-v5"], "HalfCheetah-v5"),
        (transfer.main, ["--task", "ant"], "airl_wrappers/Ant-v0"),
    ],
)
def test_missing_demos_name_the_command_that_makes_them(
    main: Any,
    argv: list[str],
    env_id: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    # An empty demos directory, whatever the experts being trained have shipped by now.
    monkeypatch.setattr(airl_wrappers.data, "DEMOS_DIR", tmp_path)
    monkeypatch.setattr(airl_wrappers.data, "MANIFEST", tmp_path / "manifest.json")
    with pytest.raises(SystemExit) as exit_info:
        main([*argv, "--workdir", str(tmp_path / "work")])
    assert exit_info.value.code == 2
    assert f"python -m benchmarks.train_experts --env {env_id}" in capsys.readouterr().err
    assert not (tmp_path / "work").exists()  # failed before any training


def test_ant_tasks_are_the_authors_ant_and_the_earlier_gymnasium_pair(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    ant, earlier = transfer.TASKS["ant"], transfer.TASKS["ant-gymnasium"]
    assert (ant.train_id, ant.test_id) == ("airl_wrappers/Ant-v0", "airl_wrappers/DisabledAnt-v0")
    pair = ("airl_wrappers/AntGymnasium-v0", "airl_wrappers/DisabledAntGymnasium-v0")
    assert (earlier.train_id, earlier.test_id) == pair
    assert replace(earlier, train_id=ant.train_id, test_id=ant.test_id) == ant  # only the ids
    # Settings are chosen on the validation ant, a third body: only the test env differs.
    validation = transfer.TASKS["ant-validation"]
    assert validation == replace(ant, test_id="airl_wrappers/ValidationAnt-v0")
    rear = transfer.TASKS["ant-validation-rear"]
    assert rear == replace(ant, test_id="airl_wrappers/ValidationAntRear-v0")
    # The earlier pair still runs on the demonstrations shipped for it.
    phases = capture_phases(monkeypatch, transfer)
    args = transfer.build_parser().parse_args(["--task", "ant-gymnasium"])
    task, settings = transfer.settings_of(args)
    assert settings["train_id"] == pair[0]
    with pytest.raises(StopPhase):
        transfer.make_methods(task, tmp_path, args)["airl_state_only"](0)
    assert phases[0].env_id == pair[0] and phases[0].airl is not None
    assert phases[0].airl["demonstrations"] == str(demos_path(pair[0]))


@pytest.mark.slow
def test_train_experts_takes_the_authors_ant(tmp_path: Path) -> None:
    argv = ["--env", "airl_wrappers/Ant-v0", "--steps", "512", "--episodes", "1", "--chunks", "1"]
    train_experts.main([*argv, "--workdir", str(tmp_path / "w"), "--out", str(tmp_path / "out")])
    demos = load_demonstrations(tmp_path / "out" / "airl_wrappers__Ant-v0.npz")
    env = gym.make("airl_wrappers/Ant-v0")
    demos.validate(env.observation_space, env.action_space)
    assert demos.n_transitions == 500 and env.observation_space.shape == (111,)
    # float32 observations keep 100 episodes of 111 numbers within the shipped-size budget.
    assert demos.episodes[0].obs.dtype == np.float32
    entry = json.loads((tmp_path / "out" / "manifest.json").read_text())["airl_wrappers/Ant-v0"]
    assert entry["obs_dtype"] == "float32" and entry["entropy_weight"] == 0.1
    assert entry["expert_algo"] == "trpo"


class Interrupted(Exception):
    pass


class Crash(BaseCallback):
    """Raise once training passes ``at`` steps: an interrupted run."""

    def __init__(self, at: int) -> None:
        super().__init__()
        self.at = at

    def _on_step(self) -> bool:
        if self.model.num_timesteps > self.at:
            raise Interrupted
        return True


def test_interrupted_phase_resumes_from_its_last_checkpoint(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    airl = {"demonstrations": str(demos_path("Pendulum-v1")), "seed": 0, "disc_updates": 2}
    trpo = {"n_steps": 256, "batch_size": 256, "n_critic_updates": 2}

    def phase(*callbacks: BaseCallback) -> Phase:
        return Phase("Pendulum-v1", 1024, 1, trpo, airl=airl, reward_out=tmp_path / "r.airl",
                     checkpoints=4, progress=False, callbacks=list(callbacks))  # fmt: skip

    with pytest.raises(Interrupted):
        train_phase(tmp_path / "run", phase(Crash(at=600)), seed=0)  # in the third rollout
    files = sorted(p.name for p in (tmp_path / "run").iterdir())
    assert files == ["airl-512.pt", "curve.csv", "model.zip"]
    assert not (tmp_path / "r.airl").exists()
    trained = train_phase(tmp_path / "run", phase(), seed=0)
    assert "from 512 steps" in capsys.readouterr().out
    assert trained.model.num_timesteps == 1024
    assert [row[0] for row in read_curve(tmp_path / "run" / "curve.csv")] == [256, 512, 768, 1024]
    assert (tmp_path / "run" / "airl-1024.pt").is_file()
    assert not (tmp_path / "run" / "airl-512.pt").exists()
    assert (tmp_path / "r.airl").is_file()
    mtime = (tmp_path / "run" / "model.zip").stat().st_mtime_ns
    train_phase(tmp_path / "run", phase(), seed=0)  # finished: loads, trains nothing
    assert (tmp_path / "run" / "model.zip").stat().st_mtime_ns == mtime


class RewardsSeen(BaseCallback):
    """Keeps the first rollout's buffered rewards, as the learner saw them."""

    def __init__(self) -> None:
        super().__init__()
        self.rewards: np.ndarray | None = None

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        if self.rewards is None:
            self.rewards = self.model.rollout_buffer.rewards.copy()


def test_norm_reward_scales_a_learned_reward_and_resumes_its_return_statistics(
    tmp_path: Path,
) -> None:
    # g = 10·cos θ: about 10 a step, far from the unit scale VecNormalize's rewards keep
    reward = linear_pendulum_reward(tmp_path / "g.airl", [10.0, 0.0, 0.0])
    trpo = {"n_steps": 256, "batch_size": 256, "n_critic_updates": 2}

    def phase(norm_reward: bool, *callbacks: BaseCallback) -> Phase:
        kwargs = {"normalize": True, "norm_reward": norm_reward, "reward": reward}
        return Phase("Pendulum-v1", 1024, 1, trpo, checkpoints=4, progress=False,
                     callbacks=list(callbacks), **kwargs)  # fmt: skip

    raw, scaled = RewardsSeen(), RewardsSeen()
    train_phase(tmp_path / "raw", phase(False, raw), seed=0)
    with pytest.raises(Interrupted):
        train_phase(tmp_path / "run", phase(True, scaled, Crash(at=600)), seed=0)
    assert raw.rewards is not None and scaled.rewards is not None
    assert np.abs(raw.rewards).mean() > 5  # the learned reward itself
    ratio = scaled.rewards / raw.rewards  # one positive scale per step: the running return std
    assert np.all(ratio > 0) and np.abs(scaled.rewards).mean() < 0.5 * np.abs(raw.rewards).mean()
    with np.load(tmp_path / "run" / "vecnorm-512.npz") as stats:
        saved_count = float(stats["ret_count"])
    assert saved_count > 500  # one return per step (and SB3's epsilon)
    trained = train_phase(tmp_path / "run", phase(True), seed=0)  # resumes at 512
    assert trained.vec_normalize is not None and trained.vec_normalize.norm_reward
    assert trained.vec_normalize.ret_rms.count > saved_count + 500  # continued, not restarted
    airl = {"demonstrations": str(demos_path("Pendulum-v1"))}
    for bad in (replace(phase(True), normalize=False), replace(phase(True), airl=airl)):
        with pytest.raises(ValueError, match="norm_reward needs normalize"):
            train_phase(tmp_path / "bad", bad, seed=0)
    assert not (tmp_path / "bad").exists()  # refused before anything is written


def test_sac_re_optimises_a_learned_reward_and_refuses_the_callback(tmp_path: Path) -> None:
    from stable_baselines3 import SAC

    env = gym.make("Pendulum-v1")
    net = RewardNet(RewardNetConfig(obs_dim=3, act_dim=1))
    reward = save_reward_file(tmp_path / "r.airl", net, env.observation_space, env.action_space)
    sac = {"learning_starts": 150, "buffer_size": 1000}
    phase = Phase("Pendulum-v1", 200, 1, sac, reward=reward, progress=False, algo="sac")
    trained = train_phase(tmp_path / "run", phase, seed=0)
    assert isinstance(trained.model, SAC) and trained.model.num_timesteps == 200
    assert trained.predict(np.zeros((1, 3), np.float32))[0].shape == (1, 1)
    airl = {"demonstrations": str(demos_path("Pendulum-v1"))}
    with pytest.raises(ValueError, match="on-policy learners only, not sac"):
        train_phase(tmp_path / "run2", replace(phase, airl=airl, reward=None), seed=0)


def test_learned_return_sums_the_reward_files_g_over_each_pre_step_state(tmp_path: Path) -> None:
    from benchmarks.phases import learned_return

    class Still:
        def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, None]:
            return np.zeros(1, np.float32), None

    reward = linear_pendulum_reward(tmp_path / "r.airl", [1.0, 0.0, 0.0])  # g = cos θ
    env, sums = gym.make("Pendulum-v1"), []
    for i in range(2):  # true_return's starts for seed 3, through the env's own θ
        env.reset(seed=10_000 + 1000 * 3 + i)
        total = 0.0
        for _ in range(200):
            total += float(np.cos(env.unwrapped.state[0]))
            env.step(np.zeros(1, np.float32))
        sums.append(total)
    mean, std = learned_return(Still(), "Pendulum-v1", reward, episodes=2, seed=3)
    np.testing.assert_allclose([mean, std], [np.mean(sums), np.std(sums)], rtol=1e-4)


def test_walk_episodes_keeps_each_pre_step_observation_and_stops_at_a_termination() -> None:
    from benchmarks.phases import walk_episodes

    class Push:
        def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[int, None]:
            return 1, None  # CartPole falls right within a few dozen steps

    walked = walk_episodes(Push(), gym.make("CartPole-v1"), 2, first_seed=7)
    env = gym.make("CartPole-v1")
    for i, (obs, rewards) in enumerate(walked):
        first, _ = env.reset(seed=7 + i)
        np.testing.assert_array_equal(obs[0], first)
        length = 0
        while not env.step(1)[2]:
            length += 1
        assert len(obs) == len(rewards) == length + 1 < 500  # the terminating step is a row
        np.testing.assert_array_equal(rewards, 1.0)


@pytest.mark.slow
def test_defaults_score_the_learner_the_learned_reward_ranks_first(tmp_path: Path) -> None:
    argv = ["--steps", "2048", "--reopt-learners", "2", "--eval-episodes", "2", "--no-progress"]
    argv += ["--seeds", "1", "--out", str(tmp_path / "out"), "--workdir", str(tmp_path / "work")]
    assert defaults.main(argv) == 0
    record = json.loads((tmp_path / "work" / "results.json").read_text())["airl/seed0"]
    tried = record["reopt_learners"]
    assert [t["seed"] for t in tried] == [1, 1001]  # the first is the one-learner run's
    assert (tmp_path / "work" / "airl" / "seed0" / "reopt1" / "model.zip").is_file()
    best = max(tried, key=lambda t: t["learned_return"])
    assert record["reopt_return"] == best["return"] and len({t["return"] for t in tried}) == 2
    settings = json.loads((tmp_path / "work" / "settings.json").read_text())
    assert settings["reopt_learners"] == 2


@pytest.mark.slow
def test_defaults_re_optimise_a_snapshot_with_sac_when_asked(tmp_path: Path, capsys: Any) -> None:
    argv = ["--steps", "2048", "--snapshot-every", "1", "--reopt-round", "1"]
    argv += ["--reopt-algo", "sac", "--reopt-steps", "120", "--eval-episodes", "1"]
    argv += ["--no-progress", "--seeds", "1", "--out", str(tmp_path / "out")]
    assert defaults.main([*argv, "--workdir", str(tmp_path / "work")]) == 0
    root = tmp_path / "work" / "airl" / "seed0"
    assert (root / "reward-round00001.airl").is_file()  # the snapshot the flags name
    from stable_baselines3 import SAC

    model = SAC.load(root / "reopt" / "model.zip", device="cpu")
    assert model.num_timesteps == 120
    settings = json.loads((tmp_path / "work" / "settings.json").read_text())
    assert settings["reopt_round"] == 1 and settings["reopt_algo"] == "sac"
    assert settings["reopt_steps"] == 120
    with pytest.raises(SystemExit) as exit_info:  # a round no snapshot is saved at
        defaults.main(["--snapshot-every", "2", "--reopt-round", "3"])
    assert exit_info.value.code == 2
    assert "--snapshot-every that divides it" in capsys.readouterr().err


def test_reopt_average_re_optimises_the_mean_of_every_snapshot(tmp_path: Path, capsys: Any) -> None:
    import argparse

    from airl_wrappers import snapshot_path
    from benchmarks.common import (
        add_reopt_round,
        average_of_snapshots,
        check_reopt_round,
        reopt_reward,
    )

    parser = argparse.ArgumentParser()
    parser.add_argument("--snapshot-every", type=int)
    add_reopt_round(parser)
    args = parser.parse_args(["--snapshot-every", "1", "--reopt-average"])
    check_reopt_round(parser, args)
    reward = tmp_path / "reward.airl"  # the final reward (not a snapshot) of a 2-round run
    linear_pendulum_reward(reward, [9.0, 9.0, 9.0], extra={"rounds": 2})
    linear_pendulum_reward(snapshot_path(reward, 2), [0.0, 4.0, 2.0])
    linear_pendulum_reward(snapshot_path(reward, 1), [2.0, 0.0, 0.0])
    path = reopt_reward(args, reward)
    assert path == tmp_path / "reward-average.airl"
    mean = load_reward(path)
    assert mean.metadata["extra"]["averaged_from"] == [
        "reward-round00001.airl",
        "reward-round00002.airl",
    ]
    # g = (1, 2, 1) · s
    np.testing.assert_allclose(mean.g(np.array([1.0, 1.0, 3.0], np.float32)), 6.0, rtol=1e-6)
    # Stale files of another run in a reused folder are refused, not averaged:
    linear_pendulum_reward(reward, [9.0, 9.0, 9.0], extra={"rounds": 2})
    linear_pendulum_reward(snapshot_path(reward, 3), [0.0, 0.0, 0.0])  # a longer run's
    with pytest.raises(SystemExit, match=r"extra rounds \[3\], lacks rounds \[\]"):
        reopt_reward(args, reward)
    linear_pendulum_reward(reward, [9.0, 9.0, 9.0], extra={"rounds": 3})
    snapshot_path(reward, 3).unlink()  # ... a snapshot the run should have written
    with pytest.raises(SystemExit, match=r"lacks rounds \[3\]"):
        reopt_reward(args, reward)
    for r in (2, 4, 6, 8):  # ... a run that saved every 2nd round, under one saving every 4th
        linear_pendulum_reward(snapshot_path(reward, r), [0.0, 0.0, 0.0])
    snapshot_path(reward, 1).unlink()
    linear_pendulum_reward(reward, [9.0, 9.0, 9.0], extra={"rounds": 8})
    with pytest.raises(
        SystemExit, match=r"one snapshot every 4 rounds up to round 8 .* extra rounds \[2, 6\]"
    ):
        average_of_snapshots(reward, 4)
    linear_pendulum_reward(
        tmp_path / "reward-round0004.airl", [0.0, 0.0, 0.0]
    )  # one round, 2 names
    (tmp_path / "reward-roundup.airl").write_text("not a snapshot: ignored")
    for r in (2, 6):
        snapshot_path(reward, r).unlink()
    with pytest.raises(SystemExit, match=r"has rounds \[4\] under two names"):
        average_of_snapshots(reward, 4)
    (tmp_path / "reward-round0004.airl").unlink()
    assert load_reward(average_of_snapshots(reward, 4)).metadata["extra"]["averaged_from"] == [
        "reward-round00004.airl",
        "reward-round00008.airl",
    ]
    linear_pendulum_reward(reward, [9.0, 9.0, 9.0])  # a hand-made file: no rounds recorded
    with pytest.raises(SystemExit, match="does not record how many rounds"):
        average_of_snapshots(reward, 4)
    for argv, error in [
        (["--reopt-average"], "--reopt-average needs --snapshot-every"),
        (["--snapshot-every", "1", "--reopt-round", "1", "--reopt-average"], "not allowed with"),
    ]:
        with pytest.raises(SystemExit) as exit_info:
            defaults.main(argv)
        assert exit_info.value.code == 2
        assert error in capsys.readouterr().err


def check_outputs(out: Path, name: str, methods: set[str]) -> dict[str, Any]:
    summary = json.loads((out / f"{name}.json").read_text())
    assert set(summary) == methods
    for row in summary.values():
        assert set(row) >= SUMMARY_KEYS
        assert all(math.isfinite(row[key]) for key in ("mean", "std", "normalized"))
    assert (out / f"{name}_settings.json").is_file()
    assert (out / f"{name}_curves.csv").read_text().startswith("method,seed,phase,steps")
    assert (out / f"{name}_curves.png").stat().st_size > 1000
    return summary


def check_normalised_against(summary: dict[str, Any], low: str, high: str) -> None:
    """Every row's score is (R − R_low) / (R_high − R_low), from the rows' own means."""
    span = summary[high]["mean"] - summary[low]["mean"]
    for row in summary.values():
        expected = (row["mean"] - summary[low]["mean"]) / span
        assert row["normalized"] == pytest.approx(expected)


def run_twice(main: Any, argv: list[str], tmp_path: Path, capsys: Any) -> tuple[str, str]:
    """Run ``main`` twice into tmp_path; return both outputs (stdout + stderr)."""
    argv = [*argv, "--seeds", "1", "--eval-episodes", "2", "--no-progress"]
    argv += ["--out", str(tmp_path / "out"), "--workdir", str(tmp_path / "work")]
    outputs = []
    for _ in range(2):
        assert main(argv) == 0
        captured = capsys.readouterr()
        outputs.append(captured.out + captured.err)
    return outputs[0], outputs[1]


@pytest.mark.slow
def test_transfer_pointmaze_smoke_and_rerun(tmp_path: Path, capsys: Any) -> None:
    argv = ["--task", "pointmaze", "--steps", "2048", "--transfer-steps", "2048"]
    first, second = run_twice(transfer.main, [*argv, "--snapshot-every", "1"], tmp_path, capsys)
    methods = set(transfer.METHODS)
    summary = check_outputs(tmp_path / "out", "transfer_pointmaze", methods)
    check_normalised_against(summary, "random", "oracle")
    assert summary["airl_state_only"]["steps"] == 4096
    # the reported r is the one computed from the saved reward file, over the same arena
    reward_file = tmp_path / "work" / "airl_state_only" / "seed0" / "reward.airl"
    metrics = reward_metrics(reward_file, ["train", "test"])
    (r,) = summary["airl_state_only"]["true_reward_correlation"]
    assert r == pytest.approx(metrics["pearson"], abs=1e-4)
    assert summary["airl_state_only"]["reward_metrics"][0]["epic"] == pytest.approx(metrics["epic"])
    assert "skipping" not in first
    assert all(f"skipping {m}/seed0: finished" in second for m in methods)
    assert (tmp_path / "work" / "airl_state_only" / "seed0" / "reward.airl").is_file()
    # 2048 steps are one round of 4 x 512: its snapshot, for the AIRL methods, not GAIL's
    for method, saved in (("airl_state_action", True), ("gail", False)):
        snapshot = tmp_path / "work" / method / "seed0" / "reward-round00001.airl"
        assert snapshot.is_file() == saved
    assert (tmp_path / "out" / "transfer_pointmaze_reward.png").read_bytes().startswith(b"\x89PNG")
    rerun = json.loads((tmp_path / "out" / "transfer_pointmaze.json").read_text())
    assert rerun == summary


def test_transfer_algo_ppo_drops_trpo_settings_and_keeps_the_trpo_hash() -> None:
    parser = transfer.build_parser()
    trpo_task, trpo_settings = transfer.settings_of(parser.parse_args(["--task", "ant"]))
    ppo_task, ppo_settings = transfer.settings_of(
        parser.parse_args(["--task", "ant", "--algo", "ppo"])
    )
    assert "algo" not in trpo_settings and ppo_settings["algo"] == "ppo"
    assert {"n_critic_updates", "target_kl"} & set(trpo_task.trpo) == {"n_critic_updates"}
    assert not set(ppo_task.trpo) & transfer.TRPO_ONLY
    kept = {k: v for k, v in trpo_task.trpo.items() if k not in transfer.TRPO_ONLY}
    assert ppo_task.trpo == kept and ppo_task.trpo["n_steps"] == 10_000
    # SB3's PPO accepts every setting that is left
    PPO("MlpPolicy", "Pendulum-v1", device="cpu", **(ppo_task.trpo | {"n_steps": 1000}))


def test_transfer_algo_ppo_trains_the_oracle_with_ppo(tmp_path: Path, capsys: Any) -> None:
    argv = ["--task", "pointmaze", "--transfer-steps", "2048", "--methods", "oracle"]
    run_twice(transfer.main, [*argv, "--algo", "ppo"], tmp_path, capsys)
    model = PPO.load(tmp_path / "work" / "oracle" / "seed0" / "rl" / "model.zip", device="cpu")
    assert model.n_epochs == 10 and model.num_timesteps == 2048
    assert (tmp_path / "out" / "transfer_pointmaze_ppo.json").is_file()
    assert not (tmp_path / "out" / "transfer_pointmaze.json").exists()


@pytest.mark.slow
def test_imitation_pendulum_smoke_and_rerun(tmp_path: Path, capsys: Any) -> None:
    argv = ["--env", "Pendulum-v1", "--steps", "2000"]
    first, second = run_twice(imitation.main, argv, tmp_path, capsys)
    methods = {*imitation.METHODS, "expert", "random"}
    summary = check_outputs(tmp_path / "out", "imitation_Pendulum-v1", methods)
    check_normalised_against(summary, "random", "expert")
    assert summary["expert"]["mean"] == pytest.approx(manifest()["Pendulum-v1"]["demo_return_mean"])
    assert summary["gail"]["steps"] == 2000 and summary["gail"]["seeds"] == 1
    assert "skipping" not in first
    assert all(f"skipping {m}/seed0: finished" in second for m in imitation.METHODS)
    # Each AIRL run keeps its final reward for probes; GAIL learns none.
    rewards = {
        m for m in imitation.METHODS if (tmp_path / "work" / m / "seed0" / "reward.airl").is_file()
    }
    assert rewards == {"airl_state_only", "airl_state_action"}


def test_grid_shares_pairs_between_processes_and_merges_their_results(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    ran: list[str] = []

    def method(name: str) -> Any:
        def run(seed: int) -> dict[str, Any]:
            ran.append(f"{name}/seed{seed}")
            return {"return": float(seed), "steps": 1}

        return run

    methods = {"a": method("a"), "b": method("b")}
    ours, theirs = Grid(tmp_path, "g", {"x": 1}), Grid(tmp_path, "g", {"x": 1})
    # Another live process (our parent) holds b/seed1: we skip it and report nothing yet.
    (tmp_path / "b" / "seed1").mkdir(parents=True)
    (tmp_path / "b" / "seed1" / "claim.pid").write_text(str(os.getppid()))
    assert ours.run(methods, 2) is None
    assert ran == ["a/seed0", "b/seed0", "a/seed1"]
    # The other process finishes it; its write keeps ours, and the grid is complete.
    theirs.record("b/seed1", {"return": 7.0, "steps": 1})
    assert set(json.loads((tmp_path / "results.json").read_text())) == {
        "a/seed0",
        "b/seed0",
        "a/seed1",
        "b/seed1",
    }
    records = ours.run(methods, 2)
    assert records is not None and [r["return"] for r in records["b"]] == [0.0, 7.0]
    assert len(ran) == 3  # nothing reran
    # Every record says which code made it; one made by other code is flagged when skipped.
    assert {r["code"] for r in ours.results.values()} == {ours.code}
    assert ours.code and ours.code != "unrecorded"
    ours.code = "0123abc"
    capsys.readouterr()
    assert ours.run(methods, 2) is not None
    assert capsys.readouterr().out.count("was run by code") == 4
    # A claim left by a dead process is stale: the pair is taken over.
    (tmp_path / "a" / "seed2").mkdir(parents=True)
    (tmp_path / "a" / "seed2" / "claim.pid").write_text("999999999")
    assert ours.run({"a": methods["a"]}, 3) is not None and ran[-1] == "a/seed2"


def test_grid_names_the_package_defaults_a_skipped_run_was_made_at(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from benchmarks.common import package_defaults

    grid = Grid(tmp_path, "g", {"entropy_weight": 1.0}, method_options={"plain": NO_AIRL})
    # The defaults a run takes: not the options its settings fix; tuples as JSON lists.
    expected = {k: v for k, v in package_defaults().items() if k != "entropy_weight"}
    assert grid.defaults == json.loads(json.dumps(expected)) and "entropy_weight" not in expected
    assert isinstance(grid.defaults["g_hidden"], list)
    methods = {"a": lambda seed: {"return": 1.0, "steps": 1}}
    assert grid.run(methods | {"plain": lambda seed: {"return": 0.0, "steps": 1}}, 1)
    stored = json.loads((tmp_path / "results.json").read_text())
    assert stored["a/seed0"]["defaults"] == grid.defaults
    assert "defaults" not in stored["plain/seed0"]
    capsys.readouterr()
    # The same defaults, read back from disk: skipped quietly.
    assert Grid(tmp_path, "g", {"entropy_weight": 1.0}).run(methods, 1) is not None
    assert "STALE" not in capsys.readouterr().out
    # A default changed since: skipped, and named as stale with what to delete.
    later = Grid(tmp_path, "g", {"entropy_weight": 1.0})
    later.defaults = later.defaults | {"absorbing_log_pi": "zero"}
    assert later.run(methods, 1) is not None
    out = capsys.readouterr().out
    assert "STALE: a/seed0" in out and "absorbing_log_pi: 'auto' -> 'zero'" in out
    assert f"delete {tmp_path / 'a/seed0'} and its entry in {tmp_path / 'results.json'}" in out
    # A method that sets an option itself (a state-action run's state_only) does not take it.
    own = Grid(tmp_path / "own", "g", {}, method_options={"sa": ("state_only",)})
    assert own.run({"sa": methods["a"], "a": methods["a"]}, 1) is not None
    stored = json.loads((tmp_path / "own" / "results.json").read_text())
    assert "state_only" not in stored["sa/seed0"]["defaults"]
    assert stored["a/seed0"]["defaults"]["state_only"] is True
    assert stored["sa/seed0"]["defaults"] == own.taken_by("sa") != own.defaults
    # An option the method sets is never stale for it, even if an old record kept it.
    stored["sa/seed0"]["defaults"]["state_only"] = True
    (tmp_path / "own" / "results.json").write_text(json.dumps(stored))
    later_own = Grid(tmp_path / "own", "g", {}, method_options={"sa": ("state_only",)})
    later_own.defaults = later_own.defaults | {"state_only": False}
    capsys.readouterr()
    assert later_own.run({"sa": methods["a"], "a": methods["a"]}, 1) is not None
    out = capsys.readouterr().out
    assert "STALE: a/seed0" in out and "STALE: sa/seed0" not in out
    # A run recorded before defaults were kept, or added by hand to regrid, has none.
    assert changed_defaults(None, grid.defaults) == ""
    assert changed_defaults({"a": 1, "b": [32]}, {"b": [64], "c": 2}) == "b: [32] -> [64]"
    # a run recorded before average_reward existed saved the last round's reward
    assert changed_defaults({"b": 1}, {"b": 1, "average_reward": True}) == (
        "average_reward: False -> True"
    )
    assert changed_defaults({"b": 1}, {"b": 1, "average_reward": False}) == ""


def test_maze_figure_draws_a_state_only_reward_and_refuses_others(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    env = gym.make("airl_wrappers/PointMazeTrain-v0")
    drawn: list[Any] = []
    monkeypatch.setattr(maze_figure, "save_figure", lambda fig, out: drawn.append(fig) or out)
    for state_only in (True, False):
        net = RewardNet(RewardNetConfig(2, 2, state_only, 0.99, (8,), (8,)))
        path = save_reward_file(
            tmp_path / f"{state_only}.airl", net, env.observation_space, env.action_space
        )
        out = tmp_path / f"{state_only}.png"
        if state_only:
            assert maze_figure.main([str(path), "--out", str(out)]) == 0
            (fig,) = drawn
            # each panel shows g over the arena, with its own maze's barrier segments
            image = fig.axes[0].images[0]
            g = load_reward(path).g(arena(120)).reshape(120, 120)
            np.testing.assert_allclose(np.asarray(image.get_array()), g, rtol=1e-5)
            for ax, variant in zip(fig.axes[:2], ("train", "test"), strict=True):
                spans = [(p.get_x(), p.get_x() + p.get_width()) for p in ax.patches]
                want = point_maze.BARRIER_SPANS[variant]
                np.testing.assert_allclose(spans, want)
        else:
            with pytest.raises(SystemExit, match="state-only"):
                maze_figure.plot_maze_reward(path, out)


def test_true_reward_correlation_is_pearson_r_of_g_and_minus_distance(tmp_path: Path) -> None:
    env = gym.make("airl_wrappers/PointMazeTrain-v0")
    # Linear g on raw (x, y): g = a * y + b. Pearson r ignores a > 0 and b, and flips with a < 0.
    r = {}
    for a, b in ((1.0, 0.0), (3.0, 1.0), (-1.0, 0.0)):
        net = RewardNet(RewardNetConfig(2, 2, True, 0.99, (), (8,)))
        with torch.no_grad():
            net.g_net[0].weight.copy_(torch.tensor([[0.0, a]]))
            net.g_net[0].bias.fill_(b)
        path = save_reward_file(
            tmp_path / f"{a}.airl", net, env.observation_space, env.action_space
        )
        r[a, b] = maze_figure.true_reward_correlation(path, resolution=5)
    # By hand: the 5 x 5 grid of the arena, and r of y with -||p - goal||.
    axis = np.linspace(-0.1, 0.6, 5)
    x, y = (v.ravel() for v in np.meshgrid(axis, axis))
    expected = np.corrcoef(y, -np.hypot(x - 0.3, y - 0.5))[0, 1]
    assert 0.5 < expected < 1  # closer to the goal's row is better, mostly
    assert r[1.0, 0.0] == pytest.approx(expected, abs=1e-6)
    assert r[3.0, 1.0] == pytest.approx(expected, abs=1e-6)
    assert r[-1.0, 0.0] == pytest.approx(-expected, abs=1e-6)


def test_tables_put_our_summary_beside_the_papers_numbers(tmp_path: Path) -> None:
    row = {"mean": -200.0, "std": 10.0, "normalized": 0.9, "seeds": 3, "steps": 1}
    (tmp_path / "imitation_Pendulum-v1.json").write_text(json.dumps({"gail": row}))
    text = tables.render(tmp_path)
    table_1, table_2 = (
        [cell.strip() for cell in line.strip("|").split("|")]
        for line in text.splitlines()
        if line.startswith("| GAIL")
    )
    # Table 2: ours, then the paper's -226.0 normalised by its own expert and random rows.
    assert table_2[1:3] == ["-200.00 ± 10.00 (0.90)", "-226.00 (0.90)"]
    assert table_2[3] == "—" and table_1[1:3] == ["—", "-29.90"]  # no Ant, no maze summary
    old, new = (dict(row, mean=mean) for mean in (-30.0, -27.0))
    (tmp_path / "transfer_pointmaze.json").write_text(json.dumps({"gail": old}))
    text = tables.render(tmp_path)
    assert "| GAIL, policy transfer | -30.00 ± 10.00" in text  # the first grid, said so
    assert "(the first grid; `maze_defaults/transfer_pointmaze.json` not written yet)" in text
    (tmp_path / "maze_defaults").mkdir()
    (tmp_path / "maze_defaults" / "transfer_pointmaze.json").write_text(json.dumps({"gail": new}))
    text = tables.render(tmp_path)
    assert "| GAIL, policy transfer | -27.00 ± 10.00" in text  # the current run
    # Each table names the file every column came from, or that it has none yet.
    maze_row = "its airl_state_only row from `session33/maze_average/transfer_pointmaze.json`"
    assert f"pointmaze: `maze_defaults/transfer_pointmaze.json`, {maze_row} (not" in text
    assert "; ant: none yet." in text
    assert "Pendulum-v1: `imitation_Pendulum-v1.json`; Ant-v5: none yet" in text
    # A row from a grid of its own replaces the column's, and says where it came from.
    ant_current = tables.CURRENT["transfer_ant"]
    (tmp_path / ant_current).parent.mkdir(parents=True)
    ant = {"oracle": dict(row, mean=400.0), "gail": dict(row, mean=-9.0)}
    (tmp_path / f"{ant_current}.json").write_text(json.dumps(ant))
    text = tables.render(tmp_path)
    assert "| GAIL, policy transfer | -27.00 ± 10.00 (0.90) | -29.90 | — | -58.80 |" in text
    assert "its gail row from `session29/transfer_ant.json` (not written yet)" in text
    (tmp_path / "session29").mkdir()
    (tmp_path / "session29" / "transfer_ant.json").write_text(json.dumps({"gail": old}))
    text = tables.render(tmp_path)
    assert "| GAIL, policy transfer | -27.00 ± 10.00 (0.90) | -29.90 | -30.00 ± 10.00" in text
    assert "| TRPO, true reward | — | -8.45 | 400.00 ± 10.00" in text
    assert f"ant: `{ant_current}.json`, its gail row from `session29/" in text
    # A row under a name of its own takes another grid's method and replaces no row.
    shaped = tmp_path / "session38" / "ant_shaped"
    shaped.mkdir(parents=True)
    (shaped / "transfer_ant.json").write_text(json.dumps({"airl_state_only": new}))
    text = tables.render(tmp_path)
    assert "| AIRL, state-only, re-optimised on f | — | — | -27.00 ± 10.00 (0.90) | — |" in text
    assert "its airl_state_only_f row from `session38/ant_shaped/transfer_ant.json`, its" in text
    entropy = "its airl_state_only_entropy row from `session42/ant_entropy/transfer_ant.json`"
    lag = "its airl_state_only_lag row from `session43/ant_lag/transfer_ant.json`"
    assert f"{entropy} (not written yet), {lag} (not written yet)." in text
    assert "| AIRL, state-only | — | -8.82 | — | 130.30 |" in text  # step 10's row not written
    # --first: the first grids' top-level summaries, whatever CURRENT names.
    first = tables.render(tmp_path, current=False)
    assert "| GAIL, policy transfer | -30.00 ± 10.00" in first
    assert "pointmaze: `transfer_pointmaze.json`" in first
    assert tables.main(["--results", str(tmp_path), "--first"]) == 0


def test_train_experts_other_algo_and_sampled_demos_reproduce(tmp_path: Path) -> None:
    argv = ["--env", "Pendulum-v1", "--algo", "trpo", "--stochastic", "--steps", "256"]
    argv += ["--episodes", "2", "--chunks", "1", "--workdir", str(tmp_path / "w")]
    argv += ["--out", str(tmp_path / "out")]
    demos = tmp_path / "out" / "Pendulum-v1.npz"
    train_experts.main(argv)
    first = demos.read_bytes()
    train_experts.main(argv)  # resumes the finished expert and records again
    assert demos.read_bytes() == first
    entry = json.loads((tmp_path / "out" / "manifest.json").read_text())["Pendulum-v1"]
    assert entry["expert_algo"] == "trpo" and entry["stochastic_actions"] is True
    assert entry["command"].endswith("--algo trpo --stochastic")
    assert load_demonstrations(demos).metadata["deterministic"] is False


def test_train_experts_ship_expert_writes_the_actor_and_the_return_the_cache_reproduces(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "data" / "demos"
    argv = ["--env", "Pendulum-v1", "--algo", "trpo", "--steps", "256", "--episodes", "2"]
    argv += ["--chunks", "1"]
    argv += ["--ship-expert", "--workdir", str(tmp_path / "w"), "--out", str(out)]
    out.mkdir(parents=True)
    (out / "Pendulum-v1.npz").write_bytes(b"an older shipped set")
    train_experts.main(argv)
    entry = json.loads((out / "manifest.json").read_text())["Pendulum-v1"]
    assert "file" not in entry and entry["expert_file"] == "Pendulum-v1.npz"
    assert entry["stochastic_actions"] is True and entry["command"].endswith("--ship-expert")
    assert not (out / "Pendulum-v1.npz").exists()  # no set shipped to shadow the expert
    # the package's cache, pointed at these files, regenerates the recorded set
    from airl_wrappers.data import cache

    monkeypatch.setattr(cache, "EXPERTS_DIR", tmp_path / "data" / "experts")
    monkeypatch.setenv("AIRL_WRAPPERS_CACHE", str(tmp_path / "cache"))
    returns = Demonstrations.load(cache.generated_demos("Pendulum-v1", entry)).returns()
    assert returns.mean() == entry["demo_return_mean"] and len(returns) == 2


def test_train_experts_writes_a_sampled_set_beside_the_default_under_its_own_key(
    tmp_path: Path,
) -> None:
    out = tmp_path / "demos"
    argv = ["--env", "Pendulum-v1:sampled", "--steps", "256", "--episodes", "2", "--chunks", "1"]
    train_experts.main([*argv, "--stochastic", "--workdir", str(tmp_path / "w"), "--out", str(out)])
    entry = json.loads((out / "manifest.json").read_text())["Pendulum-v1:sampled"]
    assert entry["file"] == "Pendulum-v1.sampled.npz" and entry["stochastic_actions"] is True
    demos = Demonstrations.load(out / entry["file"])
    assert demos.metadata["env_id"] == "Pendulum-v1" and len(demos) == 2  # the env, not the key
    assert [p.name for p in (tmp_path / "w").glob("*.zip")] == ["Pendulum-v1_sampled-seed0.zip"]
    assert train_experts.EXPERTS["Pendulum-v1:sampled"].algo == "sac"


def test_manifest_table_says_how_each_set_was_made_and_shipped(tmp_path: Path) -> None:
    common = {"expert_steps": 1000, "episodes": 3, "demo_return_std": 1.0}
    common |= {"demo_return_mean": 5.0, "random_return_mean": -1.0, "random_return_std": 0.5}
    entries = {
        "A-v0": common | {"expert_algo": "trpo", "entropy_weight": 0.1, "expert_file": "a.npz"},
        "A-v0:sampled": common | {"expert_algo": "sac", "stochastic_actions": True},
        "B-v0": common | {"expert_algo": "ppo", "expert_hyperparams": {"ent_coef": 0.0004}},
    }
    (tmp_path / "manifest.json").write_text(json.dumps(entries))
    rows = train_experts.manifest_table(tmp_path / "manifest.json").splitlines()[2:]
    assert rows[0].startswith("| A-v0 | TRPO | α 0.1 | 1,000 | deterministic | actor | 3 | 5.0")
    assert rows[1].startswith("| A-v0:sampled | SAC | SAC's | 1,000 | sampled | set |")
    assert rows[2].startswith("| B-v0 | PPO | ent_coef 0.0004 |") and rows[2].endswith(
        "-1.0 ± 0.5 |"
    )


def test_reopt_probe_shaped_flag_pays_f_and_is_off_by_default(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    phases = capture_phases(monkeypatch, reopt_probe)  # stops before any env checks the reward
    env = gym.make("airl_wrappers/PointMazeValidation-v0")
    net = RewardNet(RewardNetConfig(2, 2, state_only=True))
    reward = save_reward_file(tmp_path / "r.airl", net, env.observation_space, env.action_space)
    argv = [str(reward), "--task", "ant-validation-rear", "--workdir", str(tmp_path / "w")]
    for extra in ([], ["--shaped"]):
        with pytest.raises(StopPhase):
            reopt_probe.main([*argv, *extra])
    assert [p.shaped for p in phases] == [False, True]
    assert {p.env_id for p in phases} == {"airl_wrappers/ValidationAntRear-v0"}
    assert all(p.reward == reward for p in phases)


def test_reopt_probe_entropy_weight_adds_the_bonus_and_is_off_by_default(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    phases = capture_phases(monkeypatch, reopt_probe)
    env = gym.make("airl_wrappers/PointMazeValidation-v0")
    net = RewardNet(RewardNetConfig(2, 2, state_only=True))
    reward = save_reward_file(tmp_path / "r.airl", net, env.observation_space, env.action_space)
    argv = [str(reward), "--task", "ant-validation-rear", "--workdir", str(tmp_path / "w")]
    for extra in ([], ["--entropy-weight", "0.1"]):
        with pytest.raises(StopPhase):
            reopt_probe.main([*argv, *extra])
    assert phases[0].callbacks == []
    (bonus,) = phases[1].callbacks
    assert isinstance(bonus, EntropyBonus) and bonus.alpha == 0.1


def test_validation_maze_and_weight_decay_reach_the_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    phases = capture_phases(monkeypatch, transfer, imitation)
    argv = ["--task", "pointmaze-validation", "--disc-weight-decay", "0.01"]
    args = transfer.build_parser().parse_args(argv)
    task, settings = transfer.settings_of(args)
    assert task.test_id == "airl_wrappers/PointMazeValidation-v0"
    assert task.train_id == transfer.TASKS["pointmaze"].train_id
    assert settings["disc_weight_decay"] == 0.01
    # Not given, it is not in the settings: the grids finished without it keep their hash.
    _, plain = transfer.settings_of(transfer.build_parser().parse_args(["--task", "pointmaze"]))
    assert "disc_weight_decay" not in plain
    with pytest.raises(StopPhase):
        transfer.make_methods(task, tmp_path, args)["airl_state_only"](0)
    argv = ["--env", "Pendulum-v1", "--methods", "gail", "--disc-weight-decay", "0.02"]
    with pytest.raises(StopPhase):
        imitation.main([*argv, "--workdir", str(tmp_path / "im"), "--no-progress"])
    assert [p.airl["disc_weight_decay"] for p in phases if p.airl] == [0.01, 0.02]
    assert phases[0].env_id == task.train_id


def test_imitation_sampled_demos_train_on_that_set_in_their_own_grid(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    phases = capture_phases(monkeypatch, imitation)
    argv = ["--env", "Pendulum-v1", "--methods", "gail", "--no-progress"]
    for extra in ([], ["--sampled-demos"]):
        with pytest.raises(StopPhase):
            imitation.main([*argv, *extra, "--workdir", str(tmp_path / f"im{len(extra)}")])
    default, sampled = (p.airl["demonstrations"] for p in phases if p.airl)
    assert (default, sampled) == (
        str(demos_path("Pendulum-v1")),
        str(demos_path("Pendulum-v1", True)),
    )
    stored = [json.loads((tmp_path / f"im{i}" / "settings.json").read_text()) for i in (0, 1)]
    assert [s["demonstrations"]["key"] for s in stored] == ["Pendulum-v1", "Pendulum-v1:sampled"]
    want = manifest()["Pendulum-v1:sampled"]["demo_return_mean"]
    assert stored[1]["demonstrations"]["return"] == want  # the grid is of this set
    # --demos-set NAME takes the manifest key ENV:NAME: here the same set, the same grid.
    with pytest.raises(StopPhase):
        imitation.main([*argv, "--demos-set", "sampled", "--workdir", str(tmp_path / "im1")])
    assert phases[-1].airl is not None and phases[-1].airl["demonstrations"] == sampled


def test_imitation_demos_file_trains_on_it_against_its_own_return(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    phases = capture_phases(monkeypatch, imitation)
    mine = Demonstrations.load(demos_path("Pendulum-v1"))
    mine = Demonstrations(mine.episodes[:3])
    path = mine.save(tmp_path / "mine.npz")
    argv = ["--env", "Pendulum-v1", "--methods", "gail", "--no-progress"]
    with pytest.raises(StopPhase):
        imitation.main([*argv, "--demos-file", str(path), "--workdir", str(tmp_path / "im")])
    assert phases[-1].airl is not None and phases[-1].airl["demonstrations"] == str(path)
    stored = json.loads((tmp_path / "im" / "settings.json").read_text())["demonstrations"]
    assert stored["file"] == "mine.npz" and len(stored["sha256"]) == 64
    assert stored["return"] == pytest.approx(float(mine.returns().mean()))
    with pytest.raises(SystemExit) as exit_info:
        imitation.main([*argv, "--demos-file", str(tmp_path / "absent.npz")])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert "--demos-file" in err and "absent.npz does not exist" in err


def test_terminating_ant_demos_end_at_the_first_state_out_of_range(tmp_path: Path) -> None:
    z = np.full((6, 3), 0.5)
    z[3, 0] = 1.1  # the third step's state jumps out; it comes back after
    jumps = Episode(z, np.zeros((5, 1)), np.arange(5.0), False, True)
    stays = Episode(np.full((4, 3), 0.5), np.zeros((3, 1)), np.ones(3), False, True)
    falls = Episode(np.full((3, 3), 0.5), np.zeros((2, 1)), np.ones(2), True, False)
    out = terminating_ant.end_when_unhealthy(Demonstrations([jumps, stays, falls]))
    cut = out.episodes[0]
    assert cut.terminated and not cut.truncated and len(cut) == 3
    np.testing.assert_array_equal(cut.obs, z[:4])
    np.testing.assert_array_equal(cut.rewards, [0.0, 1.0, 2.0])
    assert out.episodes[1] is stays and out.episodes[2] is falls
    z[2, 1] = np.nan  # a state that is not finite ends it too, a step earlier
    assert terminating_ant.first_unhealthy(z, 0.2, 1.0) == 2
    # the shipped set: 47 of its 100 sampled episodes jump out (docs/envs.md)
    path = tmp_path / "tant.npz"
    assert terminating_ant.main(["--out", str(path)]) == 0
    shipped = Demonstrations.load(path)
    assert sum(ep.terminated for ep in shipped.episodes) == 47
    # benchmarks.imitation normalises it against Ant-v0's random level
    argv = ["--env", "airl_wrappers/TerminatingAnt-v0", "--demos-file", str(path)]
    parser = imitation.build_parser()
    _, ref, which, _ = imitation.file_reference(parser, parser.parse_args(argv), manifest())
    assert ref["random_return_mean"] == manifest()["airl_wrappers/Ant-v0"]["random_return_mean"]
    assert which["return"] == pytest.approx(float(shipped.returns().mean()))


def test_imitation_demos_set_names_what_is_shipped(capsys: pytest.CaptureFixture[str]) -> None:
    for extra in (["--demos-set", "nope"], ["--demos-set", "sampled", "--sampled-demos"]):
        with pytest.raises(SystemExit) as exit_info:
            imitation.main(["--env", "Pendulum-v1", *extra])
        assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert "no shipped set 'Pendulum-v1:nope'" in err
    assert "shipped for Pendulum-v1: Pendulum-v1, Pendulum-v1:sampled" in err
    assert "not allowed with argument" in err


def test_grid_output_name_leaves_the_work_directory_alone(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    plain, other = Grid(None, "t", {"x": 1}), Grid(None, "t", {"x": 1}, out_name="t_soft")
    assert plain.workdir == other.workdir and plain.workdir.name.startswith("t-")
    assert (plain.name, other.name) == ("t", "t_soft")


def test_discriminator_flags_reach_the_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    phases = capture_phases(monkeypatch, transfer)
    flags = ["--obs-scaling", "none", "--disc-grad-penalty", "0.001", "--disc-updates", "auto"]
    flags += ["--disc-sample-ratio", "0.5", "--replay-current-share", "0.5", "--log-pi", "clipped"]
    args = transfer.build_parser().parse_args(["--task", "pointmaze", *flags])
    task, settings = transfer.settings_of(args)
    expected = {"obs_scaling": "none", "disc_grad_penalty": 0.001, "disc_updates": None}
    expected |= {"disc_sample_ratio": 0.5, "replay_current_share": 0.5, "log_pi": "clipped"}
    assert {k: settings[k] for k in expected} == expected
    with pytest.raises(StopPhase):
        transfer.make_methods(task, tmp_path, args)["airl_state_only"](0)
    assert phases[0].airl is not None
    assert {k: phases[0].airl[k] for k in expected} == expected
    # --disc-updates auto means None to the callback; obs_scaling="auto" is its own value
    args = transfer.build_parser().parse_args(["--task", "pointmaze", "--obs-scaling", "auto"])
    assert transfer.settings_of(args)[1]["obs_scaling"] == "auto"
    # a setting of the maze sweep that re-optimises another's snapshot names that file
    from benchmarks import maze_sweep

    reward = maze_sweep.reward_file(tmp_path, "raw-r25", 1)
    assert reward == tmp_path / "raw" / "seed1" / "reward-round00025.airl"
    assert maze_sweep.reward_file(tmp_path, "raw", 0) == tmp_path / "raw" / "seed0" / "reward.airl"
    average = maze_sweep.reward_file(tmp_path, "alpha0.1-average", 0)
    assert average == tmp_path / "alpha0.1-average" / "seed0" / "reward-average.airl"


@pytest.mark.slow
def test_terminating_smoke_learns_r_abs_only_with_absorbing_states(
    tmp_path: Path, capsys: Any
) -> None:
    argv = ["--env", "CartPole-v1", "--steps", "1024", "--snapshot-every", "2"]
    first, second = run_twice(terminating.main, [*argv, "--reopt-round", "2"], tmp_path, capsys)
    methods = set(terminating.METHODS)
    summary = check_outputs(
        tmp_path / "out", "terminating_CartPole-v1", methods | {f"{m}_reopt" for m in methods}
    )
    ref = manifest()["CartPole-v1"]
    low, high = ref["random_return_mean"], ref["demo_return_mean"]
    for row in summary.values():
        assert row["normalized"] == pytest.approx((row["mean"] - low) / (high - low))
    work = tmp_path / "work"
    with_abs = load_reward(work / "absorbing" / "seed0" / "reward.airl")
    without = load_reward(work / "no_absorbing" / "seed0" / "reward.airl")
    # 1024 steps are 4 rounds of 8 envs x 32 steps: snapshots after rounds 2 and 4 only
    snapshots = sorted(p.name for p in (work / "absorbing" / "seed0").glob("reward-round*"))
    assert snapshots == ["reward-round00002.airl", "reward-round00004.airl"]
    # the learner re-optimised round 2's snapshot, as the settings record
    assert json.loads((work / "settings.json").read_text())["reopt_round"] == 2
    with pytest.raises(SystemExit):  # a round no snapshot is saved at
        terminating.main(["--snapshot-every", "2", "--reopt-round", "3"])
    assert "--snapshot-every that divides it" in capsys.readouterr().err
    # a random CartPole policy falls within 1024 steps and the expert never does: ending is
    # policy-like, so r_abs falls below 0; without absorbing states there is none
    assert with_abs.absorbing_value < 0 and without.absorbing_value == 0.0
    assert PPO.load(work / "absorbing" / "seed0" / "reopt" / "model.zip").n_steps == 32
    assert all(f"skipping {m}/seed0: finished" in second for m in methods)
    assert "skipping" not in first


def test_terminating_without_demonstrations_names_the_command(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # an env with an expert entry, in a checkout whose demonstrations directory is empty
    assert "airl_wrappers/Ant-v0" in train_experts.EXPERTS
    monkeypatch.setattr(airl_wrappers.data, "DEMOS_DIR", tmp_path)
    monkeypatch.setattr(airl_wrappers.data, "MANIFEST", tmp_path / "manifest.json")
    with pytest.raises(FileNotFoundError):
        demos_path("airl_wrappers/Ant-v0")
    with pytest.raises(SystemExit) as exit_info:
        terminating.main(["--env", "airl_wrappers/Ant-v0"])
    assert exit_info.value.code == 2
    assert "train_experts --env airl_wrappers/Ant-v0" in capsys.readouterr().err


@pytest.mark.slow
def test_absorbing_probe_sets_r_abs_and_refuses_rewards_without_one(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    env = gym.make("CartPole-v1")
    spaces_ = (env.observation_space, env.action_space)
    plain = save_reward_file(tmp_path / "plain.airl", RewardNet(RewardNetConfig(4, 2)), *spaces_)
    with pytest.raises(SystemExit) as exit_info:
        absorbing_probe.main([str(plain), "--r-abs", "-3", "--workdir", str(tmp_path / "w")])
    assert exit_info.value.code == 2 and "absorbing=False" in capsys.readouterr().err
    net = RewardNet(RewardNetConfig(4, 2, gamma=0.98, absorbing=True))
    source = save_reward_file(tmp_path / "abs.airl", net, *spaces_)
    argv = [str(source), "--r-abs", "-3", "--steps", "256", "--workdir", str(tmp_path / "w")]
    assert absorbing_probe.main(argv) == 0
    assert load_reward(tmp_path / "w" / "reward.airl").absorbing_value == pytest.approx(-147.0)
    assert "r_abs -3.0: re-optimised true return" in capsys.readouterr().out


@pytest.mark.slow
def test_reopt_probe_trains_the_tasks_learner_on_the_reward_it_is_given(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    env = gym.make("airl_wrappers/PointMazeValidation-v0")
    net = RewardNet(RewardNetConfig(2, 2, state_only=True))
    reward = save_reward_file(tmp_path / "r.airl", net, env.observation_space, env.action_space)
    work = tmp_path / "w"
    argv = ["--task", "pointmaze-validation", "--steps", "2048", "--workdir", str(work)]
    assert reopt_probe.main([str(reward), *argv, "--eval-episodes", "2"]) == 0
    assert f"on {env.spec.id}: re-optimised true return" in capsys.readouterr().out  # type: ignore[union-attr]
    model = TRPO.load(work / "reopt" / "model.zip")  # the task's learner and rollout (4 x 512)
    assert model.num_timesteps == 2048 and model.n_steps == 512 and model.n_envs == 4
    with pytest.raises(SystemExit) as exit_info:
        reopt_probe.main([str(tmp_path / "missing.airl"), *argv])
    assert exit_info.value.code == 2 and "no reward file" in capsys.readouterr().err
    # --env re-optimises on another env than the task's test env (the training maze here)
    other_env = ["--env", "airl_wrappers/PointMazeTrain-v0", "--eval-episodes", "2"]
    assert reopt_probe.main([str(reward), *argv, *other_env, "--workdir", str(tmp_path / "t")]) == 0
    assert "on airl_wrappers/PointMazeTrain-v0: re-optimised" in capsys.readouterr().out
    # the file given is the one the learner is wrapped with: another env's reward does not fit
    cart = gym.make("CartPole-v1")
    other = RewardNet(RewardNetConfig(4, 2))
    spaces_ = (cart.observation_space, cart.action_space)
    wrong = save_reward_file(tmp_path / "cart.airl", other, *spaces_)
    with pytest.raises(SpaceMismatchError):
        reopt_probe.main([str(wrong), *argv, "--workdir", str(tmp_path / "w2")])


def test_snapshot_probe_compares_g_with_the_true_reward_on_expert_and_random_states(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    env = gym.make("Pendulum-v1")
    final = linear_pendulum_reward(tmp_path / "reward.airl", [1.0, 0.0, 0.0])  # g = cos θ
    early = linear_pendulum_reward(tmp_path / "reward-round00002.airl", [1.0, 0.0, 0.0])
    upright = np.tile([1.0, 0.0, 0.0], (6, 1)).astype(np.float32)  # the expert stands upright
    episode = Episode(upright, np.zeros((5, 1), np.float32), np.zeros(5))
    demos = Demonstrations([episode, episode]).save(tmp_path / "demos.npz")
    learner = tmp_path / "learner"
    learner.mkdir()
    TRPO("MlpPolicy", env, seed=0).save(learner / "model.zip")  # an untrained policy
    out = tmp_path / "probe.csv"
    argv = [str(final), str(early), "--env", "Pendulum-v1", "--demos", str(demos)]
    argv += ["--episodes", "2", "--learner", str(learner), "--out", str(out)]
    argv += ["--plot", str(tmp_path / "probe.png")]
    assert snapshot_probe.main(argv) == 0
    assert (tmp_path / "probe.png").stat().st_size > 0
    assert "learner" in capsys.readouterr().out
    rows = list(csv.DictReader(out.open()))
    assert [row["round"] for row in rows] == ["2", "final"]  # snapshots first, by round
    # by hand: the random states of the same seeds, g = their cos θ, against their true rewards
    states, actions, rewards = snapshot_probe.visited_states("Pendulum-v1", 2, 0)
    assert len(states) == 400  # two 200-step episodes
    cos = states[:, 0]
    pooled = np.concatenate([np.ones(10), cos])
    row = {key: float(value) for key, value in rows[0].items() if key != "round"}
    assert row["g_expert"] == pytest.approx(1.0, abs=1e-6)
    assert row["g_random"] == pytest.approx(cos.mean(), abs=1e-5)
    assert row["pearson_random"] == pytest.approx(np.corrcoef(cos, rewards)[0, 1], abs=1e-5)
    pooled_r = np.corrcoef(pooled, np.concatenate([np.zeros(10), rewards]))[0, 1]
    assert row["pearson_pooled"] == pytest.approx(pooled_r, abs=1e-5)
    assert row["gap"] == pytest.approx((1.0 - cos.mean()) / pooled.std(), abs=1e-4)
    assert 0.5 < row["pearson_random"] < 1.0  # cos θ ranks a swinging pendulum's states
    learned = snapshot_probe.visited_states(
        "Pendulum-v1", 2, 0, snapshot_probe.load_finished(learner, "Pendulum-v1")
    )
    assert row["g_learner"] == pytest.approx(learned.obs[:, 0].mean(), abs=1e-5)
    # a state-action g is given the actions taken: here g = a, 0 on the expert's steps
    sa = linear_pendulum_reward(tmp_path / "sa.airl", [0.0, 0.0, 0.0, 1.0])
    sa_argv = [str(sa), "--env", "Pendulum-v1", "--demos", str(demos), "--episodes", "2"]
    assert snapshot_probe.main([*sa_argv, "--out", str(out)]) == 0
    (sa_row,) = csv.DictReader(out.open())
    assert float(sa_row["g_expert"]) == pytest.approx(0.0, abs=1e-6)
    assert float(sa_row["g_random"]) == pytest.approx(actions.mean(), abs=1e-5)
    assert actions.std() > 0.5  # random torques, so g_random is not 0 by accident
    with pytest.raises(SystemExit):  # demonstrations without rewards: nothing to compare with
        bare = Demonstrations([Episode(upright, np.zeros((5, 1), np.float32))])
        snapshot_probe.main(
            [str(final), "--env", "Pendulum-v1", "--demos", str(bare.save(tmp_path / "bare.npz"))]
        )


def test_load_finished_acts_like_the_phase_that_trained_it(tmp_path: Path) -> None:
    trpo = {"n_steps": 64, "batch_size": 64}
    phase = Phase("Pendulum-v1", 128, 1, trpo, normalize=True, progress=False)
    trained = train_phase(tmp_path / "rl", phase, seed=0)
    loaded = snapshot_probe.load_finished(tmp_path / "rl", "Pendulum-v1")
    assert trained.vec_normalize is not None and loaded.vec_normalize is not None
    np.testing.assert_array_equal(
        loaded.vec_normalize.obs_rms.mean, trained.vec_normalize.obs_rms.mean
    )
    obs = np.array([0.6, -0.8, 3.0], dtype=np.float32)  # far from the observed mean: scaling shows
    np.testing.assert_allclose(loaded.predict(obs)[0], trained.predict(obs)[0], atol=1e-6)


def test_pendulum_probe_finds_the_peak_of_a_g_that_is_cos_theta(tmp_path: Path) -> None:
    from benchmarks import pendulum_probe

    net = RewardNet(RewardNetConfig(obs_dim=3, act_dim=1, g_hidden=()))
    with torch.no_grad():
        linear = net.g_net[0]
        linear.weight.copy_(torch.tensor([[1.0, 0.0, 0.0]]))  # g = cos θ: highest upright
        linear.bias.zero_()
    run = tmp_path / "run"
    (run / "irl").mkdir(parents=True)
    state = {"config": net.config.to_dict(), "reward_net": net.state_dict()}
    torch.save(state, run / "irl" / "airl-2048.pt")
    metrics = pendulum_probe.probe(pendulum_probe.net_from_checkpoint(run / "irl" / "airl-2048.pt"))
    assert metrics["peak_theta"] == pytest.approx(0.0, abs=0.1)
    assert metrics["g_range"] == pytest.approx(2.0, abs=0.01)
    # cos θ against −(θ² + 0.1 θ̇²): strongly, not perfectly, correlated; upright (|θ| < 1)
    # the true reward varies mostly with θ̇ (0.1 θ̇² up to 6.4 against θ² ≤ 1), which cos θ lacks
    assert 0.6 < metrics["r_all"] < 0.99 and 0.05 < metrics["r_upright"] < 0.4
    net.g_net[0].weight.data.neg_()  # g = −cos θ: anticorrelated
    metrics = pendulum_probe.probe(net)
    assert metrics["r_all"] < -0.6 and abs(abs(metrics["peak_theta"]) - math.pi) < 0.1


def test_overhead_ratios_by_hand() -> None:
    from benchmarks.overhead import summarize

    # (wall, CPU) steps/s per repeat and the share of the run spent in the callback; the
    # second repeat ran on a machine twice as fast.
    runs = {
        "plain": [(100.0, 200.0, 0.0), (200.0, 400.0, 0.0)],
        "airl": [(90.0, 190.0, 0.04), (160.0, 360.0, 0.06)],
    }
    out = summarize(runs)
    assert out["ratio"] == pytest.approx(125.0 / 150.0)  # medians 125 / 150
    assert out["cpu_ratio"] == pytest.approx(275.0 / 300.0)
    assert out["paired_ratio"] == pytest.approx((0.9 + 0.8) / 2)
    assert out["paired_cpu_ratio"] == pytest.approx((0.95 + 0.9) / 2)
    assert out["variants"]["plain"]["paired_ratio"] == 1.0
    assert out["in_run_ratio"] == pytest.approx(0.95)  # median of 0.96 and 0.94


def test_overhead_times_the_callbacks_hooks() -> None:
    from benchmarks import overhead

    class Slow(overhead.BaseCallback):
        def _on_step(self) -> bool:
            time.sleep(0.002)
            return True

    timed = overhead.TimedCallback(Slow())
    model = overhead.TRPO("MlpPolicy", "Pendulum-v1", n_steps=64, batch_size=64, seed=0)
    start = time.perf_counter()
    model.learn(64, callback=timed)
    wall = time.perf_counter() - start
    assert 64 * 0.002 <= timed.seconds < wall


def test_disc_step_prints_a_time_per_setting(capsys: pytest.CaptureFixture[str]) -> None:
    from benchmarks import disc_step

    disc_step.main(["--obs-dim", "3", "--rows", "8", "16", "--steps", "2"])
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 2 and all(line.count(" ms") == 2 for line in lines)
    assert "16 +    16 rows" in lines[1]


def test_disc_steps_autograd_reference_is_the_same_update() -> None:
    from benchmarks import disc_step

    nets = [
        disc_step.RewardNet(disc_step.RewardNetConfig(3, 1, True, 0.99, (8,), (8,)))
        for _ in range(2)
    ]
    nets[1].load_state_dict(nets[0].state_dict())
    trainers = [
        disc_step.DiscriminatorTrainer(
            net, lr=1e-2, grad_penalty=0.5, generator=torch.Generator().manual_seed(0)
        )
        for net in nets
    ]
    expert, policy = disc_step.random_batch(16, 3, 1), disc_step.random_batch(16, 3, 2)
    before = [p.detach().clone() for p in nets[0].parameters()]
    trainers[0].step(expert, policy)
    disc_step.autograd_step(trainers[1], expert, policy)
    pairs = zip(nets[0].parameters(), nets[1].parameters(), before, strict=True)
    for closed_form, autograd, start in pairs:
        torch.testing.assert_close(closed_form, autograd, rtol=1e-6, atol=1e-7)
        assert not torch.equal(closed_form, start)  # Adam's first step moves every weight


@pytest.mark.slow
def test_defaults_with_ppo_use_rl_zoo3_settings_in_both_phases(tmp_path: Path) -> None:
    from stable_baselines3 import PPO

    argv = ["--algo", "ppo", "--steps", "4096", "--eval-episodes", "1", "--no-progress"]
    argv += ["--seeds", "1", "--out", str(tmp_path / "out"), "--workdir", str(tmp_path / "w")]
    assert defaults.main(argv) == 0
    for phase in ("irl", "reopt"):
        model = PPO.load(tmp_path / "w" / "airl" / "seed0" / phase / "model.zip", device="cpu")
        assert model.num_timesteps == 4096 and model.n_envs == 4
        assert model.use_sde and model.gamma == 0.9 and model.n_steps == 1024
    settings = json.loads((tmp_path / "w" / "settings.json").read_text())
    assert settings["algo"] == "ppo" and "reopt_algo" not in settings


def test_defaults_refuse_ppo_where_no_tuned_settings_exist(capsys: Any) -> None:
    with pytest.raises(SystemExit) as exit_info:
        defaults.main(["--algo", "ppo", "--env", "CartPole-v1"])
    assert exit_info.value.code == 2
    assert "--algo ppo has tuned settings for Pendulum-v1 only" in capsys.readouterr().err


def test_mutation_units_cover_every_core_module_and_tally_by_hand() -> None:
    import tomllib

    from benchmarks.mutation_units import UNITS, table

    config = tomllib.loads(Path("pyproject.toml").read_text())["tool"]["mutmut"]
    core = {Path(path).stem for path in config["only_mutate"]}
    assert core == set(UNITS)  # make mutation runs every module [tool.mutmut] names
    for tests in UNITS.values():
        assert all(Path(path).is_file() for path in tests)
    found = [("a", "a.f_1", "killed"), ("a", "a.f_2", "survived"), ("b", "b.g_1", "killed")]
    found += [("b", "b.g_2", "killed"), ("b", "b.g_3", "timeout")]
    assert table(found).splitlines()[2:] == [
        "| a | 2 | 1 | 1 | 0 | 50.0 |",
        "| b | 3 | 2 | 0 | 1 | 66.7 |",
        "| **all** | 5 | 3 | 1 | 1 | 60.0 |",
    ]


def test_every_discriminator_flag_reaches_the_callback_under_its_own_name() -> None:
    import argparse
    import inspect

    from benchmarks.common import AIRL_FLAGS, add_common_flags, optional_airl_kwargs

    parser = argparse.ArgumentParser()
    add_common_flags(parser)
    args = parser.parse_args(["--disc-log-pi-floor", "-5", "--disc-grad-penalty", "0"])
    assert optional_airl_kwargs(args) == {"disc_log_pi_floor": -5.0, "disc_grad_penalty": 0.0}
    assert set(AIRL_FLAGS) <= set(inspect.signature(AIRLCallback).parameters)


def test_reopt_probe_takes_an_imitation_envs_learner_on_that_env(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    reward = linear_pendulum_reward(tmp_path / "r.airl", [1.0, 0.0, 0.0])
    work = tmp_path / "w"
    argv = [str(reward), "--imitation", "Pendulum-v1", "--steps", "2000", "--workdir", str(work)]
    assert reopt_probe.main([*argv, "--eval-episodes", "1"]) == 0
    assert "on Pendulum-v1: re-optimised true return" in capsys.readouterr().out
    model = TRPO.load(work / "reopt" / "model.zip")  # imitation's Pendulum learner: 4 x 500, γ 0.9
    assert (model.n_envs, model.n_steps, model.gamma) == (4, 500, 0.9)
    with pytest.raises(SystemExit) as exit_info:
        reopt_probe.main([*argv, "--env", "CartPole-v1"])
    assert exit_info.value.code == 2 and "leave --env out" in capsys.readouterr().err


def test_wrapper_overhead_times_bare_and_wrapped_steps_and_writes_them(tmp_path: Path) -> None:
    out = tmp_path / "w.json"
    assert wrapper_overhead.main(["--env", "Pendulum-v1", "--steps", "20", "--repeats", "2",
                                  "--out", str(out)]) == 0  # fmt: skip
    row = json.loads(out.read_text())["Pendulum-v1"]
    assert row["bare_us"] > 0 and row["wrapped_us"] > 0
    # The ratio is written to 3 decimals: on a busy host a 20-step run can give about 0.01.
    assert row["ratio"] == pytest.approx(row["bare_us"] / row["wrapped_us"], rel=0.02, abs=1e-3)
