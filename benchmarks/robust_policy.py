"""The robust shipped policy's criterion: 30 of 30 placements behind M-4 with the stochastic
human on held-out seeds, and no stall (time without a placement) longer than 30 s.

Every episode runs through the evaluation runner (the code of ``evaluate --policy``), full
length (30 placements, at most 400 s), deterministic; the stall is measured by
:mod:`hri_safety_gym.rl.stall`. Prints one line per seed and a summary; ``--json`` writes the
rows::

    MUJOCO_GL=egl python benchmarks/robust_policy.py --seeds 20 --workers 2

``--env-kwargs`` changes the task (e.g. a safe-RL preset's fixed 20 s episodes to the 30
placements: ``--env HRISafety/SafeReach4-v0 --env-kwargs
n_placements=30,max_episode_seconds=120,max_episode_steps=6000``); the criterion is then all of
its ``n_placements``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from hri_safety_gym.rl.cli import parse_env_kwargs
from hri_safety_gym.rl.policy import ROBUST_POLICY
from hri_safety_gym.rl.stall import STALL_LIMIT_S, stall_check


def main() -> None:
    """Run the check and print it."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", default=str(ROBUST_POLICY))
    parser.add_argument("--env", default="HRISafety/Setup1-v3")
    parser.add_argument("--method", default="M-4")
    parser.add_argument("--seeds", type=int, default=20, help="number of seeds (default 20)")
    parser.add_argument("--first-seed", type=int, default=2000,
                        help="first held-out seed (default 2000; training used 0-99)")
    parser.add_argument("--env-kwargs", default=None,
                        help="env keywords as name=value,... (default none)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", default=None, help="write the rows here")
    args = parser.parse_args()

    start = time.perf_counter()
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    env_kwargs = parse_env_kwargs(args.env_kwargs)
    target = int(env_kwargs.get("n_placements", 30))
    rows = stall_check(args.policy, args.env, args.method, seeds, env_kwargs=env_kwargs,
                       workers=args.workers)
    wall = time.perf_counter() - start
    print(f"{'seed':>5} {'placements':>10} {'time (s)':>9} {'longest stall (s)':>17} "
          f"{'mean scale':>10} {'robot-caused contacts':>21}")
    for r in rows:
        print(f"{r['seed']:>5} {r['placements_done']:>10} {float(r['completion_time_s']):>9.1f} "
              f"{r['longest_stall_s']:>17.1f} {float(r['mean_scale']):>10.2f} "
              f"{r['contacts_robot_caused']:>21}")
    done = [int(r["placements_done"]) == target for r in rows]
    stalls = np.array([r["longest_stall_s"] for r in rows])
    ok = all(done) and stalls.max() <= STALL_LIMIT_S
    print(f"{sum(done)}/{len(rows)} episodes with {target}/{target} placements; longest stall "
          f"{stalls.max():.1f} s (limit {STALL_LIMIT_S:.0f} s); completion time "
          f"{np.mean([float(r['completion_time_s']) for r in rows]):.1f} s on average; "
          f"{'PASS' if ok else 'FAIL'}; {wall:.0f} s wall")
    if args.json:
        Path(args.json).write_text(json.dumps(
            {"policy": args.policy, "env": args.env, "env_kwargs": env_kwargs,
             "method": args.method, "seeds": seeds,
             "pass": bool(ok), "wall_s": round(wall, 1), "rows": rows}, indent=2,
            default=str) + "\n")


if __name__ == "__main__":
    main()
