"""The discriminator's fit as a job, run one round behind: here, or in a second process.

With ``AIRLCallback(disc_worker="inline" | "process")`` each rollout is relabelled by the
discriminator as it stood before that rollout joined the replay, and the fit on it becomes a
`DiscJob`. ``"inline"`` runs the job in this process when it is collected; ``"process"`` runs
it in a background Python process while SB3 updates the policy and collects the next
rollout, which hides the fit's cost on a second core. Both run `run_job` on the same inputs,
so they compute the same numbers, and ``"inline"`` reproduces a ``"process"`` run without a
second process.

Plain torch, like the discriminator: log π arrives in the job's batches, computed by the
callback, which owns the policy.
"""

from __future__ import annotations

import contextlib
import copy
import os
import pickle
import select
import subprocess
import sys
from dataclasses import dataclass
from typing import IO, Any, Protocol

import torch

from airl_wrappers.discriminator import Batch, DiscriminatorTrainer, adam

WORKER_FAILED = "disc_worker='inline' runs the same schedule in this process, without a second one"


@dataclass
class DiscJob:
    """One round's fit: the reward model's state to start from, the expert and replayed rows
    of every step (``steps`` × ``size`` each, log π included), and the seed of the penalty's
    interpolation draws."""

    net_state: dict[str, torch.Tensor]
    expert: Batch
    policy: Batch
    steps: int
    size: int
    penalty_every: int
    seed: int


@dataclass
class DiscResult:
    """A finished job: the reward model's state after the fit, the steps' mean metrics and,
    from a worker process, Adam's state after the fit (``None`` inline: the trainer is it)."""

    net_state: dict[str, torch.Tensor]
    metrics: dict[str, float]
    optimizer_state: dict[str, Any] | None = None


def run_steps(
    trainer: DiscriminatorTrainer,
    expert: Batch,
    policy: Batch,
    steps: int,
    size: int,
    every: int,
) -> dict[str, float]:
    """``steps`` discriminator steps of ``size`` rows per class, the gradient penalty on every
    ``every``-th; the steps' mean metrics (the penalty's over the steps that computed it)."""
    totals: dict[str, float] = {}
    penalised = len(range(0, steps, every))
    for i in range(steps):
        rows = slice(i * size, (i + 1) * size)
        # every=1 calls step as it always did, so such runs stay bit-identical; a penalised
        # step stands for the steps up to the next one, so a round's weight is n·λ whether or
        # not k divides n
        lazy = () if every == 1 else (float(min(every, steps - i)) if i % every == 0 else 0.0,)
        for key, value in trainer.step(expert.rows(rows), policy.rows(rows), *lazy).items():
            share = penalised if key == "grad_penalty" else steps
            totals[key] = totals.get(key, 0.0) + value / share
    return totals


def state_copy(net: torch.nn.Module) -> dict[str, torch.Tensor]:
    """``net``'s state dict as tensors of its own, which later updates do not change."""
    return {k: v.detach().clone() for k, v in net.state_dict().items()}


def run_job(
    trainer: DiscriminatorTrainer, job: DiscJob, optimizer_state: dict[str, Any] | None = None
) -> DiscResult:
    """Fit ``trainer``'s reward model from ``job.net_state`` (and Adam from
    ``optimizer_state``, where given) on the job's rows."""
    net = trainer.reward_net
    net.load_state_dict(job.net_state)
    if optimizer_state is not None:
        trainer.optimizer.load_state_dict(optimizer_state)
    kept = trainer.generator
    trainer.generator = torch.Generator(device=job.expert.obs.device).manual_seed(job.seed)
    try:
        metrics = run_steps(trainer, job.expert, job.policy, job.steps, job.size, job.penalty_every)
    finally:
        trainer.generator = kept
    return DiscResult(state_copy(net), metrics)


class DiscWorker(Protocol):
    """Where jobs run: `submit` one, `collect` its result (None if none is pending)."""

    def submit(self, job: DiscJob) -> None: ...
    def collect(self) -> DiscResult | None: ...
    def close(self) -> None: ...


class InlineWorker:
    """Runs each job on the callback's own trainer when its result is collected, so the
    reward model between a submit and its collection is the one a worker process leaves."""

    def __init__(self, trainer: DiscriminatorTrainer):
        self.trainer = trainer
        self._job: DiscJob | None = None

    def submit(self, job: DiscJob) -> None:
        assert self._job is None, "collect the pending job's result first"
        self._job = job

    def collect(self) -> DiscResult | None:
        job, self._job = self._job, None
        return None if job is None else run_job(self.trainer, job)

    def close(self) -> None:
        self._job = None


