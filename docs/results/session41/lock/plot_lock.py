import csv
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

root = Path("docs/results/session41/lock")
fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
RUNS = (  # file suffix, label, colour
    ("seed0", "seed 0, λ = 0", "tab:blue"),
    ("seed1", "seed 1, λ = 0", "tab:red"),
    ("seed1_D", "seed 1, λ = 1e-3 (default)", "tab:orange"),
    ("seed1_sa", "seed 1, λ = 0, state-action", "tab:purple"),
)
for name, label, color in RUNS:
    rows = list(csv.DictReader((root / f"rounds_{name}.csv").open()))
    steps = [int(r["steps"]) / 1e3 for r in rows]
    gap = [float(r["expert_nll"]) - float(r["policy_nll"]) for r in rows]
    a.plot(steps, gap, color=color, label=label)
    curve = list(csv.DictReader((root / f"curve_{name}.csv").open()))
    b.plot([int(r["steps"]) / 1e3 for r in curve], [float(r["return"]) for r in curve], color=color,
           label=label)
a.axhline(40, color="k", ls="--", lw=1, label="lock line: 20 nats × 2 dims")
for at, color in ((330, "tab:red"), (270, "tab:orange"), (320, "tab:purple")):
    a.axvline(at, color=color, ls=":", lw=1)
a.set(xlabel="steps (k)", ylabel="expert −log π − policy −log π (nats)", yscale="symlog",
      title="Swimmer-v5: the log-π gap per round (dotted: the warning)")
a.legend(fontsize=8)
b.axhline(139.6, color="gray", ls="--", lw=1, label="demonstrations (139.6)")
b.set(xlabel="steps (k)", ylabel="true return (training episodes)", title="training return")
b.legend(fontsize=8)
fig.tight_layout()
fig.savefig("docs/results/session41/lock/lock_probe.png", dpi=110)
