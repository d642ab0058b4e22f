"""``airl-wrappers plot``: learning curves from SB3's progress.csv or Monitor files, and reward
heat-maps. Scripts can call `plot_curves` and `plot_reward` directly.

matplotlib is imported only here and only when a plot is drawn (the ``plot`` extra).
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from airl_wrappers.cli import CLIError
from airl_wrappers.reward_file import LearnedReward, load_reward
from airl_wrappers.wrappers import check_reward_fits

STEPS, RETURN, DISC_LOSS = "time/total_timesteps", "rollout/ep_rew_mean", "airl/disc_loss"
SUMMARY = "plot learning curves, or a learned reward over a 2-D observation box"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``airl-wrappers plot``."""
    p.add_argument("runs", type=Path, nargs="*", metavar="RUN", help="run folders or CSV files")
    p.add_argument("--reward", type=Path, help="draw this reward's g and h as heat-maps instead")
    p.add_argument("--env", help="with --reward: take the box from this env's observations")
    p.add_argument("--xlim", type=float, nargs=2, metavar=("LOW", "HIGH"), help="x range")
    p.add_argument("--ylim", type=float, nargs=2, metavar=("LOW", "HIGH"), help="y range")
    p.add_argument("--resolution", type=int, default=100, help="grid points per axis (100)")
    p.add_argument("--out", type=Path, required=True, help="PNG file to write")


def pyplot() -> Any:
    """matplotlib.pyplot on the Agg backend, or a CLIError naming the extra to install."""
    try:
        import matplotlib
    except ImportError:
        raise CLIError(
            "plot needs matplotlib: pip install 'airl-wrappers[plot]' (or matplotlib)"
        ) from None
    matplotlib.use("Agg")  # files only: no display is needed or wanted
    import matplotlib.pyplot as plt

    return plt


def read_monitor(paths: list[Path]) -> dict[str, np.ndarray]:
    """SB3 ``Monitor`` files (one per env) as a progress table: each finished episode's true
    return against the env steps taken by then (episodes of all envs in wall-clock order)."""
    rows = []
    for path in paths:
        with path.open(newline="") as handle:
            handle.readline()  # the '#{"t_start": ...}' line Monitor writes first
            rows += [(float(r["t"]), float(r["l"]), float(r["r"])) for r in csv.DictReader(handle)]
    if not rows:
        raise CLIError(f"{paths[0]}: no finished episode was logged yet")
    t, lengths, returns = np.array(sorted(rows)).T
    return {STEPS: np.cumsum(lengths), RETURN: returns}


def read_progress(path: Path) -> dict[str, np.ndarray]:
    """Columns of an SB3 ``progress.csv`` as float arrays (blank cells become NaN), or the
    episodes of ``*.monitor.csv`` files (a file, or a folder without progress.csv)."""
    monitors = sorted(path.glob("*monitor.csv")) if path.is_dir() else [path]
    if path.name.endswith("monitor.csv") or (
        path.is_dir() and monitors and not (path / "progress.csv").is_file()
    ):
        return read_monitor(monitors)
    if path.is_dir():
        path = path / "progress.csv"
    if not path.is_file():
        raise FileNotFoundError(f"no progress.csv at {path}")
    with path.open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    if not rows:
        raise CLIError(f"{path} has no rows yet")
    columns = {}
    for key in rows[0]:
        # SB3 leaves a key's cell empty in rows logged before the key first appeared.
        columns[key] = np.array([float(r[key]) if r.get(key) else math.nan for r in rows])
    if STEPS not in columns:
        raise CLIError(f"{path} is not an SB3 progress.csv (no {STEPS} column)")
    return columns


