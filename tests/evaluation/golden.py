"""A small recorded protocol: the rows every optimisation must give back unchanged.

``python -m tests.evaluation.golden`` re-records ``tests/data/golden_rows.csv``. Do that only in
a commit that says which change moved the results (the performance issue's rule: optimisations
change no result).
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

from hri_safety_gym.evaluation.runner import ROW_FIELDS, EpisodeTask, run_episode

GOLDEN_CSV = Path(__file__).resolve().parent.parent / "data" / "golden_rows.csv"

IGNORED = ("wall_time_s",)
"""Columns that may change between runs."""

SECONDS = 6.0
"""Episode length (s): long enough for the test cases' contacts and a few placements."""


def golden_tasks() -> list[EpisodeTask]:
    """Setups 1 and 6 (scripted and stochastic human), TC-1, TC-4 and TC-5, under the reference,
    M-3, M-4, GVM-SI and M-4+Withdrawal, and setup 8 under M-4 with a hurried stochastic human;
    every step stepped (no fast-forward)."""
    kwargs = {"max_episode_seconds": SECONDS}
    envs = [("HRISafety/Setup1-v3", "scripted"), ("HRISafety/Setup1-v3", "stochastic"),
            ("HRISafety/Setup6-v3", "scripted"), ("HRISafety/TC1-v3", "scripted"),
            ("HRISafety/TC4-v3", "scripted"), ("HRISafety/TC5-v3", "scripted")]
    methods = ("none", "M-3", "M-4", "GVM-SI", "M-4+Withdrawal")
    tasks = [EpisodeTask(env_id, method, 0, 7, human=human, fast_forward=False,
                         env_kwargs=dict(kwargs))
             for env_id, human in envs for method in methods]
    # a hurried human who runs into the stopped robot: human-caused contacts
    return [*tasks, EpisodeTask("HRISafety/Setup8-v3", "M-4", 0, 1, human="stochastic",
                                fast_forward=False,
                                env_kwargs={**kwargs, "irruption_rate": 30.0})]


def run_golden() -> list[dict[str, str]]:
    """The protocol's rows, every value as ``results.csv`` writes it (str)."""
    return [{k: str(v) for k, v in run_episode(task).items()} for task in golden_tasks()]


def main() -> None:
    rows = run_golden()
    failed = [r for r in rows if r["status"] != "ok"]
    if failed:
        sys.exit(f"{len(failed)} golden episodes failed: {failed[0]['error']}")
    GOLDEN_CSV.parent.mkdir(parents=True, exist_ok=True)
    with GOLDEN_CSV.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=ROW_FIELDS)
        writer.writeheader()
        writer.writerows(rows)
    print(f"wrote {len(rows)} rows to {GOLDEN_CSV}")


if __name__ == "__main__":
    main()
