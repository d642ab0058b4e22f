"""A trained Gaussian MLP policy as plain numpy arrays: an expert that can ship in a pickle-free
file and regenerate its demonstrations on another machine, with no SB3 and no code to unpickle.

SB3's own zip stores parts of a model with cloudpickle, so loading one can run code. This file
holds only the actor: its layers, the state-independent log std, the VecNormalize observation
statistics it was trained under, and, for SAC's tanh-squashed Gaussian, its state-dependent log
std and the action bounds. `GaussianExpert.from_sb3` exports an SB3 ``MlpPolicy`` (PPO, A2C,
TRPO, SAC); ``predict`` acts like ``model.predict`` on raw observations, with sampled actions
drawn from the expert's own seeded generator.
"""

from __future__ import annotations

import io
import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from airl_wrappers.atomic import atomic_write_bytes
from airl_wrappers.errors import DemonstrationsError


def _relu(x: np.ndarray) -> np.ndarray:
    return np.maximum(x, 0.0)


def _tanh(x: np.ndarray) -> np.ndarray:
    return np.tanh(x)


ACTIVATIONS: dict[str, Callable[[np.ndarray], np.ndarray]] = {"ReLU": _relu, "Tanh": _tanh}


def _weights(linear: Any) -> tuple[np.ndarray, np.ndarray]:
    """A torch ``Linear``'s (W, b) for ``x @ W + b``."""
    return linear.weight.detach().cpu().numpy().T, linear.bias.detach().cpu().numpy()


# SB3's SAC clamps its state-dependent log std to this range.
SAC_LOG_STD_RANGE = (-20.0, 2.0)


