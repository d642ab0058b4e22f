"""A trained Gaussian MLP policy as plain numpy arrays: an expert that can ship in a pickle-free
file and regenerate its demonstrations on another machine, with no SB3 and no code to unpickle.

SB3's own zip stores parts of a model with cloudpickle, so loading one can run code. This file
holds only the actor: its layers, the state-independent log std, the VecNormalize observation
statistics it was trained under, and the action bounds. `GaussianExpert.from_sb3` exports an
SB3 ``MlpPolicy`` (PPO, A2C, TRPO); ``predict`` acts like ``model.predict`` on raw observations,
with sampled actions drawn from the expert's own seeded generator.
"""

from __future__ import annotations

import io
import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from airl_wrappers._io import atomic_write_bytes
from airl_wrappers.errors import DemonstrationsError


def _relu(x: np.ndarray) -> np.ndarray:
    return np.maximum(x, 0.0)


def _tanh(x: np.ndarray) -> np.ndarray:
    return np.tanh(x)


ACTIVATIONS: dict[str, Callable[[np.ndarray], np.ndarray]] = {"ReLU": _relu, "Tanh": _tanh}


def _weights(linear: Any) -> tuple[np.ndarray, np.ndarray]:
    """A torch ``Linear``'s (W, b) for ``x @ W + b``."""
    return linear.weight.detach().cpu().numpy().T, linear.bias.detach().cpu().numpy()


class GaussianExpert:
    """π(a|s) = N(μ(s), diag(exp(log_std))²) with μ an MLP of the normalised observation."""

    def __init__(
        self,
        layers: list[tuple[np.ndarray, np.ndarray]],
        activation: str,
        log_std: np.ndarray,
        obs_mean: np.ndarray | None = None,
        obs_var: np.ndarray | None = None,
        clip_obs: float = 10.0,
        epsilon: float = 1e-8,
        seed: int | None = None,
    ) -> None:
        if activation not in ACTIVATIONS:
            raise ValueError(f"activation must be one of {sorted(ACTIVATIONS)}, got {activation}")
        self.layers = [(np.asarray(w, np.float64), np.asarray(b, np.float64)) for w, b in layers]
        self.activation = activation
        self.log_std = np.asarray(log_std, np.float64)
        self.obs_mean = None if obs_mean is None else np.asarray(obs_mean, np.float64)
        self.obs_var = None if obs_var is None else np.asarray(obs_var, np.float64)
        self.clip_obs, self.epsilon = float(clip_obs), float(epsilon)
        self.rng = np.random.default_rng(seed)

    @classmethod
    def from_sb3(cls, model: Any, vec_normalize: Any = None) -> GaussianExpert:
        """The actor of an SB3 on-policy ``MlpPolicy`` with a Gaussian action head (and the
        observation statistics of the ``VecNormalize`` it was trained under, if any)."""
        policy = model.policy
        if not hasattr(policy, "log_std") or not hasattr(policy, "mlp_extractor"):
            raise ValueError(
                f"{type(policy).__name__} is not a Gaussian MlpPolicy of PPO, A2C or TRPO "
                "(no state-independent log_std; SAC's squashed Gaussian is not supported): "
                "train the expert with TRPO or PPO, or ship its demonstrations instead"
            )
        linear = [m for m in policy.mlp_extractor.policy_net if hasattr(m, "weight")]
        activations = {type(m).__name__ for m in policy.mlp_extractor.policy_net} - {"Linear"}
        activation = activations.pop() if activations else "ReLU"
        layers = [
            (m.weight.detach().cpu().numpy().T, m.bias.detach().cpu().numpy()) for m in linear
        ]
        head = policy.action_net
        layers.append((head.weight.detach().cpu().numpy().T, head.bias.detach().cpu().numpy()))
        stats: dict[str, Any] = {}
        if vec_normalize is not None and vec_normalize.norm_obs:
            rms = vec_normalize.obs_rms
            stats = {"obs_mean": rms.mean, "obs_var": rms.var, "clip_obs": vec_normalize.clip_obs}
            stats["epsilon"] = vec_normalize.epsilon
        log_std = policy.log_std.detach().cpu().numpy()
        return cls(layers, activation, log_std, **stats)

    def seed(self, seed: int | None) -> None:
        """Reseed the generator of sampled actions."""
        self.rng = np.random.default_rng(seed)

    def mean_action(self, obs: np.ndarray) -> np.ndarray:
        """μ(s) for raw observations (one or a batch), normalised as in training."""
        x = np.asarray(obs, np.float64)
        if self.obs_mean is not None and self.obs_var is not None:
            x = np.clip((x - self.obs_mean) / np.sqrt(self.obs_var + self.epsilon), *self._clip)
        act = ACTIVATIONS[self.activation]
        for w, b in self.layers[:-1]:
            x = act(x @ w + b)
        w, b = self.layers[-1]
        return x @ w + b

    @property
    def _clip(self) -> tuple[float, float]:
        return -self.clip_obs, self.clip_obs

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, None]:
        """Like SB3's ``predict``: μ(s), or a sample of π(·|s). Unclipped, as SB3 returns it."""
        mean = self.mean_action(obs)
        if deterministic:
            return mean.astype(np.float32), None
        noise = self.rng.standard_normal(mean.shape)
        return (mean + np.exp(self.log_std) * noise).astype(np.float32), None

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write a compressed, pickle-free .npz atomically."""
        arrays: dict[str, np.ndarray] = {"log_std": self.log_std}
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
                log_std = data["log_std"]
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
            **stats,
        )
