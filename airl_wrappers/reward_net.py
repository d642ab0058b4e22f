"""The AIRL reward model of §5: f(s, a, s') = g(s, a) + γ·h(s') − h(s). Plain torch."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F


@dataclass(frozen=True)
class RewardNetConfig:
    """Everything needed to rebuild a `RewardNet` (stored in reward files)."""

    obs_dim: int
    act_dim: int
    state_only: bool = True
    gamma: float = 0.99
    g_hidden: tuple[int, ...] = ()
    h_hidden: tuple[int, ...] = (32, 32)
    kind: str = "airl"  # "gail": an unstructured D(s, a) with g_hidden as its hidden layers
    absorbing: bool = False  # a learned reward of the absorbing state after a termination

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RewardNetConfig:
        return cls(
            obs_dim=int(data["obs_dim"]),
            act_dim=int(data["act_dim"]),
            state_only=bool(data["state_only"]),
            gamma=float(data["gamma"]),
            g_hidden=tuple(int(x) for x in data["g_hidden"]),
            h_hidden=tuple(int(x) for x in data["h_hidden"]),
            kind=str(data.get("kind", "airl")),
            absorbing=bool(data.get("absorbing", False)),
        )


def mlp(in_dim: int, hidden: Sequence[int], out_dim: int = 1) -> nn.Sequential:
    """ReLU MLP; no hidden layers gives the linear approximator of App. D."""
    layers: list[nn.Module] = []
    for width in hidden:
        layers += [nn.Linear(in_dim, width), nn.ReLU()]
        in_dim = width
    layers.append(nn.Linear(in_dim, out_dim))
    return nn.Sequential(*layers)


def run_mlp(layers: nn.Sequential, x: torch.Tensor) -> torch.Tensor:
    """``layers(x)`` for an `mlp`, by the same ``F.linear`` and ``F.relu`` calls that its
    modules make, so bit-identical; without ``nn.Module``'s per-call dispatch, which is most
    of a one-row forward pass (a wrapped env's reward on every step)."""
    for layer in layers:
        # exact types, as `logit_backprop` checks: a subclass may override forward
        if type(layer) is nn.Linear:
            x = F.linear(x, layer.weight, layer.bias)
        elif type(layer) is nn.ReLU:
            x = F.relu(x)
        else:
            raise TypeError(f"run_mlp takes Linear and ReLU layers, not {type(layer).__name__}")
    return x


class _Normalized(nn.Module):
    """A network built from a config, with observation standardisation saved inside it, and,
    with ``config.absorbing``, the learned logit of the absorbing state."""

    obs_mean: torch.Tensor
    obs_std: torch.Tensor
    absorbing_logit: torch.Tensor | None

    def __init__(
        self,
        config: RewardNetConfig,
        obs_mean: np.ndarray | None = None,
        obs_std: np.ndarray | None = None,
    ) -> None:
        super().__init__()
        self.config = config
        mean = np.zeros(config.obs_dim) if obs_mean is None else obs_mean
        std = np.ones(config.obs_dim) if obs_std is None else obs_std
        self.register_buffer("obs_mean", torch.as_tensor(mean, dtype=torch.float32).reshape(-1))
        self.register_buffer("obs_std", torch.as_tensor(std, dtype=torch.float32).reshape(-1))
        if config.absorbing and not 0.0 <= config.gamma < 1.0:
            raise ValueError(
                f"absorbing states need a discount gamma < 1 (got {config.gamma}): the absorbing "
                "state's reward repeats forever, and its sum is finite only when discounted"
            )
        # Zero at first: an env that never terminates never trains it, and it never acts there.
        self.absorbing_logit = nn.Parameter(torch.zeros(())) if config.absorbing else None

    def absorbing_rows(self, logits: torch.Tensor, absorbing: torch.Tensor) -> torch.Tensor:
        """``logits``, with the absorbing state's own logit in the rows flagged ``absorbing``."""
        if self.absorbing_logit is None:
            return logits
        return torch.where(absorbing.bool(), self.absorbing_logit, logits)

    def absorbing_value(self) -> torch.Tensor:
        """Σ_{k≥1} γᵏ·r_abs = γ·r_abs / (1 − γ): what the absorbing state's reward r_abs adds
        to the return of a step that truly terminates (Kostrikov et al., 2019); 0 without one.

        r_abs is the absorbing state's logit, f − log π with h = 0 there (as a termination
        zeroes h(s') in Eq. 4) and a single action (log π = 0).
        """
        if self.absorbing_logit is None:
            return torch.zeros(())
        return self.config.gamma / (1.0 - self.config.gamma) * self.absorbing_logit

    def normalize(self, obs: torch.Tensor) -> torch.Tensor:
        return (obs - self.obs_mean) / self.obs_std


class RewardNet(_Normalized):
    """g_θ and h_φ of Eq. (4), with observation normalisation kept inside the model.

    Keeping the normalisation statistics as buffers makes a saved reward independent of any
    VecNormalize file: it always takes original (unnormalised) observations.
    """

    def __init__(
        self,
        config: RewardNetConfig,
        obs_mean: np.ndarray | None = None,
        obs_std: np.ndarray | None = None,
    ) -> None:
        super().__init__(config, obs_mean, obs_std)
        g_in = config.obs_dim + (0 if config.state_only else config.act_dim)
        self.g_net = mlp(g_in, config.g_hidden)
        self.h_net = mlp(config.obs_dim, config.h_hidden)

    @property
    def gamma(self) -> float:
        return self.config.gamma

    def g(self, obs: torch.Tensor, acts: torch.Tensor | None = None) -> torch.Tensor:
        """g_θ(s) or g_θ(s, a): the reward approximator of Eq. (4), shape (N,)."""
        x = self.normalize(obs)
        if not self.config.state_only:
            if acts is None:
                raise ValueError("this reward is state-action: g(s, a) needs the actions")
            x = torch.cat([x, acts], dim=-1)
        return run_mlp(self.g_net, x).squeeze(-1)

    def h(self, obs: torch.Tensor) -> torch.Tensor:
        """h_φ(s): the shaping potential of Eq. (4), shape (N,)."""
        return run_mlp(self.h_net, self.normalize(obs)).squeeze(-1)

    def f(
        self,
        obs: torch.Tensor,
        acts: torch.Tensor | None,
        next_obs: torch.Tensor,
        terminated: torch.Tensor,
    ) -> torch.Tensor:
        """f(s, a, s') = g(s, a) + γ·(1 − terminated)·h(s') − h(s), Eq. (4).

        Only a true termination zeroes h(s'): after a time-limit truncation the episode would
        have gone on, so s' keeps its potential.
        """
        keep = 1.0 - terminated.to(obs.dtype)
        return self.g(obs, acts) + self.gamma * keep * self.h(next_obs) - self.h(obs)


class GAILNet(_Normalized):
    """The GAIL baseline's unstructured discriminator D(s, a) = σ(d(s, a)) (App. D: 2×32 ReLU)."""

    def __init__(
        self,
        config: RewardNetConfig,
        obs_mean: np.ndarray | None = None,
        obs_std: np.ndarray | None = None,
    ) -> None:
        super().__init__(config, obs_mean, obs_std)
        self.d_net = mlp(config.obs_dim + config.act_dim, config.g_hidden)

    def logits(self, obs: torch.Tensor, acts: torch.Tensor) -> torch.Tensor:
        """d(s, a) = log D − log(1 − D), shape (N,)."""
        return run_mlp(self.d_net, torch.cat([self.normalize(obs), acts], dim=-1)).squeeze(-1)


def make_net(
    config: RewardNetConfig, obs_mean: np.ndarray | None = None, obs_std: np.ndarray | None = None
) -> RewardNet | GAILNet:
    """The discriminator network ``config.kind`` asks for."""
    if config.kind == "gail":
        return GAILNet(config, obs_mean, obs_std)
    if config.kind != "airl":
        raise ValueError(f'unknown discriminator kind {config.kind!r}; use "airl" or "gail"')
    return RewardNet(config, obs_mean, obs_std)
