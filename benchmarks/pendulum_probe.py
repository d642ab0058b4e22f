"""How close each saved g of a Pendulum run is to the true reward, snapshot by snapshot.

    python -m benchmarks.pendulum_probe runs/benchmarks/defaults_Pendulum-v1-*/airl/seed10

For every AIRL checkpoint (``irl/airl-<steps>.pt``) of each run: Pearson's r between g and
the true reward −(θ² + 0.1·θ̇²) over a uniform grid of the state space (θ ∈ [−π, π),
θ̇ ∈ [−8, 8]) and over the upright region |θ| < 1, and where g peaks. No policy is trained:
it is a probe of the reward alone, to watch it form or overfit during training.
"""

from __future__ import annotations

import argparse
import math
import re
from pathlib import Path

import numpy as np
import torch

from airl_wrappers.metrics import pearson
from airl_wrappers.reward_net import RewardNet, RewardNetConfig, make_net


def grid(n: int = 64) -> tuple[np.ndarray, np.ndarray]:
    """(θ, θ̇) pairs on an n × n grid, and Pendulum's true reward there (zero torque)."""
    mesh = np.meshgrid(np.linspace(-math.pi, math.pi, n, endpoint=False), np.linspace(-8, 8, n))
    theta, theta_dot = mesh[0].ravel(), mesh[1].ravel()
    return np.stack([theta, theta_dot], 1), -(theta**2 + 0.1 * theta_dot**2)


def net_from_checkpoint(path: Path) -> RewardNet:
    state = torch.load(path, weights_only=True, map_location="cpu")
    net = make_net(RewardNetConfig.from_dict(state["config"]))
    net.load_state_dict(state["reward_net"])
    assert isinstance(net, RewardNet), "a GAIL run has no g to probe"
    return net.eval()


def probe(net: RewardNet) -> dict[str, float]:
    states, true = grid()
    obs = np.stack([np.cos(states[:, 0]), np.sin(states[:, 0]), states[:, 1]], 1)
    with torch.no_grad():
        acts = torch.zeros(len(obs), 1)
        g = net.g(torch.as_tensor(obs, dtype=torch.float32), acts).numpy()
    upright = np.abs(states[:, 0]) < 1.0
    peak = states[int(np.argmax(g))]
    return {
        "r_all": pearson(g, true),
        "r_upright": pearson(g[upright], true[upright]),
        "g_range": float(np.ptp(g)),
        "peak_theta": float(peak[0]),
        "peak_theta_dot": float(peak[1]),
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.pendulum_probe", description=__doc__
    )
    parser.add_argument("runs", nargs="+", type=Path, help="run directories holding irl/")
    args = parser.parse_args(argv)
    print(f"{'run':60s} {'steps':>7s} {'r all':>6s} {'r up':>6s} {'range':>6s}  peak (θ, θ̇)")
    for run in args.runs:
        checkpoints = sorted(
            (run / "irl").glob("airl-*.pt"), key=lambda p: int(re.findall(r"\d+", p.stem)[-1])
        )
        for path in checkpoints:
            m = probe(net_from_checkpoint(path))
            steps = int(re.findall(r"\d+", path.stem)[-1])
            print(
                f"{str(run)[-60:]:60s} {steps:7d} {m['r_all']:6.2f} {m['r_upright']:6.2f} "
                f"{m['g_range']:6.1f}  ({m['peak_theta']:+.2f}, {m['peak_theta_dot']:+.1f})"
            )


if __name__ == "__main__":
    main()
