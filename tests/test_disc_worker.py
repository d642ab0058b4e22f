"""The lagged schedule (``disc_worker``): rollout k relabelled by the fit through rollout k − 1,
the same numbers in a worker process as inline, and the worker's failures named."""

from __future__ import annotations

import copy
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.env_util import make_vec_env

from airl_wrappers import AIRLCallback, Demonstrations, load_reward
from airl_wrappers.disc_worker import AIRLWorkerError, ProcessWorker, run_job
from airl_wrappers.reward_net import RewardNet
from tests.test_callback import Probe
from tests.test_callback_options import pendulum_trpo

ROOT = Path(__file__).resolve().parents[1]
# Generous bounds for a child's start (import torch) and end: about 3 s on an idle machine,
# far more on one whose cores other jobs hold. A bound that is hit fails the test.
START = 600


class StartNet(BaseCallback):
    """The reward model as the AIRL callback built it, before any fit."""

    def __init__(self, airl: AIRLCallback) -> None:
        super().__init__()
        self.airl = airl
        self.net: dict[str, torch.Tensor] = {}

    def _on_training_start(self) -> None:
        assert self.airl.reward_net is not None
        self.net = {k: v.clone() for k, v in self.airl.reward_net.state_dict().items()}

    def _on_step(self) -> bool:
        return True


Mode = Literal["off", "inline", "process"]


def lagged_run(demos: Demonstrations, mode: Mode, rollouts: int) -> tuple[AIRLCallback, Any]:
    model = pendulum_trpo()
    airl = AIRLCallback(demos, seed=0, disc_batch_size=16, disc_worker=mode)
    probe, start = Probe(airl), StartNet(airl)
    model.learn(64 * rollouts, callback=CallbackList([airl, probe, start]))
    return airl, (probe, start)


def g_reward(net_state: dict[str, torch.Tensor], config: Any, snap: dict[str, Any]) -> np.ndarray:
    net = RewardNet(config)
    net.load_state_dict(net_state)
    with torch.no_grad():
        g = net.g(torch.as_tensor(snap["obs"]), torch.as_tensor(snap["actions"])).numpy()
    return g.reshape(snap["rewards"].shape) - 0.1 * snap["log_probs"].reshape(g.shape)


def test_each_rollout_is_relabelled_by_the_fit_through_the_one_before(
    pendulum_demos: Demonstrations,
) -> None:
    airl, (probe, start) = lagged_run(pendulum_demos, "inline", 3)
    first, second, third = probe.snapshots
    config = airl.reward_net.config  # type: ignore[union-attr]
    # rollout 1 by the untrained model, which no fit has moved yet at its end
    for key, value in start.net.items():
        assert torch.equal(first["net"][key], value)
    np.testing.assert_allclose(first["rewards"], g_reward(start.net, config, first), atol=1e-5)
    # rollout 2 by the fit on rollout 1: a different model, and its rewards
    assert not torch.equal(second["net"]["g_net.0.weight"], start.net["g_net.0.weight"])
    expected = g_reward(second["net"], config, second)
    np.testing.assert_allclose(second["rewards"], expected, atol=1e-5)
    assert third["logged"]["airl/disc_loss"] > 0  # the fit's metrics, one round on
    # the last fit is collected when training ends: three fits for three rollouts
    assert airl.n_rounds == 3 and airl.worker is None


def test_off_relabels_after_the_fit(pendulum_demos: Demonstrations) -> None:
    airl, (probe, start) = lagged_run(pendulum_demos, "off", 1)
    assert not torch.equal(probe.snapshots[0]["net"]["g_net.0.weight"], start.net["g_net.0.weight"])


class ReadyWorker(ProcessWorker):
    """A worker process waited for at its start, so that a short run's jobs all go to it."""

    def __init__(self, trainer: Any) -> None:
        super().__init__(trainer)
        assert self.ready(timeout=START)


