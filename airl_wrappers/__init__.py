"""AIRL (Fu, Luo & Levine, ICLR 2018) for Stable-Baselines3 and Gymnasium.

Learn a reward with `AIRLCallback`, save it, and train on it with
`LearnedRewardWrapper`.
"""

from airl_wrappers.callback import AIRLCallback
from airl_wrappers.callback_state import snapshot_path
from airl_wrappers.collection import collect_demonstrations
from airl_wrappers.demonstrations import Demonstrations, Episode, Transitions
from airl_wrappers.errors import (
    AIRLError,
    DemonstrationsError,
    LogPiLockWarning,
    NonFiniteError,
    RewardFileError,
    SpaceMismatchError,
    UnsupportedAlgorithmError,
    VariableHorizonWarning,
)
from airl_wrappers.formats import load_demonstrations, resolve_time_limits
from airl_wrappers.metrics import epic_distance, pearson
from airl_wrappers.reward_average import average_rewards
from airl_wrappers.reward_file import LearnedReward, load_reward
from airl_wrappers.reward_net import RewardNet, RewardNetConfig
from airl_wrappers.vec_wrapper import LearnedRewardVecEnvWrapper
from airl_wrappers.wrappers import LearnedRewardWrapper

__version__ = "0.1.0"

__all__ = [
    "AIRLCallback",
    "AIRLError",
    "Demonstrations",
    "DemonstrationsError",
    "Episode",
    "LearnedReward",
    "LearnedRewardVecEnvWrapper",
    "LearnedRewardWrapper",
    "LogPiLockWarning",
    "NonFiniteError",
    "RewardFileError",
    "RewardNet",
    "RewardNetConfig",
    "SpaceMismatchError",
    "Transitions",
    "UnsupportedAlgorithmError",
    "VariableHorizonWarning",
    "__version__",
    "average_rewards",
    "collect_demonstrations",
    "epic_distance",
    "load_demonstrations",
    "load_reward",
    "snapshot_path",
    "pearson",
    "resolve_time_limits",
]
