"""Tables 1 and 2 of the AIRL paper in Markdown: our summaries beside the paper's numbers.

    python -m benchmarks.tables              # each column's current summary under docs/results

A column whose current run sits elsewhere is read from there (``CURRENT``): the maze's from
``maze_defaults/``, the package defaults' run, and the MuJoCo columns from the 2M-step grids of
issue 14. A row run in a grid of its own on the column's scale is read from that (``ROWS_FROM``).
``--first`` prints the first grids instead, whose summaries sit at the top level.

Each cell is "mean ± std over seeds (normalised score)"; a "—" means that the column's summary
has no such row (not produced yet, or that method not run in its grid). The paper's cells are
its Tables 1 and 2 (means over 5 runs, no std given); Table 2's normalised score is computed from
its own expert and random rows, Table 1 gives no random return.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

# Table 1 of the paper: mean true return on the test env over 5 runs.
PAPER_TRANSFER = {
    "pointmaze": {"airl_state_action": -31.2, "airl_state_only": -8.82, "gail": -29.9,
                  "oracle": -8.45},
    "ant": {"airl_state_action": -41.4, "airl_state_only": 130.3, "gail": -58.8, "oracle": 315.5},
}  # fmt: skip
# Table 2 of the paper; its random and expert rows are the normalised scale's ends.
PAPER_IMITATION = {
    "Pendulum-v1": {"gail": -226.0, "airl_state_action": -204.7, "airl_state_only": -221.5,
                    "expert": -179.6, "random": -654.5},
    "Ant-v5": {"gail": 1358.7, "airl_state_action": 1238.6, "airl_state_only": 1089.3,
               "expert": 1537.9, "random": -108.1},
    "Swimmer-v5": {"gail": 140.2, "airl_state_action": 139.1, "airl_state_only": 136.4,
                   "expert": 141.1, "random": -11.5},
    "HalfCheetah-v5": {"gail": 1642.8, "airl_state_action": 1839.8, "airl_state_only": 891.9,
                       "expert": 1811.2, "random": -988.4},
}  # fmt: skip
LABELS = {
    "airl_state_action": "AIRL, state-action",
    "airl_state_only": "AIRL, state-only",
    "airl_state_only_f": "AIRL, state-only, re-optimised on f",
    "airl_state_only_entropy": "AIRL, state-only, re-optimised on g − 0.1·log π",
    "airl_state_only_lag": "AIRL, state-only, relabelled one round behind the fit",
    "airl_state_only_held_out": "AIRL, state-only, λ chosen on a held-out body",
    "airl_state_action_held_out": "AIRL, state-action, λ chosen on a held-out body",
    "gail": "GAIL",
    "oracle": "TRPO, true reward",
    "trpo": "TRPO, true reward (same budget)",
    "expert": "Expert",
    "random": "Random",
}


def _cell(row: dict[str, Any] | None) -> str:
    if row is None:
        return "—"
    norm = "" if row.get("normalized") is None else f" ({row['normalized']:.2f})"
    return f"{row['mean']:.2f} ± {row['std']:.2f}{norm}"


def _paper_cell(value: float, low: float, high: float) -> str:
    return f"{value:.2f} ({(value - low) / (high - low):.2f})"


def _table(columns: list[str], ours: dict[str, dict[str, Any]], paper: dict[str, dict[str, float]],
           methods: list[str], low_key: str | None, high_key: str) -> str:  # fmt: skip
    header = ["method"] + [f"{c} {who}" for c in columns for who in ("(ours)", "(paper)")]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for method in methods:
        transfer = method == "gail" and low_key is None  # Table 1 runs GAIL's policy as it is
        cells = [LABELS[method] + (", policy transfer" if transfer else "")]
        for column in columns:
            summary = ours.get(column, {})
            cells.append(_cell(summary.get(method)))
            numbers = paper[column]
            value = numbers.get(method)
            if value is None:
                cells.append("—")
            elif low_key is None:  # Table 1 gives no random return to normalise with
                cells.append(f"{value:.2f}")
            else:
                cells.append(_paper_cell(value, numbers[low_key], numbers[high_key]))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


# Where a column's current run lives when it is not the top-level summary, which stays the
# first grid's (the first defaults, 200k-600k steps): the maze's is the package defaults' run of
# session 8; the MuJoCo imitation columns are issue 14's 2M-step grids on the sampled sets; the
# ant's is the authors' ant at 2M re-optimisation steps, rerun in session 31 after the fix of the
# terminal observation under VecNormalize (the top-level one is Ant-v5 at gear 150).
CURRENT = {
    "transfer_pointmaze": "maze_defaults/transfer_pointmaze",
    "transfer_ant": "session31/ant_R4/transfer_ant",
    "imitation_HalfCheetah-v5": "session17/imitation_HalfCheetah-v5",
    "imitation_Swimmer-v5": "session22/imitation_Swimmer-v5",
    "imitation_Ant-v5": "session25/imitation_Ant-v5",
}

# Rows a current column takes from a grid of their own, on the same scale (that grid took the
# column's oracle and random runs with --scale-from). The ant's GAIL policy gets 2M steps of its
# own (session 29), where the column's grid trains for 40k steps, an AIRL reward snapshot's; its
# state-only row is the reward averaged over the 15 rounds of a 150k-step AIRL phase (the
# package default since session 33), which E9 chose over the snapshot rule's round 15 on the
# rear validation ant (step 10, session 34), and its state-action row ran that same protocol
# (E12, session 37), so the two AIRL rows differ in the reward's form alone. The maze's AIRL
# rows are the package defaults' again after `average_reward` became one (session 33). A row
# named (grid, method) takes that grid's method under a row name of its own: step 11's
# state-only rewards re-optimised on f (session 39), beside step 10's row, which it does not
# replace, and step 12's re-optimised on g − 0.1·log π as the authors' transfer did (session
# 42), and step 13's AIRL phase relabelled one round behind its fit (`disc_worker`, session
# 43), which replace nothing either. Swimmer's rows of that kind are its two AIRL cells at the
# gradient penalty that a held-out swimmer chose (λ = 0, session 40), beside the package
# default's rows.
ROWS_FROM: dict[str, dict[str, str | tuple[str, str]]] = {
    "transfer_ant": {
        "gail": "session29/transfer_ant",
        "airl_state_only": "session33/ant_average/transfer_ant",
        "airl_state_action": "session35/ant_average_sa/transfer_ant",
        "airl_state_only_f": ("session38/ant_shaped/transfer_ant", "airl_state_only"),
        "airl_state_only_entropy": ("session42/ant_entropy/transfer_ant", "airl_state_only"),
        "airl_state_only_lag": ("session43/ant_lag/transfer_ant", "airl_state_only"),
    },
    "transfer_pointmaze": {
        "airl_state_only": "session33/maze_average/transfer_pointmaze",
        "airl_state_action": "session33/maze_average_sa/transfer_pointmaze",
    },
    "imitation_Swimmer-v5": {
        "airl_state_only_held_out": ("session40/swimmer_N/imitation_Swimmer-v5", "airl_state_only"),
        "airl_state_action_held_out": (
            "session40/swimmer_sa_N/imitation_Swimmer-v5",
            "airl_state_action",
        ),
    },
}


def _load(directory: Path, name: str, current: bool) -> tuple[dict[str, Any], str]:
    """A column's summary and where it came from ("" when there is none yet)."""
    stem = CURRENT.get(name, name) if current else name
    summary, source = {}, ""
    for candidate in dict.fromkeys((stem, name)):  # the first grid while the current is not done
        path = directory / f"{candidate}.json"
        if path.is_file():
            late = "" if candidate == stem else f" (the first grid; `{stem}.json` not written yet)"
            summary, source = dict(json.loads(path.read_text())), f"`{candidate}.json`{late}"
            break
    for method, spec in (ROWS_FROM.get(name, {}) if current and summary else {}).items():
        other, taken = spec if isinstance(spec, tuple) else (spec, method)
        path = directory / f"{other}.json"
        rows = json.loads(path.read_text()) if path.is_file() else {}
        summary.pop(method, None)  # the column's own grid ran another experiment, if any
        if taken in rows:
            summary[method] = rows[taken]
        late = "" if taken in rows else " (not written yet)"
        source += f", its {method} row from `{other}.json`{late}"
    return summary, source


