"""SafetyMonitor: per-step records and episode metrics in ``info["hri_episode"]``."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from hri_safety_gym.errors import ParameterError
from hri_safety_gym.metrics.episode import EpisodeRecorder

STATS_KEY = "hri_episode"
"""Where :class:`SafetyMonitor` writes the episode metrics by default: not ``info["episode"]``,
which Gymnasium's ``RecordEpisodeStatistics`` and Stable-Baselines3's ``Monitor`` own."""


class SafetyMonitor(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Records every step's ``info["hri"]`` (and ``info["filter"]``) and, on the last step of an
    episode, writes the metrics of :func:`hri_safety_gym.metrics.summarize` into
    ``info[stats_key]`` (default ``"hri_episode"``, :data:`STATS_KEY`), with ``placements_done``
    for the scenario envs.

    Put it outermost, above the safety filters, so that it sees their reports. ``records`` holds
    the current episode's per-step records (the per-step traces of the evaluation).
    """

    def __init__(self, env: gym.Env, stats_key: str = STATS_KEY) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, stats_key=stats_key)
        gym.Wrapper.__init__(self, env)
        if not isinstance(stats_key, str) or not stats_key or stats_key == "episode":
            raise ParameterError(f"stats_key must be a non-empty info key other than 'episode' "
                                 f"(Gymnasium's and SB3's), got {stats_key!r}")
        self.stats_key = stats_key
        if getattr(env.unwrapped, "info_kind", "full") == "light":
            raise ParameterError("SafetyMonitor records info['hri'], which info='light' leaves "
                                 "out; make the env with info='full' (the default)")
        self._recorder = EpisodeRecorder(env.unwrapped.control_dt)

    @property
    def records(self) -> list[dict[str, Any]]:
        """Per-step records of the current episode."""
        return self._recorder.records

    def loop_state(self) -> np.ndarray:
        """Nothing the loop depends on: the records do not change what the robot does."""
        return np.zeros(0)

    def reset(self, **kwargs: Any):
        self._recorder = EpisodeRecorder(self.env.unwrapped.control_dt)
        return self.env.reset(**kwargs)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._recorder.record(info)
        if terminated or truncated:
            info[self.stats_key] = self._episode(terminated, truncated)
        return obs, reward, terminated, truncated, info

    def _episode(self, terminated: bool, truncated: bool) -> dict[str, Any]:
        episode = self._recorder.summary(terminated, truncated)
        episode["placements_done"] = getattr(self.env.unwrapped.task, "placements_done", None)
        return episode

    def extend_periodic(self, period_steps: int) -> dict[str, Any]:
        """End the episode as if its last ``period_steps`` steps repeated until the env's time
        limit; the truncated episode's metrics, with ``fast_forward_s``, the simulated time (s)
        so added.

        For a loop found periodic by
        :class:`~hri_safety_gym.evaluation.fast_forward.LimitCycleDetector`: the records of the
        remaining steps are those of the last period, in order, at their times.

        Raises:
            ValueError: fewer than ``period_steps`` steps recorded.
        """
        records = self._recorder.records
        if not 1 <= period_steps <= len(records):
            raise ValueError(f"period_steps must be in [1, {len(records)}] (the steps recorded), "
                             f"got {period_steps}")
        base = self.env.unwrapped
        dt, last = base.control_dt, records[-1]["time"]
        remaining = max(0, int(np.ceil((base.max_episode_seconds - last) / dt - 1e-6)))
        cycle = records[-period_steps:]
        for i in range(remaining):
            records.append({**cycle[i % period_steps], "time": last + (i + 1) * dt})
        episode = self._episode(False, True)
        episode["fast_forward_s"] = remaining * dt
        return episode
