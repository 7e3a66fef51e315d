"""Baseline controllers and methods: scripted policies (M-1..M-3 wrappers come with the filters)."""

from hri_safety_gym.baselines.policies import TrajectoryPolicy, applied_scale

__all__ = ["TrajectoryPolicy", "applied_scale"]
