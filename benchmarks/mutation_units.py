"""Mutation score of the core modules that have unit tests of their own, per module.

    python -m benchmarks.mutation_units            # about 10 minutes on 2 cores
    python -m benchmarks.mutation_units --modules wrappers vec_wrapper reward_file
    python -m benchmarks.mutation_units --each --modules all   # make mutation: ~50 min

Each run scopes mutmut to the modules given, against their fast test files (``UNITS``
below), in a copy of the tree under ``build/mutation-units`` (so the checkout's mutmut state
and ``pyproject.toml`` stay as they are), then prints killed / survived per module and writes
the survivors' names to ``survivors.txt`` in the copy. With ``--each`` every module gets a
run and a copy of its own, against its own tests only: that is what ``make mutation`` runs
over every core module, writing the table to ``build/mutation-units/score.md``. A score here
is a lower bound: the slow training tests (``test_learning.py``, ``test_resume.py``) that
also reach these modules are left out, since each mutant would run them.
"""

from __future__ import annotations

import argparse
import collections
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

CALLBACK_TESTS = (
    "tests/test_callback.py",
    "tests/test_callback_options.py",
    "tests/test_callback_rounds.py",
    "tests/test_callback_setup.py",
    "tests/test_log_pi_lock.py",
    "tests/test_robustness.py",
)

# Each module and the fast test files that test it (the bad-input tests are its error paths).
UNITS: dict[str, tuple[str, ...]] = {
    "reward_net": ("tests/test_reward_net.py",),
    "discriminator": ("tests/test_discriminator.py", "tests/test_logit_backprop.py"),
    "logit_backprop": ("tests/test_logit_backprop.py", "tests/test_discriminator.py"),
    "replay": ("tests/test_replay.py",),
    "gae": ("tests/test_gae.py",),
    "recorder": ("tests/test_recorder.py",),
    "wrappers": ("tests/test_wrappers.py", "tests/test_robustness.py"),
    "vec_wrapper": ("tests/test_wrappers.py", "tests/test_robustness.py"),
    "reward_file": (
        "tests/test_reward_file.py",
        "tests/test_robustness.py",
        "tests/test_wrappers.py",  # LearnedReward.f is tested through the shaped wrappers
    ),
    # The callback's tests train for a few rounds on toy envs; test_learning.py (about 27 s a
    # mutant) and test_resume.py (10 s set-ups) are left out, so these scores are lower bounds.
    "callback": CALLBACK_TESTS,
    "callback_rounds": CALLBACK_TESTS,
    "callback_relabel": (*CALLBACK_TESTS, "tests/test_gae.py"),
    "callback_setup": CALLBACK_TESTS,
}


def scoped_config(names: list[str]) -> str:
    modules = ", ".join(f'"airl_wrappers/{name}.py"' for name in names)
    paths = dict.fromkeys(path for name in names for path in UNITS[name])
    tests = ", ".join(f'"{path}"' for path in paths)
    return (
        "[tool.mutmut]\n"
        'source_paths = ["airl_wrappers/"]\n'
        f"only_mutate = [{modules}]\n"
        'pytest_add_cli_args = ["--timeout=0", "-p", "no:cacheprovider"]\n'
        f'pytest_add_cli_args_test_selection = [{tests}, "-m", "not slow"]\n'
    )


def prepare(root: Path, work: Path, names: list[str]) -> None:
    work.mkdir(parents=True, exist_ok=True)
    for name in ("airl_wrappers", "tests"):
        shutil.rmtree(work / name, ignore_errors=True)
        shutil.copytree(root / name, work / name, ignore=shutil.ignore_patterns("__pycache__"))
    text = (root / "pyproject.toml").read_text()
    text = re.sub(r"\[tool\.mutmut\].*?(?=\n\[|\Z)", scoped_config(names), text, flags=re.S)
    (work / "pyproject.toml").write_text(text)


def statuses(results: str) -> list[tuple[str, str, str]]:
    """(module, mutant, status) from ``mutmut results --all true`` lines ``mutant: status``."""
    found = (
        re.match(r"\s*(airl_wrappers\.(\w+)\.\S+): (\w[\w ]*)$", line)
        for line in results.splitlines()
    )
    return [(m.group(2), m.group(1), m.group(3).strip()) for m in found if m]


def run_mutmut(work: Path, max_children: int) -> list[tuple[str, str, str]]:
    """``mutmut run`` in a prepared copy, then every mutant's (module, name, status)."""
    mutmut = [str(Path(sys.executable).with_name("mutmut"))]
    # One OpenMP thread: mutmut forks workers from a process that has run torch, and a forked
    # child entering an OpenMP region of the parent's thread pool waits forever.
    env = os.environ | {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    run = [*mutmut, "run", "--max-children", str(max_children)]
    subprocess.run(run, cwd=work, env=env, check=False)
    listing = [*mutmut, "results", "--all", "true"]
    out = subprocess.run(listing, cwd=work, env=env, capture_output=True, text=True).stdout
    found = statuses(out)
    survivors = [mutant for _, mutant, status in found if status == "survived"]
    (work / "survivors.txt").write_text("\n".join(survivors) + "\n")
    return found


def table(found: list[tuple[str, str, str]]) -> str:
    """Killed / survived per module, and over all of them, as a markdown table."""
    counts: dict[str, collections.Counter[str]] = collections.defaultdict(collections.Counter)
    for module, _, status in found:
        counts[module][status] += 1
        counts["**all**"][status] += 1
    lines = [
        "| module | mutants | killed | survived | other | killed % |",
        "|---|---|---|---|---|---|",
    ]
    for module in [*sorted(m for m in counts if m != "**all**"), "**all**"]:
        n, killed, survived = (
            sum(counts[module].values()),
            counts[module]["killed"],
            counts[module]["survived"],
        )
        if n:
            other = n - killed - survived
            lines.append(
                f"| {module} | {n} | {killed} | {survived} | {other} | {100 * killed / n:.1f} |"
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--work", type=Path, default=Path("build/mutation-units"))
    parser.add_argument("--max-children", type=int, default=2)
    # By default the five with unit tests of their own that session 10 measured.
    first = ["reward_net", "discriminator", "replay", "gae", "recorder"]
    parser.add_argument(
        "--modules", nargs="+", choices=[*sorted(UNITS), "all"], default=first, help="or all"
    )
    parser.add_argument(
        "--each",
        action="store_true",
        help="one mutmut run per module, against its own tests only (what make mutation runs)",
    )
    args = parser.parse_args(argv)
    names = sorted(UNITS) if "all" in args.modules else args.modules
    root = Path.cwd()
    groups = [[name] for name in names] if args.each else [names]
    found: list[tuple[str, str, str]] = []
    for group in groups:
        work = args.work / group[0] if args.each else args.work
        prepare(root, work, group)
        found += run_mutmut(work, args.max_children)  # only ``group`` is mutated there
        print(table(found), flush=True)  # so far: a long run shows its progress
    (args.work / "score.md").write_text(table(found) + "\n")


if __name__ == "__main__":
    main()
