"""Stalls: the longest time an episode goes without a placement, measured through the runner.

:class:`ProgressClock` wraps a controller and notes when the observation's ``task_progress``
(the fraction of placements done) rises; :func:`longest_stall_s` turns those times and the end
of the episode into the longest gap (s), from the start to the first placement, between
placements, and from the last placement to the end (the time limit when the episode did not
finish). :func:`stall_check` runs a saved policy with it on many seeds through
:func:`~hri_safety_gym.evaluation.runner.run_episode` (the code of ``evaluate --policy``).
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from hri_safety_gym.errors import ParameterError

STALL_LIMIT_S = 30.0
"""The longest time without a placement (s) the robust policy's criterion allows
(``benchmarks/robust_policy.py``, ``benchmarks/select_checkpoint.py``)."""


class ProgressClock:
    """A controller (SB3's ``predict``) that records when ``observation[index]`` rises.

    ``predict`` is called with the observation after every step (the reset one first), so the
    ``k``-th call sees the state at ``k * dt`` s.

    Attributes:
        rises_s: times (s) at which the progress entry was seen higher than before.
    """

    def __init__(self, controller: Any, index: int, dt: float) -> None:
        self.controller, self.index, self.dt = controller, int(index), float(dt)
        self.calls, self.last = 0, 0.0
        self.rises_s: list[float] = []

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The wrapped controller's action; notes a rise of the progress entry."""
        progress = float(np.asarray(observation).reshape(-1)[self.index])
        if progress > self.last + 1e-9:
            self.rises_s.append(self.calls * self.dt)
        self.last, self.calls = max(self.last, progress), self.calls + 1
        return self.controller.predict(observation, state, episode_start, deterministic)

    def loop_state(self) -> np.ndarray:
        """The wrapped controller's (the clock itself never changes the commands)."""
        return self.controller.loop_state()


def longest_stall_s(rises_s: Sequence[float], end_s: float) -> float:
    """The longest of the gaps between 0, the placement times ``rises_s`` and ``end_s`` (s)."""
    times = np.concatenate([[0.0], np.asarray(rises_s, dtype=float), [float(end_s)]])
    return float(np.max(np.diff(times)))


def _layout(env_id: str) -> tuple[int, float]:
    """The ``task_progress`` index and the control period (s) of ``env_id``."""
    import gymnasium as gym

    env = gym.make(env_id)
    index, dt = env.unwrapped.obs_layout["task_progress"].start, env.unwrapped.control_dt
    env.close()
    return int(index), float(dt)


def stall_episode(policy: str, env_id: str, method: str, seed: int, human: str,
                  env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """One runner episode of the saved ``policy``; its row with ``longest_stall_s`` (s).

    Raises:
        RuntimeError: the episode failed (the runner's error).
    """
    from hri_safety_gym.evaluation.runner import EpisodeTask, run_episode
    from hri_safety_gym.rl.policy import load_policy

    clock = ProgressClock(load_policy(policy), *_layout(env_id))
    task = EpisodeTask(env_id, method, 0, seed, human=human, policy=policy,
                       env_kwargs=dict(env_kwargs))
    row = run_episode(task, controller=clock)
    if row["status"] != "ok":
        raise RuntimeError(f"{env_id} {method} seed {seed}: {row['error']}")
    row["longest_stall_s"] = longest_stall_s(clock.rises_s, float(row["completion_time_s"]))
    return row


def stall_check(policy: str | Path, env_id: str, method: str, seeds: Sequence[int],
                human: str = "stochastic", env_kwargs: dict[str, Any] | None = None,
                workers: int = 2) -> list[dict[str, Any]]:
    """:func:`stall_episode` on every seed (``workers`` processes); the rows in seed order."""
    if workers < 1 or not seeds:
        raise ParameterError(f"need workers >= 1 and seeds, got {workers}, {list(seeds)}")
    args = [(str(policy), env_id, method, int(s), human, dict(env_kwargs or {})) for s in seeds]
    if workers == 1:
        return [stall_episode(*a) for a in args]
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("forkserver")) \
            as pool:
        return list(pool.map(stall_episode, *zip(*args, strict=True)))
