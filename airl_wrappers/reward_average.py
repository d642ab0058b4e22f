"""One reward from several snapshots of a run: the weighted mean of their parameters.

A discriminator forgets. Once the early policies' samples leave its replay, nothing holds g
down where only they went (session 9 on Pendulum: the bottom of the swing rises above the
sides, and a fresh TRPO stays there), while an early snapshot has not yet learned enough for new
dynamics (the maze). Averaging the snapshots' weights (Polyak and Juditsky, 1992; SWA,
Izmailov et al., 2018) keeps both without choosing a round. The snapshots must come from one
run, so that they share an architecture, observation scaling and spaces.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch

from airl_wrappers.reward_file import read_reward_file, save_reward_file
from airl_wrappers.reward_net import RewardNet, RewardNetConfig
from airl_wrappers.spaces import space_from_dict

# Fixed by the spaces, not learned: they must agree, and they are copied, not averaged.
_SCALING = ("obs_mean", "obs_std")
_SAME = ("config", "observation_space", "action_space")


def average_rewards(
    paths: Sequence[str | os.PathLike[str]],
    out: str | os.PathLike[str],
    weights: Sequence[float] | None = None,
) -> Path:
    """Write the reward whose every parameter is the ``weights``-weighted mean of that
    parameter in the reward files ``paths`` (uniform by default); returns ``out``.

    Each file is read as `load_reward` reads it (checksummed, no code run). They must share
    g's and h's architecture, γ, the spaces and the observation scaling, which is true of the
    snapshots of one `AIRLCallback` run (``save_reward_every``) unless its ``obs_scaling`` is
    ``"running"``; anything
    else raises a ValueError naming what differs. The written file's metadata ``extra`` is
    the last file's, plus the files (by name) and weights it was averaged from.
    """
    files = [Path(p) for p in paths]
    if not files:
        raise ValueError("average_rewards needs at least one reward file")
    w = np.ones(len(files)) if weights is None else np.asarray(weights, dtype=np.float64)
    if w.shape != (len(files),) or not np.isfinite(w).all() or (w < 0).any() or w.sum() <= 0:
        raise ValueError(
            f"weights must be {len(files)} finite, non-negative numbers (one per file) with a "
            f"positive sum; got {weights!r}"
        )
    first_meta, first = read_reward_file(files[0])
    learned = [name for name in first if name not in _SCALING]
    total = {name: w[0] * first[name].astype(np.float64) for name in learned}
    meta = first_meta
    for path, weight in zip(files[1:], w[1:], strict=True):
        meta, tensors = read_reward_file(path)
        for key in _SAME:
            if meta[key] != first_meta[key]:
                raise ValueError(
                    f"{path} and {files[0]} differ in {key}: only snapshots of one run "
                    "(one architecture, γ and spaces) can be averaged"
                )
        if tensors.keys() != first.keys():
            raise ValueError(f"{path} and {files[0]} hold different tensors")
        for name in _SCALING:
            if not np.array_equal(tensors[name], first[name]):
                raise ValueError(
                    f"{path} and {files[0]} scale observations differently ({name}): the "
                    "weights of models that see differently scaled inputs have no common "
                    "meaning. Average the snapshots of a run whose scaling is fixed (any "
                    "obs_scaling but 'running')."
                )
        for name in learned:
            total[name] += weight * tensors[name].astype(np.float64)
    # np.asarray: a 0-d tensor (the absorbing logit) divides to a numpy scalar, not an array
    mean = {name: np.asarray(t / w.sum(), first[name].dtype) for name, t in total.items()}
    mean |= {name: first[name] for name in _SCALING}
    net = RewardNet(RewardNetConfig.from_dict(first_meta["config"]))
    net.load_state_dict({k: torch.from_numpy(v) for k, v in mean.items()}, strict=True)
    extra = dict(meta["extra"]) | {
        "averaged_from": [f.name for f in files],
        "average_weights": [float(x) for x in w],
    }
    obs_space = space_from_dict(first_meta["observation_space"])
    act_space = space_from_dict(first_meta["action_space"])
    return save_reward_file(out, net, obs_space, act_space, extra)
