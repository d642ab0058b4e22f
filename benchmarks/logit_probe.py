"""Which term of the AIRL logit f − log π tells the expert from a learner, in one saved run.

    python -m benchmarks.logit_probe REWARD.airl --learner DIR --env Swimmer-v5

The learner (a trained phase's directory, ``model.zip``) acts with sampled actions, as in its
rollouts, and log π is of the unclipped sample, as SB3's buffer stores it; the expert's rows
are its demonstrations' transitions, with log π of their actions under the same policy. For
each class the probe prints the mean g, the mean shaping γ·h(s′) − h(s) and the mean −log π,
then the AUC (the chance that an expert row scores above a learner row) of f alone and of the
whole logit. A logit AUC near 1 while f's is near or below 0.5 is a discriminator that wins
through −log π alone: its loss is saturated, and f, and so g, has stopped learning
(docs/results.md, session 21). ``--floor`` applies ``AIRLCallback``'s ``disc_log_pi_floor``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.policies import ActorCriticPolicy

import airl_wrappers.envs  # noqa: F401  (registers our envs)
from airl_wrappers import load_demonstrations, load_reward
from airl_wrappers.data import demos_path
from airl_wrappers.demonstrations import Transitions
from airl_wrappers.metrics import auc
from airl_wrappers.policy_log_prob import policy_log_prob
from airl_wrappers.spaces import action_factors
from benchmarks.common import LEARNERS, positive_int, write_json
from benchmarks.phases import Trained, load_finished


def sampled_transitions(env_id: str, policy: Trained, steps: int, seed: int) -> Transitions:
    """``steps`` transitions of ``policy`` sampling its actions; the actions are the unclipped
    samples, the env gets them clipped to its bounds (as SB3 does)."""
    env = gym.make(env_id)
    space, actor = env.action_space, policy.model.policy
    assert isinstance(actor, ActorCriticPolicy), "the probe needs an actor-critic policy"
    obs, _ = env.reset(seed=seed)
    torch.manual_seed(seed)
    rows: list[list[Any]] = [[], [], [], []]
    for _ in range(steps):
        seen = obs if policy.vec_normalize is None else policy.vec_normalize.normalize_obs(obs)
        with torch.no_grad():
            tensor = torch.as_tensor(np.asarray(seen, np.float32)[None])
            action = actor.get_distribution(tensor).sample().numpy()[0]
        executed = (
            np.clip(action, space.low, space.high) if isinstance(space, gym.spaces.Box) else action
        )
        next_obs, _, terminated, truncated, _ = env.step(executed)
        for column, value in zip(rows, (obs, action, next_obs, terminated), strict=True):
            column.append(value)
        obs = env.reset()[0] if terminated or truncated else next_obs
    env.close()
    columns = [np.asarray(column, np.float32) for column in rows]
    return Transitions(columns[0], columns[1], columns[2], columns[3].astype(bool))


def decompose(
    reward_path: Path,
    policy: Trained,
    expert: Transitions,
    learner: Transitions,
    floor: float | None = None,
) -> dict[str, float]:
    """Per class (``expert_*``, ``learner_*``): mean g, shaping and −log π; AUCs of f and of
    the logit f − max(log π, floor · action factors)."""
    reward = load_reward(reward_path)
    space, actor = policy.model.action_space, policy.model.policy
    assert isinstance(actor, ActorCriticPolicy), "the probe needs an actor-critic policy"
    out: dict[str, float] = {}
    logits, fs = [], []
    for name, rows in (("expert", expert), ("learner", learner)):
        g_acts = None if reward.state_only else rows.acts
        g = reward.g(rows.obs, g_acts)
        f = reward.f(rows.obs, g_acts, rows.next_obs, rows.terminated)
        log_pi = (
            policy_log_prob(
                actor,
                {"obs": rows.obs, "pi_acts": rows.acts.astype(np.float32)},
                policy.model.observation_space,
                space,
                policy.vec_normalize,
                clipped=False,
            )
            .cpu()
            .numpy()
        )
        if floor is not None:
            log_pi = np.maximum(log_pi, floor * action_factors(space))
        out |= {
            f"{name}_g": float(g.mean()),
            f"{name}_shaping": float((f - g).mean()),
            f"{name}_neg_log_pi": float(-log_pi.mean()),
        }
        fs.append(f)
        logits.append(f - log_pi)
    return out | {"auc_f": auc(*fs), "auc_logit": auc(*logits)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.logit_probe", description=__doc__)
    parser.add_argument("reward", type=Path)
    parser.add_argument("--learner", type=Path, required=True, help="a phase's directory")
    parser.add_argument("--learner-algo", default="trpo", choices=sorted(LEARNERS))
    parser.add_argument("--env", required=True)
    parser.add_argument("--demos", type=Path, help="default: the env's shipped demonstrations")
    parser.add_argument("--steps", type=positive_int, default=3000, help="learner transitions")
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--floor", type=float, help="disc_log_pi_floor, nats per dimension")
    parser.add_argument("--out", type=Path, help="also write the numbers to this JSON")
    args = parser.parse_args(argv)
    policy = load_finished(args.learner, args.env, args.learner_algo)
    expert = load_demonstrations(args.demos or demos_path(args.env)).transitions()
    learner = sampled_transitions(args.env, policy, args.steps, args.seed)
    row = decompose(args.reward, policy, expert, learner, args.floor)
    for key, value in row.items():
        print(f"{key:>20} {value:10.3f}")
    if args.out is not None:
        write_json(args.out, row)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
