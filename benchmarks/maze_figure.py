"""Fig. 4 of the AIRL paper: a learned point-maze reward g(x, y) with walls, start and goal.

python -m benchmarks.maze_figure REWARD.airl --out docs/results/transfer_pointmaze_reward.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

from airl_wrappers import LearnedReward, load_reward
from airl_wrappers.cli_plot import pyplot, save_figure  # the CLI's figure set-up and saving
from airl_wrappers.envs import point_maze as maze
from airl_wrappers.metrics import pearson
from benchmarks.maze_metrics import RESOLUTION, arena, true_reward

# Grid points per axis for the correlation: coarser than the figure's, and the same everywhere.
CORRELATION_RESOLUTION = RESOLUTION


def _maze_reward(reward_path: Path) -> LearnedReward:
    reward = load_reward(reward_path)
    if not reward.state_only or reward.observation_space.shape != (2,):
        raise SystemExit(f"{reward_path}: a maze heat-map needs a state-only reward of (x, y)")
    return reward


def true_reward_correlation(reward_path: Path, resolution: int = CORRELATION_RESOLUTION) -> float:
    """Pearson r of g(x, y) and the maze's true reward −‖(x, y) − goal‖ over the arena.

    1 means g is the true reward up to scale and a constant (what §5 says g recovers);
    it does not depend on the barrier, so it scores the reward without any maze's policy.
    """
    return _correlation(_maze_reward(reward_path), resolution)


def _correlation(reward: LearnedReward, resolution: int) -> float:
    grid = arena(resolution)
    return pearson(reward.g(grid), true_reward(grid))


def plot_maze_reward(
    reward_path: Path, out: Path, resolution: int = 120, test_variant: str = "test"
) -> Path:
    """g over the arena, with the train and the ``test_variant`` barrier, as one PNG at ``out``."""
    plt = pyplot()
    from matplotlib.patches import Rectangle

    reward = _maze_reward(reward_path)
    lo, hi = maze.ARENA_MIN, maze.ARENA_MAX
    grid = arena(resolution)
    g = reward.g(grid).reshape(resolution, resolution)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.4))
    for ax, variant in zip(axes, ("train", test_variant), strict=True):
        image = ax.imshow(g, origin="lower", extent=(lo, hi, lo, hi), cmap="viridis")
        t = maze.WALL_HALF_THICKNESS
        for b_lo, b_hi in maze.BARRIER_SPANS[variant]:
            corner = (b_lo, maze.BARRIER_Y - t)
            ax.add_patch(Rectangle(corner, b_hi - b_lo, 2 * t, color="#e6669a"))
        ax.plot(*maze.START, "o", color="white", markersize=10, markeredgecolor="black")
        ax.plot(*maze.GOAL, "*", color="#22dd33", markersize=16, markeredgecolor="black")
        ax.set(title=f"g(x, y) with the {variant} barrier", xlabel="x", ylabel="y")
        fig.colorbar(image, ax=ax)
    r = _correlation(reward, CORRELATION_RESOLUTION)
    title = f"learned state-only reward ({reward_path.parent.name}; r = {r:.2f} with the true"
    fig.suptitle(f"{title} reward); o start, * goal")
    return save_figure(fig, out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.maze_figure", description=__doc__)
    parser.add_argument("reward", type=Path, help="a state-only reward file of the point maze")
    default = Path("docs/results/transfer_pointmaze_reward.png")
    parser.add_argument("--out", type=Path, default=default)
    args = parser.parse_args(argv)
    print(f"maze reward -> {plot_maze_reward(args.reward, args.out)}")
    print(f"correlation with the true reward: {true_reward_correlation(args.reward):.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
