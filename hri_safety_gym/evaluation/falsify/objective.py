"""The objective of falsification: the robustness of one episode, and the episode itself.

**Robustness** (:class:`RobustnessProbe`; higher is safer, negative is a failure of the method):

- no robot-caused contact: the smallest surface clearance (m), over the episode, between the
  human and a robot point whose safe command (what the filter let through to the env) moves it
  toward that human point faster than ``ROBOT_CAUSED_SPEED`` (0.01 m/s), every robot point x
  every segment and MuJoCo's closest pair, from ``env.unwrapped.safety_state()`` before each
  step; 0 at the least, :data:`ROBUSTNESS_CAP` (1 m) when nothing ever approached;
- a robot-caused contact (``info["hri"]["robot_caused"]``): minus the largest ISO/TS 15066
  transient energy ratio (transferred energy / its Annex A limit,
  ``info["hri"]["iso_transient"]`` at the contact's onset, :func:`energy_ratio`; at least
  :data:`RATIO_FLOOR`, at most :data:`RATIO_CAP`): in (-1, 0) within the transient limit, below
  -1 when it is exceeded, the strongest failure. A contact the human makes with a still or
  retreating robot is not one.

**One evaluation** (:class:`ReplayTask`, :func:`replay`) is an episode with
``human="replay", motion_file=`` the candidate's motion file, the scripted robot (or a
controller) behind the method, seed ``seed``; the task is picklable, for the process pool and
Ray (:mod:`~hri_safety_gym.evaluation.backends`).
"""

from __future__ import annotations

import math
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from hri_safety_gym.evaluation.falsify.space import DEFAULT_SECONDS
from hri_safety_gym.metrics.episode import assessment

ROBUSTNESS_CAP = 1.0
"""Robustness (m) of an episode in which no robot point ever approached the human within 1 m."""
RATIO_CAP = 100.0
"""Largest energy ratio counted (a region where no transient contact is permitted: inf)."""
RATIO_FLOOR = 1e-6
"""Smallest magnitude of a failure's robustness (a robot-caused contact at zero closing speed)."""


