"""The scripted robot policy (Algorithm 1's internal time) and the validity checks that drive it.

The compared methods M-1 and M-2 are filter wrappers
(:class:`~hri_safety_gym.wrappers.StopInWorkspace`,
:class:`~hri_safety_gym.wrappers.DistanceScaling`), exported here too.
"""

from hri_safety_gym.baselines.policies import TrajectoryPolicy, applied_scale
from hri_safety_gym.wrappers import DistanceScaling, StopInWorkspace

__all__ = ["DistanceScaling", "StopInWorkspace", "TrajectoryPolicy", "applied_scale"]
