"""The compared methods M-1 and M-2 and the scripted robot policy (Algorithm 1's internal time)."""

from hri_safety_gym.baselines.policies import TrajectoryPolicy, applied_scale
from hri_safety_gym.baselines.restrictions import DistanceScaling, StopInWorkspace

__all__ = ["DistanceScaling", "StopInWorkspace", "TrajectoryPolicy", "applied_scale"]
