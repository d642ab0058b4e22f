"""The docs' table of AIRLCallback arguments matches the code, so it cannot go stale again."""

from __future__ import annotations

import ast
import inspect
import re
from pathlib import Path

from airl_wrappers import AIRLCallback

API = Path(__file__).resolve().parents[1] / "docs" / "api.md"


def test_api_table_lists_every_callback_argument_with_its_default() -> None:
    text = API.read_text()
    section = text[text.index("| argument | default | meaning |") :].split("\n\n")[0]
    rows = dict(re.findall(r"^\| `(\w+)` \| ([^|]+) \|", section, flags=re.MULTILINE))
    params = inspect.signature(AIRLCallback.__init__).parameters
    documented = set(params) - {"self", "verbose"}
    assert set(rows) == documented
    for name, cell in rows.items():
        default = params[name].default
        if cell.strip().startswith("`"):
            assert ast.literal_eval(cell.strip().strip("`")) == default, name
        else:  # "—" (required) or prose such as "the algorithm's" (None: filled in later)
            assert default in (inspect.Parameter.empty, None), name
