"""CPU time of a method's scaler alone (``SafetyFilter.scale``), over one episode's states.

Runs one episode of the scripted robot (``--env``, ``--human``) under ``--method``, records the
(state, command, dt) of every ``scale`` call, then times ``scale`` on them again ``--repeats``
times with ``time.thread_time`` (this thread's CPU time: other jobs and numpy's BLAS threads do
not count). Prints the minimum and the median over the repeats of the mean microseconds per call.
The env's step (physics, the state build) is not in these figures: ``benchmarks/step_profile.py``
and ``benchmarks/env_step.py`` give those.

    MUJOCO_GL=egl python benchmarks/scaler.py [--env HRISafety/Setup1-v3] [--method GVM-SI]
        [--human scripted] [--steps 1500] [--repeats 7]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import hri_safety_gym  # noqa: F401
from hri_safety_gym.baselines import TrajectoryPolicy
from hri_safety_gym.methods import make_method
from hri_safety_gym.wrappers.filter import outermost_with


def recorded_calls(env: gym.Env, steps: int, seed: int = 0) -> tuple[object, list[tuple]]:
    """The outermost safety filter of ``env`` and the (state, qdot, dt) of its ``scale`` calls
    along one episode of the scripted policy (at most ``steps`` steps)."""
    flt = outermost_with(env, "safety_filter").safety_filter
    calls: list[tuple] = []
    scale = flt.scale

    def recording(state, qdot, dt):
        calls.append((state, np.array(qdot, dtype=float), dt))
        return scale(state, qdot, dt)

    flt.scale = recording
    policy = TrajectoryPolicy(env)
    obs, _ = env.reset(seed=seed)
    for _ in range(steps):
        obs, _, terminated, truncated, _ = env.step(policy.predict(obs)[0])
        if terminated or truncated:
            break
    del flt.scale
    return flt, calls


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="HRISafety/Setup1-v3")
    parser.add_argument("--method", default="GVM-SI")
    parser.add_argument("--human", default="scripted")
    parser.add_argument("--steps", type=int, default=1500)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    env = make_method(args.method, gym.make(args.env, human=args.human))
    flt, calls = recorded_calls(env, args.steps)
    env.close()
    means = []
    for _ in range(args.repeats):
        start = time.thread_time()
        for state, qdot, dt in calls:
            flt.scale(state, qdot, dt)
        means.append((time.thread_time() - start) / len(calls))
    print(f"{args.env} ({args.human} human), {args.method}: {len(calls)} states, scale "
          f"{min(means) * 1e6:.1f} us CPU per call (min of {args.repeats}), median "
          f"{np.median(means) * 1e6:.1f} us")


if __name__ == "__main__":
    main()