def plot_curves(runs: list[Path], out: Path) -> Path:
    """True return vs steps for each run, and the discriminator loss where logged."""
    data = {run: read_progress(run) for run in runs}
    for run, cols in data.items():
        if RETURN not in cols or np.isnan(cols[RETURN]).all():
            raise CLIError(f"{run}: no finished episode was logged ({RETURN} is empty)")
    with_loss = [run for run, cols in data.items() if DISC_LOSS in cols]
    plt = pyplot()
    from matplotlib.ticker import EngFormatter

    n_panels = 2 if with_loss else 1
    fig, axes = plt.subplots(1, n_panels, figsize=(5.5 * n_panels, 4), squeeze=False)
    for run, cols in data.items():
        label = run.name if run.is_dir() else run.parent.name
        ok = ~np.isnan(cols[RETURN])
        axes[0, 0].plot(cols[STEPS][ok], cols[RETURN][ok], _style(ok), label=label)
    axes[0, 0].set(xlabel="environment steps", ylabel="true episode return (ep_rew_mean)")
    axes[0, 0].legend()
    if with_loss:
        for run in with_loss:
            cols = data[run]
            ok = ~np.isnan(cols[DISC_LOSS])
            label = run.name if run.is_dir() else run.parent.name
            axes[0, 1].plot(cols[STEPS][ok], cols[DISC_LOSS][ok], _style(ok), label=label)
        axes[0, 1].axhline(math.log(2), ls=":", c="grey", label="log 2 (D = ½ everywhere)")
        axes[0, 1].set(xlabel="environment steps", ylabel="discriminator loss")
        axes[0, 1].legend()
    for ax in axes.flat:
        ax.xaxis.set_major_formatter(EngFormatter())  # 200 k, not 200000 run into its neighbour
    return save_figure(fig, out)


def save_figure(fig: Any, out: Path) -> Path:
    """Write a finished figure to ``out`` (making its folder) and free it."""
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    pyplot().close(fig)
    return out


def _style(logged: np.ndarray) -> str:
    """Markers only for short runs, where a line of one or two points would not show."""
    return ".-" if logged.sum() < 20 else "-"


def _box(reward: LearnedReward, env_id: str | None) -> spaces.Box:
    space = reward.observation_space
    if env_id is not None:
        env = gym.make(env_id)
        check_reward_fits(reward, env.observation_space, env.action_space)
        space = env.observation_space
    if not isinstance(space, spaces.Box) or space.shape != (2,):
        raise CLIError(f"a heat-map needs a 2-D Box observation space, not {space}")
    return space


def _limits(given: list[float] | None, low: float, high: float, axis: str) -> tuple[float, float]:
    lo, hi = given if given is not None else (low, high)
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise CLIError(f"the {axis} range [{lo}, {hi}] is not a finite interval: pass --{axis}lim")
    return float(lo), float(hi)


def plot_reward(
    path: Path,
    out: Path,
    env_id: str | None = None,
    xlim: list[float] | None = None,
    ylim: list[float] | None = None,
    resolution: int = 100,
) -> Path:
    """g(s) and h(s) of a state-only reward over a 2-D observation box, as heat-maps."""
    reward = load_reward(path)
    if not reward.state_only:
        raise CLIError(f"{path} is a state-action reward g(s, a); a heat-map needs g(s)")
    box = _box(reward, env_id)
    x0, x1 = _limits(xlim, box.low[0], box.high[0], "x")
    y0, y1 = _limits(ylim, box.low[1], box.high[1], "y")
    xs, ys = np.linspace(x0, x1, resolution), np.linspace(y0, y1, resolution)
    grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2).astype(box.dtype)
    values = {
        "learned reward g(s)": reward.g(grid).reshape(resolution, resolution),
        "shaping potential h(s)": reward.h(grid).reshape(resolution, resolution),
    }
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for ax, (title, z) in zip(axes, values.items(), strict=True):
        image = ax.imshow(z, origin="lower", extent=(x0, x1, y0, y1), aspect="auto")
        fig.colorbar(image, ax=ax)
        ax.set(title=title, xlabel="observation[0]", ylabel="observation[1]")
    fig.suptitle(f"{path.name}" + (f" on {env_id}" if env_id else ""))
    return save_figure(fig, out)


def run(args: argparse.Namespace) -> int:
    """Entry point of ``airl-wrappers plot``."""
    if args.reward is not None:
        if args.runs:
            raise CLIError("give run folders or --reward, not both")
        out = plot_reward(args.reward, args.out, args.env, args.xlim, args.ylim, args.resolution)
    elif args.runs:
        out = plot_curves(args.runs, args.out)
    else:
        raise CLIError("nothing to plot: give run folders, or --reward FILE for a heat-map")
    print(f"plot -> {out}")
    return 0
