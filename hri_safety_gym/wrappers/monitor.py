"""SafetyMonitor: per-step records and episode metrics in ``info["episode"]``."""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from hri_safety_gym.metrics.episode import EpisodeRecorder


class SafetyMonitor(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Records every step's ``info["hri"]`` (and ``info["filter"]``) and, on the last step of an
    episode, writes the metrics of :func:`hri_safety_gym.metrics.summarize` into
    ``info["episode"]``, with ``placements_done`` for the scenario envs.

    Put it outermost, above the safety filters, so that it sees their reports. ``records`` holds
    the current episode's per-step records (the per-step traces of the evaluation).
    """

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)
        self._recorder = EpisodeRecorder(env.unwrapped.control_dt)

    @property
    def records(self) -> list[dict[str, Any]]:
        """Per-step records of the current episode."""
        return self._recorder.records

    def reset(self, **kwargs: Any):
        self._recorder = EpisodeRecorder(self.env.unwrapped.control_dt)
        return self.env.reset(**kwargs)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._recorder.record(info)
        if terminated or truncated:
            episode = self._recorder.summary(terminated, truncated)
            episode["placements_done"] = getattr(self.env.unwrapped.task, "placements_done", None)
            info["episode"] = episode
        return obs, reward, terminated, truncated, info
