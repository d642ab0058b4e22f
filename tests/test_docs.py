"""The docs' table of AIRLCallback arguments matches the code, so it cannot go stale again."""

from __future__ import annotations

import ast
import inspect
import re
from pathlib import Path

import pytest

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


README = API.parents[1] / "README.md"


def readme_quickstart() -> str:
    """The README's first python block: the quickstart, as a user would paste it."""
    match = re.search(r"```python\n(.*?)```", README.read_text(), re.S)
    assert match, "README.md has no ```python block"
    return match.group(1)


def test_the_readme_quickstart_runs_as_printed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    code = readme_quickstart()
    budgets = re.findall(r"\.learn\((\d[\d_]*)", code)
    assert budgets, "the quickstart trains nothing"
    short = re.sub(r"\.learn\(\d[\d_]*", ".learn(2_048", code)  # the same code, tiny budgets
    monkeypatch.chdir(tmp_path)  # it writes reward.airl where it runs
    exec(compile(short, "README.md quickstart", "exec"), {"__name__": "__main__"})
    assert (tmp_path / "reward.airl").is_file()
    assert "true return" in capsys.readouterr().out
