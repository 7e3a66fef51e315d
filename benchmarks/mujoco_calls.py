"""Time ``env.step`` with the compiled MuJoCo calls (``envs/mujoco_c.py``) against the plain path.

Both envs replay the same episode's actions open loop (the scripted robot's commands of one
episode, recorded first), warm, interleaved ``--repeats`` times; the plain env has its
simulation switched to the plain-Python measurement and substeps. Prints the stepping thread's
CPU time per step of each (median and fastest), the median of the paired differences and the
ratio plain / compiled. Both give the same results (``tests/envs/test_mujoco_c.py``).

    MUJOCO_GL=egl python benchmarks/mujoco_calls.py [--env HRISafety/Setup1-v3] [--method M-4]
        [--repeats 7]
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import numpy as np

import hri_safety_gym  # noqa: F401
from hri_safety_gym.baselines import TrajectoryPolicy
from hri_safety_gym.methods import make_method


def make(env_id: str, method: str, compiled: bool) -> gym.Env:
    """The env (behind ``method`` unless "none"), on the compiled or the plain path."""
    env = gym.make(env_id)
    if method != "none":
        env = make_method(method, env)
    if not compiled:
        env.unwrapped.sim._raw = None  # what Simulation does when its views go stale
    return env


def episode_actions(env: gym.Env) -> list[np.ndarray]:
    """The scripted policy's actions of one episode (seed 0)."""
    policy, actions, done = TrajectoryPolicy(env), [], False
    obs, _ = env.reset(seed=0)
    while not done:
        action = policy.predict(obs)[0]
        actions.append(action)
        obs, _, terminated, truncated, _ = env.step(action)
        done = terminated or truncated
    return actions


def step_time(env: gym.Env, actions: list[np.ndarray]) -> float:
    """This thread's CPU seconds per ``env.step`` over ``actions`` from a seed-0 reset."""
    env.reset(seed=0)
    start = time.thread_time()
    for action in actions:
        env.step(action)
    return (time.thread_time() - start) / len(actions)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="HRISafety/Setup1-v3")
    parser.add_argument("--method", default="none")
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    actions = episode_actions(make(args.env, args.method, True))
    envs = {"compiled": make(args.env, args.method, True),
            "plain": make(args.env, args.method, False)}
    times: dict[str, list[float]] = {name: [] for name in envs}
    for env in envs.values():
        step_time(env, actions)  # warm-up
    for _ in range(args.repeats):
        for name, env in envs.items():
            times[name].append(step_time(env, actions) * 1e6)
    print(f"{args.env}, {args.method}: {len(actions)} steps replayed open loop, "
          f"{args.repeats} interleaved runs (CPU time per env.step)")
    for name, values in times.items():
        print(f"  {name:9s} median {statistics.median(values):6.1f} us   fastest "
              f"{min(values):6.1f} us")
    saved = [p - c for p, c in zip(times["plain"], times["compiled"], strict=True)]
    ratios = [p / c for p, c in zip(times["plain"], times["compiled"], strict=True)]
    print(f"  saved per step {statistics.median(saved):.1f} us (median of paired differences), "
          f"plain / compiled {statistics.median(ratios):.2f} (runs {min(ratios):.2f}-"
          f"{max(ratios):.2f})")


if __name__ == "__main__":
    main()
