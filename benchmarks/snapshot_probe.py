"""How each saved g of a run ranks states, snapshot by snapshot, on the states a learner meets.

    python -m benchmarks.snapshot_probe runs/X/reward-round*.airl --env airl_wrappers/Ant-v0

No policy is trained. For every reward file, g (with the actions taken, for a state-action g) is
evaluated on the expert's demonstrations and on the states of uniformly random actions in
``--env`` (what a fresh learner first visits), and compared with the true reward of each step
(Pearson's r): over both sets pooled, and over the random states alone, where a reward that
cannot tell better from worse among a beginner's states gives a fresh learner nothing to climb.
``gap`` is how far the expert's mean g sits above the random states', in units of g's spread
over both. Snapshot numbers order the rows.

``--learner DIR`` adds the states of a trained policy (a benchmark phase's directory, such as a
re-optimisation's ``reopt/``, acting deterministically in ``--env``): its true return and each
g's mean on its states. A learner whose mean g reaches the expert's while its true return stays
at random level has found what g pays for without doing the task.
"""

from __future__ import annotations

import argparse
import csv
import re
import sys
from pathlib import Path
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np

import airl_wrappers.envs  # noqa: F401  (registers our envs)
from airl_wrappers import load_demonstrations, load_reward
from airl_wrappers.data import demos_path
from airl_wrappers.metrics import pearson
from benchmarks.common import LEARNERS, positive_int
from benchmarks.phases import RandomPolicy, load_finished

FIELDS = ("round", "pearson_pooled", "pearson_random", "gap", "g_expert", "g_random", "g_std")


class States(NamedTuple):
    """Visited steps: observations, the actions taken there (a state-action g needs them)
    and the true reward of each step."""

    obs: np.ndarray
    acts: np.ndarray
    rewards: np.ndarray


def visited_states(env_id: str, episodes: int, seed: int, policy: Any = None) -> States:
    """The states ``policy`` (deterministic; default uniformly random actions) visits."""
    env = gym.make(env_id)
    policy = policy or RandomPolicy(env.action_space, seed)
    states, actions, rewards = [], [], []
    for i in range(episodes):
        obs, _ = env.reset(seed=seed + i)
        over = False
        while not over:
            action, _ = policy.predict(obs, deterministic=True)
            next_obs, reward, terminated, truncated, _ = env.step(action)
            states.append(obs)
            actions.append(action)
            rewards.append(float(reward))
            obs, over = next_obs, terminated or truncated
    env.close()
    return States(np.asarray(states, np.float32), np.asarray(actions), np.asarray(rewards))


def expert_states(path: Path) -> States | None:
    """The demonstrations' steps as `States`; None if they hold no rewards."""
    demos = load_demonstrations(path)
    rewards = [ep.rewards for ep in demos.episodes if ep.rewards is not None]
    if len(rewards) < len(demos.episodes):
        return None
    return States(
        np.concatenate([ep.obs[:-1] for ep in demos.episodes]).astype(np.float32),
        np.concatenate([ep.acts for ep in demos.episodes]),
        np.concatenate(rewards),
    )


def round_of(path: Path) -> int:
    """The snapshot's round from its name; the final reward (no number) sorts last."""
    found = re.search(r"round(\d+)", path.name)
    return int(found.group(1)) if found else sys.maxsize


def probe(path: Path, expert: States, rand: States, learner: States | None) -> dict[str, Any]:
    """One row of ``FIELDS`` (and ``g_learner`` with a learner) for the reward in ``path``."""
    reward = load_reward(path)
    g_exp, g_rand = reward.g(expert.obs, expert.acts), reward.g(rand.obs, rand.acts)
    pooled_g = np.concatenate([g_exp, g_rand])
    spread = float(np.std(pooled_g))
    number = round_of(path)
    row = {
        "round": "final" if number == sys.maxsize else number,
        "pearson_pooled": pearson(pooled_g, np.concatenate([expert.rewards, rand.rewards])),
        "pearson_random": pearson(g_rand, rand.rewards),
        "gap": (float(g_exp.mean()) - float(g_rand.mean())) / spread if spread else float("nan"),
        "g_expert": float(g_exp.mean()),
        "g_random": float(g_rand.mean()),
        "g_std": spread,
    }
    if learner is not None:
        row["g_learner"] = float(reward.g(learner.obs, learner.acts).mean())
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.snapshot_probe")
    parser.add_argument("rewards", type=Path, nargs="+")
    parser.add_argument("--env", required=True, help="the env the random states come from")
    parser.add_argument("--demos", type=Path, help="default: the shipped ones of --expert-env")
    parser.add_argument("--expert-env", help="whose shipped demonstrations (default: --env)")
    parser.add_argument("--episodes", type=positive_int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--learner", type=Path, help="a trained phase's directory (model.zip)")
    parser.add_argument("--learner-algo", default="trpo", choices=sorted(LEARNERS))
    parser.add_argument("--out", type=Path, help="also write the rows to this CSV")
    parser.add_argument("--plot", type=Path, help="also draw r and mean g against the round")
    args = parser.parse_args(argv)
    expert = expert_states(args.demos or demos_path(args.expert_env or args.env))
    if expert is None:
        parser.error("the demonstrations hold no rewards to compare g with")
    rand = visited_states(args.env, args.episodes, args.seed)
    learner, fields = None, list(FIELDS)
    if args.learner is not None:
        policy = load_finished(args.learner, args.env, args.learner_algo)
        learner = visited_states(args.env, args.episodes, args.seed, policy)
        fields.append("g_learner")
        print(f"learner {args.learner}: true return {learner.rewards.sum() / args.episodes:.1f}")
    rows = [probe(path, expert, rand, learner) for path in sorted(args.rewards, key=round_of)]
    print(" ".join(f"{name:>14}" for name in fields))
    for row in rows:
        print(" ".join(f"{row[k]:>14}" if k == "round" else f"{row[k]:>14.3f}" for k in fields))
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        with args.out.open("w", newline="") as handle:
            writer = csv.DictWriter(handle, fields)
            writer.writeheader()
            writer.writerows(rows)
    if args.plot is not None:
        plot_rows([row for row in rows if row["round"] != "final"], args.plot)
    return 0


def plot_rows(rows: list[dict[str, Any]], path: Path) -> None:
    """Two panels against the snapshot's round: Pearson's r, and the mean g of each state set."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rounds = [row["round"] for row in rows]
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 3.8))
    left.plot(rounds, [r["pearson_pooled"] for r in rows], "o-", label="expert + random states")
    left.plot(rounds, [r["pearson_random"] for r in rows], "s-", label="random states only")
    left.axhline(0, color="grey", lw=0.8)
    left.set(xlabel="round (snapshot)", ylabel="Pearson r(g, true reward)", title="g's ranking")
    for key, label in (("g_expert", "expert"), ("g_random", "random"), ("g_learner", "learner")):
        if key in rows[0]:
            right.plot(rounds, [r[key] for r in rows], "o-", label=f"{label} states")
    right.set(xlabel="round (snapshot)", ylabel="mean g", title="g's level")
    for ax in (left, right):
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"figure -> {path}")


if __name__ == "__main__":
    raise SystemExit(main())
