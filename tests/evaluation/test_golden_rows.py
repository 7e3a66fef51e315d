"""Optimisations change no result: a small protocol against rows recorded before them.

The rows are ``tests/data/golden_rows.csv`` (re-record with ``python -m tests.evaluation.golden``
only in a commit that names the change that moved them). Every column but wall time must match:
text and integers exactly, floats to 1e-9 relative (the same MuJoCo build is deterministic;
the tolerance only absorbs the last digit of a float printed on another CPU).
"""

import csv
import math

import pytest

from tests.evaluation.golden import GOLDEN_CSV, IGNORED, run_golden


def _same(recorded: str, now: str) -> bool:
    if recorded == now:
        return True
    try:
        a, b = float(recorded), float(now)
    except ValueError:
        return False
    return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)


@pytest.fixture(scope="module")
def rows_now() -> list[dict[str, str]]:
    return run_golden()


def test_golden_protocol_gives_the_recorded_rows(rows_now):
    with GOLDEN_CSV.open() as f:
        recorded = list(csv.DictReader(f))
    assert len(rows_now) == len(recorded)
    differences = [
        f"{r['env']} {r['method']} {r['human']}: {key} {r[key]!r} -> {n[key]!r}"
        for r, n in zip(recorded, rows_now, strict=True)
        for key in r if key not in IGNORED and not _same(r[key], n[key])
    ]
    assert not differences, "\n".join(differences)


def test_golden_protocol_is_not_blind(rows_now):
    """The recorded rows hold contacts of both kinds, placements and filter slowdowns, so a
    change to any of them shows."""
    assert any(int(r["contacts_robot_caused"]) > 0 for r in rows_now)
    assert any(int(r["contacts_human_caused"]) > 0 for r in rows_now)
    assert any(r["placements_done"] not in ("", "0") for r in rows_now)
    assert any(float(r["mean_scale"]) < 1.0 for r in rows_now)