@pytest.fixture
def ready_workers(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("airl_wrappers.callback_lag.ProcessWorker", ReadyWorker)


def test_a_worker_process_computes_what_inline_does(
    pendulum_demos: Demonstrations, ready_workers: None
) -> None:
    inline, (inline_probe, _) = lagged_run(pendulum_demos, "inline", 3)
    process, (process_probe, _) = lagged_run(pendulum_demos, "process", 3)
    for a, b in zip(inline_probe.snapshots, process_probe.snapshots, strict=True):
        np.testing.assert_array_equal(a["rewards"], b["rewards"])
    for key, value in inline.reward_net.state_dict().items():  # type: ignore[union-attr]
        assert torch.equal(value, process.reward_net.state_dict()[key])  # type: ignore[union-attr]
    # Adam's state is this process's at the end, whichever ran each fit
    a = inline.trainer.optimizer.state_dict()  # type: ignore[union-attr]
    b = process.trainer.optimizer.state_dict()  # type: ignore[union-attr]
    for key in a["state"]:
        assert torch.equal(a["state"][key]["exp_avg_sq"], b["state"][key]["exp_avg_sq"])


@pytest.mark.parametrize("case", ["cartpole-absorbing", "pendulum-gail"])
def test_terminations_and_gail_fit_alike_in_a_worker_process(
    case: str,
    pendulum_demos: Demonstrations,
    cartpole_demos: Demonstrations,
    ready_workers: None,
) -> None:
    rewards = []
    for mode in ("inline", "process"):
        if case == "cartpole-absorbing":  # true terminations: absorbing rows and r_abs
            env = make_vec_env("CartPole-v1", n_envs=2, seed=1)
            model: Any = PPO("MlpPolicy", env, n_steps=64, batch_size=64, n_epochs=1, seed=0)
            airl = AIRLCallback(cartpole_demos, seed=0, disc_batch_size=16, disc_worker=mode)
        else:
            model = pendulum_trpo()
            kwargs: Any = {"discriminator": "gail", "disc_worker": mode}
            airl = AIRLCallback(pendulum_demos, seed=0, disc_batch_size=16, **kwargs)
        probe = Probe(airl)
        model.learn(model.n_steps * model.n_envs * 3, callback=CallbackList([airl, probe]))
        assert airl.n_rounds == 3
        rewards.append([snap["rewards"] for snap in probe.snapshots])
    for a, b in zip(*rewards, strict=True):
        np.testing.assert_array_equal(a, b)


def test_lagged_snapshots_hold_each_fit_as_it_was_collected(
    pendulum_demos: Demonstrations, tmp_path: Path
) -> None:
    model = pendulum_trpo()
    path = tmp_path / "reward.airl"
    airl = AIRLCallback(
        pendulum_demos,
        seed=0,
        disc_batch_size=16,
        disc_worker="inline",
        save_reward_path=path,
        save_reward_every=1,
    )
    probe = Probe(airl)
    model.learn(64 * 3, callback=CallbackList([airl, probe]))
    # fit 1 is collected at rollout 2's end, fit 3 when training ends
    fits = [probe.snapshots[1]["net"], probe.snapshots[2]["net"], airl.reward_net.state_dict()]  # type: ignore[union-attr]
    for round_, state in enumerate(fits, start=1):
        saved = load_reward(tmp_path / f"reward-round{round_:05d}.airl").net.state_dict()
        for key, value in state.items():
            assert torch.equal(saved[key], value), (round_, key)


class Checkpoints(BaseCallback):
    """Takes the AIRL callback's state at every rollout start, as a checkpointing run does."""

    def __init__(self, airl: AIRLCallback) -> None:
        super().__init__()
        self.airl = airl

    def _on_rollout_start(self) -> None:
        if self.airl.reward_net is not None:
            self.airl.state_dict()

    def _on_step(self) -> bool:
        return True


def test_a_checkpoint_between_rounds_changes_no_number(
    pendulum_demos: Demonstrations, ready_workers: None
) -> None:
    plain, _ = lagged_run(pendulum_demos, "process", 3)
    model = pendulum_trpo()
    airl = AIRLCallback(pendulum_demos, seed=0, disc_batch_size=16, disc_worker="process")
    model.learn(64 * 3, callback=CallbackList([airl, Checkpoints(airl)]))
    for key, value in plain.reward_net.state_dict().items():  # type: ignore[union-attr]
        assert torch.equal(value, airl.reward_net.state_dict()[key])  # type: ignore[union-attr]
    assert airl.n_rounds == plain.n_rounds == 3


# A user's script, top level only (no main guard), up to its model and callback.
SCRIPT = (
    "import time\n"
    "import gymnasium as gym\n"
    "from sb3_contrib import TRPO\n"
    "from airl_wrappers import AIRLCallback, collect_demonstrations\n"
    "demos = collect_demonstrations(lambda o: [0.0], gym.make('Pendulum-v1'), 2, seed=0)\n"
    "airl = AIRLCallback(demos, seed=0, disc_batch_size=16, disc_worker='process')\n"
    "model = TRPO('MlpPolicy', 'Pendulum-v1', n_steps=64, batch_size=64, seed=0)\n"
)


def test_a_script_without_a_main_guard_can_use_a_worker_process() -> None:
    # multiprocessing's spawn would re-run this script in the child and fail
    script = SCRIPT + "model.learn(192, callback=airl)\nprint('rounds', airl.n_rounds)\n"
    done = subprocess.run(
        [sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=START
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert "rounds 3" in done.stdout


def test_a_ready_worker_process_fits_as_inline_does(pendulum_demos: Demonstrations) -> None:
    model = pendulum_trpo()
    airl = AIRLCallback(pendulum_demos, seed=0, disc_batch_size=16)
    model.learn(64 * 2, callback=airl)
    assert airl.trainer is not None and airl.reward_net is not None
    twin = copy.deepcopy(airl.trainer)  # the same model and Adam state, run inline
    worker = ProcessWorker(airl.trainer)
    try:
        assert worker.ready(timeout=START)
        for _ in range(2):  # the second job starts from the first's Adam state
            job, _ = airl.disc_job()
            worker.submit(job)
            result = worker.collect()
            expected = run_job(twin, job)
            assert result is not None and result.metrics == expected.metrics
            for key, value in expected.net_state.items():
                assert torch.equal(result.net_state[key], value)
            airl.reward_net.load_state_dict(result.net_state)
        for a, b in zip(
            twin.optimizer.state_dict()["state"].values(),
            airl.trainer.optimizer.state_dict()["state"].values(),
            strict=True,
        ):
            assert torch.equal(a["exp_avg"], b["exp_avg"]) and a["step"] == b["step"]
    finally:
        worker.close()
    assert worker._process.wait(timeout=START) == 0  # its pipe closed, it ended cleanly


def test_a_worker_process_that_dies_is_named(pendulum_demos: Demonstrations) -> None:
    model = pendulum_trpo()
    airl = AIRLCallback(pendulum_demos, seed=0, disc_batch_size=16, disc_worker="process")
    model.learn(64, callback=airl)  # builds the trainer; the worker is closed after
    assert airl.trainer is not None
    worker = ProcessWorker(airl.trainer)
    assert worker.ready(timeout=START)
    worker._process.kill()
    worker._process.wait()
    job, _ = airl.disc_job()
    with pytest.raises(AIRLWorkerError, match="ended unexpectedly.*disc_worker='inline'"):
        worker.submit(job)
        worker.collect()
    worker.close()


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_a_worker_process_ends_with_its_killed_parent() -> None:
    script = SCRIPT + (
        "airl.init_callback(model)\nprint(airl.worker._process.pid, flush=True)\ntime.sleep(600)\n"
    )
    parent = subprocess.Popen(
        [sys.executable, "-c", script], cwd=ROOT, stdout=subprocess.PIPE, text=True
    )
    try:
        assert parent.stdout is not None
        child = int(parent.stdout.readline())
    finally:
        parent.send_signal(signal.SIGKILL)
        parent.wait()
        assert parent.stdout is not None
        parent.stdout.close()
    deadline = time.monotonic() + START
    while running(child) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not running(child), "the worker process outlived its parent"


def running(pid: int) -> bool:
    """Whether ``pid`` runs: it exists and has not ended (a zombie, waiting for its reaper)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, IndexError):
        return False
    return state != "Z"


def test_a_worker_process_needs_the_cpu(pendulum_demos: Demonstrations) -> None:
    model = pendulum_trpo()
    airl = AIRLCallback(pendulum_demos, seed=0, disc_batch_size=16, disc_worker="process")
    model.learn(64, callback=airl)
    airl.device = torch.device("meta")  # as a model on a GPU would have it
    with pytest.raises(ValueError, match="disc_worker='inline'"):
        airl.start_worker()


def test_an_unknown_worker_is_refused(pendulum_demos: Demonstrations) -> None:
    with pytest.raises(ValueError, match='disc_worker must be .*"process", got .thread.'):
        AIRLCallback(pendulum_demos, disc_worker="thread")  # type: ignore[arg-type]
