"""The parking search: Withdrawal's parking position in ``HRISafety/Setup3-v3``, searched openly.

    MUJOCO_GL=egl python benchmarks/parking_search.py [--out docs/parking_search.csv] \
        [--cap 150] [--passes first,refine] [--only NAMES] [--append]

Section 3.2 does not give the parking position; it gives what it is for. The constraints a
candidate must meet, and the sentences they come from:

- *Away from the human, within the release logic.* "TakeOut places the end-effector in a safer
  location." "Once the end-effector has increased the distance to the human, the PlaceBack
  phase starts." "F^parking attracts the end-effector to a fixed position, where we assume it
  is safe to park the end-effector." "We set F^parking as a constant force to make the
  end-effector converge to the parking position." (eq. 3.7) An end-effector that reaches the
  parking position must therefore have increased its distance to the human enough for
  PlaceBack to start: the parking position's clearance to the human (the wrapper's measure,
  the end-effector point's surface clearance, :func:`clearance`) is at least the release
  distance (``WithdrawalParams.release_distance``, D_max = 0.30 m) at every sample of the
  scripted human's cycle (4 s at 50 Hz, seeds 0-9). Below that, TakeOut can only end when
  the human happens to move away.
- *Reachable.* The parking position is "a fixed position" the end-effector converges to, so
  the right arm must reach it: the position IK (:func:`~hri_safety_gym.envs.tasks.
  reach_configurations`, joint limits) puts the right end-effector there.
- The grid stays at or above the robot's target plane (0.20 m above the 0.70 m table) and in
  front of the robot's chest (x >= 0.15 m), on the robot's side of the table.

The grid (:data:`PASSES`, robot frame, m), in two passes:

- ``first``: x 0.15, 0.20, 0.25; y -0.08, -0.20, -0.32, -0.44; z 0.95, 1.10 (24 candidates;
  :data:`~hri_safety_gym.wrappers.withdrawal.DEFAULT_PARKING` is one of them);
- ``refine``, run because no first-pass candidate completed all ten seeds: a finer grid around
  the first-pass candidates that completed the most seeds (y -0.20, x 0.15-0.20): x 0.15,
  0.20; y -0.14, -0.17, -0.23, -0.26; z 0.95, 1.025, 1.10 (24 candidates).

Each valid candidate runs M-4+Withdrawal on setup 3 of the v3 ids (its v2 layout with
the candidate as ``parking_position``), scripted human, seeds 0-9 (the full protocol's), each
episode cut at ``--cap`` s (150 s; the full protocol cuts at 400 s), the runner's
fast-forward on; a candidate stops at its first episode that does not complete its 30
placements. The candidates whose seed 0 did not complete within 150 s are run again with the
full protocol's 400 s limit (``--cap 400 --only NAMES --append``, rows with ``cap_s`` 400): a
150 s cut is not always a lock (P+0.150-0.320+0.950 completes seed 0 in 241.7 s).

Criterion, fixed before the search (:func:`select`, over both passes): the most completed
episodes (of 10), then the smallest mean completion time, then the smallest distance from
``DEFAULT_PARKING``. A chosen position would then be run on the full protocol
(``hri-safety-gym evaluate --full --envs Setup3``) before a layout took it.

Outcome (``docs/parking_search.csv``, ``docs/layouts.md``): no candidate completes all ten
seeds, so no layout gives a parking position and Withdrawal keeps ``DEFAULT_PARKING``.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import os
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
import numpy as np

import hri_safety_gym  # noqa: F401
from hri_safety_gym.envs.layouts import SETUPS_V2
from hri_safety_gym.envs.tasks import reach_configurations
from hri_safety_gym.errors import ParameterError
from hri_safety_gym.evaluation.runner import EpisodeTask, run_episode
from hri_safety_gym.safety import WithdrawalParams
from hri_safety_gym.wrappers import read_safety_state
from hri_safety_gym.wrappers.withdrawal import DEFAULT_PARKING

ENV_ID = "HRISafety/Setup3-v3"
METHOD = "M-4+Withdrawal"
SEEDS = tuple(range(10))
RELEASE = WithdrawalParams().release_distance
FIELDS = ("candidate", "pass", "cap_s", "x", "y", "z", "distance_from_default_m", "reachable",
          "min_clearance_m", "status", "episodes_run", "completed", "mean_time_s",
          "times_s", "chosen", "reason")


PASSES: dict[str, tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]] = {
    "first": ((0.15, 0.20, 0.25), (-0.08, -0.20, -0.32, -0.44), (0.95, 1.10)),
    "refine": ((0.15, 0.20), (-0.14, -0.17, -0.23, -0.26), (0.95, 1.025, 1.10)),
}
"""The x, y and z values (m, robot frame) of each pass's grid."""


def candidates(name: str) -> list[tuple[float, float, float]]:
    """The parking positions (m, robot frame) of the pass ``name``."""
    return list(itertools.product(*PASSES[name]))  # type: ignore[arg-type]


