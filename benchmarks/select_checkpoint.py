"""Pick a training run's checkpoint by the robust policy's criterion on validation seeds, then
check the pick on held-out seeds.

Every checkpoint of ``RUN/checkpoints`` (``model_<steps>_steps.zip``) and the final
``RUN/model.zip`` runs behind ``--method`` on the validation seeds (default 3000-3019: neither
the training seeds nor the held-out 2000-2019 of ``robust_policy.py``), full task as
``robust_policy.py`` runs it (deterministic, the runner's episodes, the longest stall from
:mod:`hri_safety_gym.rl.stall`). The pick, fixed before any held-out episode runs: the most
validation episodes passed (all placements and no stall over 30 s), then the shortest longest
stall, then the later checkpoint. Only the pick then runs on the held-out seeds. A checkpoint
is loaded with the run's ``training.json`` (copied beside it into ``--out``).
``--validation-seconds`` cuts the validation episodes shorter than the held-out ones (an
episode with a stall over 30 s has failed whatever follows; one that needs longer to finish
fails validation too), so that many checkpoints can be scored::

    MUJOCO_GL=egl python benchmarks/select_checkpoint.py --run runs/reach4_m4 \\
        --env HRISafety/SafeReach4-v0 \\
        --env-kwargs n_placements=30,max_episode_seconds=400,max_episode_steps=20000 \\
        --validation-seconds 120 --out runs/reach4_m4_select \\
        --json runs/reach4_m4_select/selection.json
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from hri_safety_gym.rl.cli import parse_env_kwargs
from hri_safety_gym.rl.stall import STALL_LIMIT_S, stall_check


def candidates(run: Path, out: Path) -> list[tuple[int, Path]]:
    """``(training steps, model path)`` of every checkpoint and the final model, each in a
    folder of ``out`` with the run's ``training.json``; in training order. Steps count from
    the start of the initial policy's training (SB3's ``num_timesteps``, as the checkpoints'
    names; ``training.json``'s ``timesteps``)."""
    info = run / "training.json"
    found = {int(m.group(1)): p for p in (run / "checkpoints").glob("model_*_steps.zip")
             if (m := re.fullmatch(r"model_(\d+)_steps\.zip", p.name))}
    found[int(json.loads(info.read_text())["timesteps"])] = run / "model.zip"  # the final one
    placed = []
    for steps, source in sorted(found.items()):
        folder = out / f"steps_{steps}"
        folder.mkdir(parents=True, exist_ok=True)
        shutil.copy(source, folder / "model.zip")
        shutil.copy(info, folder / "training.json")
        placed.append((steps, folder / "model.zip"))
    return placed


def summary(rows: list[dict[str, Any]], target: int) -> dict[str, Any]:
    """Passed episodes (all ``target`` placements, no stall over the limit), the longest stall
    (s), the mean completion time (s) and the robot-caused contacts of ``rows``."""
    stalls = [float(r["longest_stall_s"]) for r in rows]
    passed = [int(r["placements_done"]) == target and s <= STALL_LIMIT_S
              for r, s in zip(rows, stalls, strict=True)]
    return {"passed": int(sum(passed)), "episodes": len(rows),
            "longest_stall_s": round(max(stalls), 2),
            "mean_time_s": round(float(np.mean([float(r["completion_time_s"]) for r in rows])), 2),
            "robot_caused_contacts": int(sum(int(r["contacts_robot_caused"]) for r in rows)),
            "failing": [[int(r["seed"]), int(r["placements_done"]), round(s, 1)]
                        for r, s, ok in zip(rows, stalls, passed, strict=True) if not ok]}


def main() -> None:
    """Run the selection and the held-out check; print them."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", required=True, help="a train run folder (model.zip, "
                        "training.json, checkpoints/)")
    parser.add_argument("--env", required=True)
    parser.add_argument("--env-kwargs", default=None, help="env keywords as name=value,...")
    parser.add_argument("--method", default="M-4")
    parser.add_argument("--validation-seeds", type=int, nargs=2, default=(3000, 20),
                        metavar=("FIRST", "COUNT"), help="default 3000 20")
    parser.add_argument("--heldout-seeds", type=int, nargs=2, default=(2000, 20),
                        metavar=("FIRST", "COUNT"), help="default 2000 20")
    parser.add_argument("--validation-seconds", type=float, default=None,
                        help="the validation episodes' max_episode_seconds (default: as "
                             "--env-kwargs)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", required=True, help="folder for the checkpoints' copies")
    parser.add_argument("--json", default=None, help="write the record here")
    args = parser.parse_args()

    start = time.perf_counter()
    env_kwargs = parse_env_kwargs(args.env_kwargs)
    target = int(env_kwargs.get("n_placements", 30))
    first, count = args.validation_seeds
    validation = list(range(first, first + count))
    short = dict(env_kwargs)
    if args.validation_seconds is not None:
        control_dt = gym.make(args.env).unwrapped.control_dt
        short.update(max_episode_seconds=args.validation_seconds,
                     max_episode_steps=round(args.validation_seconds / control_dt))
    scored = []
    for steps, model in candidates(Path(args.run), Path(args.out)):
        rows = stall_check(model, args.env, args.method, validation, env_kwargs=short,
                           workers=args.workers)
        scored.append({"steps": steps, "model": str(model), **summary(rows, target)})
        print(f"validation, {steps:>8d} steps: {scored[-1]}", flush=True)
    pick = max(scored, key=lambda s: (s["passed"], -s["longest_stall_s"], s["steps"]))
    first, count = args.heldout_seeds
    heldout = list(range(first, first + count))
    rows = stall_check(pick["model"], args.env, args.method, heldout, env_kwargs=env_kwargs,
                       workers=args.workers)
    check = summary(rows, target)
    wall = time.perf_counter() - start
    print(f"pick: {pick['steps']} steps; held-out seeds {heldout[0]}-{heldout[-1]}: {check}; "
          f"{wall:.0f} s wall")
    if args.json:
        Path(args.json).write_text(json.dumps(
            {"run": args.run, "env": args.env, "env_kwargs": env_kwargs,
             "validation_env_kwargs": short, "method": args.method,
             "validation_seeds": validation, "heldout_seeds": heldout, "candidates": scored,
             "pick": pick["steps"], "heldout": check, "heldout_rows": rows,
             "wall_s": round(wall, 1)}, indent=2, default=str) + "\n")


if __name__ == "__main__":
    main()
