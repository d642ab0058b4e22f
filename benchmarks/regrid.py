"""Rebuild a benchmark's work directory from its published outputs, so a grid whose ``runs/``
was lost (a new machine, a new session) resumes without rerunning its finished pairs.

    python -m benchmarks.regrid docs/results/session17/imitation_HalfCheetah-v5

reads ``<prefix>_settings.json`` (settings, work directory, every finished run's record) and
``<prefix>_curves.csv`` (each run's training curve), and writes ``settings.json``,
``results.json`` and ``<method>/seed<k>/<phase>/curve.csv`` into the work directory the
settings name. A run finished after the last summary was written can be added by hand with
``--add KEY RETURN NOTE``; the note (where the number came from) is kept in its record, and
such a run has no curve. Nothing is overwritten: a work directory that already holds results
is refused.

A grid that has not finished has no published outputs yet. ``--save-from WORKDIR`` writes them
for its finished runs (the same two files, under ``prefix``), so that a grid spread over
sessions can be committed part-done and rebuilt on a new machine:

    python -m benchmarks.regrid docs/results/session27/transfer_ant_partial \
        --save-from runs/benchmarks/transfer_ant-5c539b3c --command "python -m benchmarks..."
"""

from __future__ import annotations

import argparse
import csv
import json
from collections.abc import Collection, Sequence
from pathlib import Path
from typing import Any

from benchmarks.common import write_json
from benchmarks.curves import curve_rows, write_curves
from benchmarks.grid import Grid, outputs_info
from benchmarks.phases import write_curve

CurvePoint = tuple[int, float, int]  # steps, mean return, episodes


def read_outputs(prefix: Path) -> tuple[dict[str, Any], dict[Path, list[CurvePoint]]]:
    """``prefix``'s settings file (settings, work directory, finished runs) and its training
    curves, each keyed by its path under a work directory (``method/seedK/phase``)."""
    settings_file = prefix.with_name(prefix.name + "_settings.json")
    if not settings_file.is_file():
        raise SystemExit(f"{settings_file} not found: pass the outputs' prefix, without _settings")
    curves_file = prefix.with_name(prefix.name + "_curves.csv")
    if not curves_file.is_file():
        raise SystemExit(f"{curves_file} not found: the outputs are incomplete")
    curves: dict[Path, list[CurvePoint]] = {}
    with open(curves_file, newline="") as f:
        for row in csv.DictReader(f):
            path = Path(row["method"]) / f"seed{row['seed']}" / row["phase"]
            point = (int(row["steps"]), float(row["return"]), int(row["episodes"]))
            curves.setdefault(path, []).append(point)
    return json.loads(settings_file.read_text()), curves


def write_curves_under(workdir: Path, curves: dict[Path, list[CurvePoint]]) -> None:
    for path, rows in curves.items():
        (workdir / path).mkdir(parents=True, exist_ok=True)
        write_curve(workdir / path / "curve.csv", rows)


def regrid(prefix: Path, added: list[tuple[str, float, str]], workdir: Path | None = None) -> Path:
    """Write the work directory of ``prefix``'s outputs; returns it."""
    info, curves = read_outputs(prefix)
    workdir = workdir or Path(info["workdir"])
    if (workdir / "results.json").is_file():
        raise SystemExit(f"{workdir} already holds results: nothing to restore")
    runs = dict(info["runs"])
    for key, ret, note in added:
        if key in runs:
            raise SystemExit(f"--add {key}: that run is already in {prefix}_settings.json")
        steps = next(iter(runs.values()))["steps"] if runs else 0
        runs[key] = {"return": ret, "steps": steps, "code": "unrecorded", "restored_from": note}
    write_json(workdir / "settings.json", info["settings"])
    write_curves_under(workdir, curves)
    write_json(workdir / "results.json", runs)
    print(f"{workdir}: {len(runs)} finished run(s), {len(curves)} curve(s) restored")
    return workdir


def adopt(grid: Grid, prefix: Path, keys: Sequence[str], unread: Collection[str]) -> None:
    """Give ``grid`` the finished runs ``keys`` of another grid's outputs, records and curves,
    instead of running them again. Only where the two grids' settings differ in nothing but
    ``unread``, settings those runs never read: then they would repeat exactly."""
    info, curves = read_outputs(prefix)
    theirs, ours = info["settings"], grid.settings
    differ = sorted(k for k in {*theirs, *ours} - set(unread) if theirs.get(k) != ours.get(k))
    if differ:
        raise SystemExit(
            f"{prefix}: its settings differ from this grid's in {differ}, which {list(keys)} "
            "read; run them here instead"
        )
    missing = [key for key in keys if key not in info["runs"]]
    if missing:
        raise SystemExit(f"{prefix} has no finished {missing}; run them here instead")
    new = [key for key in keys if key not in grid.results]  # a rerun adopts nothing twice
    write_curves_under(grid.workdir, {p: c for p, c in curves.items() if str(p.parent) in new})
    grid.adopt({key: info["runs"][key] | {"adopted_from": str(prefix)} for key in new})


def save_partial(workdir: Path, prefix: Path, command: str) -> Path:
    """Write ``prefix``'s settings and curves from ``workdir``'s finished runs; returns the
    settings file. Unfinished runs are left out: on a new machine they start over."""
    settings, results = workdir / "settings.json", workdir / "results.json"
    if not settings.is_file() or not results.is_file():
        raise SystemExit(f"{workdir} holds no finished runs (no settings.json or results.json)")
    if prefix.with_name(prefix.name + ".json").is_file():
        raise SystemExit(f"{prefix}.json exists: that grid was published whole; use another prefix")
    runs = json.loads(results.read_text())
    parsed = {key: key.rpartition("/seed") for key in sorted(runs)}
    odd = [key for key, (_, _, seed) in parsed.items() if not seed.isdigit()]
    if odd:
        raise SystemExit(f"{results}: run keys {odd} are not METHOD/seedK; fix them by hand first")
    info = outputs_info(command, json.loads(settings.read_text()), workdir, runs)
    info["partial"] = f"{len(runs)} finished run(s); written by benchmarks.regrid --save-from"
    rows = []
    for method, _, seed in parsed.values():
        rows += curve_rows(workdir, method, int(seed))
    out = prefix.with_name(prefix.name + "_settings.json")
    out.parent.mkdir(parents=True, exist_ok=True)
    write_json(out, info)
    write_curves(prefix.with_name(prefix.name + "_curves.csv"), rows)
    print(f"{out}: {len(runs)} finished run(s), {len(rows)} curve point(s)")
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("prefix", type=Path, help="OUT/<name>, as the benchmark wrote it")
    parser.add_argument("--workdir", type=Path, help="default: the one the settings name")
    parser.add_argument(
        "--add",
        nargs=3,
        action="append",
        default=[],
        metavar=("KEY", "RETURN", "NOTE"),
        help="a finished run missing from the outputs, e.g. gail/seed2 2500.3 'docs/results.md'",
    )
    parser.add_argument(
        "--save-from",
        type=Path,
        metavar="WORKDIR",
        help="instead: write PREFIX's outputs from this work directory's finished runs; give "
        "the path the grid itself uses (runs/benchmarks/NAME-HASH), which they record",
    )
    parser.add_argument("--command", default="", help="with --save-from: the grid's command")
    args = parser.parse_args()
    if args.save_from is not None:
        if args.add or args.workdir:
            parser.error("--save-from writes outputs; --add and --workdir restore them")
        save_partial(args.save_from, args.prefix, args.command)
        return
    regrid(args.prefix, [(k, float(r), n) for k, r, n in args.add], args.workdir)


if __name__ == "__main__":
    main()
