"""Steps per second of one env against ``gymnasium.vector.AsyncVectorEnv`` over 2 workers.

Prints, from one run: the control steps per second of one env in this process, of an
``AsyncVectorEnv`` of ``--workers`` copies (all copies' steps counted), and their ratio (the
performance issue asks for >= 1.8 with 2 workers on a 2-core machine), and the CPU time the main
process spends per vector step (sending actions, receiving and merging results and infos): work
that the workers cannot overlap, so it caps the speed-up. Actions are the scripted robot's
commands of a recorded episode replayed open loop, so both runs do the same work.

It then runs the same vector env over ``CartPole-v1`` (a ~5 us step): the wall time per vector
step there is the vector env's own cost (pipes, process wake-ups, result merging), paid in series
with the workers' steps, and bounds the ratio any env of this step time can reach
(``--no-floor`` skips it).

``--backend sb3`` measures Stable-Baselines3's ``SubprocVecEnv`` instead (what ``train`` uses;
it passes infos as a list of dicts instead of merging them into arrays), ``--backend sync``
Gymnasium's ``SyncVectorEnv`` (the copies stepped in turn in this process: no speed-up possible,
the cost of the vector API alone).

    MUJOCO_GL=egl python benchmarks/vector_env.py [--env HRISafety/Setup1-v3] [--steps 2000]
        [--workers 2] [--method none] [--backend gymnasium|sb3|sync] [--no-floor]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

from hri_safety_gym.evaluation.rollout import steps
from hri_safety_gym.methods import make_method


def make(env_id: str, method: str):
    """A factory of the env (for the vector env's workers)."""
    def build() -> gym.Env:
        return make_method(method, gym.make(env_id, max_episode_seconds=1e4,
                                            max_episode_steps=10**6))
    return build


def vector_rate(build, actions: np.ndarray, workers: int, backend: str, warmup: int = 500
                ) -> tuple[float, float]:
    """(env steps per second, main-process CPU s per vector step) of ``workers`` copies of
    ``build()`` stepping ``actions`` (one per vector step, the same for every copy), after
    ``warmup`` untimed vector steps: building an env wakes numpy's OpenBLAS worker thread in each
    worker, which spins for about 0.1 s on the cores the workers share."""
    if backend == "sb3":
        from stable_baselines3.common.vec_env import SubprocVecEnv

        vec = SubprocVecEnv([build] * workers)
        vec.seed(0)
        vec.reset()
    elif backend == "sync":
        vec = gym.vector.SyncVectorEnv([build] * workers)
        vec.reset(seed=0)
    else:
        vec = gym.vector.AsyncVectorEnv([build] * workers)
        vec.reset(seed=0)
    batch = np.repeat(actions[:, None], workers, axis=1)
    for action in batch[:warmup]:   # untimed: see ``warmup``
        vec.step(action)
    start, cpu = time.perf_counter(), time.process_time()
    for action in batch:
        vec.step(action)
    rate = batch.shape[0] * workers / (time.perf_counter() - start)
    main_cpu = (time.process_time() - cpu) / batch.shape[0]
    vec.close()
    return rate, main_cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="HRISafety/Setup1-v3")
    parser.add_argument("--steps", type=int, default=2000, help="steps per env copy")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--method", default="none")
    parser.add_argument("--backend", default="gymnasium", choices=("gymnasium", "sb3", "sync"))
    parser.add_argument("--no-floor", action="store_true",
                        help="skip the vector env's own cost, measured on CartPole-v1")
    args = parser.parse_args()
    build = make(args.env, args.method)
    env = build()
    actions = np.array([s.action for s in steps(env, seed=0, max_steps=args.steps)])
    env.reset(seed=0)
    for action in actions[:500]:    # untimed, as the vector env's warm-up
        env.step(action)
    env.reset(seed=0)
    start = time.perf_counter()
    for action in actions:
        env.step(action)
    single = len(actions) / (time.perf_counter() - start)
    vectorised, main_cpu = vector_rate(build, actions, args.workers, args.backend)
    name = {"sb3": "SubprocVecEnv", "sync": "SyncVectorEnv"}.get(args.backend, "AsyncVectorEnv")
    print(f"{args.env} ({args.method}): one env {single:8.0f} steps/s "
          f"({1e6 / single:5.0f} us per step), {name} x{args.workers} "
          f"{vectorised:8.0f} steps/s, ratio {vectorised / single:4.2f}; main process "
          f"{main_cpu * 1e6:5.0f} us CPU per vector step")
    if args.no_floor:
        return
    # The vector env's own cost per vector step: the same run over an env that costs ~5 us.
    floor_rate, floor_cpu = vector_rate(lambda: gym.make("CartPole-v1"),
                                        np.zeros(len(actions), dtype=np.int64), args.workers,
                                        args.backend)
    overhead = args.workers / floor_rate
    step = 1.0 / single
    print(f"{name} x{args.workers} over CartPole-v1: {overhead * 1e6:5.0f} us wall and "
          f"{floor_cpu * 1e6:5.0f} us main-process CPU per vector step (the vector env's own "
          f"cost); with it in series with one {step * 1e6:.0f} us step the ratio is at most "
          f"{args.workers * step / (step + overhead):4.2f}; {0.9 * args.workers:.1f} "
          f"({args.workers} x 0.9) needs steps of >= {9 * overhead * 1e6:.0f} us")


if __name__ == "__main__":
    main()
