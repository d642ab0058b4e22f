import csv
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

root = Path("docs/results/session41/lock")
fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
for seed, color in ((0, "tab:blue"), (1, "tab:red")):
    rows = list(csv.DictReader((root / f"rounds_seed{seed}.csv").open()))
    steps = [int(r["steps"]) / 1e3 for r in rows]
    gap = [float(r["expert_nll"]) - float(r["policy_nll"]) for r in rows]
    a.plot(steps, gap, color=color, label=f"seed {seed}")
    curve = list(csv.DictReader((root / f"curve_seed{seed}.csv").open()))
    b.plot([int(r["steps"]) / 1e3 for r in curve], [float(r["return"]) for r in curve], color=color,
           label=f"seed {seed}")
a.axhline(40, color="k", ls="--", lw=1, label="lock line: 20 nats × 2 dims")
a.axvline(330, color="tab:red", ls=":", lw=1, label="warning (seed 1, round 33)")
a.set(xlabel="steps (k)", ylabel="expert −log π − policy −log π (nats)", yscale="symlog",
      title="Swimmer-v5, λ = 0: the log-π gap per round")
a.legend(fontsize=8)
b.axhline(139.6, color="gray", ls="--", lw=1, label="demonstrations (139.6)")
b.set(xlabel="steps (k)", ylabel="true return (training episodes)", title="training return")
b.legend(fontsize=8)
fig.tight_layout()
fig.savefig("docs/results/session41/lock/lock_probe.png", dpi=110)