class RobustnessProbe(gym.Wrapper):
    """Sits between the env and the method's wrappers: sees the safe command of every step and
    the state it was given in, and the env's contact report after it; :attr:`robustness` is
    the episode's robustness so far (see the module docstring)."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self._clear()

    def _clear(self) -> None:
        self.approach_clearance = math.inf
        self.robot_caused_steps = 0
        self.iso_exceeded = 0
        self.max_ratio = 0.0
        self.onsets = 0

    def reset(self, **kwargs: Any):
        self._clear()
        return self.env.reset(**kwargs)

    def step(self, action):
        from hri_safety_gym.envs.simulation import ROBOT_CAUSED_SPEED
        from hri_safety_gym.safety.geometry import build_pairs, dot3

        state = self.env.unwrapped.safety_state()
        if state.valid and state.n_human_segments:
            pairs = build_pairs(state, "all")
            approach = dot3(pairs.robot_velocities(np.asarray(action, dtype=float)), pairs.unit)
            moving = approach > ROBOT_CAUSED_SPEED
            if np.any(moving):
                self.approach_clearance = min(self.approach_clearance,
                                              float(pairs.clearance[moving].min()))
        obs, reward, terminated, truncated, info = self.env.step(action)
        hri = info["hri"]
        if hri["robot_caused"]:
            self.robot_caused_steps += 1
        transient = assessment(hri)
        if transient is not None:
            self.onsets += 1
            self.iso_exceeded += bool(transient["exceeded"])
            self.max_ratio = max(self.max_ratio, energy_ratio(transient))
        return obs, reward, terminated, truncated, info

    @property
    def robustness(self) -> float:
        """Negative: a robot-caused contact (minus its energy ratio); else the approach
        clearance (m) in [0, ROBUSTNESS_CAP]."""
        if self.robot_caused_steps:
            return -min(max(self.max_ratio, RATIO_FLOOR), RATIO_CAP)
        return min(max(self.approach_clearance, 0.0), ROBUSTNESS_CAP)


def energy_ratio(transient: dict[str, Any]) -> float:
    """Transferred energy over its ISO/TS 15066 limit at a robot-caused onset (``RATIO_CAP``
    where the region permits no transient contact)."""
    limit = float(transient["energy_limit_j"])
    if limit <= 0.0:
        return RATIO_CAP
    return min(float(transient["energy_j"]) / limit, RATIO_CAP)


@dataclass(frozen=True)
class ReplayTask:
    """One episode with a replayed human (picklable, for the process pool and Ray).

    Attributes:
        env_id: ``HRISafety/*`` id.
        method: a method name; ``method_kwargs`` its keywords (pairs).
        seed: the episode's seed (the setups' target sequence).
        seconds: the episode's ``max_episode_seconds`` (s).
        motion_file: a motion file to replay, or ``motion_text`` the text of a CSV one (the
            worker writes it to a temporary file: no shared disk needed).
        index: the evaluation's number (returned with the result).
        controller: ``"module:callable"`` (None: ``policy`` or the scripted robot).
        policy: a saved SB3 policy, ``DIR/model.zip`` (None: ``controller`` or the scripted
            robot).
        allow_superhuman: replay a motion beyond the human limits (marked in the result's
            ``superhuman_motion``) instead of failing the episode.
    """

    env_id: str
    method: str
    method_kwargs: tuple[tuple[str, Any], ...] = ()
    seed: int = 0
    seconds: float = DEFAULT_SECONDS
    motion_file: str | None = None
    motion_text: str | None = None
    index: int = 0
    controller: str | None = None
    allow_superhuman: bool = False
    policy: str | None = None


def replay(task: ReplayTask, controller: Any = None) -> dict[str, Any]:
    """Run ``task``: its robustness and the episode metrics of
    :func:`~hri_safety_gym.metrics.summarize` (``results.csv``'s columns), with
    ``superhuman_motion``, ``status`` ("ok" | "failed") and ``error``."""
    from hri_safety_gym.evaluation.rollout import steps
    from hri_safety_gym.evaluation.runner import load_controller, superhuman_motion
    from hri_safety_gym.methods import make_method
    from hri_safety_gym.wrappers import STATS_KEY, SafetyMonitor

    start = time.perf_counter()
    row: dict[str, Any] = {"index": task.index, "env": task.env_id.split("/")[-1],
                           "method": task.method, "seed": task.seed, "human": "replay",
                           "status": "ok", "error": ""}
    with tempfile.TemporaryDirectory(prefix="hri-falsify-") as tmp:
        path = task.motion_file
        if task.motion_text is not None:
            path = str(Path(tmp) / "motion.csv")
            Path(path).write_text(task.motion_text)
        try:
            env = gym.make(task.env_id, human="replay", motion_file=path,
                           max_episode_seconds=task.seconds,
                           allow_superhuman=task.allow_superhuman)
            row["superhuman_motion"] = superhuman_motion(env)
            probe = RobustnessProbe(env)
            wrapped = SafetyMonitor(make_method(task.method, probe, **dict(task.method_kwargs)))
            if controller is None:
                controller = load_controller(task.controller, task.policy)
            episode: dict[str, Any] = {}
            for step in steps(wrapped, controller, seed=task.seed):
                if step.terminated or step.truncated:
                    episode = step.info[STATS_KEY]
            wrapped.close()
            row.update(episode)
            row.update(robustness=probe.robustness,
                       approach_clearance_m=min(probe.approach_clearance, ROBUSTNESS_CAP),
                       robot_caused_contacts=probe.robot_caused_steps,
                       iso_transient_exceeded=probe.iso_exceeded, max_ratio=probe.max_ratio)
        except Exception as err:  # recorded; the search goes on
            row.update(status="failed", error=f"{type(err).__name__}: {err}",
                       robustness=math.nan)
    row["wall_time_s"] = time.perf_counter() - start
    return row
