"""Size the safe-RL table's budget: time short runs of each agent, two at a time as the table
runs them, with one env and with the batched vector env, then one run's evaluation.

Per ``--n-envs`` value, the agents of :data:`~hri_safety_gym.rl.table.AGENTS` train
``--timesteps`` steps each on ``--task``, two runs at a time (the table's ``--jobs 2``), from the
table's initial policy; prints each run's training steps per second (``training.json``) and its
whole wall time (env building and the warm start included). Then two runs' evaluations (their
held-out episodes, bare and behind M-4) at a time. Finally the timesteps per run that fit
``--minutes`` for the whole table (both presets, 3 seeds)::

    MUJOCO_GL=egl python benchmarks/rl_table_budget.py --out /tmp/budget --json budget.json
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from hri_safety_gym.envs import SAFE_RL_IDS
from hri_safety_gym.rl.table import (
    AGENTS,
    SEEDS,
    TableRun,
    TableSettings,
    evaluate_run,
    train_run,
)
from hri_safety_gym.rl.train import INFO_FILE


def timed_train(run: TableRun, settings: TableSettings) -> dict[str, Any]:
    """Train one run; its steps per second and its whole wall time (s)."""
    start = time.perf_counter()
    train_run(run, settings)
    wall = time.perf_counter() - start
    info = json.loads((run.out_dir / INFO_FILE).read_text())
    return {"agent": run.agent, "n_envs": settings.n_envs,
            "steps": info["run_timesteps"], "steps_per_s": info["timings"]["steps_per_s"],
            "learn_s": info["timings"]["train_wall_s"], "wall_s": round(wall, 1)}


def timed_eval(run: TableRun, settings: TableSettings) -> float:
    """Evaluate one run; the wall time (s)."""
    start = time.perf_counter()
    evaluate_run(run, settings)
    return time.perf_counter() - start


def main() -> None:
    """Measure, print, and size the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="run folder (required)")
    parser.add_argument("--task", default=SAFE_RL_IDS[0], help="preset (default SafeReach4)")
    parser.add_argument("--timesteps", type=int, default=4096, help="steps per run (default 4096)")
    parser.add_argument("--n-envs", nargs="+", type=int, default=[1, 2],
                        help="envs per run to time (default 1 2)")
    parser.add_argument("--minutes", type=float, default=50.0,
                        help="wall time for the whole table (default 50)")
    parser.add_argument("--json", default=None, help="write the timings here (default none)")
    args = parser.parse_args()
    ctx = multiprocessing.get_context("forkserver")
    out = Path(args.out)
    record: dict[str, Any] = {"timesteps": args.timesteps, "task": args.task, "train": []}
    for n_envs in args.n_envs:
        settings = TableSettings(args.timesteps, n_envs)
        runs = [TableRun(a, args.task, 0, out / f"n{n_envs}" / a.replace(" ", "_"))
                for a in AGENTS]
        with ProcessPoolExecutor(2, mp_context=ctx) as pool:
            rows = list(pool.map(timed_train, runs, [settings] * len(runs)))
        for row in rows:
            print(json.dumps(row), flush=True)
        record["train"] += rows
    settings = TableSettings(args.timesteps, args.n_envs[0])
    evaluated = [TableRun(a, args.task, 0, out / f"n{args.n_envs[0]}" / a.replace(" ", "_"))
                 for a in list(AGENTS)[:2]]
    with ProcessPoolExecutor(2, mp_context=ctx) as pool:
        record["eval_wall_s"] = [round(t, 1) for t in pool.map(timed_eval, evaluated,
                                                                [settings] * 2)]
    episodes = len(settings.eval_seeds) * len(settings.eval_methods)
    print(f"evaluation of 2 runs at a time ({episodes} episodes each): "
          f"{record['eval_wall_s']} s", flush=True)
    # the table: per preset one start run (evaluated only) and len(AGENTS) x 3 trained runs
    n_runs = len(AGENTS) * len(SEEDS) * len(SAFE_RL_IDS)
    n_evals = n_runs + len(SAFE_RL_IDS)
    eval_s = n_evals * max(record["eval_wall_s"]) / 2
    for n_envs in args.n_envs:
        rows = [r for r in record["train"] if r["n_envs"] == n_envs]
        rate = sum(r["steps_per_s"] for r in rows) / len(rows)
        overhead = sum(r["wall_s"] - r["learn_s"] for r in rows) / len(rows)
        train_s = args.minutes * 60.0 - eval_s - n_runs * overhead / 2
        steps = int(train_s * 2 / n_runs * rate)
        record[f"timesteps_per_run_n{n_envs}"] = steps
        print(f"n_envs {n_envs}: mean {rate:.0f} steps/s per run (2 at a time), overhead "
              f"{overhead:.0f} s per run; {n_runs} runs + {n_evals} evaluations in "
              f"{args.minutes:.0f} min: {steps} steps per run", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(record, indent=1) + "\n")


if __name__ == "__main__":
    main()
