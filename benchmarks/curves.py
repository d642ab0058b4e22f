"""A grid's learning curves: rows read from its work directory, the CSV that `benchmarks.regrid`
reads back, and the figure, one panel per phase."""

from __future__ import annotations

import csv
import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from airl_wrappers.atomic import atomic_write_bytes
from benchmarks.phases import read_curve

Panel = tuple[str, Sequence[tuple[str, str]], Mapping[str, float]]  # title, (method, phase)s


def curve_rows(workdir: Path, method: str, seed: int) -> list[list[Any]]:
    """(method, seed, phase, steps, return, episodes) for every phase curve of one run."""
    rows = []
    for path in sorted((workdir / method / f"seed{seed}").glob("*/curve.csv")):
        rows += [[method, seed, path.parent.name, *row] for row in read_curve(path)]
    return rows


def write_curves(path: Path, rows: Sequence[Sequence[Any]]) -> None:
    """A grid's ``<name>_curves.csv`` (what `benchmarks.regrid` reads back), atomically."""
    buffer = io.StringIO()
    header = ["method", "seed", "phase", "steps", "return", "episodes"]
    csv.writer(buffer).writerows([header, *rows])
    atomic_write_bytes(path, buffer.getvalue().encode())


def plot_curves(rows: Sequence[Sequence[Any]], path: Path, panels: Sequence[Panel]) -> None:
    """One panel per (title, [(method, phase)], {label: level}): mean ± std over seeds."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is missing (pip install '.[plot]'): no figure written")
        return
    # One colour per method in every panel; a level's colour is that of its label's first word.
    names = [m.split()[0] for _, series, levels in panels for m in [*dict(series), *levels]]
    colour = {name: f"C{i}" for i, name in enumerate(dict.fromkeys(names))}
    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 4), squeeze=False)
    for ax, (title, series, levels) in zip(axes[0], panels, strict=True):
        phases: dict[str, list[str]] = {}
        for method, phase in series:
            phases.setdefault(method, []).append(phase)
        for method, phase in series:
            runs: dict[int, list[tuple[int, float]]] = {}
            for m, seed, p, steps, ret, _ in rows:
                if (m, p) == (method, phase):
                    runs.setdefault(seed, []).append((steps, ret))
            if runs:
                # Seeds may log at different steps: put all on the shortest run's steps.
                x = np.array([s for s, _ in min(runs.values(), key=lambda r: r[-1][0])], float)
                ys = np.stack([np.interp(x, *np.array(run).T) for run in runs.values()])
                mean, std = ys.mean(0), ys.std(0)
                marker = "." if len(x) < 30 else None  # a short run is a few points
                # A method shown in several phases (AIRL, then re-optimised): one line style
                # per phase, and the phase in the label.
                nth = phases[method].index(phase)
                style = {"color": colour[method]}
                name = f"{method}, {phase}" if len(phases[method]) > 1 else method
                ax.plot(
                    x,
                    mean,
                    marker=marker,
                    ls=("-", ":")[nth % 2],
                    label=f"{name} ({len(runs)})",
                    **style,
                )
                ax.fill_between(x, mean - std, mean + std, alpha=0.2, **style)
        for label, level in levels.items():
            ax.axhline(level, ls="--", lw=1, color=colour[label.split()[0]], label=label)
        ax.set(title=title, xlabel="env steps", ylabel="true return of training episodes")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8, title="method (seeds); dashed: final score", title_fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
