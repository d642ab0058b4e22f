"""How a finished HalfCheetah policy moves: return, mean forward velocity and mean torso angle
over one deterministic episode, to tell a runner from one lying on its back (angle near π).

    python -m benchmarks.gait_probe WORKDIR/airl_state_only/seed0/train [DIR ...]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np

from benchmarks.phases import load_finished


def gait(directory: Path, env_id: str = "HalfCheetah-v5", seed: int = 0) -> dict[str, float]:
    """Return, mean ``info["x_velocity"]`` and mean torso angle (observation 1) of one episode."""
    policy = load_finished(directory, env_id)
    env = gym.make(env_id)
    obs, _ = env.reset(seed=seed)
    angles, speeds, total = [], [], 0.0
    done = False
    while not done:
        action, _ = policy.predict(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        angles.append(float(obs[1]))
        speeds.append(float(info["x_velocity"]))
        total += float(reward)
        done = terminated or truncated
    return {"return": total, "x_velocity": float(np.mean(speeds)), "angle": float(np.mean(angles))}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("dirs", nargs="+", type=Path, help="a phase's directory (model.zip)")
    parser.add_argument("--env", default="HalfCheetah-v5")
    args = parser.parse_args(argv)
    for directory in args.dirs:
        g = gait(directory, args.env)
        print(
            f"{directory}: return {g['return']:.1f}, mean x-velocity {g['x_velocity']:.2f}, "
            f"mean torso angle {g['angle']:.2f} rad"
        )


if __name__ == "__main__":
    main()
