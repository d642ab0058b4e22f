"""The single-file examples run end to end (in short form) and say what they learned."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.slow
def test_cartpole_example_runs_and_reports_the_absorbing_tail(tmp_path: Path) -> None:
    out = subprocess.run(
        [sys.executable, str(EXAMPLES / "cartpole_ppo.py"), "--quick", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
        check=True,
    ).stdout
    assert (tmp_path / "reward.airl").is_file()
    # a quick PPO falls often and the expert never does: the tail of a fall is negative
    tail = float(re.search(r"= (-?[\d.]+)\n", out).group(1))  # type: ignore[union-attr]
    assert tail < 0
    returns = [float(x) for x in re.findall(r"([\d.]+) of 500", out)]
    assert len(returns) == 2 and all(0 < r <= 500 for r in returns)
