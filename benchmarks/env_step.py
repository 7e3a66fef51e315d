"""Time ``env.step`` against raw ``mujoco.mj_step``, and the cost of each safety method.

Prints, from one run:

1. the mean time of one control step of the bare env (the policy's time excluded), the mean time
   of the same number of raw physics substeps (one ``mujoco.mj_step`` call each, same actions) on
   the same model from the env's state after reset, and their ratio;
2. the real-time factor of a full episode (400 s of simulated time at most, scripted policy);
3. the mean step time of the env wrapped in each method, and its ratios to the bare env and to
   raw physics.

Times are this process's CPU time (``time.process_time``) by default, so other jobs on the
machine do not inflate them (``--clock wall`` for wall time); the real-time factor is always
simulated over wall seconds.

    MUJOCO_GL=egl python benchmarks/env_step.py [--env HRISafety/Setup1-v2] [--steps 2000]
        [--methods M-3,M-4,GVM-SI,M-4+Withdrawal] [--clock cpu|wall]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import mujoco
import numpy as np

import hri_safety_gym  # noqa: F401
from hri_safety_gym.baselines import TrajectoryPolicy
from hri_safety_gym.methods import make_method

CLOCKS = {"cpu": time.process_time, "wall": time.perf_counter}


def step_time(env: gym.Env, steps: int, clock=time.process_time, warmup: int = 25
              ) -> tuple[float, list[np.ndarray]]:
    """Mean seconds per ``env.step`` (the policy's time excluded) and the actions sent, after
    ``warmup`` untimed steps (compiled kernels and caches ready)."""
    policy = TrajectoryPolicy(env)
    obs, _ = env.reset(seed=0)
    for _ in range(warmup):
        obs, *_ = env.step(policy.predict(obs)[0])
    obs, _ = env.reset(seed=0)
    policy = TrajectoryPolicy(env)
    actions, elapsed = [], 0.0
    for _ in range(steps):
        action, _ = policy.predict(obs)
        actions.append(action)
        start = clock()
        obs, _, terminated, truncated, _ = env.step(action)
        elapsed += clock() - start
        if terminated or truncated:
            obs, _ = env.reset(seed=0)
    return elapsed / steps, actions


def raw_time(env_id: str, actions: list[np.ndarray], clock=time.process_time) -> float:
    """Mean seconds of the substeps of one control step as raw ``mj_step`` calls."""
    env = gym.make(env_id)
    env.reset(seed=0)
    base = env.unwrapped
    model, data = base.sim.model, base.sim.data
    start = clock()
    for action in actions:
        data.ctrl[base.sim.actuator_index] = action
        for _ in range(base.n_substeps):
            mujoco.mj_step(model, data)
    return (clock() - start) / len(actions)


def episode_realtime(env_id: str) -> tuple[float, float, bool]:
    """(simulated s, wall s, terminated) of one full episode with the scripted policy."""
    env = gym.make(env_id)
    policy = TrajectoryPolicy(env)
    obs, _ = env.reset(seed=0)
    start = time.perf_counter()
    terminated = truncated = False
    while not (terminated or truncated):
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, _ = env.step(action)
    wall = time.perf_counter() - start
    return env.unwrapped.time, wall, terminated


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="HRISafety/Setup1-v2")
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--methods", default="M-3,M-4,GVM-SI,M-4+Withdrawal")
    parser.add_argument("--clock", default="cpu", choices=tuple(CLOCKS))
    args = parser.parse_args()
    clock = CLOCKS[args.clock]
    bare, actions = step_time(gym.make(args.env), args.steps, clock)
    raw = raw_time(args.env, actions, clock)
    print(f"{args.env} ({args.clock} time): env.step {bare * 1e6:8.1f} us   raw mj_step x "
          f"substeps {raw * 1e6:8.1f} us   ratio {bare / raw:5.2f}")
    sim_time, wall, terminated = episode_realtime(args.env)
    status = "terminated" if terminated else "truncated"
    print(f"{args.env}: episode {sim_time:6.1f} s simulated ({status}) in {wall:5.2f} s wall, "
          f"real-time factor {sim_time / wall:6.1f}")
    for method in filter(None, args.methods.split(",")):
        wrapped, _ = step_time(make_method(method, gym.make(args.env)), args.steps, clock)
        print(f"{args.env}: {method:15s} step {wrapped * 1e6:8.1f} us   x{wrapped / bare:5.2f} "
              f"of the bare env   {wrapped / raw:5.2f} of raw physics")
    print(f"numpy {np.__version__}, mujoco {mujoco.__version__}")


if __name__ == "__main__":
    main()
