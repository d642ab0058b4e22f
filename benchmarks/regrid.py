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
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

from benchmarks.common import write_curve, write_json


def regrid(prefix: Path, added: list[tuple[str, float, str]], workdir: Path | None = None) -> Path:
    """Write the work directory of ``prefix``'s outputs; returns it."""
    settings_file = prefix.with_name(prefix.name + "_settings.json")
    if not settings_file.is_file():
        raise SystemExit(f"{settings_file} not found: pass the outputs' prefix, without _settings")
    info = json.loads(settings_file.read_text())
    workdir = workdir or Path(info["workdir"])
    if (workdir / "results.json").is_file():
        raise SystemExit(f"{workdir} already holds results: nothing to restore")
    runs = dict(info["runs"])
    for key, ret, note in added:
        if key in runs:
            raise SystemExit(f"--add {key}: that run is already in {settings_file}")
        steps = next(iter(runs.values()))["steps"] if runs else 0
        runs[key] = {"return": ret, "steps": steps, "code": "unrecorded", "restored_from": note}
    curves: dict[Path, list[tuple[int, float, int]]] = {}
    curves_file = prefix.with_name(prefix.name + "_curves.csv")
    with open(curves_file, newline="") as f:
        for row in csv.DictReader(f):
            path = workdir / row["method"] / f"seed{row['seed']}" / row["phase"] / "curve.csv"
            point = (int(row["steps"]), float(row["return"]), int(row["episodes"]))
            curves.setdefault(path, []).append(point)
    write_json(workdir / "settings.json", info["settings"])
    for path, rows in curves.items():
        path.parent.mkdir(parents=True, exist_ok=True)
        write_curve(path, rows)
    write_json(workdir / "results.json", runs)
    print(f"{workdir}: {len(runs)} finished run(s), {len(curves)} curve(s) restored")
    return workdir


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
    args = parser.parse_args()
    regrid(args.prefix, [(k, float(r), n) for k, r, n in args.add], args.workdir)


if __name__ == "__main__":
    main()
