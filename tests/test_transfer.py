"""benchmarks.transfer's GAIL budget, shaped re-optimisation and shared scale: flags that let a
row of its own run beside a finished grid without rerunning that grid's oracle and random."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from benchmarks import transfer
from benchmarks.entropy_bonus import EntropyBonus
from tests.conftest import StopPhase, capture_phases


def test_gail_steps_set_only_gails_phase_and_enter_the_settings_only_when_given(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    phases = capture_phases(monkeypatch, transfer)
    argv = ["--task", "ant", "--steps", "40000"]
    args = transfer.build_parser().parse_args([*argv, "--gail-steps", "2000000"])
    task, settings = transfer.settings_of(args)
    _, plain = transfer.settings_of(transfer.build_parser().parse_args(argv))
    assert settings == plain | {"gail_steps": 2_000_000}  # without it, the old grids' hash
    methods = transfer.make_methods(task, tmp_path, args)
    for method in ("gail", "airl_state_only"):
        with pytest.raises(StopPhase):
            methods[method](0)
    assert [p.steps for p in phases] == [2_000_000, 40_000]
    assert phases[0].airl is not None and phases[0].airl["discriminator"] == "gail"


def test_reopt_shaped_pays_f_in_the_re_optimisation_only_and_enters_settings_when_given(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # stop at the re-optimisation, after an AIRL phase let pass and scored as 0
    phases = capture_phases(monkeypatch, transfer, stop=lambda phase: phase.airl is None)
    monkeypatch.setattr(transfer, "true_return", lambda *args: (0.0, 0.0))
    for extra in ([], ["--reopt-shaped"]):
        args = transfer.build_parser().parse_args(["--task", "pointmaze", *extra])
        task, settings = transfer.settings_of(args)
        assert settings.get("reopt_shaped", False) is bool(extra)  # absent: old grids' hash
        with pytest.raises(StopPhase):
            transfer.make_methods(task, tmp_path, args)["airl_state_only"](0)
    flags = [(p.airl is not None, p.reward is not None, p.shaped) for p in phases]
    assert flags == [
        (True, False, False),
        (False, True, False),
        (True, False, False),
        (False, True, True),
    ]


def test_reopt_entropy_weight_adds_the_bonus_to_the_re_optimisation_only(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    phases = capture_phases(monkeypatch, transfer, stop=lambda phase: phase.airl is None)
    monkeypatch.setattr(transfer, "true_return", lambda *args: (0.0, 0.0))
    for extra in ([], ["--reopt-entropy-weight", "0.1"]):
        args = transfer.build_parser().parse_args(["--task", "pointmaze", *extra])
        task, settings = transfer.settings_of(args)
        assert settings.get("reopt_entropy_weight") == (0.1 if extra else None)  # old hash kept
        with pytest.raises(StopPhase):
            transfer.make_methods(task, tmp_path, args)["airl_state_only"](0)
    assert [len(p.callbacks) for p in phases] == [0, 0, 0, 1]  # AIRL, reopt, AIRL, reopt
    (bonus,) = phases[3].callbacks
    assert isinstance(bonus, EntropyBonus) and bonus.alpha == 0.1


def test_the_oracle_and_random_read_none_of_the_settings_scale_from_may_differ_in(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    phases = capture_phases(monkeypatch, transfer)
    seen = []
    monkeypatch.setattr(transfer, "true_return", lambda policy, *args: seen.append(args) or (0, 0))
    plain = ["--task", "ant"]
    changed = [*plain, "--steps", "1000", "--gail-steps", "2000", "--reopt-shaped"]
    changed += ["--reopt-entropy-weight", "0.1"]
    changed += ["--policy-reward", "f", "--entropy-weight", "0.5", "--g-hidden", "8"]
    changed += ["--disc-grad-penalty", "0.01", "--obs-scaling", "none", "--sampled-demos"]
    settings = []
    for argv in (plain, changed):
        args = transfer.build_parser().parse_args(argv)
        task, grid_settings = transfer.settings_of(args)
        settings.append(grid_settings)
        methods = transfer.make_methods(task, tmp_path / str(len(settings)), args)
        with pytest.raises(StopPhase):
            methods["oracle"](0)
        methods["random"](0)
    differ = {k for k in {*settings[0], *settings[1]} if settings[0].get(k) != settings[1].get(k)}
    assert {"disc_grad_penalty", "entropy_weight", "demos"} <= differ <= transfer.SCALE_UNREAD
    assert phases[0] == phases[1] and phases[0].airl is None and phases[0].reward is None
    assert seen[0] == seen[1]  # random's scoring too


@pytest.mark.slow
def test_scale_from_takes_the_oracle_and_random_and_refuses_a_grid_they_would_differ_in(
    tmp_path: Path, capsys: Any
) -> None:
    common = ["--task", "pointmaze", "--seeds", "1", "--eval-episodes", "2", "--no-progress"]
    common += ["--steps", "2048", "--transfer-steps", "2048"]
    first = tmp_path / "first"
    argv = [*common, "--methods", "oracle", "--out", str(first), "--workdir", str(tmp_path / "w1")]
    assert transfer.main(argv) == 0
    scale = json.loads((first / "transfer_pointmaze.json").read_text())

    second = tmp_path / "second"
    airl_budget = [*common[:-4], "--steps", "1024", *common[-2:]]  # the oracle never reads it
    argv = [*airl_budget, "--methods", "gail", "--gail-steps", "4096", "--out", str(second)]
    argv += ["--reopt-shaped"]  # nor that one
    argv += ["--workdir", str(tmp_path / "w2"), "--scale-from", str(first / "transfer_pointmaze")]
    capsys.readouterr()
    assert transfer.main(argv) == 0
    log = capsys.readouterr()
    assert "skipping oracle/seed0: finished" in log.out + log.err  # taken, not rerun
    summary = json.loads((second / "transfer_pointmaze.json").read_text())
    for method in ("oracle", "random"):
        assert summary[method]["per_seed"] == scale[method]["per_seed"]
    assert summary["gail"]["steps"] == 4096
    low, high = scale["random"]["mean"], scale["oracle"]["mean"]
    expected = (summary["gail"]["mean"] - low) / (high - low)
    assert summary["gail"]["normalized"] == pytest.approx(expected)
    runs = json.loads((second / "transfer_pointmaze_settings.json").read_text())["runs"]
    assert runs["oracle/seed0"]["adopted_from"] == str(first / "transfer_pointmaze")
    assert "oracle,0,rl," in (second / "transfer_pointmaze_curves.csv").read_text()

    other = [*common[:-1], "4096", "--methods", "gail", "--workdir", str(tmp_path / "w3")]
    with pytest.raises(SystemExit, match="transfer_steps"):  # the oracle reads that one
        transfer.main([*other, "--scale-from", str(first / "transfer_pointmaze")])
