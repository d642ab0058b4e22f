"""benchmarks.regrid: a lost work directory is rebuilt from the published outputs."""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from benchmarks.grid import Grid, report, summarize
from benchmarks.phases import CURVE_HEADER
from benchmarks.regrid import adopt, regrid, save_partial


def recording_run(
    workdir: Path, ran: list[int], points: list[tuple[int, float, int]]
) -> Callable[[int], dict[str, Any]]:
    """A grid method "a" that notes each seed it runs and writes a train curve of ``points``
    (steps, return − seed, episodes); its record's return is the seed."""

    def run(seed: int) -> dict[str, Any]:
        ran.append(seed)
        curve = workdir / "a" / f"seed{seed}" / "train" / "curve.csv"
        curve.parent.mkdir(parents=True, exist_ok=True)
        curve.write_text(CURVE_HEADER + "".join(f"{t},{seed + r},{n}\n" for t, r, n in points))
        return {"return": float(seed), "steps": points[-1][0]}

    return run


def test_regrid_restores_finished_runs_and_curves_so_nothing_reruns(tmp_path: Path) -> None:
    workdir, out = tmp_path / "work", tmp_path / "out"
    ran: list[int] = []
    run = recording_run(workdir, ran, [(10, 0.5, 3), (20, 1.25, 4)])

    grid = Grid(workdir, "g", {"x": 1})
    records = grid.run({"a": run}, 2)
    assert records is not None
    report(grid, summarize(records, 0.0, 1.0), out, "cmd", [("t", [("a", "train")], {})], 2)
    curves = {p: p.read_text() for p in workdir.glob("a/*/train/curve.csv")}
    shutil.rmtree(workdir)

    regrid(out / "g", [("a/seed2", 9.5, "by hand, from the notes")], workdir)
    again = Grid(workdir, "g", {"x": 1})
    records = again.run({"a": run}, 3)
    assert ran == [0, 1]  # seeds 0-1 restored, seed 2 added: nothing reruns
    assert records is not None and [r["return"] for r in records["a"]] == [0.0, 1.0, 9.5]
    assert records["a"][2]["restored_from"] == "by hand, from the notes"
    assert records["a"][2]["steps"] == 20 and records["a"][2]["code"] == "unrecorded"
    # Restored runs keep the package defaults they took; one added by hand has none.
    assert records["a"][0]["defaults"] == again.defaults and "defaults" not in records["a"][2]
    assert {p: p.read_text() for p in workdir.glob("a/*/train/curve.csv")} == curves
    # A work directory with results is never overwritten, and a run is never added twice.
    with pytest.raises(SystemExit, match="already holds results"):
        regrid(out / "g", [], workdir)
    shutil.rmtree(workdir)
    with pytest.raises(SystemExit, match="already in"):
        regrid(out / "g", [("a/seed1", 1.0, "dup")], workdir)
    with pytest.raises(SystemExit, match="not found"):
        regrid(out / "nothing", [], workdir)
    assert json.loads((out / "g_settings.json").read_text())["settings"] == {"x": 1}


def test_a_part_done_grid_saved_with_save_partial_is_rebuilt_and_only_the_rest_reruns(
    tmp_path: Path,
) -> None:
    workdir, prefix = tmp_path / "work", tmp_path / "out" / "g_partial"
    ran: list[int] = []
    run = recording_run(workdir, ran, [(10, 0.5, 3)])

    assert Grid(workdir, "g", {"x": 1}).run({"a": run}, 1) is not None  # seed 0 of 2 done
    unfinished = workdir / "a" / "seed1" / "train" / "curve.csv"  # a run cut off mid-way
    unfinished.parent.mkdir(parents=True)
    unfinished.write_text(CURVE_HEADER + "10,7.0,3\n")
    save_partial(workdir, prefix, "the grid's command")
    info = json.loads((tmp_path / "out" / "g_partial_settings.json").read_text())
    assert list(info["runs"]) == ["a/seed0"] and info["command"] == "the grid's command"
    curves = (tmp_path / "out" / "g_partial_curves.csv").read_text()
    assert "a,0,train,10,0.5,3" in curves and "7.0" not in curves
    shutil.rmtree(workdir)

    regrid(prefix, [], workdir)
    records = Grid(workdir, "g", {"x": 1}).run({"a": run}, 2)
    assert ran == [0, 1]  # seed 0 restored; only seed 1 ran again
    assert records is not None and [r["return"] for r in records["a"]] == [0.0, 1.0]
    assert (workdir / "a" / "seed0" / "train" / "curve.csv").read_text().endswith("10,0.5,3\n")
    with pytest.raises(SystemExit, match="no finished runs"):
        save_partial(tmp_path / "empty", prefix, "")
    (tmp_path / "out" / "g_partial.json").write_text("{}")  # a whole grid's summary
    with pytest.raises(SystemExit, match="published whole"):
        save_partial(workdir, prefix, "")


def test_adopt_takes_another_grids_finished_runs_only_where_the_settings_they_read_agree(
    tmp_path: Path,
) -> None:
    out, ran = tmp_path / "out", list[int]()
    first = Grid(tmp_path / "one", "g", {"x": 1})
    records = first.run({"a": recording_run(first.workdir, ran, [(10, 0.5, 3)])}, 2)
    assert records is not None
    report(first, summarize(records, 0.0, 1.0), out, "cmd", [("t", [("a", "train")], {})], 2)

    # "y" is a setting method "a" never reads: its runs are taken, not rerun.
    second = Grid(tmp_path / "two", "g", {"x": 1, "y": 2})
    adopt(second, out / "g", ["a/seed0", "a/seed1"], unread={"y"})
    again: list[int] = []
    records = second.run({"a": recording_run(second.workdir, again, [(10, 0.5, 3)])}, 2)
    assert again == [] and records is not None
    assert [r["return"] for r in records["a"]] == [0.0, 1.0]
    assert records["a"][1]["adopted_from"] == str(out / "g")
    assert (second.workdir / "a/seed1/train/curve.csv").read_text().endswith("10,1.5,3\n")
    # A run the grid has finished itself is kept, and its curve is not overwritten.
    own = Grid(tmp_path / "own", "g", {"x": 1, "y": 2})
    (own.workdir / "a/seed0/train").mkdir(parents=True)
    (own.workdir / "a/seed0/train/curve.csv").write_text(CURVE_HEADER + "10,7.0,3\n")
    own.record("a/seed0", {"return": 7.0, "steps": 10})
    adopt(own, out / "g", ["a/seed0", "a/seed1"], unread={"y"})
    assert [own.results[f"a/seed{k}"]["return"] for k in (0, 1)] == [7.0, 1.0]
    assert (own.workdir / "a/seed0/train/curve.csv").read_text().endswith("10,7.0,3\n")

    with pytest.raises(SystemExit, match=r"differ from this grid's in \['y'\]"):
        adopt(Grid(tmp_path / "three", "g", {"x": 1, "y": 2}), out / "g", ["a/seed0"], unread=[])
    with pytest.raises(SystemExit, match=r"differ from this grid's in \['x'\]"):
        adopt(Grid(tmp_path / "four", "g", {"x": 2}), out / "g", ["a/seed0"], unread={"y"})
    with pytest.raises(SystemExit, match=r"no finished \['a/seed2'\]"):
        adopt(Grid(tmp_path / "five", "g", {"x": 1}), out / "g", ["a/seed2"], unread=[])
    (out / "g_curves.csv").unlink()
    with pytest.raises(SystemExit, match="incomplete"):
        adopt(Grid(tmp_path / "six", "g", {"x": 1}), out / "g", ["a/seed0"], unread=[])