class GaussianExpert:
    """π(a|s) = N(μ(s), diag(exp(log_std))²) with μ an MLP of the normalised observation; with
    ``squash`` (SAC), a = low + (tanh(u) + 1)·(high − low)/2 for u of that Gaussian, whose log
    std is then a linear layer (``log_std`` as (W, b)) of the last hidden layer."""

    def __init__(
        self,
        layers: list[tuple[np.ndarray, np.ndarray]],
        activation: str,
        log_std: np.ndarray | tuple[np.ndarray, np.ndarray],
        obs_mean: np.ndarray | None = None,
        obs_var: np.ndarray | None = None,
        clip_obs: float = 10.0,
        epsilon: float = 1e-8,
        seed: int | None = None,
        squash: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> None:
        if activation not in ACTIVATIONS:
            raise ValueError(f"activation must be one of {sorted(ACTIVATIONS)}, got {activation}")
        self.layers = [(np.asarray(w, np.float64), np.asarray(b, np.float64)) for w, b in layers]
        self.activation = activation
        if squash is not None and not isinstance(log_std, tuple):
            raise ValueError("a squashed (SAC) expert takes its log std as a layer (W, b)")
        self.log_std: Any = (
            tuple(np.asarray(a, np.float64) for a in log_std)
            if isinstance(log_std, tuple)
            else np.asarray(log_std, np.float64)
        )
        self.squash = None if squash is None else tuple(np.asarray(a, np.float64) for a in squash)
        self.obs_mean = None if obs_mean is None else np.asarray(obs_mean, np.float64)
        self.obs_var = None if obs_var is None else np.asarray(obs_var, np.float64)
        self.clip_obs, self.epsilon = float(clip_obs), float(epsilon)
        self.rng = np.random.default_rng(seed)

    @classmethod
    def from_sb3(cls, model: Any, vec_normalize: Any = None) -> GaussianExpert:
        """The actor of an SB3 ``MlpPolicy`` with a Gaussian action head: PPO's, A2C's or
        TRPO's, or SAC's squashed one (and the observation statistics of the ``VecNormalize``
        it was trained under, if any)."""
        policy = model.policy
        squash = None
        if hasattr(getattr(policy, "actor", None), "mu"):  # SAC
            actor = policy.actor
            if actor.use_sde:
                raise ValueError("a SAC expert with gSDE cannot be exported; train it without")
            hidden, head, log_std = actor.latent_pi, actor.mu, _weights(actor.log_std)
            space = model.action_space
            squash = (space.low, space.high)
        elif hasattr(policy, "log_std") and hasattr(policy, "mlp_extractor"):
            hidden, head = policy.mlp_extractor.policy_net, policy.action_net
            log_std = policy.log_std.detach().cpu().numpy()
        else:
            raise ValueError(
                f"{type(policy).__name__} is not a Gaussian MlpPolicy of PPO, A2C, TRPO or "
                "SAC: export the expert's actor another way, or ship its demonstrations"
            )
        linear = [m for m in hidden if hasattr(m, "weight")]
        activations = {type(m).__name__ for m in hidden} - {"Linear"}
        activation = activations.pop() if activations else "ReLU"
        layers = [_weights(m) for m in [*linear, head]]
        stats: dict[str, Any] = {}
        if vec_normalize is not None and vec_normalize.norm_obs:
            rms = vec_normalize.obs_rms
            stats = {"obs_mean": rms.mean, "obs_var": rms.var, "clip_obs": vec_normalize.clip_obs}
            stats["epsilon"] = vec_normalize.epsilon
        return cls(layers, activation, log_std, squash=squash, **stats)

    def seed(self, seed: int | None) -> None:
        """Reseed the generator of sampled actions."""
        self.rng = np.random.default_rng(seed)

    def _head(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The last hidden layer's output and the Gaussian's mean, for raw observations."""
        x = np.asarray(obs, np.float64)
        if self.obs_mean is not None and self.obs_var is not None:
            x = (x - self.obs_mean) / np.sqrt(self.obs_var + self.epsilon)
            x = np.clip(x, -self.clip_obs, self.clip_obs)
        act = ACTIVATIONS[self.activation]
        for w, b in self.layers[:-1]:
            x = act(x @ w + b)
        w, b = self.layers[-1]
        return x, x @ w + b

    def _to_bounds(self, u: np.ndarray) -> np.ndarray:
        if self.squash is None:
            return u
        low, high = self.squash
        return low + 0.5 * (np.tanh(u) + 1.0) * (high - low)

    def mean_action(self, obs: np.ndarray) -> np.ndarray:
        """The deterministic action for raw observations (one or a batch), normalised as in
        training: μ(s), squashed into the bounds for SAC."""
        return self._to_bounds(self._head(obs)[1])

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, None]:
        """Like SB3's ``predict``: the deterministic action, or a sample of π(·|s); unclipped,
        as SB3 returns it (a squashed sample lies within the bounds)."""
        if deterministic:
            return self.mean_action(obs).astype(np.float32), None
        latent, mean = self._head(obs)
        if isinstance(self.log_std, tuple):
            w, b = self.log_std
            log_std = np.clip(latent @ w + b, *SAC_LOG_STD_RANGE)
        else:
            log_std = self.log_std
        noise = self.rng.standard_normal(mean.shape)
        return self._to_bounds(mean + np.exp(log_std) * noise).astype(np.float32), None

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write a compressed, pickle-free .npz atomically."""
        arrays: dict[str, np.ndarray] = {}
        if isinstance(self.log_std, tuple):
            arrays["log_std_weight"], arrays["log_std_bias"] = self.log_std
        else:
            arrays["log_std"] = self.log_std
        if self.squash is not None:
            arrays["action_low"], arrays["action_high"] = self.squash
        for i, (w, b) in enumerate(self.layers):
            arrays[f"layer{i}_weight"], arrays[f"layer{i}_bias"] = w, b
        if self.obs_mean is not None and self.obs_var is not None:
            arrays["obs_mean"], arrays["obs_var"] = self.obs_mean, self.obs_var
        config = {"activation": self.activation, "n_layers": len(self.layers)}
        config |= {"clip_obs": self.clip_obs, "epsilon": self.epsilon}
        arrays["config"] = np.array(json.dumps(config))
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **arrays)  # type: ignore[arg-type]
        return atomic_write_bytes(Path(path), buffer.getvalue())

    @classmethod
    def load(cls, path: str | os.PathLike[str], seed: int | None = None) -> GaussianExpert:
        """Read a file written by ``save``; never unpickles."""
        try:
            with np.load(path, allow_pickle=False) as data:
                config = json.loads(str(data["config"]))
                layers = [
                    (data[f"layer{i}_weight"], data[f"layer{i}_bias"])
                    for i in range(config["n_layers"])
                ]
                stats = {k: data[k] for k in ("obs_mean", "obs_var") if k in data}
                log_std = (
                    data["log_std"]
                    if "log_std" in data
                    else (data["log_std_weight"], data["log_std_bias"])
                )
                squash = (data["action_low"], data["action_high"]) if "action_low" in data else None
        except (OSError, KeyError, ValueError) as err:
            raise DemonstrationsError(
                f"{path} is not an expert written by GaussianExpert.save ({err}); re-export it "
                "with GaussianExpert.from_sb3(model, vec_normalize).save(path)"
            ) from err
        return cls(
            layers,
            config["activation"],
            log_std,
            clip_obs=config["clip_obs"],
            epsilon=config["epsilon"],
            seed=seed,
            squash=squash,
            **stats,
        )
