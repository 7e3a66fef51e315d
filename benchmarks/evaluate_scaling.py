"""Wall time of one evaluation sweep with 1 and with 2 workers, and the full protocol's estimate.

Runs the same sweep (default: setups 1 and 2, every method of the default comparison, one episode)
with ``--workers 1`` and ``--workers 2`` through the evaluation runner, prints both wall times and
the speed-up, and estimates the wall time of the dissertation's full protocol (8 setups x 7
methods x 10 episodes) from the measured mean time per (setup, method) episode.

    MUJOCO_GL=egl python benchmarks/evaluate_scaling.py [--envs Setup1,Setup2] [--methods ...]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections import defaultdict
from pathlib import Path

from hri_safety_gym.baselines import runner
from hri_safety_gym.cli import DEFAULT_METHODS, expand_envs, expand_methods


def sweep(env_ids: list[str], methods: list[str], workers: int) -> tuple[float, list[dict]]:
    """Wall time (s) and rows of one sweep."""
    with tempfile.TemporaryDirectory() as tmp:
        tasks = runner.plan(env_ids, methods, 1, 0, out_dir=Path(tmp),
                            trace=lambda env_id: False)
        start = time.perf_counter()
        rows = runner.run(tasks, Path(tmp) / "results.csv", workers=workers, progress=False)
        return time.perf_counter() - start, rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", default="Setup1,Setup2")
    parser.add_argument("--methods", default=DEFAULT_METHODS)
    args = parser.parse_args()
    env_ids, methods = expand_envs(args.envs), expand_methods(args.methods)
    one, rows = sweep(env_ids, methods, 1)
    two, _ = sweep(env_ids, methods, 2)
    print(f"{len(rows)} episodes: 1 worker {one:7.1f} s, 2 workers {two:7.1f} s, "
          f"speed-up x{one / two:4.2f}")
    per_method: dict[str, list[float]] = defaultdict(list)
    for row in rows:
        per_method[row["method"]].append(float(row["wall_time_s"]))
    for method, walls in per_method.items():
        print(f"  {method:15s} {statistics.fmean(walls):7.1f} s per episode")
    episode = sum(statistics.fmean(w) for w in per_method.values())  # one episode of each method
    full = 8 * 10 * episode / (one / two)
    print(f"full protocol (8 setups x {len(methods)} methods x 10 episodes) with 2 workers: "
          f"about {full / 60:5.1f} min (estimated from these setups)")


if __name__ == "__main__":
    main()
