"""The discriminator's side of an AIRL round: rows as batches with the current log π, the
updates on expert vs replayed rows, the absorbing rows' weights, and the probes that show a
reward overfitting. A mixin of ``AIRLCallback``, which owns the attributes it reads.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.vec_env import VecNormalize

from airl_wrappers.disc_worker import DiscJob, run_steps, state_copy
from airl_wrappers.discriminator import Batch, DiscriminatorTrainer
from airl_wrappers.errors import LogPiLockWarning, log_pi_lock_message
from airl_wrappers.metrics import pearson
from airl_wrappers.policy_log_prob import policy_log_prob, uses_clipped_log_pi
from airl_wrappers.recorder import RolloutRecorder
from airl_wrappers.replay import Rollout, RolloutReplay, draw
from airl_wrappers.reward_net import GAILNet, RewardNet
from airl_wrappers.spaces import action_factors

LOCK_NATS = 20.0
"""Nats per factor of log π by which the expert's −log π may exceed the policy's own before a
round counts as locked: runs that imitate show 1–4, Swimmer-v5's stalled runs 40–1,041
(docs/results.md, sessions 21 and 40)."""
LOCK_ROUNDS = 3
"""Locked rounds in a row before `LogPiLockWarning`, so one round's outliers do not warn."""


class DiscriminatorRounds:
    """Discriminator training and probes over ``expert`` rows and the ``replay``."""

    reward_net: RewardNet | GAILNet | None
    trainer: DiscriminatorTrainer | None
    replay: RolloutReplay
    generator: torch.Generator
    expert: Rollout
    recorder: RolloutRecorder
    device: torch.device
    obs_space: spaces.Space[Any]
    act_space: spaces.Space[Any]
    vec_normalize: VecNormalize | None
    log_pi: str
    absorbing_log_pi: str
    disc_updates: int | None
    disc_sample_ratio: float
    disc_batch_size: int
    disc_log_pi_floor: float | None
    disc_grad_penalty_every: int
    replay_current_share: float | None
    model: Any
    logger: Any  # BaseCallback's
    _locked_rounds: int
    _warned_lock: bool

    @property
    def algo(self) -> OnPolicyAlgorithm:
        """The algorithm being trained (checked to be on-policy at set-up)."""
        assert isinstance(self.model, OnPolicyAlgorithm)
        return self.model

    def _tensors(self, rows: Rollout, keys: Sequence[str]) -> list[torch.Tensor]:
        return [torch.as_tensor(rows[k], device=self.device) for k in keys]

    def _clipped_log_pi(self) -> bool:
        return uses_clipped_log_pi(self.algo.policy, self.act_space, self.log_pi)

    def _log_pi(self, rows: Rollout, policy_obs: np.ndarray | None = None) -> torch.Tensor:
        """log π(a|s) under the current policy, for expert or replayed rows (``log_pi``);
        ``policy_obs``: the rows' observations as the policy saw them, where known."""
        policy, clipped = self.algo.policy, self._clipped_log_pi()
        return policy_log_prob(
            policy, rows, self.obs_space, self.act_space, self.vec_normalize, clipped, policy_obs
        )

    def n_disc_updates(self) -> int:
        """Discriminator steps per rollout: ``disc_updates``, or from ``disc_sample_ratio``."""
        if self.disc_updates is not None:
            return self.disc_updates
        rollout = self.algo.n_steps * self.algo.n_envs
        return max(1, round(self.disc_sample_ratio * rollout / self.disc_batch_size))

    def _batch(self, rows: Rollout) -> Batch:
        obs, acts, next_obs, terminated, absorbing = self._tensors(
            rows, ("obs", "g_acts", "next_obs", "terminated", "absorbing")
        )
        log_pi = self._log_pi(rows)
        # The absorbing state's action: one (log π = 0), or, with absorbing_log_pi="mean", the
        # policy's mean log π over its live rows, so r_abs is on the scale of g (which absorbs
        # log π's scale); set in `train_discriminator`, the same for both classes.
        log_pi = torch.where(absorbing.bool(), torch.zeros_like(log_pi), log_pi)
        return Batch(obs, acts, next_obs, terminated, log_pi, absorbing)

    def _disc_batches(self) -> tuple[Batch, Batch, dict[str, float]]:
        """A round's expert and replayed rows for every step, with log π under the current
        policy, and each class's mean −log π.

        The policy does not change during the steps, so log π of every sampled row is
        computed in one pass up front: the same numbers as per step, at a fraction of the cost.
        """
        n, size = self.n_disc_updates(), self.disc_batch_size
        idx = draw(len(self.expert["obs"]), n * size, self.generator, self.expert["weight"])
        expert = self._batch({k: v[idx] for k, v in self.expert.items()})
        policy = self._batch(
            self.replay.sample(n * size, self.generator, self.replay_current_share)
        )
        neg_log_pi = {
            f"{name}_neg_log_pi": float(-_live_mean(b.log_pi, b))
            for name, b in (("expert", expert), ("policy", policy))
        }
        if self.disc_log_pi_floor is not None:
            # Below the floor, −log π alone would tell the classes apart and saturate the loss,
            # leaving f without a gradient (docs/results.md, session 21).
            floor = self.disc_log_pi_floor * action_factors(self.act_space)
            for batch in (expert, policy):
                batch.log_pi = batch.log_pi.clamp(min=floor)
        if self.absorbing_log_pi == "mean":
            mean = _live_mean(policy.log_pi, policy)
            for batch in (expert, policy):
                batch.log_pi = torch.where(batch.absorbing.bool(), mean, batch.log_pi)
        return expert, policy, neg_log_pi

    def train_discriminator(self) -> dict[str, float]:
        """``disc_updates`` steps on expert vs replayed policy samples; mean metrics."""
        assert self.trainer is not None
        expert, policy, metrics = self._disc_batches()
        n, size = self.n_disc_updates(), self.disc_batch_size
        steps = run_steps(self.trainer, expert, policy, n, size, self.disc_grad_penalty_every)
        return metrics | steps

    def disc_job(self) -> tuple[DiscJob, dict[str, float]]:
        """The same round as `train_discriminator`, as a job for ``disc_worker`` (its
        penalty draws from a seed of their own), and the classes' mean −log π."""
        assert self.reward_net is not None
        expert, policy, metrics = self._disc_batches()
        seed = int(torch.randint(2**62, (), generator=self.generator))
        state = state_copy(self.reward_net)
        n, size = self.n_disc_updates(), self.disc_batch_size
        job = DiscJob(state, expert, policy, n, size, self.disc_grad_penalty_every, seed)
        return job, metrics

    def log_round(self, metrics: dict[str, float], reward: np.ndarray | None) -> None:
        """Record a round's metrics, the relabelled reward's mean (if given), the replay's size
        and r_abs under ``airl/``."""
        for key, value in metrics.items():
            self.logger.record(f"airl/{key}", value)
        if reward is not None:
            self.logger.record("airl/reward_mean", float(reward.mean()))
        self.logger.record("airl/replay_size", len(self.replay))
        if self.reward_net is not None and self.reward_net.absorbing_logit is not None:
            r_abs = float(self.reward_net.absorbing_logit.detach())
            self.logger.record("airl/absorbing_reward", r_abs)

    def watch_log_pi(self, metrics: dict[str, float], round_: str) -> None:
        """Warn once (`LogPiLockWarning`) after `LOCK_ROUNDS` locked rounds in a row.

        A round is locked when the expert's mean −log π exceeds the policy's own by more than
        `LOCK_NATS` per factor of log π: the AIRL logit f − log π then separates the classes
        through −log π alone (docs/results.md, session 21). Not with a floor, nor for GAIL.
        """
        if self._warned_lock or self.disc_log_pi_floor is not None:
            return  # a floor is the fix; once told, a user needs no repeat
        if not isinstance(self.reward_net, RewardNet):
            return  # GAIL's logit has no log π
        expert, policy = metrics["expert_neg_log_pi"], metrics["policy_neg_log_pi"]
        locked = expert - policy > LOCK_NATS * action_factors(self.act_space)
        self._locked_rounds = self._locked_rounds + 1 if locked else 0
        if self._locked_rounds >= LOCK_ROUNDS:
            message = log_pi_lock_message(round_, expert, policy, LOCK_ROUNDS)
            warnings.warn(message, LogPiLockWarning, stacklevel=2)
            self._warned_lock = True

    def probe(self, rows: Rollout) -> dict[str, float]:
        """What shows a reward overfitting as it happens, over the newest rollout: g's range
        (max − min) and its Pearson r with the env's own reward (when the env has one)."""
        if not isinstance(self.reward_net, RewardNet):
            return {}
        obs, acts = self._tensors(rows, ("obs", "g_acts"))
        with torch.no_grad():
            g = self.reward_net.g(obs, acts).cpu().numpy()
        env_reward = self.recorder.env_rewards.reshape(-1)
        out = {"g_range": float(g.max() - g.min())}
        if np.ptp(env_reward) > 0 and np.ptp(g) > 0:
            out["g_env_reward_corr"] = pearson(g, env_reward)
        return out


def _live_mean(values: torch.Tensor, batch: Batch) -> torch.Tensor:
    """Mean of ``values`` over ``batch``'s rows that are not absorbing (0 if there are none)."""
    live = batch.absorbing == 0
    return values[live].mean() if live.any() else values.new_zeros(())
