"""The least a control step of this benchmark can cost in Python: a floor for ``env.step``.

A step must at least: write the command, put the human at its pose of the step's end (the
motion's interpolation and the capsules' mocap poses), run the physics substeps, recompute the
kinematics, run the collision pass that finds the closest robot-human pair (as far as the env's
shortened pass looks), read that pair and write an observation. ``FloorEnv`` does exactly these
calls on the env's own compiled scene, motion and kernels (the poses, physics, kinematics,
collision pass and closest pair in one compiled call, the env's own
``envs/mujoco_c.place_step_and_measure``), and nothing else: no contact report, task, reward
terms, info, action check, or substep-by-substep physics near the human. Its step
time against raw physics is a ratio that no Python step of this env goes below (``HRIEnv.step``
does more, never less).

Prints, from one run: raw physics of the same episode (``env_step.raw_time``), the floor step
(bare and under ``gym.make``'s wrappers: ``TimeLimit``, ``OrderEnforcing``,
``PassiveEnvChecker``) and ``HRIEnv.step`` under ``gym.make``, each as CPU time per control step
and as a ratio to raw physics, on the scripted robot's commands of one episode replayed; all
warm (see ``benchmarks/env_step.py``), each the median of ``--repeats`` interleaved runs.

    MUJOCO_GL=egl python benchmarks/step_floor.py [--env HRISafety/Setup1-v3] [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import numpy as np
from env_step import raw_time, step_time, warm_up  # a sibling script

import hri_safety_gym  # noqa: F401
from hri_safety_gym.envs import mujoco_c
from hri_safety_gym.envs.base import HRIEnv
from hri_safety_gym.envs.kernels import fill_observation
from hri_safety_gym.envs.scene import DISTANCE_MARGIN
from hri_safety_gym.envs.simulation import MEASURE_SLACK


class FloorEnv(gym.Env):
    """The required calls of one control step of ``base`` (an ``HRIEnv``), nothing more."""

    def __init__(self, base: HRIEnv) -> None:
        self.base = base
        self.observation_space, self.action_space = base.observation_space, base.action_space
        self._distance = np.inf
        self._out = np.empty(10)
        if not base.sim.compiled:
            raise RuntimeError("the floor needs the compiled measurement (envs/mujoco_c.py)")

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        obs, _ = self.base.reset(seed=seed)
        self._distance = self.base._distance()
        return obs, {}

    def step(self, action):
        base = self.base
        sim, d = base.sim, base.sim.data
        d.ctrl[sim._actuator_rows] = action
        now = base.motion.endpoints(d.time + base.control_dt)
        reach = min(DISTANCE_MARGIN, max(self._distance, 0.0) + MEASURE_SLACK)
        # capsule poses, mocap write, physics steps, kinematics, collision pass and closest
        # pair in one call; a step that ends in contact is measured after it
        *_, found = sim._c_place_step_measure(base.n_substeps, now, reach, self._out)
        if found == mujoco_c.NOT_MEASURED:
            found = sim._c_measure(reach, self._out)
        self._distance = distance = self._out[0] if found else np.inf
        obs = np.empty(self.observation_space.shape)
        fill_observation(obs, d.qpos, sim.qpos_index, d.qvel, sim.dof_index,
                         d.site_xpos[sim.ee_sites], base.task.target, base._ee_index, now,
                         base.motion.velocities(d.time), distance, 0.0)
        return obs, 0.0, False, False, {}


def cpu_per_step(env: gym.Env, actions: np.ndarray) -> float:
    """Mean CPU seconds (this thread's) per ``env.step`` over ``actions`` (one episode's) from
    ``reset(seed=0)``."""
    env.reset(seed=0)
    start = time.thread_time()
    for action in actions:
        env.step(action)
    return (time.thread_time() - start) / len(actions)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="HRISafety/Setup1-v3")
    parser.add_argument("--repeats", type=int, default=5,
                        help="time each part this many times, interleaved; report the median")
    args = parser.parse_args()
    kwargs = {"max_episode_seconds": 1e4, "max_episode_steps": 10**6}
    bare = gym.make(args.env)
    warm_up(bare)
    _, run = step_time(bare, 20_000, one_episode=True)
    actions = np.array(run.ctrl)
    raw_env = gym.make(args.env).unwrapped
    envs = {"floor step (FloorEnv)": FloorEnv(gym.make(args.env, **kwargs).unwrapped),
            "floor step under gym.make's wrappers": gym.wrappers.TimeLimit(
                gym.wrappers.OrderEnforcing(gym.wrappers.PassiveEnvChecker(
                    FloorEnv(gym.make(args.env, **kwargs).unwrapped))), 10**6),
            "HRIEnv.step under gym.make": gym.make(args.env, **kwargs)}
    raw_time(raw_env, run)                     # warm up (see env_step.warm_up)
    for env in envs.values():
        cpu_per_step(env, actions)
    times: dict[str, list[float]] = {"raw physics (mj_step, nstep=substeps)": []}
    times.update({name: [] for name in envs})
    for _ in range(args.repeats):
        times["raw physics (mj_step, nstep=substeps)"].append(raw_time(raw_env, run))
        for name, env in envs.items():
            times[name].append(cpu_per_step(env, actions))
    raw = statistics.median(times["raw physics (mj_step, nstep=substeps)"])
    print(f"{args.env}, one episode of {len(actions)} control steps, warm (CPU time per control "
          f"step, median of {args.repeats} interleaved runs):")
    for name, values in times.items():
        seconds = statistics.median(values)
        print(f"  {name:40s} {seconds * 1e6:7.1f} us   ratio {seconds / raw:4.2f}")


if __name__ == "__main__":
    main()
