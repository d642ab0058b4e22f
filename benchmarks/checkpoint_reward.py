"""A reward file from a benchmark phase's AIRL checkpoint (``airl-<steps>.pt``), for the grids
that ran before ``benchmarks.imitation`` kept each run's ``reward.airl``.

    python -m benchmarks.checkpoint_reward WORKDIR/airl_state_only/seed0/train/airl-2000000.pt \\
        --env Swimmer-v5 --out WORKDIR/airl_state_only/seed0/reward.airl

The checkpoint holds the reward model's weights and configuration (tensors only, read with
``weights_only``); the env gives the spaces the file records. GAIL's checkpoints hold no reward.
Where the run averaged its reward over rounds (``average_reward``, the default since session
33), the file holds that average, as the run's own ``reward.airl`` would.
"""

from __future__ import annotations

import argparse
import io
from pathlib import Path

import gymnasium as gym
import torch

import airl_wrappers.envs  # noqa: F401  (registers our envs)
from airl_wrappers.reward_file import save_reward_file
from airl_wrappers.reward_net import RewardNet, RewardNetConfig


def reward_from_checkpoint(checkpoint: Path, env_id: str, out: Path) -> Path:
    """Write the reward model of ``checkpoint`` to ``out`` with ``env_id``'s spaces."""
    data = io.BytesIO(checkpoint.read_bytes())
    state = torch.load(data, weights_only=True, map_location="cpu")
    config = RewardNetConfig.from_dict(state["config"])
    if config.kind != "airl":
        raise SystemExit(f"{checkpoint} is a {config.kind} run's: its discriminator is no reward")
    net = RewardNet(config)
    averaged = "average_net" in state
    net.load_state_dict(state["average_net" if averaged else "reward_net"])
    env = gym.make(env_id)
    extra = {"rounds": int(state["n_rounds"]), "env_id": env_id, "checkpoint": checkpoint.name}
    extra |= {"averaged_rounds": int(state["n_rounds"])} if averaged else {}
    return save_reward_file(out, net, env.observation_space, env.action_space, extra)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.checkpoint_reward")
    parser.add_argument("checkpoint", type=Path, help="a phase's airl-<steps>.pt")
    parser.add_argument("--env", required=True, help="the env the run trained on")
    parser.add_argument("--out", type=Path, required=True, help="the reward file to write")
    args = parser.parse_args(argv)
    print(reward_from_checkpoint(args.checkpoint, args.env, args.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
