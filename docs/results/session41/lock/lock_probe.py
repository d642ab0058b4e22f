"""Session 41: when does LogPiLockWarning fire on Swimmer-v5 at lambda = 0 (a diagnostic)?

python runs/s41/lock_probe.py SEED WORKDIR [LAMBDA [state-action]]   (PYTHONPATH at the code)
Swimmer-v5, the imitation benchmark's settings, AIRL (state-only unless told), 500k steps,
disc_grad_penalty LAMBDA (default 0); LOCK_ENV=ID runs another env of the imitation benchmark.
Writes WORKDIR/rounds.csv (per round: steps, expert and policy -log pi) and warnings.txt.
"""

import csv
import os
import sys
import warnings
from pathlib import Path

import torch

from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.utils import set_random_seed

from airl_wrappers import LogPiLockWarning
from airl_wrappers.data import demos_key, demos_path
from benchmarks.common import FIXED_AIRL_KWARGS
from benchmarks.imitation import ENVS
from benchmarks.phases import Phase, train_phase


class Rounds(BaseCallback):
    def __init__(self, path: Path) -> None:
        super().__init__()
        self.path, self.rows = path, []

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        v = self.model.logger.name_to_value
        self.rows.append((self.num_timesteps, v["airl/expert_neg_log_pi"], v["airl/policy_neg_log_pi"]))
        with self.path.open("w", newline="") as f:
            csv.writer(f).writerows([("steps", "expert_nll", "policy_nll"), *self.rows])


seed, work = int(sys.argv[1]), Path(sys.argv[2])
penalty = float(sys.argv[3]) if len(sys.argv) > 3 else 0.0
state_only = not (len(sys.argv) > 4 and sys.argv[4] == "state-action")
work.mkdir(parents=True, exist_ok=True)
env_id = os.environ.get("LOCK_ENV", "Swimmer-v5")
c = ENVS[env_id]
airl = {
    "demonstrations": str(demos_path(demos_key(env_id, False))),
    "seed": seed, "state_only": state_only, "policy_reward": "g", "g_hidden": (32, 32),
    "entropy_weight": c.entropy_weight, "disc_grad_penalty": penalty, **FIXED_AIRL_KWARGS,
}
phase = Phase(env_id, 500_000, c.n_envs, c.trpo, normalize=c.normalize, airl=airl,
              progress=False, callbacks=[Rounds(work / "rounds.csv")])
set_random_seed(seed)  # as benchmarks.grid does before each run
torch.set_num_threads(1)  # as the benchmarks do
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always", LogPiLockWarning)
    train_phase(work / "train", phase, seed)
told = [str(w.message) for w in caught if issubclass(w.category, LogPiLockWarning)]
(work / "warnings.txt").write_text("\n".join(told) + "\n")
print(seed, "lock warnings:", told)
