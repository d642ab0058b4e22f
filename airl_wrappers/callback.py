"""AIRLCallback: AIRL (Alg. 1) inside any SB3 on-policy algorithm's ``learn`` loop.

The one module that knows SB3's rollout buffer. At each rollout end it (1) adds the rollout to
the replay of the last ``replay_iterations`` rollouts, (2) trains the discriminator on expert
vs replayed samples, (3) relabels the buffer's rewards with f − α·log π, and (4) recomputes
returns and advantages, which SB3 computed before ``on_rollout_end``. With a lagged
``disc_worker`` it relabels first and fits after (`airl_wrappers.callback_lag`).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any, Literal

import torch
from stable_baselines3.common.callbacks import BaseCallback

from airl_wrappers.callback_lag import DISC_WORKERS, LaggedRounds
from airl_wrappers.callback_relabel import BufferRelabel
from airl_wrappers.callback_setup import (
    RewardModelSetup,
    absorbing_choices,
    current_share,
    log_pi_floor,
    require_on_policy,
)
from airl_wrappers.callback_state import CallbackState, snapshot_every
from airl_wrappers.demonstrations import Demonstrations
from airl_wrappers.disc_worker import DiscWorker
from airl_wrappers.discriminator import DiscriminatorTrainer
from airl_wrappers.errors import one_of, require_count, require_number
from airl_wrappers.formats import load_demonstrations
from airl_wrappers.obs_scaling import ObsScaling, RunningMoments, check_obs_scaling
from airl_wrappers.replay import RolloutReplay, rollout_rows, with_absorbing_rows
from airl_wrappers.reward_net import GAILNet, RewardNet

NEGATIVE_ALPHA = "a negative α rewards the policy for being certain"


class AIRLCallback(LaggedRounds, BufferRelabel, RewardModelSetup, CallbackState, BaseCallback):
    """Learn an AIRL reward while an SB3 on-policy algorithm (TRPO, PPO, A2C) trains on it.

    The defaults were chosen on held-out point mazes and on Pendulum's selection seeds
    (docs/results.md, "Choosing the discriminator on validation mazes" and "Package defaults
    on Pendulum and the maze"): a 2×32 g, a gradient penalty of 1e-3 on observations scaled
    by the space's bounds, 4 discriminator samples per env step, and the policy trained on
    g − α·log π with App. D's α = 0.1, with which the AIRL policy imitates as well. Scored
    once on the test maze, the saved state-only reward re-optimises to 0.99 of the oracle.
    λ was chosen again in session 20 on the mazes, Pendulum and the authors' ant, and the
    absorbing-state options in session 24 on four terminating validation envs (below).
    They were chosen inside TRPO: with rl-zoo3's tuned PPO on Pendulum the AIRL policy reached
    0.65 of the expert and no saved reward re-optimised (docs/faq.md, "TRPO or PPO?").

    Args:
        demonstrations: expert `Demonstrations`, or a path: our ``.npz``, imitation's
            saved trajectories or a Minari dataset (see `load_demonstrations`).
        state_only: g(s) (disentangled, transferable) rather than g(s, a).
        replay_iterations: how many rollouts serve as negatives (App. D: 20).
        replay: which rollouts: ``"recent"``, the last ``replay_iterations`` (App. D), or
            ``"reservoir"``, the newest and a uniform sample of all earlier ones, so that the
            broad early policies stay among the negatives (the authors' replay favours
            keeping old paths). With clipped log π and α = 1 it made Pendulum's policy and
            reward both work but failed the validation mazes (0.21; docs/api.md).
        entropy_weight: α in the policy reward f − α·log π; 1 gives log D − log(1 − D).
            0.1 (App. D; session 7): validation mazes 0.95 against 0.92 with 1, and on
            Pendulum (selection seeds 10, 11) an AIRL policy at 0.99 and 0.96 of the expert
            against −0.38 and −0.36 with 1, whose free bonus under clipping blows the
            policy's std up; its reward re-optimised to 0.93 and 0.07 (with 1: 0.95, 0.73),
            and on the target seeds 0–2 to 0.34 by TRPO, 0.98 by SAC (policy 0.97).
        log_pi: which log π(a|s) the entropy bonus and the discriminator use for Box actions
            of a Gaussian policy. ``"clipped"``: of the action the env executed, under the
            Gaussian clipped to the bounds (a point mass on each bound), so a policy cannot
            buy entropy with samples beyond the bounds that all execute the same action.
            ``"sampled"``: of the unclipped sample, as SB3 stores it. gSDE's (unsquashed)
            Gaussian counts as Gaussian; other spaces and distributions always use SB3's own
            log π.
        policy_reward: ``"f"`` trains the policy on f − α·log π (Alg. 1). ``"g"`` trains it on
            g − α·log π, as the authors' released code does by default: f − g is shaping by the
            potential h with the policy's own γ, so both have the same optimal policy, but with
            "g" the critic need not track h, which the discriminator changes every rollout.
            Pendulum (SB3's default TRPO, seed 10): re-optimised 0.91 with "g", 0.86 with "f".
        discriminator: ``"airl"``, or ``"gail"`` for the paper's GAIL baseline: an
            unstructured D(s, a) (hidden layers ``g_hidden``, default 2×32) whose policy
            reward is log D − log(1 − D) − α·log π, the same logit form as AIRL's f − log π.
            (−log(1 − D) saturates at 0 once D is confident, and with it GAIL learned nothing
            on Pendulum or the point maze.) GAIL learns no transferable reward.
        gamma: discount of the shaping term; defaults to the algorithm's gamma.
        g_hidden: hidden widths of g; empty gives the linear g of App. D, which cannot peak at
            a goal and learned nothing on Swimmer and HalfCheetah (the default is the authors'
            released 2×32 ReLU g).
        h_hidden: hidden widths of h (App. D: two layers of 32 ReLU units).
        obs_scaling: how the reward model scales observations (kept inside the saved reward):
            ``"none"`` (raw, as the authors' code), ``"bounds"`` (the observation space's
            finite bounds onto [−1, 1]), ``"running"`` (mean and std of every expert and
            policy observation so far), ``"auto"`` (``"bounds"`` where the space has finite
            bounds, ``"running"`` on the dimensions it leaves unbounded, as MuJoCo's are),
            ``"shrink"`` (``"auto"`` that never divides by less than 1) or ``"expert"`` (the
            expert's, which puts unseen states many σ away; see `airl_wrappers.obs_scaling`).
            ``"bounds"`` kept the validation mazes (``"none"`` 0.71, ``"expert"`` 0.40) and
            re-optimised Pendulum's reward to 0.95 against 0.91 with ``"none"`` (seed 10).
        disc_updates: discriminator gradient steps per rollout; ``None`` derives them from
            ``disc_sample_ratio``, so that rollouts of any size get comparable training.
        disc_sample_ratio: with ``disc_updates=None``, policy samples (and as many expert
            samples) the discriminator trains on per env step of the rollout:
            updates = max(1, round(ratio · rollout size / ``disc_batch_size``)). The default
            4 is 32 steps of 256 per 2,048-step rollout; 0.5 (16 of 64) scored 0.54 against
            0.71 on the validation mazes. 1 (8 of 256, a quarter of the cost) kept the
            mazes (0.97) but its Pendulum rewards did not re-optimise with TRPO (−0.23).
        disc_batch_size: expert samples and policy samples per step (each).
        disc_lr: Adam learning rate of the discriminator.
        disc_weight_decay: L2 penalty on g and h, for smoother rewards far from the data.
        disc_grad_penalty: λ of a zero-centred gradient penalty on the discriminator's logit
            with respect to its inputs, between expert and policy samples (Lipschitz
            regularisation; see `DiscriminatorTrainer`). In the units of the observations
            (the maze's arena is 0.7 wide): 1e-3 scored 0.92 on the validation mazes, 0
            scored 0.71, and 1e-2 (a smooth ramp that misses the goal) 0.42. On Swimmer-v5,
            whose observations span several units, 1e-3 stalled 4 of 5 seeds at 0.2–0.4 of
            the expert (mean 0.41), where 0 reached 0.86 (500k steps, docs/faq.md); on three
            validation envs (mazes, Pendulum, the authors' ant) 1e-3 scored 0.72, 1e-4 0.64
            and 0 0.45.
        disc_grad_penalty_every: take the gradient penalty on every this-many-th
            discriminator step only, at that many times λ (a lazy penalty, Karras et al.
            2020): in a tight loop the penalty is about half a step's cost; in a run, every
            4th step moved the overhead by one to three points (docs/results.md, session 24).
            1 is every step.
        disc_log_pi_floor: the lowest log π(a|s), in nats per action dimension (a Box's
            width; 1 for Discrete), that the discriminator's logit f − log π uses; ``None``
            uses log π as it is. A policy whose mass has left every expert action is told
            apart by −log π alone and g stops learning (`LogPiLockWarning`); on Swimmer −5
            freed such a run together with ``disc_grad_penalty=0`` (docs/faq.md).
        replay_current_share: share of each discriminator batch drawn from the newest
            rollout (the rest uniform over the replay); ``None`` samples all uniformly.
        absorbing: absorbing states (Kostrikov et al., 2019) for episodes that truly
            terminate: each termination leads, in expert and policy data alike, to an absorbing
            state with a learned reward r_abs of its own, and the relabelled return of a
            terminating step bootstraps through it (+ γ·r_abs / (1 − γ)). The reward file
            keeps r_abs, and `LearnedRewardWrapper` adds the same term at a termination.
            Without it, the learned reward's offset decides whether ending early pays. It
            changes nothing where no episode terminates (time limits are not terminations).
        absorbing_weight: how much of the data a termination's absorbing state is.
            ``"episode"``: one row per terminated episode (Kostrikov et al.). ``"horizon"``:
            an episode that ends after t steps is padded with absorbing steps up to the time
            limit T (the env's ``max_episode_steps``, else 1/(1 − γ)), so its absorbing row
            weighs T − t, the share of a fixed-horizon episode it would fill. CartPole (PPO,
            selection seed 10): re-optimised 1.00 with "horizon", 0.19 with "episode", whose
            rarely drawn absorbing row kept r_abs near 0, above many states the policy lived
            in, so a fresh learner found ending early worth it.
        absorbing_log_pi: the log π the discriminator gives the absorbing state's action, its
            logit being r_abs − log π. ``"zero"``: a single action (log π = 0). ``"mean"``: the
            policy's mean log π over the live rows it draws that round, for both classes, so
            that r_abs is on the scale of g, which absorbs log π's (6–11 nats a step for a
            Gaussian over Ant-v5's eight actions; with "zero" r_abs sits above g where a
            learner starts, and Ant-v5's AIRL policies ended their episodes on purpose).
            ``"auto"``: "mean" for AIRL with Box actions, "zero" otherwise (below).
        absorbing_lr_scale: r_abs's learning rate as a multiple of ``disc_lr``. Adam moves the
            one scalar by about its rate a step, so at 1 it trails g for tens of rounds.
            ``"auto"``: 30 where log π resolves to "mean" in AIRL, 1 otherwise. Chosen on four
            terminating validation envs (session 24): "mean" and 30 where actions are a Box
            scored 0.593 against 0.521 for "zero" and 1 everywhere (the terminating ant 0.25
            against 0.05, Hopper 0.11 against 0.02); on Discrete actions they cost CartPole's
            score (0.33 against 1.00; its rewards re-optimised to 0.39 and 0.07), so there
            "auto" keeps "zero" and 1.
        seed: seeds the reward model's initialisation and minibatch sampling.
        save_reward_path: where to write the reward file when training ends (handy where no
            code runs after ``learn``, e.g. rl-zoo3's ``callback:`` entries).
        save_reward_every: also write a numbered snapshot every this many rounds (rollouts),
            beside ``save_reward_path`` (see `snapshot_path`): earlier rewards can overfit
            less, and the authors re-optimised an early one. Snapshots are of the round's
            own reward model, never the average.
        average_reward: `save_reward` writes the mean of the reward model's parameters over
            every round (Polyak–Ruppert), not the last round's; the policy always trains on the
            current one. The discriminator forgets the early negatives once they leave the
            replay, and the average keeps them. Chosen in session 33 (docs/api.md gives the
            numbers). Needs observation scaling fixed for the run (not ``"running"``, nor
            ``"auto"``/``"shrink"`` on unbounded dimensions).
        disc_worker: ``"off"`` fits the discriminator on each rollout, then relabels it;
            ``"inline"`` and ``"process"`` relabel one round behind the fit, ``"process"``
            fitting in a second process meanwhile (`airl_wrappers.disc_worker`).
    """

    def __init__(
        self,
        demonstrations: Demonstrations | str | os.PathLike[str],
        *,
        state_only: bool = True,
        replay_iterations: int = 20,
        replay: Literal["recent", "reservoir"] = "recent",
        entropy_weight: float = 0.1,
        log_pi: Literal["clipped", "sampled"] = "sampled",
        policy_reward: Literal["f", "g"] = "g",
        discriminator: Literal["airl", "gail"] = "airl",
        gamma: float | None = None,
        g_hidden: Sequence[int] = (32, 32),
        h_hidden: Sequence[int] = (32, 32),
        obs_scaling: ObsScaling = "bounds",
        disc_updates: int | None = None,
        disc_sample_ratio: float = 4.0,
        disc_batch_size: int = 256,
        disc_lr: float = 1e-3,
        disc_weight_decay: float = 0.0,
        disc_grad_penalty: float = 1e-3,
        disc_grad_penalty_every: int = 1,
        disc_log_pi_floor: float | None = None,
        replay_current_share: float | None = None,
        absorbing: bool = True,
        absorbing_weight: Literal["episode", "horizon"] = "horizon",
        absorbing_log_pi: Literal["auto", "zero", "mean"] = "auto",
        absorbing_lr_scale: float | Literal["auto"] = "auto",
        seed: int | None = None,
        save_reward_path: str | os.PathLike[str] | None = None,
        save_reward_every: int | None = None,
        average_reward: bool = True,
        disc_worker: Literal["off", "inline", "process"] = "off",
        verbose: int = 0,
    ) -> None:
        super().__init__(verbose)
        if not isinstance(demonstrations, Demonstrations):
            demonstrations = load_demonstrations(demonstrations)
        self.demonstrations = demonstrations
        self.state_only = state_only
        alpha = "entropy_weight (α in f − α·log π)"
        self.entropy_weight = require_number(alpha, entropy_weight, 0, why=NEGATIVE_ALPHA)
        self.log_pi = one_of("log_pi", log_pi, ("clipped", "sampled"))
        self.policy_reward = one_of("policy_reward", policy_reward, ("f", "g"))
        self.discriminator = one_of("discriminator", discriminator, ("airl", "gail"))
        self.gamma = gamma
        self.g_hidden = tuple(g_hidden)
        self.h_hidden = tuple(h_hidden)
        self.obs_scaling = check_obs_scaling(obs_scaling)
        self.disc_updates = disc_updates
        self.disc_sample_ratio = float(disc_sample_ratio)
        self.disc_batch_size = disc_batch_size
        self.disc_lr = disc_lr
        self.disc_weight_decay = disc_weight_decay
        self.disc_grad_penalty = float(disc_grad_penalty)
        self.disc_grad_penalty_every = require_count(
            "disc_grad_penalty_every", disc_grad_penalty_every, why="disc_grad_penalty=0 is off"
        )
        self.disc_log_pi_floor = log_pi_floor(disc_log_pi_floor)
        self.replay_current_share = current_share(replay_current_share)
        self.absorbing = bool(absorbing)
        self.absorbing_weight = one_of("absorbing_weight", absorbing_weight, ("episode", "horizon"))
        # what was asked; `_set_up_run` resolves "auto" by the action space
        self.absorbing_options = absorbing_choices(absorbing_log_pi, absorbing_lr_scale)
        self.absorbing_log_pi, self.absorbing_lr_scale = self.absorbing_options
        self.seed = seed
        self.save_reward_path = save_reward_path
        self.save_reward_every = snapshot_every(save_reward_every, save_reward_path)
        if not isinstance(average_reward, bool):
            raise TypeError(f"average_reward must be True or False, got {average_reward!r}")
        self.average_reward = average_reward
        self.disc_worker = one_of("disc_worker", disc_worker, DISC_WORKERS)
        self.worker: DiscWorker | None = None
        self._pending_metrics: dict[str, float] = {}
        self.average_net: RewardNet | None = None
        self.obs_moments: RunningMoments | None = None
        self.replay = RolloutReplay(replay_iterations, replay)  # it names a bad ``replay``
        self.reward_net: RewardNet | GAILNet | None = None
        self.trainer: DiscriminatorTrainer | None = None
        self.generator = torch.Generator()
        self.n_rounds = 0
        self._pending_state: dict[str, Any] | None = None
        self._warned_horizon = False
        self._locked_rounds, self._warned_lock = 0, False  # LogPiLockWarning's watch

    # --- set-up -------------------------------------------------------------------------
    def _init_callback(self) -> None:
        require_on_policy(self.model)
        self._set_up_run()
        self.start_worker()

    # --- during the rollout --------------------------------------------------------------
    def _on_rollout_start(self) -> None:
        self.recorder.start(self.algo._last_obs, self.algo._last_episode_starts)

    def _on_step(self) -> bool:
        if self.recorder.step(self.locals) and not self.uses_absorbing:
            self._warn_horizon()
        return True

    # --- at rollout end --------------------------------------------------------------------
    def _on_rollout_end(self) -> None:
        buf = self.algo.rollout_buffer
        rec = self.recorder
        if rec.t != buf.buffer_size:
            raise RuntimeError(
                f"AIRLCallback recorded {rec.t} steps of a {buf.buffer_size}-step rollout"
            )
        # The env executed rec.acts (clipped); the buffer holds what the policy sampled.
        rows = rollout_rows(
            self.act_space, rec.obs, rec.next_obs, rec.terminated, rec.acts, buf.actions
        )
        replayed = rows
        if self.uses_absorbing:
            weights = self._absorbing_weights(rec.terminated_lengths)
            replayed = with_absorbing_rows(rows, weights)
        if self.disc_worker != "off":
            self.lagged_round(rows, replayed)
            return
        self.replay.add(replayed, self.generator)
        if self.obs_moments is not None:
            self._update_scale(rows["obs"])
        metrics = self.train_discriminator()
        self.check_metrics(metrics)
        reward = self.relabel(rows)
        self.end_round(metrics | self.probe(rows), reward)

    def _on_training_end(self) -> None:
        self.stop_worker()
        if self.save_reward_path is not None:
            self.save_reward(self.save_reward_path)
