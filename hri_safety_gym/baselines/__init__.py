"""Baselines: the compared methods M-1..M-3, the method registry, scripted policies, the runner."""

from hri_safety_gym.baselines.limit_cycle import LimitCycleDetector
from hri_safety_gym.baselines.methods import (
    METHOD_NAMES,
    METHODS,
    DistanceScaling,
    StopInWorkspace,
    make_method,
)
from hri_safety_gym.baselines.policies import TrajectoryPolicy, applied_scale

__all__ = ["METHODS", "METHOD_NAMES", "DistanceScaling", "LimitCycleDetector", "StopInWorkspace",
           "TrajectoryPolicy", "applied_scale", "make_method"]
