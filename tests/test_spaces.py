"""Tests for space matching: what counts as the same space for a reward or demonstrations."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from gymnasium import spaces

from airl_wrappers.errors import SpaceMismatchError
from airl_wrappers.spaces import (
    action_factors,
    check_spaces_match,
    space_from_dict,
    space_to_dict,
    spaces_differ,
)

BOX = spaces.Box(-1.0, 1.0, (2,), np.float32)


def test_float_precision_does_not_matter_but_shape_bounds_and_kind_do() -> None:
    # The reward model reads float32 whatever the env's dtype: a deliberate non-difference.
    assert spaces_differ(BOX, spaces.Box(-1.0, 1.0, (2,), np.float64)) is None
    assert spaces_differ(BOX, spaces.Box(-1.0, 1.0, (3,))) == "shape (3,) instead of (2,)"
    assert "bounds" in str(spaces_differ(BOX, spaces.Box(-2.0, 1.0, (2,))))
    assert spaces_differ(BOX, spaces.Discrete(2)) == "Discrete instead of Box"
    assert spaces_differ(spaces.Discrete(3), spaces.Discrete(3, start=1)) is not None


def test_mismatch_error_names_the_space_and_the_fix() -> None:
    with pytest.raises(SpaceMismatchError, match=r"demos: the action space differs: .* Retry"):
        check_spaces_match("demos", (BOX, BOX), (BOX, spaces.Box(0.0, 1.0, (2,))), "Retry.")


@pytest.mark.parametrize(
    "space", [BOX, spaces.Box(-np.inf, np.inf, (2, 3), np.float64), spaces.Discrete(4, start=-1)]
)
def test_space_round_trips_through_its_json_form(space: spaces.Space) -> None:  # type: ignore[type-arg]
    again = space_from_dict(space_to_dict(space))
    assert again == space and spaces_differ(space, again) is None


@pytest.mark.parametrize(
    ("space", "factors"),
    [(spaces.Discrete(4), 1), (spaces.Box(-1, 1, (2,)), 2), (spaces.Box(-1, 1, (2, 3)), 6)],
)
def test_log_pi_sums_over_one_factor_per_box_entry_and_one_for_discrete(
    space: spaces.Space[Any], factors: int
) -> None:
    assert action_factors(space) == factors
