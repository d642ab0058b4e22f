"""Which observation features a learned g pays for, and where a learner sits on each.

    python -m benchmarks.feature_probe REWARD.airl --env Swimmer-v5 --learner WORKDIR/.../train

For every observation dimension: its mean and std over the expert's demonstrations, over a
trained learner's states (``--learner``, deterministic actions) and over uniformly random
actions' states, and Pearson's r between g and that dimension over all of them pooled. The last
rows give each set's mean g and mean true reward a step. A g that follows posture (joint angles)
rather than what the true reward is made of (a velocity) lets a learner that holds the expert's
usual pose score above the expert on g while it hardly moves.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

import airl_wrappers.envs  # noqa: F401  (registers our envs)
from airl_wrappers import load_reward
from airl_wrappers.data import demos_path
from airl_wrappers.metrics import pearson
from benchmarks.common import LEARNERS, positive_int
from benchmarks.phases import load_finished
from benchmarks.snapshot_probe import States, expert_states, visited_states


def feature_rows(reward: Any, sets: dict[str, States]) -> list[dict[str, Any]]:
    """One row per observation dimension: each set's mean and std there, and r(g, dimension)
    over the sets pooled; then rows ``g`` and ``true reward`` with each set's mean."""
    pooled_obs = np.concatenate([s.obs for s in sets.values()])
    g = {name: reward.g(s.obs, s.acts) for name, s in sets.items()}
    pooled_g = np.concatenate(list(g.values()))
    rows = []
    for dim in range(pooled_obs.shape[1]):
        row: dict[str, Any] = {"feature": f"obs[{dim}]"}
        for name, s in sets.items():
            row[f"{name}_mean"] = float(s.obs[:, dim].mean())
            row[f"{name}_std"] = float(s.obs[:, dim].std())
        row["r_g"] = pearson(pooled_g, pooled_obs[:, dim])
        rows.append(row)
    for label, per_set in (("g", g), ("true reward", {n: s.rewards for n, s in sets.items()})):
        row = {"feature": label, "r_g": float("nan")}
        for name, values in per_set.items():
            row[f"{name}_mean"] = float(np.mean(values))
            row[f"{name}_std"] = float(np.std(values))
        rows.append(row)
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.feature_probe", description=__doc__)
    parser.add_argument("reward", type=Path)
    parser.add_argument("--env", required=True, help="the env the learner and random states act in")
    parser.add_argument("--demos", type=Path, help="default: the env's shipped demonstrations")
    parser.add_argument("--learner", type=Path, help="a trained phase's directory (model.zip)")
    parser.add_argument("--learner-algo", default="trpo", choices=sorted(LEARNERS))
    parser.add_argument("--episodes", type=positive_int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    expert = expert_states(args.demos or demos_path(args.env))
    if expert is None:
        parser.error("the demonstrations hold no rewards to compare with")
    sets = {"expert": expert}
    if args.learner is not None:
        policy = load_finished(args.learner, args.env, args.learner_algo)
        sets["learner"] = visited_states(args.env, args.episodes, args.seed, policy)
    sets["random"] = visited_states(args.env, args.episodes, args.seed)
    rows = feature_rows(load_reward(args.reward), sets)
    print(
        f"{'feature':>12} " + " ".join(f"{name:>16}" for name in sets) + f" {'r(g, feature)':>14}"
    )
    for row in rows:
        cells = [f"{row[f'{n}_mean']:>8.2f} ± {row[f'{n}_std']:<5.2f}" for n in sets]
        r = "" if np.isnan(row["r_g"]) else f"{row['r_g']:>14.2f}"
        print(f"{row['feature']:>12} " + " ".join(f"{c:>16}" for c in cells) + f" {r}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
