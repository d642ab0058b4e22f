"""Demonstrations for ``airl_wrappers/TerminatingAnt-v0``, made from the shipped Ant-v0 set.

    python -m benchmarks.terminating_ant --out runs/terminating_ant_demos.npz

The terminating ant is the authors' ant with one rule added: an episode ends on the step whose
torso height leaves [0.2, 1.0]. The dynamics, reset and reward are the same, so each shipped
sampled episode is what the expert would have recorded there, up to that step: it is ended
there and marked terminated, and an episode that never leaves the range stays as it is.
Nothing is retrained. Prints how many episodes end early and the set's return, which is the
expert level the imitation benchmark normalises by (``--demos-file``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from airl_wrappers import Demonstrations, Episode, load_demonstrations
from airl_wrappers.data import demos_path

# Gymnasium's AntEnv default healthy_z_range, which TerminatingAnt-v0 keeps.
HEALTHY_Z = (0.2, 1.0)
SOURCE = "airl_wrappers/Ant-v0"


def first_unhealthy(obs: np.ndarray, low: float, high: float) -> int | None:
    """Index of the first observation after the reset whose torso height (observation 0:
    qpos[2], the ant excludes x and y) lies outside [low, high] or that is not finite."""
    later = np.asarray(obs[1:], dtype=np.float64)
    z = later[:, 0]
    bad = ~((z >= low) & (z <= high)) | ~np.isfinite(later).all(axis=1)
    hits = np.flatnonzero(bad)
    return int(hits[0]) + 1 if hits.size else None


def end_when_unhealthy(
    demos: Demonstrations, z_range: tuple[float, float] = HEALTHY_Z
) -> Demonstrations:
    """Each episode ended at its first state outside ``z_range`` and marked terminated; an
    episode already terminated, or one that stays in range, as it is."""
    kept: list[Episode] = []
    for ep in demos.episodes:
        t = None if ep.terminated else first_unhealthy(ep.obs, *z_range)
        if t is None:
            kept.append(ep)
            continue
        rewards = None if ep.rewards is None else ep.rewards[:t]
        kept.append(Episode(ep.obs[: t + 1], ep.acts[:t], rewards, True, False))
    meta = demos.metadata | {"env_id": "airl_wrappers/TerminatingAnt-v0"}
    return Demonstrations(kept, meta | {"ended_outside_z": list(z_range), "derived_from": SOURCE})


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.terminating_ant", description=__doc__
    )
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("--out", type=Path, required=True, help="where to write the .npz")
    args = parser.parse_args(argv)
    source = load_demonstrations(demos_path(SOURCE))
    demos = end_when_unhealthy(source)
    path = demos.save(args.out)
    ended = sum(ep.terminated for ep in demos.episodes)
    returns = demos.returns()
    lengths = [len(ep) for ep in demos.episodes]
    print(
        f"{path}: {ended} of {len(lengths)} episodes end early; "
        f"mean length {np.mean(lengths):.1f}; "
        f"return {returns.mean():.1f} ± {returns.std():.1f} (the source set: "
        f"{source.returns().mean():.1f})"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
