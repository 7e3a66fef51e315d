"""Choose ``simulation.MEASURE_SLACK``: the measurement's cost and second passes for each slack.

Records the states (joint positions, the human's mocap poses) of one scripted-policy episode
per env, then replays the measurement over them with each slack, as the env runs it (each
measurement starts from the previous one's closest pair). Prints, per env, the largest increase
of the closest distance in one control step, and per slack the mean CPU microseconds of
``Simulation.measure`` and how many measurements needed the second, full pass. The slack
changes neither of the measurement's results (``tests/envs/test_measure.py``), only its speed.

    python benchmarks/measure_slack.py [--slacks 0.15,0.08,0.05,0.03,0.02,0.01] [--repeats 3]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import hri_safety_gym.envs.simulation as simulation
from hri_safety_gym.baselines import TrajectoryPolicy

ENVS = (("HRISafety/Setup1-v3", "scripted"), ("HRISafety/Setup1-v3", "stochastic"),
        ("HRISafety/Setup7-v3", "stochastic"), ("HRISafety/TC4-v3", "scripted"))


def record(env_id: str, human: str, steps: int) -> tuple[gym.Env, list, np.ndarray]:
    """The env, the states (qpos, mocap_pos, mocap_quat) of its first ``steps`` control steps
    and the closest distances (m) measured along them (from ``reset(seed=0)``)."""
    env = gym.make(env_id, human=human)
    policy = TrajectoryPolicy(env)
    obs, info = env.reset(seed=0)
    data = env.unwrapped.sim.data
    states, distances = [], [info["hri"]["min_distance"]]
    for _ in range(steps):
        obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        states.append((data.qpos.copy(), data.mocap_pos.copy(), data.mocap_quat.copy()))
        distances.append(info["hri"]["min_distance"])
        if terminated or truncated:
            break
    return env, states, np.array(distances)


def replay(env: gym.Env, states: list, slack: float) -> tuple[float, int]:
    """(mean CPU us of a measurement, measurements with the second pass) over ``states``."""
    sim = env.unwrapped.sim
    data = sim.data
    simulation.MEASURE_SLACK = slack
    sim.closest, elapsed, second = None, 0.0, 0
    for qpos, mocap_pos, mocap_quat in states:
        data.qpos[:], data.mocap_pos[:], data.mocap_quat[:] = qpos, mocap_pos, mocap_quat
        before = sim.closest
        start = time.thread_time()
        sim.measure()
        elapsed += time.thread_time() - start
        reach = simulation.DISTANCE_MARGIN if before is None else min(
            simulation.DISTANCE_MARGIN, max(before.distance, 0.0) + slack)
        second += reach < simulation.DISTANCE_MARGIN and (
            sim.closest is None or sim.closest.distance >= reach)
    return elapsed / len(states) * 1e6, second


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--slacks", default="0.15,0.08,0.05,0.03,0.02,0.01")
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--repeats", type=int, default=3,
                        help="replay this many times, interleaved; report the fastest")
    args = parser.parse_args()
    slacks = [float(s) for s in args.slacks.split(",")]
    for env_id, human in ENVS:
        env, states, distances = record(env_id, human, args.steps)
        increase = np.diff(distances[np.isfinite(distances)])
        best = dict.fromkeys(slacks, np.inf)
        seconds: dict[float, int] = {}
        for _ in range(args.repeats):
            for slack in slacks:
                us, seconds[slack] = replay(env, states, slack)
                best[slack] = min(best[slack], us)
        print(f"{env_id} ({human}, {len(states)} steps): largest increase of the closest "
              f"distance in one step {increase.max(initial=0.0):.4f} m")
        for slack in slacks:
            print(f"  slack {slack:5.3f} m: measurement {best[slack]:6.2f} us, second pass in "
                  f"{seconds[slack]} steps")


if __name__ == "__main__":
    main()
