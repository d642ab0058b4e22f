"""rl-zoo3: the example hyper-parameter files train, re-optimise and sweep through rl_zoo3.train.

The three runs start together (each in its own process) and each test waits for its own.
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from airl_wrappers import AIRLCallback, load_reward
from tests.conftest import constant_pendulum_reward

optuna = pytest.importorskip("optuna")
pytest.importorskip("rl_zoo3")  # the heavy extras (make test-all): rl-zoo3 brings PyYAML
yaml = pytest.importorskip("yaml")

ROOT = Path(__file__).resolve().parents[1]
CONF = ROOT / "examples" / "rl_zoo3"
CONSTANT_REWARD = 100.0  # what the re-optimised policy is paid per step
# Random-sampler seed whose two TRPO trials are cheap (n_steps 64 and 2048 at 2048 timesteps);
# with seed 0 a trial samples n_steps = 4096 and takes several times longer.
SWEEP_SEED = 15


@dataclass
class Run:
    proc: subprocess.Popen[bytes]
    log: Path
    out: Path
    cwd: Path

    def wait(self, timeout: float = 300) -> str:
        rc = self.proc.wait(timeout=timeout)
        text = self.log.read_text()
        assert rc == 0, f"{self.proc.args!r} exited {rc}:\n{text[-4000:]}"
        return text


def start(name: str, tmp: Path, cwd: Path, *args: str, seed: int = 0) -> Run:
    out = tmp / name
    log = tmp / f"{name}.log"
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", "trpo", "--env", "Pendulum-v1"]
    cmd += ["-f", str(out), "--seed", str(seed), "--num-threads", "1", "--eval-freq", "-1", *args]
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    with open(log, "wb") as handle:
        proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=handle, stderr=subprocess.STDOUT)
    return Run(proc, log, out, cwd)


def constant_reward(path: Path) -> Path:
    """A Pendulum reward file whose g is CONSTANT_REWARD everywhere."""
    return constant_pendulum_reward(path, CONSTANT_REWARD)


def checkout_like(directory: Path) -> Path:
    """A working directory where airl_trpo.yml's relative demonstrations path resolves.

    The YAML's paths are relative to where rl-zoo3 runs (the repository root, for a user), and
    it writes ``runs/zoo/reward.airl`` there: the tests run it here instead, so that they
    never write into the checkout or read a file an earlier run left behind.
    """
    demos = "airl_wrappers/data/demos/Pendulum-v1.npz"
    (directory / demos).parent.mkdir(parents=True)
    (directory / demos).symlink_to(ROOT / demos)
    return directory


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, Run]]:
    tmp = tmp_path_factory.mktemp("zoo")
    # the re-optimise file names runs/quickstart/reward.airl, relative to where it runs
    workdir = tmp / "work"
    constant_reward(workdir / "runs" / "quickstart" / "reward.airl")
    airl_dir, sweep_dir = checkout_like(tmp / "airl-work"), checkout_like(tmp / "sweep-work")
    started = {
        "airl": start("airl", tmp, airl_dir, "-conf", str(CONF / "airl_trpo.yml"), "-n", "4096"),
        "reopt": start(
            "reopt", tmp, workdir, "-conf", str(CONF / "reoptimise_trpo.yml"), "-n", "4096"
        ),
        "sweep": start(
            "sweep",
            tmp,
            sweep_dir,
            *("-conf", str(CONF / "airl_trpo.yml"), "-optimize", "--n-trials", "2"),
            *("--n-timesteps", "2048", "--n-evaluations", "1", "--eval-episodes", "1"),
            *("--sampler", "random", "--pruner", "none", "--no-optim-plots", "--verbose", "2"),
            *("--storage", f"sqlite:///{tmp / 'sweep.db'}", "--study-name", "airl-trpo"),
            *("-params", "n_envs:1"),
            seed=SWEEP_SEED,
        ),
    }
    yield started
    for run in started.values():
        if run.proc.poll() is None:
            run.proc.kill()
            run.proc.wait()


def logged(text: str, key: str) -> list[float]:
    """Every value SB3's stdout logger printed for ``key``."""
    return [float(v) for v in re.findall(rf"\|\s+{re.escape(key)}\s+\|\s+(\S+)\s+\|", text)]


