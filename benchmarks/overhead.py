"""Throughput of plain TRPO vs TRPO + AIRLCallback, measured side by side in one run.

    python -m benchmarks.overhead --env HalfCheetah-v5 Pendulum-v1 --steps 20480 --repeats 3

Each repeat runs both variants with the same seed and budget, alternating which goes first, and
the script prints env-steps/s (median over repeats) and the ratio AIRL / plain, by wall clock
and by the process's CPU time, and the median of each repeat's own ratio ("paired"). On a
shared host whose speed drifts between runs (other tenants' load), the paired CPU-time ratio
is the one least moved by the drift. It also reports the share of each AIRL run's own wall
time spent inside the callback's hooks ("in-run"): measured within one run, so immune to
drift, but blind to what the callback costs SB3's own code indirectly (caches), so it is an
upper bound on the ratio, printed beside the others, not instead of them. With
``disc_worker="process"`` the hooks' time includes waiting for the worker, and CPU time
includes the worker's own.
Demonstrations come from a random policy: the callback's cost does not depend on how good
they are.

``--variant '{"disc_sample_ratio": 1.0}'`` (repeatable) also times AIRLCallback with those
keyword arguments, in the same repeats, so a candidate setting's ratio is measured beside the
defaults' on the same machine state.
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import sys
import time
from importlib.metadata import version
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from sb3_contrib import TRPO
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.env_util import make_vec_env

from airl_wrappers import AIRLCallback, collect_demonstrations
from airl_wrappers.atomic import atomic_write_bytes


class TimedCallback(CallbackList):
    """One callback, with the wall time SB3 spends in its hooks added up in ``seconds``."""

    def __init__(self, callback: BaseCallback) -> None:
        super().__init__([callback])
        self.seconds = 0.0

    def _timed(self, hook: Any) -> Any:
        start = time.perf_counter()
        out = hook()
        self.seconds += time.perf_counter() - start
        return out

    def on_step(self) -> bool:
        return bool(self._timed(super().on_step))

    def on_rollout_start(self) -> None:
        self._timed(super().on_rollout_start)

    def on_rollout_end(self) -> None:
        self._timed(super().on_rollout_end)

    def on_training_start(self, locals_: dict[str, Any], globals_: dict[str, Any]) -> None:
        self._timed(lambda: super(TimedCallback, self).on_training_start(locals_, globals_))

    def update_locals(self, locals_: dict[str, Any]) -> None:
        self._timed(lambda: super(TimedCallback, self).update_locals(locals_))

    def on_training_end(self) -> None:  # a worker process's last fit is collected here
        self._timed(super().on_training_end)


def cpu_seconds() -> float:
    """CPU time of this process and of its children that have ended (``disc_worker="process"``
    closes its child before ``learn`` returns), so a second process's work is counted."""
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


def run(
    env_id: str, steps: int, seed: int, demos: Any | None, kwargs: dict[str, Any] | None = None
) -> tuple[float, float, float]:
    """Env steps per second of wall clock and of CPU time, of one TRPO run (with AIRL, given
    ``kwargs``, when ``demos`` is), and the share of its wall time spent in the callback."""
    env = make_vec_env(env_id, n_envs=1, seed=seed)
    model = TRPO("MlpPolicy", env, seed=seed)  # SB3 defaults: 2048 steps per update
    callback = None
    if demos is not None:
        callback = TimedCallback(AIRLCallback(demos, seed=seed, **(kwargs or {})))
    start, cpu = time.perf_counter(), cpu_seconds()
    model.learn(steps, callback=callback)
    wall = time.perf_counter() - start
    share = callback.seconds / wall if callback is not None else 0.0
    return steps / wall, steps / (cpu_seconds() - cpu), share


Run = tuple[float, float, float]  # steps/s by wall clock and CPU time, share in the callback


def paired(runs: list[Run], plain: list[Run], clock: int) -> float:
    """The median over repeats of each repeat's own ratio to plain, by wall clock (0) or CPU
    time (1): a drift in machine speed between repeats cancels within one."""
    return float(np.median([r[clock] / p[clock] for r, p in zip(runs, plain, strict=True)]))


