"""Wall time of one evaluation sweep with 1 and with 2 workers, and of the full protocol.

Runs the same sweep (default: setups 1 and 2, every method of the default comparison, one episode)
with ``--workers 1`` and ``--workers 2`` through the evaluation runner, prints both wall times and
the speed-up, the mean wall time per episode of each method and how many episodes ended in a
periodic stall (fast-forwarded), and estimates the wall time of the dissertation's full protocol
(8 setups x 7 methods x 10 episodes) from them. ``--full`` also runs that protocol with 2 workers
and prints its measured wall time; ``--out DIR`` keeps its ``results.csv`` and report there.
``--human stochastic`` runs every sweep with the stochastic human (which cannot be
fast-forwarded: every episode runs its 400 s unless the task finishes).

    MUJOCO_GL=egl python benchmarks/evaluate_scaling.py [--envs Setup1,Setup2] [--methods ...]
        [--human scripted|stochastic] [--full [--out DIR]]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections import defaultdict
from pathlib import Path

from hri_safety_gym.cli import (
    DEFAULT_METHODS,
    EVALUATE_HUMANS,
    FULL_EPISODES,
    expand_envs,
    expand_methods,
)
from hri_safety_gym.evaluation import runner
from hri_safety_gym.evaluation.report import write_report


def sweep(env_ids: list[str], methods: list[str], workers: int, episodes: int = 1,
          human: str = "scripted", out: Path | None = None) -> tuple[float, list[dict]]:
    """Wall time (s) and rows of one sweep (its ``results.csv`` in ``out``, else discarded)."""
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) if out is None else out
        tasks = runner.plan(env_ids, methods, episodes, 0, human=human, out_dir=folder,
                            trace=lambda env_id: False)
        start = time.perf_counter()
        rows = runner.run(tasks, folder / "results.csv", workers=workers, progress=False)
        return time.perf_counter() - start, rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", default="Setup1,Setup2")
    parser.add_argument("--methods", default=DEFAULT_METHODS)
    parser.add_argument("--human", default="scripted", choices=EVALUATE_HUMANS)
    parser.add_argument("--full", action="store_true", help="also run the full protocol")
    parser.add_argument("--out", type=Path, help="keep the full protocol's results and report")
    args = parser.parse_args()
    env_ids, methods = expand_envs(args.envs), expand_methods(args.methods)
    one, rows = sweep(env_ids, methods, 1, human=args.human)
    two, _ = sweep(env_ids, methods, 2, human=args.human)
    print(f"{len(rows)} episodes: 1 worker {one:7.1f} s, 2 workers {two:7.1f} s, "
          f"speed-up x{one / two:4.2f}")
    per_method: dict[str, list[float]] = defaultdict(list)
    for row in rows:
        per_method[row["method"]].append(float(row["wall_time_s"]))
    stalled: dict[str, int] = defaultdict(int)
    for row in rows:
        stalled[row["method"]] += float(row["fast_forward_s"]) > 0
    for method, walls in per_method.items():
        print(f"  {method:15s} {statistics.fmean(walls):7.1f} s per episode, "
              f"{stalled[method]}/{len(walls)} fast-forwarded")
    episode = sum(statistics.fmean(w) for w in per_method.values())  # one episode of each method
    full = 8 * 10 * episode / (one / two)
    print(f"full protocol (8 setups x {len(methods)} methods x 10 episodes) with 2 workers: "
          f"about {full / 60:5.1f} min (estimated from these setups)")
    if args.full:
        if args.out is not None:
            args.out.mkdir(parents=True, exist_ok=True)
        wall, rows = sweep(expand_envs("Setup1-8"), methods, 2, episodes=FULL_EPISODES,
                           human=args.human, out=args.out)
        forwarded = sum(float(r["fast_forward_s"]) > 0 for r in rows)
        failed = sum(r["status"] != "ok" for r in rows)
        print(f"full protocol ({args.human} human), measured: {len(rows)} episodes "
              f"({forwarded} fast-forwarded, {failed} failed) with 2 workers in "
              f"{wall / 60:5.1f} min")
        if args.out is not None:
            settings = {"envs": "Setup1-8", "methods": args.methods,
                        "episodes": FULL_EPISODES, "seed": 0, "human": args.human,
                        "sensor": "suit", "policy": "scripted", "wall time (min)":
                        f"{wall / 60:.1f}"}
            results = runner.read_results(args.out / "results.csv")
            print(f"report: {write_report(args.out, results, settings)}")


if __name__ == "__main__":
    main()