def saved_config(out: Path) -> str:
    """The hyper-parameters rl-zoo3 recorded for the run, as text."""
    (config,) = out.glob("trpo/Pendulum-v1_1/Pendulum-v1/config.yml")
    return config.read_text()


def test_the_yaml_files_parse_as_rl_zoo3_reads_them() -> None:
    airl = yaml.safe_load((CONF / "airl_trpo.yml").read_text())["Pendulum-v1"]
    ((name, kwargs),) = airl["callback"][0].items()
    assert name == "airl_wrappers.AIRLCallback"
    assert isinstance(kwargs["demonstrations"], str)
    assert (ROOT / kwargs["demonstrations"]).is_file()
    AIRLCallback(**{**kwargs, "demonstrations": ROOT / kwargs["demonstrations"]})
    reopt = yaml.safe_load((CONF / "reoptimise_trpo.yml").read_text())["Pendulum-v1"]
    assert reopt["env_wrapper"] == [
        {"airl_wrappers.LearnedRewardWrapper": {"reward": "runs/quickstart/reward.airl"}}
    ]


def test_airl_callback_from_yaml_trains(runs: dict[str, Run]) -> None:
    text = runs["airl"].wait()
    assert (runs["airl"].out / "trpo" / "Pendulum-v1_1" / "Pendulum-v1.zip").is_file()
    # two rounds of 4 envs x 512 steps: the callback ran with the file's settings
    assert logged(text, "replay_size") == [2048.0, 4096.0]
    assert all(math.isfinite(v) for v in logged(text, "disc_loss"))
    assert len(logged(text, "disc_loss")) == 2
    assert "airl_wrappers.AIRLCallback" in saved_config(runs["airl"].out)
    # save_reward_path in the YAML: the reward file is written when training ends
    reward = load_reward(runs["airl"].cwd / "runs" / "zoo" / "reward.airl")
    assert reward.state_only and reward.metadata["extra"]["rounds"] >= 2


def test_learned_reward_wrapper_from_yaml_trains_on_the_learned_reward(
    runs: dict[str, Run],
) -> None:
    text = runs["reopt"].wait()
    out = runs["reopt"].out / "trpo" / "Pendulum-v1_1"
    assert (out / "Pendulum-v1.zip").is_file()
    # Monitor sits below the wrapper: the episode returns it logs are Pendulum's own (< 0) ...
    returns = [float(r) for r in logged(text, "ep_rew_mean")]
    assert returns and all(r < 0 for r in returns)
    monitor = np.loadtxt(out / "0.monitor.csv", delimiter=",", skiprows=2, ndmin=2)
    assert len(monitor) == 4096 // 4 // 200 and (monitor[:, 0] < 0).all()
    # ... while the critic was fitted to returns of +100 a step: the wrapper's reward
    (value_loss,) = logged(text, "value_loss")
    assert value_loss > 1e4, value_loss


def test_optuna_sweep_over_airl_runs_two_trials(runs: dict[str, Run]) -> None:
    text = runs["sweep"].wait()
    storage = f"sqlite:///{runs['sweep'].out.parent / 'sweep.db'}"
    study = optuna.load_study(study_name="airl-trpo", storage=storage)
    complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    assert len(complete) == 2 and all(math.isfinite(t.value) for t in complete)
    assert len(list(runs["sweep"].out.glob("trpo/report_Pendulum-v1_2-trials-2048-*.csv"))) == 1
    # every trial trained with a fresh AIRLCallback: its metrics appear in the trial logs
    assert len(logged(text, "disc_loss")) >= 2
