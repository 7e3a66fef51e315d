"""The least a control step of this benchmark can cost in Python: a floor for ``env.step``.

A step must at least: write the command, put the human at its pose of the step's end (the
motion's interpolation and the capsules' mocap poses), run the physics substeps, recompute the
kinematics, run the collision pass that finds the closest robot-human pair (as far as the env's
shortened pass looks), read that pair and write an observation. ``FloorEnv`` does exactly these
calls on the env's own compiled scene, motion and kernels, and nothing else: no contact report,
task, reward terms, info, action check, or substep-by-substep physics near the human. Its step
time against raw physics is a ratio that no Python step of this env goes below (``HRIEnv.step``
does more, never less).

Prints, from one run: raw physics, the floor step (bare and under ``gym.make``'s wrappers:
``TimeLimit``, ``OrderEnforcing``, ``PassiveEnvChecker``) and ``HRIEnv.step`` under
``gym.make``, each as CPU time per control step and as a ratio to raw physics, on the same
replayed commands; each the fastest of ``--repeats`` interleaved runs (other jobs on the machine
only ever add time).

    MUJOCO_GL=egl python benchmarks/step_floor.py [--env HRISafety/Setup1-v2] [--steps 3000]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import mujoco
import numpy as np

import hri_safety_gym  # noqa: F401
from hri_safety_gym.envs.base import HRIEnv
from hri_safety_gym.envs.human.kernels import capsule_poses
from hri_safety_gym.envs.kernels import closest_contact, fill_observation
from hri_safety_gym.envs.scene import DISTANCE_MARGIN
from hri_safety_gym.envs.simulation import MEASURE_SLACK
from hri_safety_gym.evaluation.rollout import steps


class FloorEnv(gym.Env):
    """The required calls of one control step of ``base`` (an ``HRIEnv``), nothing more."""

    def __init__(self, base: HRIEnv) -> None:
        self.base = base
        self.observation_space, self.action_space = base.observation_space, base.action_space
        self._distance = np.inf

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        obs, _ = self.base.reset(seed=seed)
        self._distance = self.base._distance()
        return obs, {}

    def step(self, action):
        base = self.base
        sim, m, d = base.sim, base.sim.model, base.sim.data
        d.ctrl[sim._actuator_rows] = action
        t = d.time + base.control_dt
        now = base.motion.endpoints(t)
        pos, quat = capsule_poses(now)
        d.mocap_pos[sim._mocap_rows] = pos
        d.mocap_quat[sim._mocap_rows] = quat
        mujoco.mj_step(m, d, nstep=base.n_substeps)
        mujoco.mj_kinematics(m, d)
        sim._collide(min(DISTANCE_MARGIN, max(self._distance, 0.0) + MEASURE_SLACK))
        c = d.contact
        self._distance = closest_contact(c.dist, c.pos, c.frame, c.geom,
                                         sim.is_robot_geom)[0] if d.ncon else np.inf
        distance = self._distance
        obs = np.empty(self.observation_space.shape)
        fill_observation(obs, d.qpos[sim.qpos_index], d.qvel[sim.dof_index],
                         d.site_xpos[sim.ee_sites], base.task.target, base._ee_index, now,
                         base.motion.velocities(d.time), distance, 0.0)
        return obs, 0.0, False, False, {}


def cpu_per_step(env: gym.Env, actions: np.ndarray, warmup: int = 25) -> float:
    """Mean CPU seconds per ``env.step`` over ``actions`` from ``reset(seed=0)``."""
    env.reset(seed=0)
    for action in actions[:warmup]:
        env.step(action)
    env.reset(seed=0)
    start = time.process_time()
    for action in actions:
        env.step(action)
    return (time.process_time() - start) / len(actions)


def raw_per_step(env_id: str, actions: np.ndarray) -> float:
    """Mean CPU seconds of the substeps of one control step as raw ``mj_step`` calls (as
    ``benchmarks/env_step.py`` times them)."""
    base = gym.make(env_id).unwrapped
    base.reset(seed=0)
    m, d = base.sim.model, base.sim.data
    start = time.process_time()
    for action in actions:
        d.ctrl[base.sim.actuator_index] = action
        for _ in range(base.n_substeps):
            mujoco.mj_step(m, d)
    return (time.process_time() - start) / len(actions)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="HRISafety/Setup1-v2")
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--repeats", type=int, default=5,
                        help="time each part this many times, interleaved; report the fastest")
    args = parser.parse_args()
    kwargs = {"max_episode_seconds": 1e4, "max_episode_steps": 10**6}
    recorded = gym.make(args.env, **kwargs)
    actions = np.array([s.action for s in steps(recorded, seed=0, max_steps=args.steps)])
    floor = FloorEnv(gym.make(args.env, **kwargs).unwrapped)
    wrapped_floor = gym.wrappers.TimeLimit(gym.wrappers.OrderEnforcing(
        gym.wrappers.PassiveEnvChecker(FloorEnv(gym.make(args.env, **kwargs).unwrapped))), 10**6)
    envs = {"floor step (FloorEnv)": floor,
            "floor step under gym.make's wrappers": wrapped_floor,
            "HRIEnv.step under gym.make": gym.make(args.env, **kwargs)}
    best = {"raw mj_step x substeps": raw_per_step(args.env, actions)}
    best.update(dict.fromkeys(envs, np.inf))
    for _ in range(args.repeats):
        best["raw mj_step x substeps"] = min(best["raw mj_step x substeps"],
                                             raw_per_step(args.env, actions))
        for name, env in envs.items():
            best[name] = min(best[name], cpu_per_step(env, actions))
    raw = best["raw mj_step x substeps"]
    rows = list(best.items())
    print(f"{args.env}, {len(actions)} replayed commands (CPU time per control step, fastest "
          f"of {args.repeats}):")
    for name, seconds in rows:
        print(f"  {name:40s} {seconds * 1e6:7.1f} us   ratio {seconds / raw:4.2f}")


if __name__ == "__main__":
    main()
