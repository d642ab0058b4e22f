"""Milliseconds per discriminator step, by batch size and gradient penalty, side by side.

    python -m benchmarks.disc_step --obs-dim 3 17 --rows 64 256 1024

What the callback's cost per rollout is made of: ``disc_updates`` such steps (32 of 256 + 256
rows with the defaults). Random rows and the defaults' 2×32 g and h; one torch thread. Each
cell also times the same step by autograd (the penalty by a double backward), the way the
package took it before its closed-form gradients, and prints the ratio.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import torch

from airl_wrappers.discriminator import (
    Batch,
    DiscriminatorTrainer,
    interpolate,
)
from airl_wrappers.reward_net import RewardNet, RewardNetConfig


def random_batch(rows: int, obs_dim: int, seed: int) -> Batch:
    gen = torch.Generator().manual_seed(seed)
    obs, next_obs = torch.randn(2, rows, obs_dim, generator=gen)
    acts, log_pi = torch.randn(rows, 1, generator=gen), torch.randn(rows, generator=gen)
    return Batch(obs, acts, next_obs, torch.zeros(rows), log_pi, torch.zeros(rows))


def autograd_step(trainer: DiscriminatorTrainer, expert: Batch, policy: Batch) -> None:
    """`DiscriminatorTrainer.step`'s update by autograd: the reference for its speed."""
    mixed = interpolate(expert, policy, trainer.generator) if trainer.grad_penalty > 0 else None
    loss = trainer.autograd_loss(expert, policy, mixed)
    trainer.optimizer.zero_grad(set_to_none=True)
    loss.backward()
    trainer.optimizer.step()


def ms_per_step(obs_dim: int, rows: int, grad_penalty: float, steps: int) -> tuple[float, float]:
    """Milliseconds per step: the package's closed form and autograd, interleaved."""
    net = RewardNet(RewardNetConfig(obs_dim, 1, True, 0.99, (32, 32), (32, 32)))
    trainer = DiscriminatorTrainer(net, grad_penalty=grad_penalty)
    expert, policy = random_batch(rows, obs_dim, 1), random_batch(rows, obs_dim, 2)
    steppers: tuple[Callable[[Any, Any], Any], ...] = (
        trainer.step,
        lambda e, p: autograd_step(trainer, e, p),
    )
    times = [0.0, 0.0]
    for block in range(11):  # block 0 warms up; then the two alternate in blocks of a tenth
        for i, step in enumerate(steppers):
            start = time.perf_counter()
            for _ in range(max(steps // 10, 1)):
                step(expert, policy)
            times[i] += (time.perf_counter() - start) if block else 0.0
    per = 10 * max(steps // 10, 1)
    return 1e3 * times[0] / per, 1e3 * times[1] / per


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--obs-dim", type=int, nargs="+", default=[3, 17])
    parser.add_argument("--rows", type=int, nargs="+", default=[64, 256, 1024])
    parser.add_argument("--penalties", type=float, nargs="+", default=[0.0, 1e-3])
    parser.add_argument("--steps", type=int, default=100)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    for obs_dim in args.obs_dim:
        for rows in args.rows:
            cells = [ms_per_step(obs_dim, rows, gp, args.steps) for gp in args.penalties]
            text = "   ".join(
                f"penalty {gp:g}: {ms:5.2f} ms (autograd {ref:5.2f}, ratio {ref / ms:4.2f})"
                for gp, (ms, ref) in zip(args.penalties, cells, strict=True)
            )
            print(f"obs {obs_dim:3d}, {rows:5d} + {rows:5d} rows   {text}", flush=True)


if __name__ == "__main__":
    main()
