"""Aggregate scores over envs and seeds, rliable-style (Agarwal et al., "Deep RL at the Edge of
the Statistical Precipice", NeurIPS 2021): the interquartile mean (IQM) of the normalised
scores of every (env, seed) run, with a 95 % stratified-bootstrap interval.

    python -m benchmarks.aggregate docs/results/imitation_*.json --out docs/results/aggregate

Each input is a grid summary (``benchmarks.grid.summarize``): per method its ``per_seed``
returns, and the ``expert`` and ``random`` rows that fix the normalisation. A method is
aggregated over the files that have it; the table says over how many runs. The bootstrap
resamples seeds with replacement within each env, so every env keeps its weight.
Writes ``OUT.json`` and ``OUT.png`` and prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from benchmarks.common import write_json

SCALE_ROWS = ("expert", "oracle", "random")  # the ends of the scale, not methods


def iqm(scores: np.ndarray) -> float:
    """Mean of the middle half: a quarter of the runs cut from each end (rounded down, as
    scipy's ``trim_mean(x, 0.25)``), so with fewer than 4 runs it is the plain mean."""
    ordered = np.sort(np.asarray(scores, dtype=float).ravel())
    cut = int(0.25 * len(ordered))
    return float(ordered[cut : len(ordered) - cut].mean())


def stratified_interval(
    per_env: Sequence[np.ndarray], reps: int = 2000, level: float = 0.95, seed: int = 0
) -> tuple[float, float]:
    """Percentile interval of the IQM over ``reps`` resamplings of each env's seeds."""
    rng = np.random.default_rng(seed)
    stats = [
        iqm(np.concatenate([rng.choice(s, size=len(s), replace=True) for s in per_env]))
        for _ in range(reps)
    ]
    low, high = np.quantile(stats, [(1 - level) / 2, (1 + level) / 2])
    return float(low), float(high)


def normalised_runs(summary: dict[str, dict[str, object]], name: str) -> dict[str, np.ndarray]:
    """Per method of one grid summary, its seeds' (R − R_random) / (R_top − R_random), where
    the top is the ``expert`` row (imitation) or the ``oracle`` (transfer)."""
    top = next((row for row in SCALE_ROWS[:2] if row in summary), None)
    if top is None or "random" not in summary:
        raise SystemExit(
            f"{name}: not a grid summary with random and expert (or oracle) rows; pass the "
            "summaries benchmarks.imitation or benchmarks.transfer wrote, not their *_settings"
        )
    low, high = (float(summary[row]["mean"]) for row in ("random", top))  # type: ignore[arg-type]
    return {
        method: (np.asarray(row["per_seed"], dtype=float) - low) / (high - low)
        for method, row in summary.items()
        if method not in SCALE_ROWS and row["per_seed"]
    }


def aggregate(paths: Sequence[Path]) -> dict[str, dict[str, object]]:
    """Per method: IQM, its interval, the mean, and which envs and how many runs it covers."""
    per_method: dict[str, dict[str, np.ndarray]] = {}
    for path in paths:
        for method, scores in normalised_runs(json.loads(path.read_text()), str(path)).items():
            per_method.setdefault(method, {})[path.stem] = scores
    out: dict[str, dict[str, object]] = {}
    for method, per_env in per_method.items():
        runs = list(per_env.values())
        low, high = stratified_interval(runs)
        scores = np.concatenate(runs)
        out[method] = {
            "iqm": iqm(scores),
            "iqm_low": low,
            "iqm_high": high,
            "mean": float(scores.mean()),
            "runs": len(scores),
            "envs": sorted(per_env),
        }
    return out


def plot(result: dict[str, dict[str, object]], path: Path, title: str) -> None:
    """IQM with its interval per method, as rliable's interval-estimate plots."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods = list(result)
    fig, ax = plt.subplots(figsize=(7, 1.0 + 0.45 * len(methods)))
    for i, method in enumerate(methods):
        row = result[method]
        low, high = float(row["iqm_low"]), float(row["iqm_high"])  # type: ignore[arg-type]
        ax.barh(i, high - low, left=low, height=0.6, alpha=0.5)
        ax.plot([float(row["iqm"])] * 2, [i - 0.3, i + 0.3], color="black")  # type: ignore[arg-type]
    ax.set_yticks(range(len(methods)), [f"{m} ({result[m]['runs']} runs)" for m in methods])
    ax.axvline(1.0, color="grey", linestyle=":", linewidth=1)
    ax.set_xlabel("IQM of normalised score, 95 % stratified bootstrap")
    ax.set_title(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.aggregate", description=__doc__)
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("summaries", nargs="+", type=Path, help="grid summary JSON files")
    parser.add_argument("--out", type=Path, required=True, help="OUT.json and OUT.png")
    parser.add_argument("--title", default="aggregate over envs and seeds")
    args = parser.parse_args(argv)
    # A shell glob over a results folder also matches each summary's settings file.
    args.summaries = [p for p in args.summaries if not p.stem.endswith("_settings")]
    missing = [str(p) for p in args.summaries if not p.is_file()]
    if missing:
        parser.error(f"no such summary: {', '.join(missing)}")
    result = aggregate(args.summaries)
    write_json(args.out.with_suffix(".json"), result)
    plot(result, args.out.with_suffix(".png"), args.title)
    print("| method | IQM | 95 % interval | mean | runs | envs |\n|---|---|---|---|---|---|")
    for method, row in result.items():
        print(
            f"| {method} | {row['iqm']:.2f} | [{row['iqm_low']:.2f}, {row['iqm_high']:.2f}] "
            f"| {row['mean']:.2f} | {row['runs']} | {len(row['envs'])} |"  # type: ignore[arg-type]
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