def _sources(loaded: dict[str, tuple[dict[str, Any], str]]) -> str:
    named = (f"{column}: {source or 'none yet'}" for column, (_, source) in loaded.items())
    return "Sources: " + "; ".join(named) + "."


def render(directory: Path, current: bool = True) -> str:
    """Both tables as Markdown, from the summaries in ``directory``: each column's current run
    (``CURRENT``), or with ``current=False`` the first grids' top-level summaries. A line under
    each table names the file each column was read from."""
    transfer = {task: _load(directory, f"transfer_{task}", current) for task in PAPER_TRANSFER}
    imitation = {env: _load(directory, f"imitation_{env}", current) for env in PAPER_IMITATION}
    methods_1 = ["airl_state_action", "airl_state_only", "airl_state_only_f"]
    methods_1 += ["airl_state_only_entropy", "airl_state_only_lag", "gail", "oracle", "random"]
    methods_2 = ["gail", "airl_state_action", "airl_state_only", "airl_state_action_held_out"]
    methods_2 += ["airl_state_only_held_out", "trpo", "expert", "random"]
    ours_1 = {task: summary for task, (summary, _) in transfer.items()}
    ours_2 = {env: summary for env, (summary, _) in imitation.items()}
    table_1 = _table(list(PAPER_TRANSFER), ours_1, PAPER_TRANSFER, methods_1, None, "oracle")
    table_2 = _table(list(PAPER_IMITATION), ours_2, PAPER_IMITATION, methods_2, "random",
                     "expert")  # fmt: skip
    return (
        f"### Table 1: transfer\n\n{table_1}\n\n{_sources(transfer)}\n\n"
        f"### Table 2: imitation\n\n{table_2}\n\n{_sources(imitation)}\n"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.tables", description=__doc__)
    parser.add_argument("--results", type=Path, default=Path("docs/results"))
    parser.add_argument(
        "--first", action="store_true", help="the first grids' top-level summaries, not CURRENT"
    )
    args = parser.parse_args(argv)
    print(render(args.results, current=not args.first))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
