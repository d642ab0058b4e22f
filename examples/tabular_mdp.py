"""Tabular AIRL on random MDPs: recover the true reward (paper Fig. 1), then transfer it (Fig. 2).

For each seed:

1. draw a random MDP (16 states, 4 actions, reward 1 in state 0, start in state 1) and get the
   MaxEnt expert with soft value iteration;
2. run AIRL twice on the expert's exact visitations: once with a state-only reward g(s), once
   with a state-action reward g(s, a), both with the shaping term h(s);
3. draw a second transition matrix T' from the same generator, optimise each learned reward
   there with soft value iteration, and score the true return it gets.

    python examples/tabular_mdp.py --seeds 5 --json out.json --plot out.png

``--plot out.png`` writes two figures next to each other: ``out_rewards.png`` (heatmaps of the
first seed's rewards) and ``out_transfer.png`` (transfer learning curves over all seeds).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from typing import Any

import numpy as np

from airl_wrappers import tabular as tb
from airl_wrappers import tabular_mdp as tm


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-states", type=int, default=16)
    parser.add_argument("--n-actions", type=int, default=4)
    parser.add_argument("--seeds", type=int, default=5, help="MDPs to run: seeds 0 .. N-1")
    parser.add_argument("--gamma", type=float, default=0.9)
    parser.add_argument("--sparsity", type=float, default=0.8)
    parser.add_argument(
        "--shaping",
        choices=["expected", "sample"],
        default="expected",
        help="h(s') in f: its exact mean under T (default) or the single-sample form",
    )
    parser.add_argument("--iters", type=int, default=300, help="AIRL discriminator/policy rounds")
    parser.add_argument(
        "--horizon", type=int, default=0, help="visitations over t < H; 0 = infinite, discounted"
    )
    parser.add_argument("--demos", type=int, default=0, help="sampled expert trajectories; 0=exact")
    parser.add_argument("--demo-horizon", type=int, default=50)
    parser.add_argument("--vi-steps", type=int, default=30, help="x-axis length of Fig. 2")
    parser.add_argument("--json", type=str, default=None, help="write the summary here")
    parser.add_argument("--plot", type=str, default=None, help="figure base name, e.g. out.png")
    return parser.parse_args()


def run_seed(seed: int, args: argparse.Namespace) -> dict[str, Any]:
    rng = np.random.default_rng(seed)
    n_s, n_a = args.n_states, args.n_actions
    horizon = args.horizon or None

    # 1. The training MDP and its MaxEnt-optimal expert (entropy weight 1, as AIRL assumes).
    #    The test dynamics T' are drawn right away, from the same generator, so that they do not
    #    depend on whether demonstrations are sampled below.
    mdp = tm.random_mdp(n_s, n_a, args.gamma, args.sparsity, seed=rng)
    test = dataclasses.replace(mdp, transitions=tm.random_transitions(n_s, n_a, args.sparsity, rng))
    expert = tm.soft_value_iteration(mdp.transitions, mdp.reward, mdp.gamma).policy
    if args.demos > 0:
        demos = tm.sample_transition_weights(mdp, expert, args.demos, args.demo_horizon, rng)
    else:
        demos = tm.transition_weights(mdp, expert, horizon)  # visitation(s, a) * T(s'|s, a)

    # 2. AIRL with a state-only and a state-action reward; the true reward is never shown.
    learned = {}
    for name, state_only in (("state_only", True), ("state_action", False)):
        config = tb.AIRLConfig(state_only, args.shaping, args.iters, horizon=horizon)
        learned[name] = tb.train_airl(mdp, demos, config).reward()

    # 3. Transfer: optimise each reward under T' (same true reward and start state) and score
    #    its true return between the uniform policy (0) and soft VI on the true reward (1).
    uniform = np.full((n_s, n_a), 1.0 / n_a)
    r_uniform = tm.expected_return(test, uniform)
    optimal = tm.soft_value_iteration(test.transitions, test.reward, test.gamma).policy
    r_optimal = tm.expected_return(test, optimal)

    def transfer(reward: tb.FloatArray) -> float:
        policy = tm.soft_value_iteration(test.transitions, reward, test.gamma).policy
        return tb.normalised_score(tm.expected_return(test, policy), r_uniform, r_optimal)

    curves = {
        "ground truth": tb.transfer_curve(test, test.reward, args.vi_steps),
        "AIRL state-only": tb.transfer_curve(test, learned["state_only"], args.vi_steps),
        "AIRL state-action": tb.transfer_curve(test, learned["state_action"], args.vi_steps),
        "uniform random": np.full(args.vi_steps + 1, r_uniform),
    }
    return {
        "metrics": {
            "state_only_corr": tb.pearson(learned["state_only"][:, 0], mdp.reward[:, 0]),
            "state_action_corr": tb.pearson(learned["state_action"], mdp.reward),
            "transfer_state_only": transfer(learned["state_only"]),
            "transfer_state_action": transfer(learned["state_action"]),
            "return_uniform": r_uniform,
            "return_optimal": r_optimal,
        },
        "rewards": {"ground truth": mdp.reward, **learned},
        # Normalised like the transfer score, so that seeds with different MDPs can be averaged.
        "curves": {k: (c - r_uniform) / (r_optimal - r_uniform) for k, c in curves.items()},
    }


def main() -> None:
    args = parse_args()
    start = time.perf_counter()
    runs = [run_seed(seed, args) for seed in range(args.seeds)]
    runtime = time.perf_counter() - start

    per_seed = {key: [run["metrics"][key] for run in runs] for key in runs[0]["metrics"]}
    summary: dict[str, Any] = {key: float(np.mean(values)) for key, values in per_seed.items()}
    summary["runtime_s"] = runtime
    summary["per_seed"] = per_seed
    summary["config"] = {k: v for k, v in vars(args).items() if k not in ("json", "plot")}

    print(f"{args.n_states} states x {args.n_actions} actions, {args.seeds} seeds, {runtime:.1f} s")
    print(f"{'metric':<24}{'mean':>8}{'min':>8}{'max':>8}")
    for key in (
        "state_only_corr",
        "state_action_corr",
        "transfer_state_only",
        "transfer_state_action",
    ):
        low, high = min(per_seed[key]), max(per_seed[key])
        print(f"{key:<24}{summary[key]:>8.4f}{low:>8.4f}{high:>8.4f}")

    if args.json:
        with open(args.json, "w") as f:
            json.dump(summary, f, indent=2)
    if args.plot:
        from airl_wrappers.tabular_plots import derived_paths, plot_rewards, plot_transfer

        rewards_path, transfer_path = derived_paths(args.plot)
        names = {
            "ground truth": "ground truth",
            "state_only": "AIRL state-only",
            "state_action": "AIRL state-action",
        }
        plot_rewards({names[k]: v for k, v in runs[0]["rewards"].items()}, rewards_path)
        curves = {k: np.stack([run["curves"][k] for run in runs]) for k in runs[0]["curves"]}
        plot_transfer(curves, transfer_path, "normalised true return under T'")
        print(f"wrote {rewards_path} and {transfer_path}")


if __name__ == "__main__":
    main()
