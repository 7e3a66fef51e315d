"""Time ``env.step`` (no filter) against raw ``mujoco.mj_step`` on the same model.

Prints, from one run: the mean time of one control step of the env, the mean time of the same
number of raw physics substeps (one ``mujoco.mj_step`` call each, same actions) on the same model
from the env's state after reset, their ratio, and the real-time factor of a full Setup episode
(400 s of simulated time at most) driven by the scripted policy.

    python benchmarks/env_step.py [--env HRISafety/Setup1-v0] [--steps 2000]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import mujoco
import numpy as np

import hri_safety_gym  # noqa: F401
from hri_safety_gym.baselines import TrajectoryPolicy


def time_steps(env_id: str, steps: int) -> tuple[float, float]:
    """Mean seconds per env.step (the policy's time excluded) and per equivalent block of raw
    mj_step calls."""
    env = gym.make(env_id)
    base = env.unwrapped
    policy = TrajectoryPolicy(env)
    obs, _ = env.reset(seed=0)
    start_state = mujoco.MjData(base.sim.model)
    mujoco.mj_copyData(start_state, base.sim.model, base.sim.data)
    actions = []
    env_time = 0.0
    for _ in range(steps):
        action, _ = policy.predict(obs)
        actions.append(action)
        start = time.perf_counter()
        obs, _, terminated, truncated, _ = env.step(action)
        env_time += time.perf_counter() - start
        if terminated or truncated:
            obs, _ = env.reset(seed=0)
    env_time /= steps
    model, data = base.sim.model, start_state  # the env's state after reset, human standing still
    start = time.perf_counter()
    for action in actions:
        data.ctrl[base.sim.actuator_index] = action
        for _ in range(base.n_substeps):
            mujoco.mj_step(model, data)
    raw_time = (time.perf_counter() - start) / steps
    env.close()
    return env_time, raw_time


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
    sim_time = env.unwrapped.time
    env.close()
    return sim_time, wall, terminated


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="HRISafety/Setup1-v0")
    parser.add_argument("--steps", type=int, default=2000)
    args = parser.parse_args()
    env_time, raw_time = time_steps(args.env, args.steps)
    print(f"{args.env}: env.step {env_time * 1e6:8.1f} us   raw mj_step x substeps "
          f"{raw_time * 1e6:8.1f} us   ratio {env_time / raw_time:5.2f}")
    sim_time, wall, terminated = episode_realtime(args.env)
    status = "terminated" if terminated else "truncated"
    print(f"{args.env}: episode {sim_time:6.1f} s simulated ({status}) in {wall:5.2f} s wall, "
          f"real-time factor {sim_time / wall:6.1f}")
    print(f"numpy {np.__version__}, mujoco {mujoco.__version__}")


if __name__ == "__main__":
    main()
