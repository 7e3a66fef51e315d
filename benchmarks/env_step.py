"""Time ``env.step`` against raw ``mujoco.mj_step``, and the cost of each safety method.

Prints, from one run:

1. the mean time of one control step of the bare env (the policy's time excluded) and its ratio
   to raw physics of the same trajectory;
2. the real-time factor of a full episode (400 s of simulated time at most, scripted policy);
3. the mean step time of the env wrapped in each method, and its ratios to the bare env and to
   raw physics of its own trajectory.

Raw physics replays exactly what the timed run asked of MuJoCo: the commands the actuators
received (after the filter, for a method), the human's mocap poses of each step and the same
resets, with one ``mujoco.mj_step(model, data, nstep=substeps)`` per control step and nothing
else. (Replaying the policy's commands as one continuous run, without the env's resets or the
human's motion, would let the robot move elsewhere than in the env from the second episode on,
and raw physics would come out 15-20 % cheaper than the physics the env ran.)

Times are the stepping thread's CPU time (``time.thread_time``), not the process's: building an
env (the robot's inverse kinematics) wakes numpy's OpenBLAS worker thread, which then spins for
about 0.1 s, and process CPU time counted that as if physics were slower (202 against 133 us of
raw physics per control step in the first 800 steps after a build, on this machine). Every env,
and the model raw physics runs on, also runs one whole episode untimed first.

CPU time is the default, so other jobs on the machine inflate the figures less (``--clock
wall`` for wall time); the real-time factor is always simulated over wall seconds. Each env
runs ``--repeats`` times, interleaved with the others. Within a run the env's steps and their
raw replay take turns every ``--chunk`` control steps (about 10 ms each), so both are timed at
the same speed of the machine, whose speed drifts by up to 30 % from minute to minute (a whole
run followed by its whole raw replay would let a drift between the two move a run's ratio by up
to 0.3). The step times are the fastest runs and the ratios the medians of
the runs' ratios (with their range).

    MUJOCO_GL=egl python benchmarks/env_step.py [--env HRISafety/Setup1-v3] [--steps 2000]
        [--methods M-3,M-4,GVM-SI,M-4+Withdrawal] [--clock cpu|wall] [--repeats 5] [--chunk 100]
"""

from __future__ import annotations

import argparse
import itertools
import statistics
import time
from collections.abc import Iterator
from dataclasses import dataclass, field

import gymnasium as gym
import mujoco
import numpy as np

import hri_safety_gym  # noqa: F401
from hri_safety_gym.baselines import TrajectoryPolicy
from hri_safety_gym.envs.base import HRIEnv
from hri_safety_gym.methods import make_method

CLOCKS = {"cpu": time.thread_time, "wall": time.perf_counter}


@dataclass
class Trajectory:
    """The physics a timed run asked for: per control step the command the env's actuators
    received (rad/s, after any filter) and the human's mocap poses (m, unit quaternions) the
    step ended with, and the steps that began an episode (after ``reset(seed=0)``)."""

    ctrl: list[np.ndarray] = field(default_factory=list)
    mocap_pos: list[np.ndarray] = field(default_factory=list)
    mocap_quat: list[np.ndarray] = field(default_factory=list)
    starts: list[int] = field(default_factory=lambda: [0])


def warm_up(env: gym.Env, max_steps: int = 20_000) -> None:
    """Run one whole episode of the scripted policy, untimed (caches ready, and any BLAS thread
    woken by the env's construction back at rest)."""
    policy = TrajectoryPolicy(env)
    obs, _ = env.reset(seed=0)
    for _ in range(max_steps):
        obs, _, terminated, truncated, _ = env.step(policy.predict(obs)[0])
        if terminated or truncated:
            return


def _timed_steps(env: gym.Env, steps: int, clock) -> Iterator[tuple[float, bool]]:
    """Run ``steps`` steps of the scripted policy from ``reset(seed=0)``; yield each
    ``env.step``'s seconds and whether it ended an episode (the env is then reset, seed 0,
    before the next step)."""
    obs, _ = env.reset(seed=0)
    policy = TrajectoryPolicy(env)
    for _ in range(steps):
        action, _ = policy.predict(obs)
        start = clock()
        obs, _, terminated, truncated, _ = env.step(action)
        yield clock() - start, terminated or truncated
        if terminated or truncated:
            obs, _ = env.reset(seed=0)


def _record(run: Trajectory, sim) -> None:
    """Append the physics the step just asked of ``sim`` to ``run``."""
    d = sim.data
    run.ctrl.append(d.ctrl[sim.actuator_index].copy())
    run.mocap_pos.append(d.mocap_pos[sim.mocap_index].copy())
    run.mocap_quat.append(d.mocap_quat[sim.mocap_index].copy())


def step_time(env: gym.Env, steps: int, clock=time.thread_time, one_episode: bool = False
              ) -> tuple[float, Trajectory]:
    """Mean seconds per ``env.step`` (the policy's time excluded) and the trajectory it ran,
    from ``reset(seed=0)`` of a warmed-up env (:func:`warm_up`): ``steps`` steps, or fewer
    when ``one_episode`` and the episode ends first."""
    sim = env.unwrapped.sim
    run, elapsed, done = Trajectory(), 0.0, 0
    for seconds, ended in _timed_steps(env, steps, clock):
        elapsed, done = elapsed + seconds, done + 1
        _record(run, sim)
        if ended:
            if one_episode:
                break
            run.starts.append(done)
    return elapsed / done, run


