"""Resume after a kill: TRPO + AIRLCallback killed with SIGKILL mid-training, resumed from its
last checkpoint in a new process, ends in the same state, bit for bit, as a run never stopped.

The training processes are tests/resume_worker.py; its docstring says what a checkpoint holds
and why each part is needed.
"""

from __future__ import annotations

import io
import os
import pickle
import re
import signal
import subprocess
import sys
import time
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
from stable_baselines3.common.save_util import load_from_zip_file

ROOT = Path(__file__).resolve().parents[1]
WORKER = Path(__file__).with_name("resume_worker.py")
KILL_AFTER = 2  # rounds checkpointed before the kill
MORE = 2  # rounds trained after the resume
TEMP_NAME = re.compile(r"^\..+\.tmp$")  # what an interrupted atomic write may leave behind


@dataclass
class Worker:
    proc: subprocess.Popen[bytes]
    log: Path


def worker(out: Path, rounds: int, *args: str) -> Worker:
    """Start resume_worker.py writing its checkpoints to ``out``, its output to OUT.log."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1"}
    cmd = [sys.executable, str(WORKER), str(out), "--rounds", str(rounds), *args]
    log = out.parent / f"{out.name}.log"
    with open(log, "wb") as handle:
        proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=handle, stderr=subprocess.STDOUT)
    return Worker(proc, log)


def finish(*workers: Worker, timeout: float = 120) -> None:
    for w in workers:
        rc = w.proc.wait(timeout=timeout)
        assert rc == 0, f"{w.proc.args!r} exited {rc}:\n{w.log.read_text()[-3000:]}"


def read_torch(path: Path) -> Any:
    return torch.load(io.BytesIO(path.read_bytes()), weights_only=True, map_location="cpu")


def check_complete(path: Path) -> None:
    """Raise if ``path`` is not a whole file of the kind its name says."""
    data = path.read_bytes()
    if path.name == "LATEST":
        round_ = int(data.decode())
        for name in (f"airl-{round_:03d}.ckpt", f"model-{round_:03d}.zip"):
            assert (path.parent / name).is_file(), f"LATEST names round {round_}, {name} missing"
    elif path.suffix == ".ckpt":
        state = torch.load(io.BytesIO(data), weights_only=True)
        assert state["n_rounds"] == int(path.stem.split("-")[1])
    elif path.suffix == ".zip":
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            assert archive.testzip() is None
            assert {"data", "policy.pth"} <= set(archive.namelist())
    elif path.suffix == ".pkl":
        assert set(pickle.loads(data)) >= {"torch_rng", "numpy_rng", "envs"}
    else:
        raise AssertionError(f"unexpected file {path.name}")


def assert_same(a: Any, b: Any, where: str = "") -> None:
    """Exact equality of nested dicts/lists of tensors, arrays and plain values."""
    if isinstance(a, torch.Tensor):
        assert isinstance(b, torch.Tensor) and a.dtype == b.dtype, where
        assert a.shape == b.shape and torch.equal(a, b), f"{where}: tensors differ"
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype, where
        np.testing.assert_array_equal(a, b, err_msg=where, strict=True)
    elif isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), f"{where}: keys differ"
        for key in a:
            assert_same(a[key], b[key], f"{where}.{key}")
    elif isinstance(a, list | tuple):
        assert type(a) is type(b) and len(a) == len(b), f"{where}: lengths differ"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{where}[{i}]")
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


def model_state(path: Path) -> dict[str, Any]:
    """What of an SB3 save decides the continuation: parameters, optimizer, loop counters."""
    data, params, _ = load_from_zip_file(path, device="cpu")
    assert data is not None and params is not None
    keep = ("num_timesteps", "_n_updates", "_last_obs", "_last_episode_starts", "_episode_num")
    return {"params": params, **{k: data[k] for k in keep}}


def assert_round_equal(a: Path, b: Path, round_: int) -> None:
    assert_same(
        read_torch(a / f"airl-{round_:03d}.ckpt"), read_torch(b / f"airl-{round_:03d}.ckpt")
    )
    assert_same(
        model_state(a / f"model-{round_:03d}.zip"), model_state(b / f"model-{round_:03d}.zip")
    )


@dataclass
class Runs:
    killed: Path
    full: Path
    resumed: Path
    round: int  # the last round the killed process checkpointed
    flags: list[str]
    checked: list[str] = field(default_factory=list)  # files verified complete while it ran


def kill_after_checkpoint(out: Path, flags: list[str]) -> Runs:
    """Start an endless run, watch its files, SIGKILL it once round KILL_AFTER is saved."""
    out.mkdir()
    proc = worker(out, 10**6, *flags).proc
    runs = Runs(out, out.parent / "full", out.parent / "resumed", -1, flags)
    seen: set[str] = set()
    deadline = time.monotonic() + 90
    try:
        while True:
            assert proc.poll() is None, (out.parent / "killed.log").read_text()[-3000:]
            assert time.monotonic() < deadline, "no checkpoint in time"
            # LATEST is written after a round's files, so reading it before the scan means
            # the scan sees every file of that round.
            latest = out / "LATEST"
            done = latest.is_file() and int(latest.read_text()) >= KILL_AFTER
            for path in sorted(out.iterdir()):
                if TEMP_NAME.match(path.name) or (path.name in seen and path.name != "LATEST"):
                    continue
                check_complete(path)  # a half-written file would fail here
                seen.add(path.name)
                runs.checked.append(path.name)
            if done:
                break
            time.sleep(0.01)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    runs.round = int((out / "LATEST").read_text())
    return runs


# A lagged discriminator in a worker process: its pending fit is collected into each
# checkpoint, and the killed parent's child ends with its pipe.
FLAGS = {"gaussian": [], "gsde": ["--sde"], "worker": ["--disc-worker", "process"]}


@pytest.fixture(scope="module", params=list(FLAGS))
def runs(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Runs:
    flags = FLAGS[request.param]
    base = tmp_path_factory.mktemp(request.param)
    runs = kill_after_checkpoint(base / "killed", flags)
    end = runs.round + MORE
    resume = ["--resume", str(runs.killed), "--round", str(runs.round)]
    finish(worker(runs.full, end, *flags), worker(runs.resumed, end, *flags, *resume))
    return runs


def test_no_partial_checkpoint_file_is_ever_visible(runs: Runs) -> None:
    # every file seen while the process ran, and every file it left, is complete
    assert {f"airl-{KILL_AFTER:03d}.ckpt", f"model-{KILL_AFTER:03d}.zip"} <= set(runs.checked)
    leftovers = []
    for path in runs.killed.iterdir():
        if TEMP_NAME.match(path.name):
            leftovers.append(path.name)
        else:
            check_complete(path)
    # a kill mid-write may leave a hidden temporary file, never one under a checkpoint's name
    assert all(name.startswith((".airl-", ".model-", ".extra-", ".LATEST")) for name in leftovers)


def test_checkpoints_before_the_kill_equal_the_uninterrupted_run(runs: Runs) -> None:
    assert runs.round >= KILL_AFTER
    for round_ in range(1, runs.round + 1):
        assert_round_equal(runs.killed, runs.full, round_)


def test_resumed_run_equals_the_uninterrupted_run(runs: Runs) -> None:
    end = runs.round + MORE
    assert sorted(p.name for p in runs.resumed.glob("airl-*.ckpt")) == [
        f"airl-{r:03d}.ckpt" for r in range(runs.round + 1, end + 1)
    ]
    for round_ in range(runs.round + 1, end + 1):
        # discriminator weights, Adam moments and step counts, replay, sampler state; and the
        # policy, its value optimizer and SB3's loop state
        assert_round_equal(runs.resumed, runs.full, round_)
    state = read_torch(runs.resumed / f"airl-{end:03d}.ckpt")
    assert state["n_rounds"] == end
    assert "average_net" in state  # the reward average resumed too, and equals the full run's
    assert int(state["optimizer"]["state"][0]["step"]) == 4 * end  # disc_updates per round
    assert model_state(runs.resumed / f"model-{end:03d}.zip")["num_timesteps"] == 64 * end


def test_resumed_replay_holds_the_rollouts_from_before_the_kill(runs: Runs) -> None:
    before = read_torch(runs.killed / f"airl-{runs.round:03d}.ckpt")["replay"]["rollouts"]
    after = read_torch(runs.resumed / f"airl-{runs.round + MORE:03d}.ckpt")["replay"]["rollouts"]
    assert len(before) == runs.round and len(after) == runs.round + MORE
    assert_same(after[: runs.round], before)


def test_sb3_format_alone_does_not_resume_exactly(runs: Runs) -> None:
    """Control: without RNG states and envs, the AIRL state restores but the run diverges."""
    if runs.flags:
        pytest.skip("one control is enough")
    plain = runs.full.parent / "plain"
    resume = ["--resume", str(runs.full), "--round", str(runs.round), "--plain"]
    finish(worker(plain, runs.round + 1, *resume))
    got = read_torch(plain / f"airl-{runs.round + 1:03d}.ckpt")
    want = read_torch(runs.full / f"airl-{runs.round + 1:03d}.ckpt")
    assert_same(got["replay"]["rollouts"][:-1], want["replay"]["rollouts"][:-1])
    # TRPO.load resets the envs and re-seeds the RNGs: another first observation, other actions
    new, ref = got["replay"]["rollouts"][-1], want["replay"]["rollouts"][-1]
    assert not torch.equal(new["obs"][:2], ref["obs"][:2])
    assert not torch.equal(new["pi_acts"], ref["pi_acts"])
    with pytest.raises(AssertionError):
        assert_same(got["reward_net"], want["reward_net"])
