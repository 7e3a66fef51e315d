"""Episode metrics: pure functions over an episode's per-step records."""

from hri_safety_gym.metrics.episode import EpisodeRecorder, summarize

__all__ = ["EpisodeRecorder", "summarize"]
