"""Where a control step's CPU time goes: the env's parts, timed inside one replayed episode.

Records the scripted robot's commands of one episode (``--env``, ``--method``), replays them, and
times the main parts of the step with ``time.thread_time`` around each call (this thread's CPU time:
other jobs and numpy's BLAS threads do not count; each timer adds well under a microsecond).
Prints the mean CPU microseconds per control step of every part, its calls per step, and the
whole step. Parts nest: ``physics`` and ``measurement`` are inside ``HRIEnv.step``, which is
inside the filter wrapper's step.

    MUJOCO_GL=egl python benchmarks/step_profile.py [--env HRISafety/Setup1-v3] [--method M-4]
"""

from __future__ import annotations

import argparse
import collections
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np

import hri_safety_gym.envs.base as env_base
from hri_safety_gym.baselines import TrajectoryPolicy
from hri_safety_gym.envs.human.motion import Table
from hri_safety_gym.envs.simulation import Simulation
from hri_safety_gym.methods import make_method
from hri_safety_gym.wrappers.filter import SafetyFilterWrapper

PARTS: tuple[tuple[object, str, str], ...] = (
    (SafetyFilterWrapper, "step", "filter wrapper step (all below)"),
    (SafetyFilterWrapper, "filter_command", "  filter: state + scaler"),
    (env_base.HRIEnv, "_measure_state", "    safety state build"),
    (env_base.HRIEnv, "step", "HRIEnv.step (all below)"),
    (Simulation, "step", "  physics (mj_step)"),
    (Simulation, "place_step_and_measure", "  far from the human: poses, steps, measurement"),
    (Simulation, "substeps", "  near the human: compiled substeps, mocap writes"),
    (Simulation, "measure", "  measurement on its own (near the human, after contacts)"),
    (Simulation, "contact_report", "  contact report"),
    (Simulation, "set_human", "  mocap write"),
    (Table, "endpoints", "  human end points"),
    (Table, "velocities", "  human velocities"),
    (env_base, "mocap_poses", "  mocap poses"),
    (env_base.HRIEnv, "_observation", "  observation"),
    (env_base.HRIEnv, "_info", "  info"),
)
"""(owner, attribute, label) of every timed part."""


def instrument(owner: object, name: str, label: str, totals: collections.Counter,
               calls: collections.Counter) -> None:
    """Replace ``owner.name`` by a version that adds its CPU time to ``totals[label]``."""
    inner: Callable = getattr(owner, name)

    def timed(*args, **kwargs):
        start = time.thread_time()
        try:
            return inner(*args, **kwargs)
        finally:
            totals[label] += time.thread_time() - start
            calls[label] += 1

    setattr(owner, name, timed)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="HRISafety/Setup1-v3")
    parser.add_argument("--method", default="none")
    parser.add_argument("--steps", type=int, default=1500)
    args = parser.parse_args()
    env = make_method(args.method, gym.make(args.env))
    policy = TrajectoryPolicy(env)
    obs, _ = env.reset(seed=0)
    actions = []
    for _ in range(args.steps):
        action, _ = policy.predict(obs)
        actions.append(np.asarray(action))
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    totals: collections.Counter = collections.Counter()
    calls: collections.Counter = collections.Counter()
    for owner, name, label in PARTS:
        instrument(owner, name, label, totals, calls)
    env.reset(seed=0)
    totals.clear()
    calls.clear()
    start = time.thread_time()
    for action in actions:
        env.step(action)
    whole = (time.thread_time() - start) / len(actions)
    print(f"{args.env}, {args.method}: {len(actions)} steps, {whole * 1e6:.1f} us CPU per "
          "env.step (timers included)")
    for _, _, label in PARTS:
        if calls[label]:
            print(f"  {label:58s} {totals[label] / len(actions) * 1e6:7.1f} us "
                  f"({calls[label] / len(actions):.2f} calls/step)")


if __name__ == "__main__":
    main()
