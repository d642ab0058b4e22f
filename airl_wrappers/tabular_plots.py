"""Figures for the tabular AIRL experiment (paper Fig. 1 and Fig. 2).

matplotlib is an optional extra (``pip install airl-wrappers[plot]``), so it is imported inside
the functions. ``matplotlib.figure.Figure`` is used instead of pyplot so that saving a figure
never touches the global backend of the caller.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from airl_wrappers.tabular_mdp import FloatArray


def derived_paths(path: str | Path) -> tuple[Path, Path]:
    """``out.png`` -> (``out_rewards.png``, ``out_transfer.png``), next to each other."""
    path = Path(path)
    suffix = path.suffix or ".png"
    return (
        path.with_name(f"{path.stem}_rewards{suffix}"),
        path.with_name(f"{path.stem}_transfer{suffix}"),
    )


def plot_rewards(panels: Mapping[str, FloatArray], path: str | Path) -> None:
    """Heatmaps of (S, A) reward tables, rows = states and columns = actions.

    The first panel is the reference: every other table is shifted by a constant so that all
    share its mean, which changes no optimal policy (paper Fig. 1) and makes them comparable
    on one colour scale.
    """
    from matplotlib.figure import Figure

    tables = list(panels.values())
    reference_mean = float(tables[0].mean())
    shifted = [table - table.mean() + reference_mean for table in tables]
    low = min(float(t.min()) for t in shifted)
    high = max(float(t.max()) for t in shifted)
    n_states, n_actions = tables[0].shape
    fig = Figure(figsize=(2.3 * len(tables) + 0.8, 0.22 * n_states + 1.4), layout="constrained")
    axes = fig.subplots(1, len(tables), sharey=True)
    image = None
    for ax, name, table in zip(np.atleast_1d(axes), panels, shifted, strict=True):
        image = ax.imshow(table, cmap="Blues", vmin=low, vmax=high, aspect="auto")
        ax.set_title(name, fontsize=10)
        ax.set_xlabel("action")
        ax.set_xticks(range(n_actions))
        ax.set_yticks(range(0, n_states, max(1, n_states // 8)))
    np.atleast_1d(axes)[0].set_ylabel("state")
    if image is not None:
        fig.colorbar(image, ax=axes, shrink=0.8, label="reward (shifted to a common mean)")
    fig.savefig(path, dpi=120)


def plot_transfer(curves: Mapping[str, FloatArray], path: str | Path, ylabel: str) -> None:
    """Learning curves, value-iteration steps on x (paper Fig. 2).

    Each value is an (n_seeds, n_steps + 1) array; the line is the mean over seeds and the band
    spans the minimum and maximum seed. The first entry is drawn as the dashed reference.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.0, 3.6), layout="constrained")
    ax = fig.subplots()
    for i, (name, curve) in enumerate(curves.items()):
        steps = np.arange(curve.shape[1])
        # The reference (first) curve is dashed and on top: a perfect learned reward hides it.
        style: dict[str, Any] = {"ls": "--", "color": "black", "zorder": 3} if i == 0 else {}
        (line,) = ax.plot(steps, curve.mean(axis=0), label=name, lw=2.0, **style)
        band = (curve.min(axis=0), curve.max(axis=0))
        ax.fill_between(steps, *band, color=line.get_color(), alpha=0.2, lw=0)
    ax.set_xlabel("soft value-iteration steps under T'")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    fig.savefig(path, dpi=120)