class ProcessWorker:
    """Runs jobs in a child Python process (``python -m airl_wrappers.disc_worker_main``).

    A fresh interpreter, not ``multiprocessing``: spawning re-imports the user's main script,
    which breaks scripts without an ``if __name__ == "__main__"`` guard, and forking a process
    whose torch threads are running can deadlock. Messages are pickles over the child's pipes;
    both ends are this package. Each job carries Adam's state there and back, so the child
    holds nothing a job needs, and until the child has imported torch (a few seconds) jobs run
    inline: a run pays no start-up wait, and gets the same numbers either way.
    """

    def __init__(self, trainer: DiscriminatorTrainer):
        self.trainer = trainer
        env = dict(os.environ)
        # the child imports this package from wherever the parent found it
        env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p)
        try:
            self._process = subprocess.Popen(
                [sys.executable, "-m", "airl_wrappers.disc_worker_main"],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                env=env,
            )
        except OSError as err:
            raise AIRLWorkerError(f"the discriminator's worker did not start: {err}") from err
        self._ready = self._started = False
        self._sent = False
        self._inline = InlineWorker(trainer)

    def ready(self, timeout: float = 0.0) -> bool:
        """Whether the child has started and waits for jobs (waiting up to ``timeout`` s)."""
        if not self._ready:
            stdout = self._process.stdout
            assert stdout is not None
            if os.name == "posix":  # elsewhere select takes no pipes: wait for the child
                readable, _, _ = select.select([stdout], [], [], timeout)
                if not readable:
                    return False
            self._ready = self._receive() == "ready"
        return self._ready

    def submit(self, job: DiscJob) -> None:
        assert not self._sent, "collect the pending job's result first"
        if not self.ready():
            self._inline.submit(job)
            return
        if not self._started:
            net = copy.deepcopy(self.trainer.reward_net).cpu()
            self._send(("start", net, self.trainer.settings))
            self._started = True
        self._send(("fit", job, self.trainer.optimizer.state_dict()))
        self._sent = True

    def collect(self) -> DiscResult | None:
        if not self._sent:
            return self._inline.collect()
        self._sent = False
        result = self._receive()
        assert isinstance(result, DiscResult) and result.optimizer_state is not None
        self.trainer.optimizer.load_state_dict(result.optimizer_state)
        return result

    def close(self) -> None:
        """Tell the child to end, without waiting: it ends on the pipe's close, and its exit
        (an interpreter with torch loaded, about a second) costs the run nothing."""
        self._inline.close()
        if self._process.poll() is None and not self._ready:
            self._process.kill()  # still importing: nothing to lose
        for pipe in (self._process.stdin, self._process.stdout):
            if pipe is not None:
                with contextlib.suppress(OSError):  # EOF on the child's stdin ends its loop
                    pipe.close()

    def __del__(self) -> None:  # a callback dropped mid-run leaves no process behind
        if getattr(self, "_process", None) is not None and self._process.poll() is None:
            self._process.kill()
            self._process.wait()  # reaped, so no zombie and no ResourceWarning

    def _send(self, message: tuple[Any, ...]) -> None:
        assert self._process.stdin is not None
        try:
            pickle.dump(message, self._process.stdin, protocol=pickle.HIGHEST_PROTOCOL)
            self._process.stdin.flush()
        except (BrokenPipeError, OSError) as err:
            raise self._died() from err

    def _receive(self) -> object:
        assert self._process.stdout is not None
        try:
            kind, payload = pickle.load(self._process.stdout)
        except (EOFError, OSError, pickle.UnpicklingError) as err:
            raise self._died() from err
        if kind == "error":
            raise AIRLWorkerError(
                f"the discriminator's worker process failed:\n{payload}\n{WORKER_FAILED}"
            )
        return payload

    def _died(self) -> AIRLWorkerError:
        try:
            code = self._process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            code = None
        return AIRLWorkerError(
            f"the discriminator's worker process ended unexpectedly (exit code {code}; its "
            f"error, if any, is on stderr above). {WORKER_FAILED}"
        )


class AIRLWorkerError(RuntimeError):
    """The discriminator's worker process failed or ended."""


def warm_up() -> None:
    """Pay torch's one-off costs before the child says it is ready: its first optimizer step
    imports more of torch (about 1 s here), which would otherwise stall the first job's pipe."""
    weight = torch.nn.Parameter(torch.zeros(2, 2))
    optimizer = adam([weight], lr=1e-3, weight_decay=0.0)
    (weight @ torch.ones(2)).sum().backward()
    optimizer.step()


def serve(inbox: IO[bytes], outbox: IO[bytes]) -> None:
    """The child's loop: say it is ready, then answer jobs until its input closes."""
    torch.set_num_threads(1)  # small networks: calls cost more than rows

    def answer(message: tuple[str, object]) -> None:
        pickle.dump(message, outbox, protocol=pickle.HIGHEST_PROTOCOL)
        outbox.flush()

    warm_up()
    answer(("ok", "ready"))
    trainer: DiscriminatorTrainer | None = None
    while True:
        try:
            message = pickle.load(inbox)
        except EOFError:  # the parent is gone
            return
        kind = message[0]
        try:
            if kind == "start":
                net, settings = message[1:]
                trainer = DiscriminatorTrainer(net, **settings)
                continue  # nothing to answer
            assert trainer is not None and kind == "fit", f"unexpected message {kind!r}"
            job, optimizer_state = message[1:]
            result = run_job(trainer, job, optimizer_state)
            result.optimizer_state = trainer.optimizer.state_dict()
            answer(("ok", result))
        except Exception:  # the parent raises it, with this traceback
            import traceback

            answer(("error", traceback.format_exc()))