def clearance(position: np.ndarray, seeds: tuple[int, ...] = SEEDS) -> float:
    """The smallest surface clearance (m) of the right end-effector point at ``position`` to the
    scripted human over one cycle of its motion, for each seed (the wrapper's measure:
    point-to-capsule axis distance minus the capsule's and the end-effector's radii)."""
    env = gym.make(ENV_ID, human="scripted")
    base = env.unwrapped
    smallest = np.inf
    for seed in seeds:
        env.reset(seed=seed)
        state = read_safety_state(env)
        point = state.robot_point_names.index("r_ee")
        radius = 0.0 if state.robot_radii is None else float(state.robot_radii[point])
        period = getattr(base.motion, "repeat_period", None) or 4.0
        for t in np.arange(0.0, period, 0.02):
            ends = base.motion.endpoints(float(t))
            a, b = ends[:, 0], ends[:, 1]
            ab = b - a
            s = np.clip(np.einsum("ij,ij->i", position - a, ab)
                        / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12), 0.0, 1.0)
            axis = np.linalg.norm(position - (a + s[:, None] * ab), axis=1)
            smallest = min(smallest, float((axis - state.human_radii).min() - radius))
    env.close()
    return smallest


def reachable(position: np.ndarray) -> bool:
    """Whether the right arm's position IK puts the end-effector at ``position``."""
    try:
        reach_configurations(position[None], side="r")
    except ParameterError:
        return False
    return True


def run_candidate(position: tuple[float, float, float], cap: float) -> list[float | None]:
    """Completion times (s; None: not completed within ``cap``) of the seeds, up to and with
    the first one that does not complete."""
    layout = replace(SETUPS_V2[2], parking_position=position)
    times: list[float | None] = []
    for seed in SEEDS:
        row = run_episode(EpisodeTask(ENV_ID, METHOD, episode=seed, seed=seed,
                                      env_kwargs={"layout": layout,
                                                  "max_episode_seconds": cap}))
        if row["status"] != "ok":
            raise RuntimeError(row["error"])
        done = int(row["placements_done"] or 0) == 30 and not row["truncated"]
        times.append(float(row["completion_time_s"]) if done else None)
        if not done:
            break
    return times


def select(rows: list[dict]) -> dict | None:
    """The chosen candidate: most completed episodes, then the smallest mean completion time,
    then the nearest to ``DEFAULT_PARKING``; None when no candidate completes all ten."""
    ran = [r for r in rows if r["status"] == "ran" and r["completed"] == len(SEEDS)]
    if not ran:
        return None
    return min(ran, key=lambda r: (-r["completed"], r["mean_time_s"],
                                   r["distance_from_default_m"]))


def search(passes: list[str], cap: float, only: set[str] | None = None) -> list[dict]:
    """Every candidate of the passes (those named in ``only``, if given) with its checks and
    outcome."""
    rows = []
    for pass_, position in ((n, c) for n in passes for c in candidates(n)):
        p = np.asarray(position)
        name = "P" + "".join(f"{v:+.3f}" for v in position)
        if only is not None and name not in only:
            continue
        row: dict = {"candidate": name, "pass": pass_, "cap_s": cap,
                     "x": position[0], "y": position[1], "z": position[2],
                     "distance_from_default_m": round(float(np.linalg.norm(
                         p - np.asarray(DEFAULT_PARKING))), 3),
                     "reachable": reachable(p), "min_clearance_m": round(clearance(p), 3),
                     "status": "rejected", "episodes_run": 0, "completed": 0,
                     "mean_time_s": "", "times_s": "", "chosen": "", "reason": ""}
        if not row["reachable"]:
            row["reason"] = "the right arm cannot reach it"
        elif row["min_clearance_m"] < RELEASE:
            row["reason"] = (f"within the release distance of the human "
                             f"({row['min_clearance_m']:.3f} m < {RELEASE:.2f} m)")
        else:
            start = time.perf_counter()
            times = run_candidate(position, cap)
            done = [t for t in times if t is not None]
            row.update(status="ran", episodes_run=len(times), completed=len(done),
                       mean_time_s=round(float(np.mean(done)), 2) if done else "",
                       times_s=" ".join("cut" if t is None else f"{t:.2f}" for t in times))
            if len(done) < len(times):
                row["reason"] = (f"seed {SEEDS[len(times) - 1]} not completed within "
                                 f"{cap:g} s")
            print(f"{name}: {row['times_s']} ({time.perf_counter() - start:.0f} s)", flush=True)
        rows.append(row)
    chosen = select(rows)
    for row in rows:
        if row is chosen:
            row["chosen"], row["reason"] = "chosen", "chosen"
        elif row["status"] == "ran" and not row["reason"]:
            row["reason"] = "slower, or farther from the default"
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("docs/parking_search.csv"))
    parser.add_argument("--cap", type=float, default=150.0,
                        help="episode time limit of the search (s)")
    parser.add_argument("--passes", default="first,refine",
                        help=f"comma-separated passes among {', '.join(PASSES)}")
    parser.add_argument("--only", help="comma-separated candidate names (default: all)")
    parser.add_argument("--append", action="store_true",
                        help="append the rows to --out instead of writing it anew")
    args = parser.parse_args()
    rows = search(args.passes.split(","), args.cap,
                  None if args.only is None else set(args.only.split(",")))
    with args.out.open("a" if args.append else "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=FIELDS)
        if not args.append:
            writer.writeheader()
        writer.writerows(rows)
    chosen = select(rows)
    print("chosen:", "none completes 10/10" if chosen is None else chosen["candidate"])


if __name__ == "__main__":
    main()
