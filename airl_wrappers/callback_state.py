"""Snapshots of an AIRL callback's learning state, for checkpoints and exact resumes, and
its reward files.

A mixin of ``AIRLCallback``: the reward model, its optimizer, the replay of recent rollouts,
the minibatch generator and the episode clock (how long each running episode has lived, for
the absorbing rows' weights), which together make a resumed run continue as if never stopped.
"""

from __future__ import annotations

import copy
import io
import os
from pathlib import Path
from typing import Any

import torch
from gymnasium import spaces

from airl_wrappers.atomic import atomic_write
from airl_wrappers.demonstrations import Demonstrations
from airl_wrappers.discriminator import DiscriminatorTrainer, own_absorbing_group
from airl_wrappers.errors import AIRLError, require_count
from airl_wrappers.obs_scaling import RunningMoments
from airl_wrappers.recorder import RolloutRecorder
from airl_wrappers.replay import RolloutReplay
from airl_wrappers.reward_file import save_reward_file
from airl_wrappers.reward_net import GAILNet, RewardNet, RewardNetConfig


class CallbackState:
    """``state_dict`` / ``load_state_dict`` and their files, for the attributes below, and
    the reward file (`save_reward`)."""

    reward_net: RewardNet | GAILNet | None
    trainer: DiscriminatorTrainer | None
    replay: RolloutReplay
    generator: torch.Generator
    n_rounds: int
    state_only: bool
    obs_moments: RunningMoments | None
    entropy_weight: float
    policy_reward: str
    demonstrations: Demonstrations
    obs_space: spaces.Space[Any]
    act_space: spaces.Space[Any]
    model: Any
    # Set by load_state_dict before the model is known; the callback applies it at set-up.
    _pending_state: dict[str, Any] | None
    settle: Any  # LaggedRounds': collects a lagged fit still pending
    absorbing_log_pi: str
    absorbing_lr_scale: float | str
    recorder: RolloutRecorder  # built at set-up, before a pending state is applied
    average_reward: bool
    # The running mean of reward_net's parameters over rounds 1..n_rounds (average_reward).
    average_net: RewardNet | None

    def state_dict(self) -> dict[str, Any]:
        """A snapshot of the reward model, optimizer, replay and sampling state.

        Deep-copied: torch's own state dicts share storage with the live tensors, so a later
        update would otherwise change a snapshot already taken.
        """
        assert self.reward_net is not None and self.trainer is not None
        self.settle()  # a lagged fit still pending joins the state it belongs to
        state = {
            "config": self.reward_net.config.to_dict(),
            "reward_net": self.reward_net.state_dict(),
            "optimizer": self.trainer.optimizer.state_dict(),
            "replay": self.replay.state_dict(),
            "generator": self.generator.get_state(),
            "n_rounds": self.n_rounds,
            "absorbing_options": [self.absorbing_log_pi, float(self.absorbing_lr_scale)],
        }
        # an episode running across the checkpoint keeps its length
        state["episode_clock"] = self.recorder.clock()
        if self.average_net is not None:
            state["average_net"] = self.average_net.state_dict()
        if self.obs_moments is not None:  # tensors: checkpoints load with weights_only
            moments = self.obs_moments.state_dict()
            state["obs_moments"] = {k: torch.as_tensor(v) for k, v in moments.items()}
        return copy.deepcopy(state)

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore `state_dict`; before ``learn`` it is applied once the model is known."""
        if self.reward_net is None:
            self._pending_state = state
            self.state_only = bool(state["config"]["state_only"])
            return
        self._apply_state(state)

    def _apply_state(self, state: dict[str, Any]) -> None:
        assert self.reward_net is not None and self.trainer is not None
        self._check_average(state, self.reward_net.config)  # before anything is loaded
        self.reward_net.load_state_dict(state["reward_net"])
        self.trainer.optimizer.load_state_dict(state["optimizer"])
        self.replay.load_state_dict(state["replay"])
        self.generator.set_state(state["generator"])
        self.n_rounds = int(state["n_rounds"])
        if "episode_clock" in state:  # absent from checkpoints before session 30
            self.recorder.set_clock(state["episode_clock"])
        if self.obs_moments is not None and "obs_moments" in state:
            moments = state["obs_moments"]
            self.obs_moments.load_state_dict({k: v.numpy() for k, v in moments.items()})
        self.average_net = None
        if self.average_reward and isinstance(self.reward_net, RewardNet) and self.n_rounds > 0:
            self.average_net = frozen_copy(self.reward_net)
            self.average_net.load_state_dict(state["average_net"])

    def _check_average(self, state: dict[str, Any], config: RewardNetConfig) -> None:
        """A clear error, before anything is built, where a checkpoint that ``average_reward``
        needs an average from holds none."""
        rounds = int(state["n_rounds"])
        if self.average_reward and config.kind == "airl" and rounds and "average_net" not in state:
            raise ValueError(
                f"the checkpoint (after {rounds} rounds) holds no reward average: it was "
                "written with average_reward=False, or before the option existed (session "
                "33). Pass average_reward=False to resume it"
            )

    def _update_average(self) -> None:
        """Fold this round's reward model into `average_net`, the mean over every round so
        far (Polyak–Ruppert averaging; see `airl_wrappers.reward_average`)."""
        if not self.average_reward or not isinstance(self.reward_net, RewardNet):
            return
        if self.average_net is None:  # round 1
            self.average_net = frozen_copy(self.reward_net)
            return
        with torch.no_grad():
            pairs = zip(self.average_net.parameters(), self.reward_net.parameters(), strict=True)
            for mean, live in pairs:
                mean.add_(live - mean, alpha=1.0 / self.n_rounds)

    def _check_absorbing_options(self, state: dict[str, Any], config: RewardNetConfig) -> None:
        """A clear error where the checkpoint's absorbing options are not this run's (the
        defaults became "auto" in session 24). Older checkpoints hold no options: then only a
        mismatch of r_abs's own optimizer group, which a scale other than 1 adds, shows."""
        scale = float(self.absorbing_lr_scale)
        here = [self.absorbing_log_pi, scale]
        fix = (
            'pass the checkpoint\'s to resume it (the defaults became "auto" in session 24: '
            '"mean" and 30 for AIRL with Box actions; before, "zero" and 1)'
        )
        saved = state.get("absorbing_options")
        if saved is not None and list(saved) != here:
            raise ValueError(
                f"the checkpoint was trained with absorbing_log_pi={saved[0]!r} and "
                f"absorbing_lr_scale={saved[1]!r}, and this callback has {here[0]!r} and "
                f"{here[1]!r}: {fix}"
            )
        groups = len(state["optimizer"]["param_groups"])
        expected = 2 if own_absorbing_group(scale, config.absorbing) else 1
        if saved is None and groups != expected:
            was = "1" if groups == 1 else "not 1"
            raise ValueError(
                f"the checkpoint was trained with absorbing_lr_scale {was}, and this callback "
                f"has {here[1]!r}: {fix}"
            )

    def save_reward(self, path: str | os.PathLike[str], *, live: bool = False) -> Path:
        """Write the frozen reward (g, h, normalisation, spaces, γ) to a safe reward file:
        with ``average_reward`` the mean of every round's reward model, else (or with
        ``live=True``, as the ``save_reward_every`` snapshots are) the current round's."""
        if self.reward_net is None:
            raise RuntimeError("no reward yet: call model.learn(..., callback=this) first")
        if not live:
            self.settle()  # the lagged schedule's pending fit belongs to the reward
        if isinstance(self.reward_net, GAILNet):
            raise AIRLError(
                "GAIL's discriminator is not a reward that transfers; save the policy "
                "(model.save) and run it instead, or use discriminator='airl'."
            )
        extra = {
            "entropy_weight": self.entropy_weight,
            "policy_reward": self.policy_reward,
            "rounds": self.n_rounds,
            "algorithm": type(self.model).__name__,
            "env_id": self.demonstrations.metadata.get("env_id"),
        }
        net = self.reward_net
        if self.average_net is not None and not live:
            net, extra["averaged_rounds"] = self.average_net, self.n_rounds
        return save_reward_file(path, net, self.obs_space, self.act_space, extra)

    def save_checkpoint(self, path: str | os.PathLike[str]) -> Path:
        """Atomically write `state_dict` (tensors only; read back with weights_only)."""
        state = self.state_dict()
        return atomic_write(path, lambda handle: torch.save(state, handle))

    def load_checkpoint(self, path: str | os.PathLike[str]) -> None:
        data = io.BytesIO(Path(path).read_bytes())
        self.load_state_dict(torch.load(data, weights_only=True, map_location="cpu"))


def frozen_copy(net: RewardNet) -> RewardNet:
    """A copy of ``net`` that no optimizer moves: the reward average's starting point."""
    return copy.deepcopy(net).requires_grad_(False)


def snapshot_path(path: str | os.PathLike[str], rounds: int) -> Path:
    """Where ``save_reward_every`` writes the reward of round ``rounds``:
    ``reward.airl`` -> ``reward-round00010.airl`` beside it."""
    path = Path(path)
    return path.with_name(f"{path.stem}-round{rounds:05d}{path.suffix}")


def snapshot_every(every: object, path: str | os.PathLike[str] | None) -> int | None:
    """``save_reward_every`` checked: None, or a whole number of rounds with a
    ``save_reward_path`` to number the snapshots after."""
    if every is None:
        return None
    rounds = require_count("save_reward_every", every, why="it counts rounds (rollouts)")
    if path is None:
        raise ValueError(
            f"save_reward_every={every!r} needs a save_reward_path to number the snapshots "
            "after (reward.airl gives reward-round00010.airl beside it)"
        )
    return rounds
