"""Draw docs/figures/*.png for docs/envs.md (mazes from model geometry, ants rendered offscreen).

Run from the repository root:  MUJOCO_GL=egl .venv/bin/python docs/figures/make_env_figures.py
"""
from __future__ import annotations

import sys
from pathlib import Path

import gymnasium as gym
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle, Rectangle

import airl_wrappers.envs  # noqa: F401
from airl_wrappers.envs import point_maze

OUT = Path("docs/figures")
ROUTES = {
    "left": [(0.05, 0.15), (0.05, 0.42), point_maze.GOAL],
    "right": [(0.5, 0.15), (0.5, 0.42), point_maze.GOAL],
}


def drive(env_id: str, route: str) -> np.ndarray:
    env = gym.make(env_id)
    pos, _ = env.reset(seed=0)
    waypoints, path, done = list(ROUTES[route]), [pos], False
    while not done:
        if len(waypoints) > 1 and np.linalg.norm(pos - waypoints[0]) < 0.05:
            waypoints.pop(0)
        action = np.clip(10.0 * (np.asarray(waypoints[0]) - pos), -1, 1).astype(np.float32)
        pos, _, terminated, truncated, _ = env.step(action)
        path.append(pos)
        done = terminated or truncated
    return np.array(path)


def draw_maze(env_id: str, variant: str, good: str, bad: str) -> None:
    env = gym.make(env_id)
    model = env.unwrapped.model
    fig, ax = plt.subplots(figsize=(4.6, 4.6))
    for g in range(model.ngeom):
        name = model.geom(g).name
        if name.startswith("wall") or name == "barrier":
            (cx, cy), (hx, hy) = model.geom_pos[g][:2], model.geom_size[g][:2]
            color = "tab:red" if name == "barrier" else "0.35"
            ax.add_patch(Rectangle((cx - hx, cy - hy), 2 * hx, 2 * hy, color=color, lw=0))
    start = model.body("particle").pos[:2]
    goal = model.site("goal").pos[:2]
    radius = model.geom("particle_geom").size[0]
    ok, blocked = drive(env_id, good), drive(env_id, bad)
    ax.plot(*ok.T, "-", color="tab:blue", lw=1.5, label=f"via the {good} gap: reaches the goal")
    ax.plot(*blocked.T, "--", color="0.5", lw=1.2, label=f"via the {bad}: blocked")
    ax.add_patch(Circle(start, radius, color="tab:blue", zorder=3))
    ax.plot(*goal, marker="*", color="tab:green", ms=16, zorder=3)
    lo, hi = model.geom("barrier").pos[0] + np.array([-1, 1]) * model.geom("barrier").size[0]
    ax.annotate(f"barrier: y = 0.3, x in [{lo:g}, {hi:g}]", ((lo + hi) / 2, 0.34), ha="center",
                fontsize=8, color="tab:red",
                bbox={"facecolor": "white", "edgecolor": "none", "pad": 1})
    ax.annotate("start (0.3, 0)", start + [0.04, -0.005], fontsize=8)
    ax.annotate("goal (0.3, 0.5)", goal + [0.04, -0.01], fontsize=8)
    ax.set(xlim=(-0.14, 0.64), ylim=(-0.14, 0.64), xlabel="x", ylabel="y", aspect="equal",
           title=f"{env_id.split('/')[1]} ({variant})")
    ax.legend(loc="lower center", fontsize=7, bbox_to_anchor=(0.5, -0.3))
    fig.tight_layout()
    fig.savefig(OUT / f"pointmaze_{variant}.png", dpi=120, bbox_inches="tight")
    plt.close(fig)


def render_ant(env_id: str, fname: str, title: str) -> None:
    fig, axes = plt.subplots(1, 2, figsize=(8, 4.2))
    views = {"perspective": {"distance": 3.0, "elevation": -30.0, "azimuth": 90.0},
             "top (x right, y up)": {"distance": 3.0, "elevation": -90.0, "azimuth": 90.0}}
    for ax, (view, cam) in zip(axes, views.items(), strict=True):
        cam = {**cam, "lookat": np.array([0.0, 0.0, 0.3])}
        env = gym.make(env_id, render_mode="rgb_array", reset_noise_scale=0.0,
                       default_camera_config=cam, width=420, height=420)
        env.reset(seed=0)
        for _ in range(20):  # let it drop onto the floor
            env.step(np.zeros(env.action_space.shape, dtype=np.float32))
        ax.imshow(env.render())
        ax.annotate("", xy=(0.95, 0.06), xytext=(0.7, 0.06), xycoords="axes fraction",
                    arrowprops={"arrowstyle": "-|>", "color": "yellow", "lw": 3})
        ax.text(0.7, 0.1, "forward (+x)", color="yellow", transform=ax.transAxes, fontsize=9,
                bbox={"facecolor": "black", "alpha": 0.6, "edgecolor": "none"})
        ax.set_title(view, fontsize=9)
        ax.axis("off")
        env.close()
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(OUT / fname, dpi=100)
    plt.close(fig)


if __name__ == "__main__":
    OUT.mkdir(parents=True, exist_ok=True)
    draw_maze("airl_wrappers/PointMazeTrain-v0", "train", "left", "right")
    draw_maze("airl_wrappers/PointMazeTest-v0", "test", "right", "left")
    if "--no-render" not in sys.argv:
        render_ant("airl_wrappers/Ant-v0", "ant.png",
                   "airl_wrappers/Ant-v0 (training; the authors' ant, eyes on the -y side)")
        render_ant("airl_wrappers/DisabledAnt-v0", "disabled_ant.png",
                   "airl_wrappers/DisabledAnt-v0 (test): red legs shrunk, gear 30 -> 1")
        render_ant("airl_wrappers/ValidationAnt-v0", "validation_ant.png",
                   "airl_wrappers/ValidationAnt-v0 (selection): one +y leg shrunk, gear 30 -> 1")