def raw_time(base: HRIEnv, run: Trajectory, clock=time.thread_time) -> float:
    """Mean seconds of raw physics per control step of ``run`` on the model and data of
    ``base`` (an unwrapped env, warmed up by an earlier replay): the same commands and human
    poses from the same resets, one ``mujoco.mj_step(model, data, nstep=substeps)`` per control
    step (Gymnasium's MuJoCo envs step so) and nothing else."""
    return replay(base, run, clock) / len(run.ctrl)


def replay(base: HRIEnv, run: Trajectory, clock=time.thread_time) -> float:
    """Seconds of raw physics of ``run`` (see :func:`raw_time`) from the current state of
    ``base``'s data; ``base`` is reset (``seed=0``, untimed) before each step in
    ``run.starts``."""
    sim = base.sim
    model, data, rows = sim.model, sim.data, sim.mocap_index
    elapsed = 0.0
    for first, end in itertools.pairwise(sorted({0, *run.starts, len(run.ctrl)})):
        if first in run.starts:
            base.reset(seed=0)
        start = clock()
        for i in range(first, end):
            data.ctrl[sim.actuator_index] = run.ctrl[i]
            data.mocap_pos[rows] = run.mocap_pos[i]
            data.mocap_quat[rows] = run.mocap_quat[i]
            mujoco.mj_step(model, data, nstep=base.n_substeps)
        elapsed += clock() - start
    return elapsed


def paired_time(env: gym.Env, base: HRIEnv, steps: int, clock=time.thread_time,
                chunk: int = 100) -> tuple[float, float]:
    """Mean seconds per ``env.step`` (the policy's time excluded) and per control step of raw
    physics of the same trajectory (:func:`raw_time`), from ``reset(seed=0)`` of a warmed-up
    env: ``steps`` steps, the env's and raw physics' alternating every ``chunk`` control steps
    (about 10 ms each), so that both are timed at the same speed of the machine."""
    sim = env.unwrapped.sim
    run, env_seconds, raw_seconds = Trajectory(), 0.0, 0.0
    for i, (seconds, ended) in enumerate(_timed_steps(env, steps, clock)):
        env_seconds += seconds
        _record(run, sim)
        if ended:
            run.starts.append(len(run.ctrl))
        if len(run.ctrl) == chunk or i == steps - 1:
            raw_seconds += replay(base, run, clock)
            reset_next = len(run.ctrl) in run.starts  # its last step ended an episode
            run = Trajectory(starts=[0] if reset_next else [])
    return env_seconds / steps, raw_seconds / steps


def episode_realtime(env: gym.Env) -> tuple[float, float, bool]:
    """(simulated s, wall s, terminated) of one full episode of ``env`` with the scripted
    policy (the policy's time included)."""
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
    parser.add_argument("--env", default="HRISafety/Setup1-v3")
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--methods", default="M-3,M-4,GVM-SI,M-4+Withdrawal")
    parser.add_argument("--clock", default="cpu", choices=tuple(CLOCKS))
    parser.add_argument("--repeats", type=int, default=5,
                        help="time everything this many times, interleaved; report the fastest")
    parser.add_argument("--chunk", type=int, default=100,
                        help="control steps of the env and of raw physics timed in turn")
    args = parser.parse_args()
    clock = CLOCKS[args.clock]
    methods = [m for m in args.methods.split(",") if m]
    envs = {"bare": gym.make(args.env)}
    envs.update({m: make_method(m, gym.make(args.env)) for m in methods})
    raw_env = gym.make(args.env).unwrapped
    for env in envs.values():
        warm_up(env)
        paired_time(env, raw_env, args.steps, clock, args.chunk)   # warms the raw model too
    best = dict.fromkeys(envs, np.inf)
    ratios: dict[str, list[float]] = {name: [] for name in envs}
    best_episode = (0.0, np.inf, False)
    for _ in range(args.repeats):
        for name, env in envs.items():
            seconds, raw = paired_time(env, raw_env, args.steps, clock, args.chunk)
            best[name] = min(best[name], seconds)
            ratios[name].append(seconds / raw)
        episode = episode_realtime(envs["bare"])
        if episode[1] < best_episode[1]:
            best_episode = episode

    def ratio(name: str) -> str:
        values = ratios[name]
        return (f"{statistics.median(values):5.2f} of raw physics "
                f"(runs {min(values):.2f}-{max(values):.2f})")

    bare = best["bare"]
    print(f"{args.env} ({args.clock} time; fastest step and median ratio of {args.repeats} "
          f"runs): env.step {bare * 1e6:8.1f} us   {ratio('bare')}")
    sim_time, wall, terminated = best_episode
    status = "terminated" if terminated else "truncated"
    print(f"{args.env}: episode {sim_time:6.1f} s simulated ({status}) in {wall:5.2f} s wall, "
          f"real-time factor {sim_time / wall:6.1f}")
    for method in methods:
        wrapped = best[method]
        print(f"{args.env}: {method:15s} step {wrapped * 1e6:8.1f} us   x{wrapped / bare:5.2f} "
              f"of the bare env   {ratio(method)}")
    print(f"numpy {np.__version__}, mujoco {mujoco.__version__}")


if __name__ == "__main__":
    main()
