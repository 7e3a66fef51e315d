"""Vector envs against one env: env steps per second and the main process's CPU per env step.

One run builds, for each method (``--methods``, default bare and M-4):

- one env stepped in this process;
- Gymnasium's ``SyncVectorEnv`` and ``AsyncVectorEnv`` of ``--workers`` envs;
- Stable-Baselines3's ``SubprocVecEnv`` of ``--workers`` envs (what ``train`` used);
- ``hri_safety_gym.vector.BatchedVectorEnv`` at ``--workers`` workers x each of
  ``--per-worker`` envs per worker (default 1, 4, 8);

and then times them in turns: ``--rounds`` rounds, each giving every vector env a chunk of
``--chunk`` env steps (all envs' steps counted), so that all are timed in the same phases of
the machine. A figure is the median over the rounds. Every env gets the same actions: the
scripted robot's commands of a recorded episode, replayed open loop, episodes long enough not
to end. Main-process CPU is ``time.process_time`` of this process per env step (for one env and
``SyncVectorEnv`` it includes the env's own step, which runs here), "all CPU" adds the worker
processes' CPU (``/proc/<pid>/stat``) per env step. The ratios are to one env of the same
round. "bound" is the ratio the CPU alone allows on 2 free cores: 2 x one env's CPU per step
over the vector env's all-CPU per step (1 x for envs stepped in this process). On a machine
busy with other sessions' work, Linux's scheduler autogroups give each session (this run's
processes together) one equal share, so more worker processes cannot raise the wall-clock
ratio above about 1 there; the bound says what the same code reaches on idle cores.

``--threads-rounds N`` adds two bare envs in this process stepped in turn against two
threads stepping one each (the compiled calls release the GIL), N rounds.

``--floor`` adds Gymnasium's ``AsyncVectorEnv`` and the batched env over ``Pendulum-v1``
(a ~10 us step): their wall and main-process CPU per vector step are the vector env's own
cost.

Then one env in a process of its own against two such processes started together that never
communicate (``--independent-rounds``): what two processes side by side get from the machine,
without any vector env.

Then, unless ``--no-ppo``, Stable-Baselines3 PPO (``train``'s settings, one torch thread) trains
for ``--ppo-steps`` env steps on the training env of ``train`` (setup 1's placement task) with
one env, with ``DummyVecEnv`` and ``SubprocVecEnv`` of ``--workers`` and of ``--workers`` x
``--ppo-per-worker`` envs, and with the batched env at ``--workers`` x 1 and x
``--ppo-per-worker`` envs, interleaved over ``--ppo-rounds`` rounds: training env steps per
second (rollouts and updates) and their ratios to one env. With more envs PPO collects the
same steps in fewer policy calls (one batched forward pass per vector step), so
``DummyVecEnv`` of as many envs in this process separates that gain from the workers'.

    MUJOCO_GL=egl python benchmarks/vector_env.py [--env HRISafety/Setup1-v3]
        [--methods none,M-4] [--workers 2] [--per-worker 1,4,8] [--rounds 5] [--chunk 1600]
        [--ppo-steps 8192] [--ppo-per-worker 4] [--no-ppo]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from collections.abc import Callable
from functools import partial
from typing import Any

import gymnasium as gym
import numpy as np
from threadpoolctl import threadpool_limits

from hri_safety_gym.evaluation.rollout import steps
from hri_safety_gym.methods import make_method
from hri_safety_gym.vector import BatchedVectorEnv, EnvRecipe

LONG = {"max_episode_seconds": 1e4, "max_episode_steps": 10**6}
"""Env keywords of the timed envs: episodes that do not end within the benchmark."""


def build_env(env_id: str, method: str, info: str = "light") -> gym.Env:
    """One timed env (module level: the vector envs' workers pickle it)."""
    return make_method(method, gym.make(env_id, info=info, **LONG))


TICK = os.sysconf("SC_CLK_TCK")


def process_cpu(pids: list[int]) -> float:
    """CPU seconds (user + system) the processes ``pids`` have used (``/proc/<pid>/stat``,
    in clock ticks of 10 ms: sum it over long stretches only)."""
    total = 0
    for pid in pids:
        with open(f"/proc/{pid}/stat") as fh:
            fields = fh.read().rsplit(")", 1)[1].split()
        total += int(fields[11]) + int(fields[12])
    return total / TICK


class Timed:
    """A vector env under test: ``step(actions)`` for ``num_envs`` envs, ``close()``, and the
    pids of its worker processes."""

    def __init__(self, name: str, num_envs: int, step: Callable[[np.ndarray], Any],
                 close: Callable[[], None], pids: list[int] | None = None) -> None:
        self.name, self.num_envs, self.step, self.close = name, num_envs, step, close
        self.pids = pids or []
        self.rates: list[float] = []
        self.cpus: list[float] = []
        self.worker_cpu = 0.0
        self.steps = 0
        self.position = 0


def one_env(env_id: str, method: str) -> Timed:
    env = build_env(env_id, method)
    env.reset(seed=0)
    return Timed("one env", 1, lambda a: env.step(a[0]), env.close)


def gymnasium_vector(env_id: str, method: str, n: int, kind: str) -> Timed:
    cls = gym.vector.SyncVectorEnv if kind == "sync" else gym.vector.AsyncVectorEnv
    vec = cls([partial(build_env, env_id, method)] * n)
    vec.reset(seed=0)
    name = f"Gymnasium {kind} x{n}"
    pids = [p.pid for p in getattr(vec, "processes", [])]
    return Timed(name, n, vec.step, vec.close, pids)


def sb3_subproc(env_id: str, method: str, n: int) -> Timed:
    from stable_baselines3.common.vec_env import SubprocVecEnv

    vec = SubprocVecEnv([partial(build_env, env_id, method)] * n, start_method="forkserver")
    vec.seed(0)
    vec.reset()

    def step(actions: np.ndarray) -> Any:
        vec.step_async(actions)
        return vec.step_wait()
    return Timed(f"SB3 SubprocVecEnv x{n}", n, step, vec.close, [p.pid for p in vec.processes])


def batched(env_id: str, method: str, workers: int, per_worker: int) -> Timed:
    vec = BatchedVectorEnv(EnvRecipe(env_id, LONG, method), workers * per_worker, workers)
    vec.reset(seed=0)
    return Timed(f"batched {workers}x{per_worker}", workers * per_worker, vec.step, vec.close,
                 [p.pid for p in vec._processes])


def run_chunk(timed: Timed, actions: np.ndarray, env_steps: int) -> tuple[float, float]:
    """``(env steps per s, main-process CPU s per env step)`` of ``env_steps // num_envs``
    vector steps, continuing ``timed``'s walk through ``actions``."""
    n = max(env_steps // timed.num_envs, 1)
    batch = [np.repeat(actions[(timed.position + k) % len(actions)][None], timed.num_envs, 0)
             for k in range(n)]
    timed.position += n
    workers = process_cpu(timed.pids)
    start, cpu = time.perf_counter(), time.process_time()
    for action in batch:
        timed.step(action)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    timed.worker_cpu += process_cpu(timed.pids) - workers
    timed.steps += n * timed.num_envs
    return n * timed.num_envs / wall, cpu / (n * timed.num_envs)


def step_benchmark(args: argparse.Namespace, method: str, actions: np.ndarray) -> None:
    w = args.workers
    print(f"\n{args.env}, method {method}: building the vector envs ...", flush=True)
    envs = [one_env(args.env, method), gymnasium_vector(args.env, method, w, "sync"),
            gymnasium_vector(args.env, method, w, "async"), sb3_subproc(args.env, method, w)]
    envs += [batched(args.env, method, w, k) for k in args.per_worker]
    for timed in envs:              # warm-up, untimed: caches, the BLAS thread's spin
        run_chunk(timed, actions, args.chunk)
    single: list[float] = []
    for timed in envs:
        timed.worker_cpu, timed.steps = 0.0, 0
    for _ in range(args.rounds):
        for timed in envs:
            rate, cpu = run_chunk(timed, actions, args.chunk)
            timed.rates.append(rate)
            timed.cpus.append(cpu)
        single.append(envs[0].rates[-1])
    print(f"{'':24s} {'steps/s':>9s} {'ratio':>6s} {'(min-max)':>11s} {'main CPU':>9s} "
          f"{'all CPU':>8s} {'bound':>6s}  (us per env step)")
    one_cpu = statistics.median(envs[0].cpus)
    for timed in envs:
        ratios = [r / s for r, s in zip(timed.rates, single, strict=True)]
        main_cpu = statistics.median(timed.cpus)
        total = main_cpu + timed.worker_cpu / timed.steps
        bound = min(2, timed.num_envs) * one_cpu / total if timed.pids else one_cpu / total
        print(f"{timed.name:24s} {statistics.median(timed.rates):9.0f} "
              f"{statistics.median(ratios):6.2f} ({min(ratios):4.2f}-{max(ratios):4.2f}) "
              f"{main_cpu * 1e6:9.1f} {total * 1e6:8.1f} {bound:6.2f}")
        timed.close()


def _alone(env_id: str, actions: np.ndarray, steps_: int, ready: Any, go: Any, out: Any
           ) -> None:
    """One env stepped in its own process after ``go``; puts (steps/s, CPU s per step)."""
    threadpool_limits(1)
    env = build_env(env_id, "none")
    env.reset(seed=0)
    for action in actions[:500]:
        env.step(action)
    ready.put(True)
    go.wait()
    start, cpu = time.perf_counter(), time.process_time()
    for k in range(steps_):
        env.step(actions[k % len(actions)])
    out.put((steps_ / (time.perf_counter() - start), (time.process_time() - cpu) / steps_))


def independent(args: argparse.Namespace, actions: np.ndarray) -> None:
    """One env in one process, then two envs in two processes that never communicate, started
    together: steps per second in all and CPU per step (``--independent-rounds`` rounds)."""
    import multiprocessing

    context = multiprocessing.get_context("forkserver")
    print("\nIndependent processes, one bare env each, no communication:")
    for _ in range(args.independent_rounds):
        for n in (1, 2):
            ready, out, go = context.Queue(), context.Queue(), context.Event()
            processes = [context.Process(target=_alone, args=(args.env, actions, 3000, ready,
                                                                 go, out)) for _ in range(n)]
            for process in processes:
                process.start()
            for _ in processes:
                ready.get()
            go.set()
            results = [out.get() for _ in processes]
            for process in processes:
                process.join()
            print(f"{n} process(es): {sum(r[0] for r in results):6.0f} steps/s in all, "
                  f"{statistics.mean(r[1] for r in results) * 1e6:5.0f} us CPU per step",
                  flush=True)


def threads(args: argparse.Namespace, actions: np.ndarray) -> None:
    """Two bare envs in this process stepped one after the other, then by two threads (the
    compiled calls release the GIL): steps per second and process CPU per step."""
    import threading

    envs = [build_env(args.env, "none") for _ in range(2)]
    for env in envs:
        env.reset(seed=0)
        for action in actions[:500]:
            env.step(action)
    n = 1500

    def walk(env: gym.Env) -> None:
        for k in range(n):
            env.step(actions[k % len(actions)])

    def serial() -> None:
        for k in range(n):
            for env in envs:
                env.step(actions[k % len(actions)])

    def threaded() -> None:
        pool = [threading.Thread(target=walk, args=(env,)) for env in envs]
        for thread in pool:
            thread.start()
        for thread in pool:
            thread.join()

    print("\nTwo bare envs in one process, stepped in turn and by two threads:")
    for _ in range(args.threads_rounds):
        rates = {}
        for name, run in (("in turn", serial), ("two threads", threaded)):
            start, cpu = time.perf_counter(), time.process_time()
            run()
            wall, cpu = time.perf_counter() - start, time.process_time() - cpu
            rates[name] = 2 * n / wall
            print(f"{name:12s} {rates[name]:6.0f} steps/s, {cpu / (2 * n) * 1e6:5.0f} us CPU "
                  f"per step", end="; " if name == "in turn" else "", flush=True)
        print(f" ratio {rates['two threads'] / rates['in turn']:4.2f}")
    for env in envs:
        env.close()


def floor(args: argparse.Namespace) -> None:
    """Gymnasium's ``AsyncVectorEnv`` and the batched env over ``Pendulum-v1`` (a ~10 us step,
    Box actions): wall and main-process CPU per vector step, the vector env's own cost."""
    steps_ = 3000
    zeros = np.zeros((steps_, args.workers, 1), dtype=np.float32)
    print(f"\nThe vector envs' own cost: {args.workers} x Pendulum-v1")
    for name, vec in (("Gymnasium async", gym.vector.AsyncVectorEnv(
            [partial(gym.make, "Pendulum-v1")] * args.workers)),
            ("batched", BatchedVectorEnv(_pendulum, args.workers, args.workers,
                                         info_keys=()))):
        vec.reset(seed=0)
        for action in zeros[:300]:
            vec.step(action)
        start, cpu = time.perf_counter(), time.process_time()
        for action in zeros:
            vec.step(action)
        wall, cpu = time.perf_counter() - start, time.process_time() - cpu
        print(f"{name:24s} {wall / steps_ * 1e6:6.0f} us wall, {cpu / steps_ * 1e6:5.0f} us "
              f"main-process CPU per vector step")
        vec.close()


def _pendulum(index: int) -> gym.Env:
    return gym.make("Pendulum-v1")


def training_env(index: int, env_id: str, method: str) -> gym.Env:
    """``train``'s env (module level for the workers)."""
    from hri_safety_gym.rl.envs import make_training_env
    from hri_safety_gym.rl.train import DEFAULT_SPEED_FRACTION, TRAINING_ENV_DEFAULTS

    return make_training_env(env_id, method, None, speed_fraction=DEFAULT_SPEED_FRACTION,
                             **TRAINING_ENV_DEFAULTS)


def ppo_benchmark(args: argparse.Namespace, method: str) -> None:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor

    from hri_safety_gym.rl.train import ALGO_DEFAULTS
    from hri_safety_gym.vector.sb3 import SB3BatchedVecEnv

    torch.set_num_threads(1)
    make = partial(training_env, env_id=args.env, method=method)
    w, k = args.workers, args.ppo_per_worker
    vecs = {"one env (DummyVecEnv)": VecMonitor(DummyVecEnv([partial(make, 0)])),
            f"DummyVecEnv x{w * k}": VecMonitor(DummyVecEnv(
                [partial(make, i) for i in range(w * k)])),
            f"SB3 SubprocVecEnv x{w}": VecMonitor(SubprocVecEnv(
                [partial(make, i) for i in range(w)], start_method="forkserver")),
            f"SB3 SubprocVecEnv x{w * k}": VecMonitor(SubprocVecEnv(
                [partial(make, i) for i in range(w * k)], start_method="forkserver")),
            f"batched {w}x1": VecMonitor(SB3BatchedVecEnv(make, w, w)),
            f"batched {w}x{k}": VecMonitor(SB3BatchedVecEnv(make, w * k, w))}
    settings = {**ALGO_DEFAULTS["ppo"]}
    rates: dict[str, list[float]] = {name: [] for name in vecs}
    print(f"\nPPO on {args.env}, method {method}, {args.ppo_steps} env steps per run, "
          f"n_steps {settings['n_steps']} per env:", flush=True)
    models = {}
    for name, vec in vecs.items():
        steps_per_env = max(args.ppo_steps // vec.num_envs, 64)
        models[name] = PPO("MlpPolicy", vec, seed=0, device="cpu", verbose=0,
                           **{**settings, "n_steps": min(settings["n_steps"], steps_per_env)})
    for _ in range(args.ppo_rounds):
        for name, model in models.items():
            start = time.perf_counter()
            model.learn(total_timesteps=args.ppo_steps, reset_num_timesteps=False)
            rates[name].append(args.ppo_steps / (time.perf_counter() - start))
    base = rates["one env (DummyVecEnv)"]
    for name, r in rates.items():
        ratios = [a / b for a, b in zip(r, base, strict=True)]
        print(f"{name:24s} {statistics.median(r):7.0f} steps/s  ratio "
              f"{statistics.median(ratios):4.2f} ({min(ratios):4.2f}-{max(ratios):4.2f})")
    for vec in vecs.values():
        vec.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="HRISafety/Setup1-v3")
    parser.add_argument("--methods", default="none,M-4")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--per-worker", default="1,4,8")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--chunk", type=int, default=1600, help="env steps per turn")
    parser.add_argument("--ppo-steps", type=int, default=8192)
    parser.add_argument("--ppo-per-worker", type=int, default=4)
    parser.add_argument("--ppo-rounds", type=int, default=2)
    parser.add_argument("--ppo-method", default="M-4")
    parser.add_argument("--no-ppo", action="store_true")
    parser.add_argument("--threads-rounds", type=int, default=0,
                        help="rounds of two envs stepped in turn against two threads")
    parser.add_argument("--floor", action="store_true",
                        help="also the vector envs' own cost over Pendulum-v1")
    parser.add_argument("--independent-rounds", type=int, default=2,
                        help="rounds of one env against two independent processes (0: none)")
    args = parser.parse_args()
    args.per_worker = [int(k) for k in args.per_worker.split(",")]
    threadpool_limits(1)    # this process's BLAS thread would spin after each env build
    import mujoco
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, load "
          f"{os.getloadavg()[0]:.2f}; Python {platform.python_version()}, gymnasium "
          f"{gym.__version__}, mujoco {mujoco.__version__}, numpy {np.__version__}")
    recorder = build_env(args.env, "none", info="full")
    actions = np.array([s.action for s in steps(recorder, seed=0, max_steps=3000)],
                       dtype=np.float32)
    recorder.close()
    for method in args.methods.split(","):
        step_benchmark(args, method, actions)
    if args.independent_rounds:
        independent(args, actions)
    if args.threads_rounds:
        threads(args, actions)
    if args.floor:
        floor(args)
    if not args.no_ppo:
        ppo_benchmark(args, args.ppo_method)
    print(f"\nload average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
