"""AIRL rounds one round behind (``disc_worker="inline" | "process"``): rollout k is relabelled
by the discriminator fitted through rollout k − 1, and the fit on rollout k is a job for
`airl_wrappers.disc_worker`, collected at the next rollout end. A mixin of ``AIRLCallback``.

A round ends (`end_round`: counted, averaged, logged, snapshotted) when its fit is collected:
at the next rollout end, when training ends, or when a checkpoint is taken (`settle`). Between
a submit and its collection nothing reads the reward model, so collecting early changes no
number: a resumed run continues as if never stopped. ``n_rounds`` counts collected fits, so
code that names a checkpoint by it calls `settle` first.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from airl_wrappers.callback_relabel import DIVERGED
from airl_wrappers.callback_state import snapshot_path
from airl_wrappers.disc_worker import DiscJob, DiscWorker, InlineWorker, ProcessWorker
from airl_wrappers.discriminator import DiscriminatorTrainer
from airl_wrappers.errors import require_finite
from airl_wrappers.replay import Rollout, RolloutReplay
from airl_wrappers.reward_net import GAILNet, RewardNet

DISC_WORKERS = ("off", "inline", "process")


class LaggedRounds:
    """Round ends shared by both schedules, and the lagged schedule's worker."""

    disc_worker: str
    worker: DiscWorker | None
    _pending_metrics: dict[str, float]
    reward_net: RewardNet | GAILNet | None
    trainer: DiscriminatorTrainer | None
    replay: RolloutReplay
    generator: torch.Generator
    device: torch.device
    n_rounds: int
    num_timesteps: int
    save_reward_every: int | None
    save_reward_path: Any
    logger: Any
    obs_moments: Any
    # the other mixins' methods this one calls
    _update_average: Any
    _update_scale: Any
    log_round: Any
    watch_log_pi: Any
    save_reward: Any
    relabel: Any
    probe: Any
    disc_job: Any

    def _round_name(self) -> str:
        """The round being finished, as errors and warnings name it."""
        return f"AIRLCallback round {self.n_rounds + 1} (after {self.num_timesteps} steps)"

    def check_metrics(self, metrics: dict[str, float]) -> None:
        """A clear error where the fit diverged (before its reward is used or saved)."""
        what = f"{self._round_name()}: the discriminator's metrics"
        require_finite(list(metrics.values()), what, DIVERGED)

    def end_round(self, metrics: dict[str, float], reward: np.ndarray | None) -> None:
        """Count a finished fit: fold it into the average, log it, snapshot it."""
        round_ = self._round_name()
        self.n_rounds += 1
        self._update_average()
        self.log_round(metrics, reward)
        self.watch_log_pi(metrics, round_)
        if self.save_reward_every and self.n_rounds % self.save_reward_every == 0:
            assert self.save_reward_path is not None
            self.save_reward(snapshot_path(self.save_reward_path, self.n_rounds), live=True)

    # --- the lagged schedule ---------------------------------------------------------------
    def start_worker(self) -> None:
        """A worker for this ``learn`` call, holding the trainer as it is now."""
        self.stop_worker()
        if self.disc_worker == "off":
            return
        assert self.trainer is not None
        if self.disc_worker == "inline":
            self.worker = InlineWorker(self.trainer)
            return
        if self.device.type != "cpu":
            raise ValueError(
                f"disc_worker='process' fits the discriminator on a second process's CPU, and "
                f"this model runs on {self.device}. Pass disc_worker='inline' (the same "
                "schedule in this process) or 'off'"
            )
        self.worker = ProcessWorker(self.trainer)

    def lagged_round(self, rows: Rollout, replayed: Rollout) -> None:
        """Relabel this rollout with the reward model as it stands, then submit its fit."""
        assert self.worker is not None
        self.settle()
        reward = self.relabel(rows)
        # the g this rollout was relabelled by, not the fit's result (that is one round on)
        self.logger.record("airl/reward_mean", float(reward.mean()))
        for key, value in self.probe(rows).items():
            self.logger.record(f"airl/{key}", value)
        self.replay.add(replayed, self.generator)
        if self.obs_moments is not None:
            self._update_scale(rows["obs"])
        job, self._pending_metrics = self.disc_job()
        assert isinstance(job, DiscJob)
        self.worker.submit(job)

    def settle(self) -> None:
        """Collect the submitted fit, if any, into the reward model (and Adam) and end its
        round: at the next rollout end, for a checkpoint, a reward file or the run's end."""
        result = self.worker.collect() if self.worker is not None else None
        if result is None:
            return
        assert self.reward_net is not None
        self.reward_net.load_state_dict(result.net_state)
        metrics = self._pending_metrics | result.metrics
        self.check_metrics(metrics)
        self.end_round(metrics, None)

    def stop_worker(self) -> None:
        """Settle and close this ``learn`` call's worker, if it has one."""
        if self.worker is None:
            return
        self.settle()
        self.worker.close()
        self.worker = None
