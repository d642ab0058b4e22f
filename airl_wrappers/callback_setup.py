"""What an AIRL run builds before its first rollout: the reward model's configuration from
the spaces and the options, the network with its input scaling, its trainer and minibatch
generator, the rollout recorder, and the expert rows with their absorbing states; and the
running scale's updates. A mixin of ``AIRLCallback``, which owns the attributes it reads.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.vec_env import VecNormalize, unwrap_vec_normalize

from airl_wrappers.demonstrations import Demonstrations
from airl_wrappers.discriminator import DiscriminatorTrainer
from airl_wrappers.errors import (
    HORIZON_MESSAGE,
    UnsupportedAlgorithmError,
    VariableHorizonWarning,
    one_of,
    require_number,
)
from airl_wrappers.formats import resolve_time_limits
from airl_wrappers.obs_scaling import RunningMoments, divisor, initial_scale, running_dims
from airl_wrappers.recorder import RolloutRecorder, keep_raw_terminal_observations
from airl_wrappers.replay import Rollout, rollout_rows, with_absorbing_rows
from airl_wrappers.reward_net import GAILNet, RewardNet, RewardNetConfig, make_net
from airl_wrappers.spaces import action_dim, check_supported, obs_dim


def absorbing_choices(log_pi: str, lr_scale: float | str) -> tuple[str, float | str]:
    """``absorbing_log_pi`` and ``absorbing_lr_scale`` as given, checked ("auto" kept)."""
    choice = one_of("absorbing_log_pi", log_pi, ("auto", "zero", "mean"))
    if isinstance(lr_scale, str):
        if lr_scale == "auto":
            return choice, "auto"
        raise ValueError(f'absorbing_lr_scale must be "auto" or a number > 0, got {lr_scale!r}')
    return choice, require_number("absorbing_lr_scale", lr_scale, 0, above=True)


def require_on_policy(model: object) -> None:
    """An `UnsupportedAlgorithmError` unless ``model`` is an SB3 on-policy algorithm."""
    if not isinstance(model, OnPolicyAlgorithm):
        raise UnsupportedAlgorithmError(
            f"AIRLCallback works with on-policy algorithms (TRPO, PPO, A2C), not "
            f"{type(model).__name__}: its replay buffer holds no rollout to relabel. "
            "Use sb3_contrib.TRPO or stable_baselines3.PPO."
        )


def log_pi_floor(floor: float | None) -> float | None:
    """``disc_log_pi_floor`` checked: None, or a finite number below 0."""
    if floor is not None and not -math.inf < floor < 0:
        raise ValueError(
            f"disc_log_pi_floor must be a finite number < 0 (nats per action dimension) or "
            f"None, got {floor}: log π of a Discrete action is at most 0, so a floor at or "
            "above 0 would erase it"
        )
    return None if floor is None else float(floor)


def current_share(share: float | None) -> float | None:
    """``replay_current_share`` checked: None, or a share in [0, 1]."""
    if share is not None and not 0.0 <= share <= 1.0:
        raise ValueError(f"replay_current_share must be in [0, 1], got {share}")
    return share


def resolve_absorbing(
    log_pi: str, lr_scale: float | str, act_space: spaces.Space[Any], kind: str = "airl"
) -> tuple[str, float]:
    """``absorbing_log_pi`` and ``absorbing_lr_scale`` with "auto" resolved: ``"mean"`` for
    AIRL with a Box action, else ``"zero"``; the scale 30 where log π resolves to "mean" in
    AIRL, else 1 (session 24, docs/results.md: the two were chosen as one setting)."""
    # A Gaussian's −log π is several nats a step, which "zero" leaves out of the absorbing
    # row's logit; a Discrete policy's is under one nat, and there "mean" with a fast r_abs
    # cost CartPole's score (0.33 against 1.00; re-optimised 0.39 and 0.07). GAIL's logit
    # has no log π.
    box_airl = isinstance(act_space, spaces.Box) and kind == "airl"
    chosen = ("mean" if box_airl else "zero") if log_pi == "auto" else log_pi
    if lr_scale != "auto":
        return chosen, float(lr_scale)
    return chosen, 30.0 if chosen == "mean" and kind == "airl" else 1.0


class RewardModelSetup:
    """Builds ``reward_net``, ``trainer``, ``recorder`` and the expert rows (fresh, or for a
    checkpoint's pending state)."""

    reward_net: RewardNet | GAILNet | None
    trainer: DiscriminatorTrainer | None
    generator: torch.Generator
    obs_moments: RunningMoments | None
    demonstrations: Demonstrations
    obs_space: spaces.Space[Any]
    act_space: spaces.Space[Any]
    device: torch.device
    gamma: float | None
    absorbing: bool
    discriminator: str
    state_only: bool
    g_hidden: tuple[int, ...]
    h_hidden: tuple[int, ...]
    obs_scaling: str
    average_reward: bool
    disc_lr: float
    disc_weight_decay: float
    disc_grad_penalty: float
    absorbing_options: tuple[str, float | str]
    absorbing_log_pi: str
    absorbing_lr_scale: float | str
    seed: int | None
    _pending_state: dict[str, Any] | None
    model: Any  # the on-policy algorithm (checked at set-up)
    vec_normalize: VecNormalize | None
    recorder: RolloutRecorder
    _apply_state: Callable[[dict[str, Any]], None]  # CallbackState's
    _check_absorbing_options: Callable[[dict[str, Any], RewardNetConfig], None]  # its too
    _check_average: Callable[[dict[str, Any], RewardNetConfig], None]
    absorbing_weight: str
    time_limit: int | None
    expert: Rollout
    _warned_horizon: bool

    def _set_up_run(self) -> None:
        """What a run needs from its model and env before the first rollout: the spaces
        checked against the demonstrations, the time limit, VecNormalize, the reward model
        (fresh, or a checkpoint's), the expert rows and the recorder."""
        self.obs_space, self.act_space = self.model.observation_space, self.model.action_space
        check_supported(self.obs_space, self.act_space)
        self.demonstrations.validate(self.obs_space, self.act_space)
        env = self.model.get_env()
        assert env is not None, "the model has no environment"
        spec = env.get_attr("spec", [0])[0]
        self.time_limit = getattr(spec, "max_episode_steps", None)
        if self.demonstrations.metadata.get("unsure_ends"):  # imitation's terminal=True at a limit
            self.demonstrations = resolve_time_limits(self.demonstrations, self.time_limit)
        self.vec_normalize = unwrap_vec_normalize(env)
        if self.vec_normalize is not None:
            keep_raw_terminal_observations(self.vec_normalize)
        self.device = self.model.device
        self._allocate()  # before a checkpoint's state, whose episode clock it takes
        if self.reward_net is None:
            pending = self._pending_state
            config = RewardNetConfig.from_dict(pending["config"]) if pending else self._new_config()
            self._check_fits(config)  # before a loaded state's weights meet the wrong shapes
            # by the network's kind: a resumed GAIL checkpoint is GAIL whatever was passed
            self.absorbing_log_pi, self.absorbing_lr_scale = resolve_absorbing(
                *self.absorbing_options, self.act_space, config.kind
            )
            if pending:  # refused before anything is built, so a retry starts clean
                self._check_absorbing_options(pending, config)
                self._check_average(pending, config)
            self._build(config)
        assert self.reward_net is not None
        self.expert = self._expert_rows()
        if not self.uses_absorbing and self.expert["terminated"].any():
            self._warn_horizon()

    def _warn_horizon(self) -> None:
        if not self._warned_horizon:
            warnings.warn(HORIZON_MESSAGE, VariableHorizonWarning, stacklevel=3)
            self._warned_horizon = True

    @property
    def uses_absorbing(self) -> bool:
        """Whether the reward model has an absorbing state (a resumed run keeps its own)."""
        return self.reward_net is not None and self.reward_net.config.absorbing

    def _absorbing_weights(self, lengths: Sequence[int]) -> np.ndarray | None:
        """Per terminated episode of these lengths, the weight of its absorbing row."""
        if self.absorbing_weight == "episode":
            return None
        assert self.reward_net is not None
        gamma = self.reward_net.config.gamma
        horizon = self.time_limit or round(1.0 / (1.0 - gamma))
        return np.maximum(horizon - np.asarray(lengths, np.float32), 1.0)

    def _check_fits(self, config: RewardNetConfig) -> None:
        env = (obs_dim(self.obs_space), action_dim(self.act_space))
        if (config.obs_dim, config.act_dim) != env:
            raise ValueError(
                f"the checkpoint's reward model was built for {config.obs_dim}-dimensional "
                f"observations and {config.act_dim}-dimensional actions, and this env has "
                f"{env[0]} and {env[1]}: resume it with the env it was trained on"
            )

    def _new_config(self) -> RewardNetConfig:
        gamma = float(self.model.gamma if self.gamma is None else self.gamma)
        if self.absorbing and not gamma < 1.0:
            raise ValueError(
                f"absorbing states need a discount below 1, and gamma is {gamma}: pass "
                "AIRLCallback(gamma=0.99), or absorbing=False for an env that never terminates"
            )
        dims = obs_dim(self.obs_space), action_dim(self.act_space)
        if self.discriminator == "gail":
            hidden = self.g_hidden or (32, 32)
            return RewardNetConfig(*dims, False, gamma, hidden, (), "gail", self.absorbing)
        return RewardNetConfig(
            *dims, self.state_only, gamma, self.g_hidden, self.h_hidden, absorbing=self.absorbing
        )

    def _build(self, config: RewardNetConfig) -> None:
        assert isinstance(self.obs_space, spaces.Box)
        expert_obs = np.concatenate([ep.obs for ep in self.demonstrations.episodes])
        mean, std = initial_scale(self.obs_scaling, self.obs_space, expert_obs)
        if running_dims(self.obs_scaling, self.obs_space) is not None:
            if self.average_reward and config.kind == "airl":
                raise ValueError(
                    f"average_reward=True averages the reward model's parameters over rounds, "
                    f"and obs_scaling={self.obs_scaling!r} rescales this observation space's "
                    "unbounded dimensions every round, so no two rounds' weights mean the same "
                    "thing. Pass average_reward=False, or a fixed scaling: obs_scaling='expert' "
                    "(the demonstrations' statistics), 'bounds' or 'none'"
                )
            self.obs_moments = RunningMoments(config.obs_dim)
            self.obs_moments.update(expert_obs)
        with torch.random.fork_rng(devices=[]):
            if self.seed is not None:
                torch.manual_seed(self.seed)
            self.reward_net = make_net(config, mean, std)
        self.reward_net.to(self.device)
        self.trainer = DiscriminatorTrainer(
            self.reward_net,
            lr=self.disc_lr,
            weight_decay=self.disc_weight_decay,
            grad_penalty=self.disc_grad_penalty,
            generator=self.generator,
            absorbing_lr_scale=float(self.absorbing_lr_scale),
        )
        if self._pending_state is None:
            # Only a fresh run draws a seed: a resumed one restores its generator, and drawing
            # from the global RNG here would shift every random stream after the resume.
            seed = self.seed if self.seed is not None else int(torch.randint(2**31, ()).item())
            self.generator.manual_seed(seed)
        else:
            self._apply_state(self._pending_state)
            self._pending_state = None

    def _update_scale(self, obs: np.ndarray) -> None:
        assert self.obs_moments is not None and self.reward_net is not None
        self.obs_moments.update(obs)
        assert isinstance(self.obs_space, spaces.Box)
        dims = torch.as_tensor(running_dims(self.obs_scaling, self.obs_space), device=self.device)
        net = self.reward_net
        for buffer, moment in (
            (net.obs_mean, self.obs_moments.mean),
            (net.obs_std, divisor(self.obs_scaling, self.obs_moments.std)),
        ):
            running = torch.as_tensor(moment, dtype=torch.float32, device=self.device)
            buffer.copy_(torch.where(dims, running, buffer))

    def _allocate(self) -> None:
        act_shape = tuple(self.act_space.shape or ())
        # A previous learn call's clock: its episodes may run on into this one.
        previous = getattr(self, "recorder", None)
        self.recorder = RolloutRecorder(
            self.model.n_steps,
            self.model.n_envs,
            obs_dim(self.obs_space),
            act_shape,
            self.vec_normalize,
        )
        if previous is not None:
            self.recorder.set_clock(previous.clock())

    def _expert_rows(self) -> Rollout:
        """The demonstrations as discriminator rows, with absorbing rows where they apply."""
        expert = self.demonstrations.transitions()
        # Demonstrations hold the executed actions: log π sees those too, in the policy's own
        # units, which a squashing (gSDE) policy's are: [-1, 1], as its buffer's actions are.
        policy = self.model.policy
        pi_acts = policy.scale_action(expert.acts) if policy.squash_output else expert.acts
        rows = rollout_rows(
            self.act_space, expert.obs, expert.next_obs, expert.terminated, expert.acts, pi_acts
        )
        if not self.uses_absorbing:
            return rows
        ended = [len(ep) for ep in self.demonstrations.episodes if ep.terminated]
        return with_absorbing_rows(rows, self._absorbing_weights(ended))
