"""benchmarks.aggregate: the IQM and its stratified bootstrap, against numbers worked by hand."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from benchmarks import aggregate


def test_iqm_cuts_a_quarter_from_each_end_rounded_down() -> None:
    assert aggregate.iqm(np.array([8, 1, 7, 2, 6, 3, 5, 4])) == 4.5  # mean of 3, 4, 5, 6
    assert aggregate.iqm(np.array([1.0, 2.0, 9.0])) == 4.0  # under 4 runs: the plain mean
    # 5 runs: int(1.25) = 1 cut from each end, so an outlier moves nothing
    assert aggregate.iqm(np.array([0.0, 1.0, 2.0, 3.0, 100.0])) == 2.0


def test_stratified_bootstrap_keeps_each_env_and_brackets_the_estimate() -> None:
    # one seed per env: every resampling is the same runs, so the interval is a point
    assert aggregate.stratified_interval([np.array([0.2]), np.array([0.8])]) == (0.5, 0.5)
    # an env whose seeds agree adds no width; the interval contains the point estimate
    runs = [np.array([0.0, 1.0, 0.5, 0.25]), np.array([0.6, 0.6, 0.6, 0.6])]
    low, high = aggregate.stratified_interval(runs, reps=500)
    point = aggregate.iqm(np.concatenate(runs))
    assert 0.0 <= low < point < high <= 1.0


def summary(top: str, **methods: list[float]) -> dict[str, object]:
    rows: dict[str, object] = {top: {"mean": 10.0, "per_seed": []}}
    rows["random"] = {"mean": 0.0, "per_seed": []}
    return rows | {m: {"mean": float(np.mean(s)), "per_seed": s} for m, s in methods.items()}


def test_runs_are_normalised_by_the_expert_or_the_oracle(tmp_path: Path) -> None:
    runs = aggregate.normalised_runs(summary("expert", gail=[5.0, 10.0]), "x")  # type: ignore[arg-type]
    np.testing.assert_allclose(runs["gail"], [0.5, 1.0])
    assert set(aggregate.normalised_runs(summary("oracle", a=[2.0]), "x")) == {"a"}  # type: ignore[arg-type]
    with pytest.raises(SystemExit, match="bad.json: not a grid summary"):
        aggregate.normalised_runs({"gail": {"mean": 1.0, "per_seed": [1.0]}}, "bad.json")


def test_main_aggregates_each_method_over_the_files_that_have_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "a.json").write_text(json.dumps(summary("expert", m=[0.0, 10.0], n=[5.0])))
    (tmp_path / "b.json").write_text(json.dumps(summary("expert", m=[5.0, 5.0])))
    (tmp_path / "a_settings.json").write_text("{}")  # what a shell glob also matches
    paths = sorted(str(p) for p in tmp_path.glob("*.json"))
    assert aggregate.main([*paths, "--out", str(tmp_path / "agg" / "out")]) == 0
    result = json.loads((tmp_path / "agg" / "out.json").read_text())
    assert result["m"]["runs"] == 4 and result["m"]["envs"] == ["a", "b"]
    assert result["m"]["iqm"] == pytest.approx(0.5) and result["n"]["envs"] == ["a"]
    assert (tmp_path / "agg" / "out.png").stat().st_size > 0
    assert "| m | 0.50 |" in capsys.readouterr().out
