"""The experts that ``benchmarks.train_experts`` trains: per env, the algorithm, its budget and
settings, and how its demonstrations are recorded. The benchmarks that re-run an expert's
learner (``terminating``, ``absorbing_probe``) read the same table."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from torch import nn


@dataclass
class ExpertConfig:
    algo: str
    steps: int
    n_envs: int
    hyperparams: dict[str, Any] = field(default_factory=dict)
    n_episodes: int = 50
    normalize: bool = False  # VecNormalize observations (and rewards) while training
    # −α·log π added to the env's reward (benchmarks.entropy_bonus); rewards then stay
    # unnormalised so that α is on the env's own scale, as in the authors' experts.
    entropy_weight: float = 0.0
    # Store observations in float32: the authors' ant's 111 numbers a step in float64 would
    # take the shipped demonstrations past their 30 MB budget.
    float32_obs: bool = False


# rl-zoo3's tuned PPO settings for MuJoCo locomotion (HalfCheetah), reused for the ants.
MUJOCO_PPO: dict[str, Any] = {
    "batch_size": 64,
    "n_steps": 512,
    "gamma": 0.98,
    "learning_rate": 2.0633e-05,
    "ent_coef": 0.000401762,
    "clip_range": 0.1,
    "n_epochs": 20,
    "gae_lambda": 0.92,
    "max_grad_norm": 0.8,
    "vf_coef": 0.58096,
    "policy_kwargs": {
        "log_std_init": -2,
        "ortho_init": False,
        "activation_fn": nn.ReLU,
        "net_arch": {"pi": [256, 256], "vf": [256, 256]},
    },
}

# rl-zoo3's tuned TRPO for Hopper (and its other MuJoCo walkers), with 2 envs.
ZOO_TRPO_LOCOMOTION: dict[str, Any] = {
    "n_steps": 1024,
    "batch_size": 128,
    "gamma": 0.99,
    "gae_lambda": 0.95,
}


def swimmer_expert() -> ExpertConfig:
    """Swimmer-v5's expert recipe, a fresh copy per key (``train_experts`` edits its config).
    Swimmer needs a discount close to 1 (rl-zoo3 uses 0.9999). Its reward per step is about a
    tenth of the ants', so the entropy weight is too."""
    return ExpertConfig(
        "trpo", 500_000, 2, {"gamma": 0.9999, "n_steps": 1024}, 100, entropy_weight=0.01
    )


EXPERTS: dict[str, ExpertConfig] = {
    # rl-zoo3's SAC settings: near-optimal swing-ups from every start in 20k steps.
    "Pendulum-v1": ExpertConfig("sac", 20_000, 1, {"learning_rate": 1e-3}),
    # Table 2's MuJoCo experts (issue 14): entropy-regularised TRPO with sampled actions, as
    # the authors' were, at about the paper's expert returns. 100 episodes of 1,000 steps do
    # not fit the shipped-size budget, so these ship the actor (--ship-expert). The earlier
    # deterministic PPO sets (HalfCheetah 6702, Ant-v5 2182) are in git history before
    # session 17.
    # HalfCheetah's training return (sampled actions) passed the paper's 1811 at about 300k
    # steps and kept rising (2544 at 400k), so its budget is set there.
    "HalfCheetah-v5": ExpertConfig(
        "trpo", 300_000, 2, ZOO_TRPO_LOCOMOTION, 100, normalize=True, entropy_weight=0.1
    ),
    # The harder row's expert (issue 14's second scale): the same seed and settings trained to
    # 1M steps, past the paper's level (the longer run's training return was 2544 at 400k).
    "HalfCheetah-v5:strong": ExpertConfig(
        "trpo", 1_000_000, 2, ZOO_TRPO_LOCOMOTION, 100, normalize=True, entropy_weight=0.1
    ),
    # Ant-v5's run was meant for 3M steps; its training return passed the paper's 1538 between
    # its 900k and 1.2M checkpoints (1314 over 1.0-1.2M, 1856 after), and it was stopped at 1.2M.
    "Ant-v5": ExpertConfig(
        "trpo", 1_200_000, 2, ZOO_TRPO_LOCOMOTION, 100, normalize=True, entropy_weight=0.1
    ),
    # The ant the shipped ant demonstrations came from (then called airl_wrappers/Ant-v0).
    "airl_wrappers/AntGymnasium-v0": ExpertConfig(
        "ppo", 600_000, 1, MUJOCO_PPO, 25, normalize=True
    ),
    # The authors' ant (gear 30, 111 observations). Their experts were TRPO with entropy
    # weight 0.1, 1500 iterations of 20000 steps (inverse_rl's scripts/ant_data_collect.py);
    # here rl-zoo3's TRPO for Hopper/Ant with the same entropy weight, at a tenth of the steps:
    # its training returns levelled off at about 950-1000 from 2.5M steps on, so the run meant
    # for 5M (checkpoints every 500k) was stopped at its 3M checkpoint.
    "airl_wrappers/Ant-v0": ExpertConfig(
        "trpo",
        3_000_000,
        2,
        ZOO_TRPO_LOCOMOTION,
        n_episodes=100,
        normalize=True,
        entropy_weight=0.1,
        float32_obs=True,
    ),
    "Swimmer-v5": swimmer_expert(),
    # The held-out swimmer bodies get Swimmer-v5's recipe, so that their sets are of its kind.
    "airl_wrappers/ValidationSwimmer-v0": swimmer_expert(),
    "airl_wrappers/ValidationSwimmerShort-v0": swimmer_expert(),
    "airl_wrappers/PointMazeTrain-v0": ExpertConfig("trpo", 300_000, 4, {"n_steps": 512}),
    # Extra sets of sampled actions (issue 14) beside the deterministic ones the package
    # defaults were chosen on. SAC is entropy-regularised by construction; the maze's
    # reward per step is about a fiftieth of the ant's, so it gets a tenth of its weight.
    "Pendulum-v1:sampled": ExpertConfig("sac", 20_000, 1, {"learning_rate": 1e-3}, 100),
    "airl_wrappers/PointMazeTrain-v0:sampled": ExpertConfig(
        "trpo", 300_000, 4, {"n_steps": 512}, 100, entropy_weight=0.01
    ),
    # Envs that terminate, for absorbing states (issue 13). rl-zoo3's tuned PPO for CartPole.
    "CartPole-v1": ExpertConfig(
        "ppo",
        100_000,
        8,
        {
            "n_steps": 32,
            "batch_size": 256,
            "gae_lambda": 0.8,
            "gamma": 0.98,
            "n_epochs": 20,
            "learning_rate": 1e-3,
        },
    ),
    # Acrobot terminates when the tip swings up: the expert ends early, the random policy not.
    "Acrobot-v1": ExpertConfig(
        "ppo",
        300_000,
        16,
        {"n_steps": 256, "gae_lambda": 0.94, "gamma": 0.99, "n_epochs": 4},
        normalize=True,
    ),
    # rl-zoo3's TRPO for Hopper; it falls (terminates) when unhealthy.
    "Hopper-v5": ExpertConfig(
        "trpo",
        1_000_000,
        2,
        ZOO_TRPO_LOCOMOTION,
        n_episodes=50,
        normalize=True,
    ),
}
