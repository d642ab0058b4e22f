"""The train/test env pairs of ``benchmarks.transfer`` (Table 1) and their defaults."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from benchmarks.common import MUJOCO_TRPO, POLICY_KWARGS


@dataclass
class Task:
    """Train/test env pair and its defaults (App. D where the paper gives them)."""

    train_id: str
    test_id: str
    steps: int  # AIRL / GAIL budget on the training env
    transfer_steps: int  # re-optimisation and oracle budget on the test env
    n_envs: int
    trpo: dict[str, Any]
    entropy_weight: float  # App. D: 1.0 point mass, 0.1 ant
    normalize: bool  # VecNormalize observations for the policies
    policy_reward: str = "f"  # Alg. 1's f − α log π; see --policy-reward
    g_hidden: tuple[int, ...] = ()  # App. D: linear g


TASKS: dict[str, Task] = {
    # 4 × 512 steps per update and 300k steps: what trained the shipped maze expert
    # (benchmarks/train_experts.py) to −4.1. 1.8M steps a seed: about 2 h for 5 seeds on
    # 2 cores shared with other training (~1400 steps/s).
    "pointmaze": Task(
        "airl_wrappers/PointMazeTrain-v0",
        "airl_wrappers/PointMazeTest-v0",
        steps=300_000,
        transfer_steps=300_000,
        n_envs=4,
        trpo={"n_steps": 512, "gamma": 0.99, "policy_kwargs": POLICY_KWARGS},
        entropy_weight=1.0,
        normalize=False,
        # The maze observes (x, y) only: a linear g is a tilted plane with no maximum at the goal
        # (docs/results.md shows the one it learns), so g gets the 32x32 MLP that h has.
        g_hidden=(32, 32),
    ),
    # App. D's TRPO batch of 10000 steps; 1M steps per phase is 100 updates. 6M steps a seed:
    # about 8 h for 5 seeds at ~1000 steps/s (--steps/--transfer-steps shorten it).
    "ant": Task(
        "airl_wrappers/Ant-v0",
        "airl_wrappers/DisabledAnt-v0",
        steps=1_000_000,
        transfer_steps=1_000_000,
        n_envs=1,
        trpo=MUJOCO_TRPO,
        entropy_weight=0.1,
        normalize=True,
    ),
}
# The maze with the validation barrier as the test env: settings are chosen on this one, so
# that the test maze scores only the final choice (never tune on the test environment).
TASKS["pointmaze-validation"] = replace(
    TASKS["pointmaze"], test_id="airl_wrappers/PointMazeValidation-v0"
)
# The same for the ant: a third body (one +y leg crippled, docs/envs.md) for choosing settings,
# such as the reward snapshot to transfer, without the disabled ant's score.
TASKS["ant-validation"] = replace(TASKS["ant"], test_id="airl_wrappers/ValidationAnt-v0")
# A harder third body (both -x legs crippled): the round-4 reward re-optimises to 1.21 of the
# oracle on the one-leg ant above, so that ant tells little apart near the top (session 32).
TASKS["ant-validation-rear"] = replace(TASKS["ant"], test_id="airl_wrappers/ValidationAntRear-v0")
# The ant pair that "ant" ran on before it became the authors' ant (docs/envs.md): the shipped
# demonstrations and docs/results.md's disabled-ant rows (transfer_ant.*) are of this pair.
TASKS["ant-gymnasium"] = replace(
    TASKS["ant"],
    train_id="airl_wrappers/AntGymnasium-v0",
    test_id="airl_wrappers/DisabledAntGymnasium-v0",
)
