"""The (method, seed) grid of a benchmark: which runs are done, who runs the rest, and the
summary, table and figure made from them. See ``benchmarks.phases`` for the work directory."""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import platform
import subprocess
import time
from collections.abc import Callable, Collection, Iterator, Mapping, Sequence
from contextlib import contextmanager
from importlib.metadata import version
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.utils import set_random_seed
from tqdm.auto import tqdm

from benchmarks.common import FIXED_AIRL_KWARGS, Record, package_defaults, write_json
from benchmarks.curves import Panel, curve_rows, plot_curves, write_curves

# A method that builds no AIRLCallback (a plain learner, a random policy) takes no package
# default, as if it set every option itself.
NO_AIRL = tuple(package_defaults())

# The options each method of the imitation and transfer grids sets itself, not a default
# (GAIL's D(s, a) has no h and always sees the action).
METHOD_OPTIONS = {
    "airl_state_only": ("state_only", *FIXED_AIRL_KWARGS),
    "airl_state_action": ("state_only", *FIXED_AIRL_KWARGS),
    "gail": ("discriminator", "state_only", "h_hidden", *FIXED_AIRL_KWARGS),
    **{plain: NO_AIRL for plain in ("trpo", "oracle", "random")},
}


class Grid:
    """The runs of one work directory: finished records in ``results.json``, settings fixed."""

    def __init__(
        self,
        workdir: Path | None,
        name: str,
        settings: Mapping[str, Any],
        out_name: str | None = None,
        method_options: Mapping[str, Collection[str]] | None = None,
    ) -> None:
        """``name`` (with the settings' hash) names the default work directory, ``out_name``
        (default ``name``) the outputs. ``method_options`` names the options a method sets
        itself (``state_only`` for a state-action run; ``NO_AIRL`` for one that builds no
        AIRLCallback), which its runs do not take from the package defaults."""
        self.settings = json.loads(json.dumps(settings, default=str))
        digest = hashlib.sha256(json.dumps(self.settings, sort_keys=True).encode()).hexdigest()
        # Other settings get another default directory, so they never share checkpoints.
        self.workdir = workdir or Path("runs/benchmarks") / f"{name}-{digest[:8]}"
        self.name, self.path = out_name or name, self.workdir / "results.json"
        stored = self.workdir / "settings.json"
        if stored.is_file() and json.loads(stored.read_text()) != self.settings:
            raise SystemExit(
                f"{self.workdir} holds runs made with other settings ({stored}); pass "
                "another --workdir, or delete that one to start over"
            )
        write_json(stored, self.settings)
        self.code = code_version()
        # The defaults a run takes: those its settings leave unset. JSON-safe, as recorded
        # (tuples become lists). An "auto" is compared as "auto", not as what it resolves to.
        taken = {k: v for k, v in package_defaults().items() if k not in self.settings}
        self.defaults = json.loads(json.dumps(taken, default=str))
        self.method_options = {m: set(o) for m, o in (method_options or {}).items()}
        self.results: dict[str, Record] = (
            json.loads(self.path.read_text()) if self.path.is_file() else {}
        )

    def run(
        self, methods: Mapping[str, Callable[[int], Record]], seeds: int
    ) -> dict[str, list[Record]] | None:
        """Run each (method, seed) that is neither finished nor being run by another live
        process on this work directory, so the same command started once per core shares the
        grid out. Seeds outermost, so a partial grid already has every method. None while
        other processes still have runs going."""
        pairs = [(method, seed) for seed in range(seeds) for method in methods]
        with tqdm(pairs, desc=self.name, unit="run") as bar:
            for method, seed in bar:
                bar.set_postfix_str(f"{method} seed {seed}")
                key = f"{method}/seed{seed}"
                if not self.claim(key):
                    continue
                start = time.perf_counter()
                set_random_seed(seed)
                record = methods[method](seed)
                self.record(key, record | {"wall_s": round(time.perf_counter() - start)})
        with self.locked():
            missing = [f"{m}/seed{s}" for m, s in pairs if f"{m}/seed{s}" not in self.results]
        if missing:
            tqdm.write(
                f"{len(missing)} run(s) still going in other processes: {missing}; "
                "rerun this command when they finish to write the summary"
            )
            return None
        return {
            method: [self.results[f"{method}/seed{s}"] for s in range(seeds)] for method in methods
        }

    @contextmanager
    def locked(self) -> Iterator[None]:
        """Hold the work directory's lock, with ``self.results`` refreshed from disk."""
        with open(self.workdir / "results.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            if self.path.is_file():
                self.results |= json.loads(self.path.read_text())
            yield

    def claim(self, key: str) -> bool:
        """Take ``key`` for this process unless it is finished or a live process has it."""
        claim = self.workdir / key / "claim.pid"
        with self.locked():
            if key in self.results:
                done = self.results[key]
                tqdm.write(f"skipping {key}: finished ({done['return']:.2f})")
                if done.get("code") != self.code:  # settings match, but the code may not
                    tqdm.write(
                        f"  note: {key} was run by code {done.get('code', 'unrecorded')}, this "
                        f"is {self.code}; if a change since then alters results, delete "
                        f"{self.workdir / key} and its entry in {self.path} to rerun it"
                    )
                changed = changed_defaults(
                    done.get("defaults"), self.taken_by(key.rsplit("/", 1)[0])
                )
                if changed:  # an option left unset ran at another value then
                    tqdm.write(
                        f"  STALE: {key} ran at other package defaults ({changed}); to rerun "
                        f"it at today's, delete {self.workdir / key} and its entry in {self.path}"
                    )
                return False
            if claim.is_file() and _alive(int(claim.read_text() or 0)):
                tqdm.write(f"skipping {key}: process {claim.read_text()} is running it")
                return False
            claim.parent.mkdir(parents=True, exist_ok=True)
            claim.write_text(str(os.getpid()))
            return True

    def taken_by(self, method: str) -> dict[str, Any]:
        """The package defaults a run of ``method`` takes: the grid's, less what it sets."""
        own = self.method_options.get(method, set())
        return {k: v for k, v in self.defaults.items() if k not in own}

    def adopt(self, runs: Mapping[str, Record]) -> None:
        """Take finished runs from elsewhere (see ``benchmarks.regrid.adopt``); a run this
        grid has finished itself is kept."""
        with self.locked():
            self.results = {**runs, **self.results}
            write_json(self.path, self.results)

    def record(self, key: str, record: Record) -> None:
        """Add one finished run to ``results.json``, merged with what others finished."""
        with self.locked():
            taken = self.taken_by(key.rsplit("/", 1)[0])
            took = {"defaults": taken} if taken else {}  # a run that takes none records none
            self.results[key] = record | {"code": self.code} | took
            write_json(self.path, self.results)
            (self.workdir / key / "claim.pid").unlink(missing_ok=True)


def code_version() -> str:
    """The git commit of this checkout (``-dirty`` with uncommitted package or benchmark
    changes), or the installed version outside git: which code produced a record."""
    root = Path(__file__).resolve().parent.parent

    def git(*args: str) -> str:
        return subprocess.run(
            ["git", *args], cwd=root, capture_output=True, text=True, check=True, timeout=30
        ).stdout.strip()

    try:
        commit = git("rev-parse", "--short=12", "HEAD")
        dirty = git("status", "--porcelain", "--", "airl_wrappers", "benchmarks")
    except (OSError, subprocess.SubprocessError):
        return f"airl-wrappers {version('airl-wrappers')}"
    return commit + ("-dirty" if dirty else "")


# Options added with a default that is not the behaviour before them, and the value that
# behaviour is: a run recorded before the option existed ran with it so.
BEHAVED_AS = {"average_reward": False}  # session 33: the reward file held the last round's


def changed_defaults(recorded: Mapping[str, Any] | None, current: Mapping[str, Any]) -> str:
    """``name: old -> new`` for each default the two share that differs; "" where none does,
    or where the run predates this record (its code note above is all that can be said). An
    option added or removed since is left out (a new option defaults to the old behaviour),
    except those of `BEHAVED_AS`, which count as what the old code did."""
    if recorded is None:
        return ""
    recorded = {**BEHAVED_AS, **recorded}
    shared = sorted(set(recorded) & set(current))
    return ", ".join(
        f"{n}: {recorded[n]!r} -> {current[n]!r}" for n in shared if recorded[n] != current[n]
    )


def _alive(pid: int) -> bool:
    """Whether another process with this pid runs (a claim of our own pid is stale)."""
    if pid <= 0 or pid == os.getpid():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def summarize(records: Mapping[str, list[Record]], low: float, high: float) -> dict[str, Record]:
    """Per method: mean and std (ddof 0) over seeds, (R − low) / (high − low), seeds, steps."""
    summary = {}
    for method, rows in records.items():
        returns = [float(row["return"]) for row in rows]
        mean = float(np.mean(returns))
        summary[method] = {
            "mean": mean,
            "std": float(np.std(returns)),
            "normalized": (mean - low) / (high - low) if high != low else None,
            "seeds": len(returns),
            "steps": int(rows[0]["steps"]),
            "per_seed": returns,
        }
    return summary


def outputs_info(
    command: str, settings: Mapping[str, Any], workdir: Path, runs: Mapping[str, Record]
) -> dict[str, Any]:
    """What a grid's ``<name>_settings.json`` records: the command, settings, work directory,
    finished runs and package versions (what `benchmarks.regrid` reads back)."""
    packages = ("airl-wrappers", "stable-baselines3", "sb3-contrib", "gymnasium", "torch")
    return {
        "command": command,
        "settings": dict(settings),
        "workdir": str(workdir),
        "runs": dict(sorted(runs.items())),
        "versions": {p: version(p) for p in packages} | {"python": platform.python_version()},
    }


def report(
    grid: Grid,
    summary: dict[str, Record],
    out: Path,
    command: str,
    panels: Sequence[Panel],
    seeds: int,
    first_seed: int = 0,
) -> None:
    """Write OUT/<name>.json, <name>_settings.json, <name>_curves.csv/.png, print a table.

    Curves are read from ``workdir/<method>/seed<k>`` for k in first_seed..first_seed+seeds-1.
    """
    write_json(out / f"{grid.name}.json", summary)
    info = outputs_info(command, grid.settings, grid.workdir, grid.results)
    info["code"] = grid.code  # each run's own is in "runs"
    write_json(out / f"{grid.name}_settings.json", info)
    rows = []
    for method in summary:
        for seed in range(first_seed, first_seed + seeds):
            rows += curve_rows(grid.workdir, method, seed)
    write_curves(out / f"{grid.name}_curves.csv", rows)
    plot_curves(rows, out / f"{grid.name}_curves.png", panels)
    print(f"\n{grid.name}: true return, {seeds} seed(s) -> {out / grid.name}.json")
    for method, row in summary.items():
        norm = "n/a" if row["normalized"] is None else f"{row['normalized']:.3f}"
        print(f"  {method:18s} {row['mean']:10.2f} ± {row['std']:8.2f}   normalized {norm}")
