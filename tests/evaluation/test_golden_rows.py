"""Optimisations change no result: a small protocol against stored rows.

The rows are ``tests/data/golden_rows.csv`` (re-record with ``python -m tests.evaluation.golden``
only in a commit that names the change that moved them). Every column but wall time must match:
text and integers exactly, floats to 1e-6 relative (1e-9 absolute).

The same MuJoCo build on the same CPU is deterministic, and there the rows come back bit for
bit. Across CPUs they do not: on an AMD EPYC the rows recorded on another CPU came back
with one penetrating TC-4 episode 1.7e-7 relative off in its minimum distance (6.6e-10 m) and
9e-9 in its peak force, with MuJoCo 4.0.1 and 4.1.0 alike. The tolerance is about six times
that drift and far below what a verdict resolves (on a 1 m distance it is 1 um);
an optimisation that changes a formula, an order of events or a step count moves a column far
more. The bit-for-bit check of an optimisation is the full protocol on one machine (see
``docs/performance.md``).
"""

import csv
import math

import pytest

from tests.evaluation.golden import GOLDEN_CSV, IGNORED, run_golden

pytestmark = pytest.mark.slow

REL_TOL = 1e-6
"""Relative tolerance on floats: about six times the drift seen across CPUs (module docstring)."""
ABS_TOL = 1e-9
"""Absolute tolerance (m, N, s) for values near 0."""


def _same(recorded: str, now: str) -> bool:
    if recorded == now:
        return True
    try:
        a, b = float(recorded), float(now)
    except ValueError:
        return False
    return math.isclose(a, b, rel_tol=REL_TOL, abs_tol=ABS_TOL)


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


def _blas_threads() -> int:
    from threadpoolctl import threadpool_info

    return max(i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas")


def test_pool_workers_run_one_blas_thread_and_give_the_same_rows(rows_now):
    """The runner's episode workers limit BLAS to one thread (it would spin on the other
    worker's core), and their rows equal the in-process rows, every column but wall time."""
    from hri_safety_gym.evaluation.runner import run_episode
    from hri_safety_gym.evaluation.workers import worker_pool
    from tests.evaluation.golden import golden_tasks

    tasks = [t for t in golden_tasks() if t.env_id == "HRISafety/TC4-v3"][:2]
    with worker_pool(2) as pool:
        assert pool.submit(_blas_threads).result() == 1
        rows = list(pool.map(run_episode, tasks))
    want = [r for r in rows_now if r["env"] == "TC4-v3"][:2]
    for row, recorded in zip(rows, want, strict=True):
        assert {k: str(v) for k, v in row.items() if k not in IGNORED} == \
            {k: v for k, v in recorded.items() if k not in IGNORED}