def summarize(runs: dict[str, list[Run]]) -> dict[str, Any]:
    """Medians over repeats and ratios to plain, by wall clock and CPU time, per variant; and
    the median share of each run's wall time outside the callback ("in-run ratio")."""
    wall = {name: float(np.median([r[0] for r in rs])) for name, rs in runs.items()}
    cpu = {name: float(np.median([r[1] for r in rs])) for name, rs in runs.items()}
    rows = {
        name: {
            "steps_per_s": wall[name],
            "cpu_steps_per_s": cpu[name],
            "ratio": wall[name] / wall["plain"],
            "cpu_ratio": cpu[name] / cpu["plain"],
            "paired_ratio": paired(rs, runs["plain"], 0),
            "paired_cpu_ratio": paired(rs, runs["plain"], 1),
            "in_run_ratio": float(np.median([1.0 - r[2] for r in rs])),
            "runs": [r[0] for r in rs],
            "cpu_runs": [r[1] for r in rs],
        }
        for name, rs in runs.items()
    }
    airl = rows["airl"]
    return {
        "plain_steps_per_s": wall["plain"],
        "airl_steps_per_s": wall["airl"],
        "ratio": airl["ratio"],
        "cpu_ratio": airl["cpu_ratio"],
        "paired_ratio": airl["paired_ratio"],
        "paired_cpu_ratio": airl["paired_cpu_ratio"],
        "in_run_ratio": airl["in_run_ratio"],
        "variants": rows,
    }


def random_demos(env_id: str, seed: int) -> Any:
    space = gym.make(env_id).action_space
    space.seed(seed)
    return collect_demonstrations(lambda obs: space.sample(), env_id, 5, seed=seed)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--env", nargs="+", default=["HalfCheetah-v5", "Pendulum-v1"])
    parser.add_argument("--steps", type=int, default=20_480)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, help="also write the numbers here")
    parser.add_argument("--threads", type=int, default=1, help="torch threads, same for both")
    parser.add_argument(
        "--variant",
        type=json.loads,
        action="append",
        default=[],
        help="AIRLCallback keyword arguments as JSON, timed beside the defaults (repeatable)",
    )
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)
    variants: dict[str, dict[str, Any] | None] = {"plain": None, "airl": {}}
    variants |= {json.dumps(v, sort_keys=True): v for v in args.variant}
    results: dict[str, Any] = {}
    for env_id in args.env:
        demos = random_demos(env_id, args.seed)
        run(env_id, 2048, args.seed, demos)  # warm-up: imports, allocator, MuJoCo model load
        runs: dict[str, list[Run]] = {name: [] for name in variants}
        for r in range(args.repeats):
            order = list(variants) if r % 2 == 0 else list(reversed(variants))
            for name in order:
                kwargs = variants[name]
                with_demos = demos if kwargs is not None else None
                runs[name].append(run(env_id, args.steps, args.seed + r, with_demos, kwargs))
        results[env_id] = summarize(runs)
        line = env_id
        for name, row in results[env_id]["variants"].items():
            wall, cpu = row["steps_per_s"], row["cpu_steps_per_s"]
            line += f"\n  {name:28s} {wall:7.0f} steps/s (CPU {cpu:7.0f})"
            line += f"   ratio {row['ratio']:.3f} (CPU {row['cpu_ratio']:.3f})"
            line += f"   paired {row['paired_ratio']:.3f} (CPU {row['paired_cpu_ratio']:.3f})"
            line += f"   in-run {row['in_run_ratio']:.3f}"
        print(line, flush=True)
    meta = {
        "threads": args.threads,
        "steps": args.steps,
        "repeats": args.repeats,
        "seed": args.seed,
        "command": "python -m benchmarks.overhead "
        + " ".join(sys.argv[1:] if argv is None else argv),
        "versions": {
            p: version(p)
            for p in ("torch", "stable-baselines3", "sb3-contrib", "gymnasium", "mujoco")
        },
        "python": platform.python_version(),
        "machine": platform.machine(),
    }
    if args.json:
        atomic_write_bytes(
            args.json, json.dumps({"meta": meta, "results": results}, indent=2).encode()
        )


if __name__ == "__main__":
    main()
