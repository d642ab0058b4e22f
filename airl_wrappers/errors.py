"""Exceptions raised for bad input, and warnings. Each message names the problem and the fix."""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from typing import TypeVar

Choice = TypeVar("Choice", bound=str)


class AIRLError(Exception):
    """Base class of every error this package raises on purpose."""


class SpaceMismatchError(AIRLError, ValueError):
    """An environment's spaces differ from the ones a reward or demonstrations expect."""


class DemonstrationsError(AIRLError, ValueError):
    """Demonstrations are empty, malformed or contain non-finite values."""


class RewardFileError(AIRLError, ValueError):
    """A reward file is missing, truncated, tampered with or of an unsupported version."""


class NonFiniteError(AIRLError, FloatingPointError):
    """A reward model, its file or a training step produced NaN or infinity."""


def one_of(name: str, value: Choice, choices: Sequence[str]) -> Choice:
    """``value``, or a ValueError naming the option and its choices."""
    if value not in choices:
        spelled = " or ".join(f'"{c}"' for c in choices)
        raise ValueError(f"{name} must be {spelled}, got {value!r}")
    return value


def require_number(
    name: str, value: float, low: float, *, above: bool = False, why: str = ""
) -> float:
    """``float(value)`` if it is finite and at least ``low`` (above it with ``above``), else a
    ValueError naming the option, the bound and ``why`` the bound is there."""
    number = float(value)
    if not (math.isfinite(number) and (number > low if above else number >= low)):
        bound = f"> {low:g}" if above else f"≥ {low:g}"
        reason = f": {why}" if why else ""
        raise ValueError(f"{name} must be a finite number {bound}, got {value}{reason}")
    return number


def require_count(name: str, value: object, low: int = 1, why: str = "") -> int:
    """``value`` if it is a whole number (an int, not a bool) ≥ ``low``, else a ValueError
    naming the option, the bound and ``why``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < low:
        reason = f"; {why}" if why else ""
        raise ValueError(f"{name} must be a whole number ≥ {low}, got {value!r}{reason}")
    return int(value)


def require_finite(values: object, what: str, fix: str) -> None:
    """Raise `NonFiniteError` naming ``what`` if ``values`` hold NaN or infinity."""
    import numpy as np

    array = np.asarray(values, dtype=np.float64)
    if not np.all(np.isfinite(array)):
        bad = int(np.size(array) - np.isfinite(array).sum())
        raise NonFiniteError(f"{what}: {bad} of {np.size(array)} values are NaN or infinite. {fix}")


class UnsupportedAlgorithmError(AIRLError, TypeError):
    """The SB3 algorithm cannot be used with the AIRL callback."""


class VariableHorizonWarning(UserWarning):
    """Episodes end early, so the learned reward's constant offset acts as a survival bonus."""


class LogPiLockWarning(UserWarning):
    """The discriminator tells expert from policy through −log π alone, so f stops learning."""


def log_pi_lock_message(round_: str, expert: float, policy: float, rounds: int) -> str:
    """What `LogPiLockWarning` says: the two classes' −log π, what it does to f, the fix."""
    return (
        f"{round_}: for {rounds} rounds the expert's actions have been far less likely under "
        f"the policy than its own (−log π {expert:.0f} against {policy:.0f} nats), so the "
        "discriminator tells them apart through −log π alone, its loss saturates and f (the "
        "reward) stops learning where it points. Pass disc_log_pi_floor=-5 (nats per action "
        "dimension) so f must carry the separation; on Swimmer-v5 a run stalled this way swam "
        "again only with disc_grad_penalty=0 as well (docs/faq.md)."
    )


HORIZON_MESSAGE = (
    "episodes end by true termination, so their lengths vary: the learned reward's constant "
    "offset then means 'live longer' (if positive) or 'die sooner' (if negative), which the "
    "discriminator does not control. Keep AIRLCallback's absorbing=True (the default), which "
    "learns what ending is worth, or use a fixed-horizon environment (no early termination)."
)
