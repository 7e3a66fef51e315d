"""The compared methods M-1 and M-2 as filter wrappers (section 3.3.3): restrictions by distance
that ignore the direction of motion (M-3 and M-4 are AVM, :class:`~hri_safety_gym.wrappers.AVM`).
"""

from __future__ import annotations

from typing import ClassVar

import gymnasium as gym

from hri_safety_gym.safety import AVMParams, DistanceScalingFilter, StopInWorkspaceFilter
from hri_safety_gym.wrappers.filter import DEFAULT_MAX_STATE_AGE, SafetyFilterWrapper


class DistanceRestriction(SafetyFilterWrapper):
    """A compared method whose filter takes :class:`~hri_safety_gym.safety.AVMParams` and a
    pair selection; keyword arguments are the fields of ``AVMParams``."""

    filter_class: ClassVar[type]
    label: ClassVar[str]

    def __init__(self, env: gym.Env, points: str = "closest",
                 max_state_age: float = DEFAULT_MAX_STATE_AGE, apply: bool = True,
                 geometry: str = "surface", **avm_params: float) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, points=points, max_state_age=max_state_age,
                                                 apply=apply, geometry=geometry, **avm_params)
        super().__init__(env, self.filter_class(AVMParams(**avm_params), points=points,
                                                geometry=geometry),
                         self.label, max_state_age, apply)


class StopInWorkspace(DistanceRestriction):
    """M-1: stop whenever the human is closer than D_max (partial isolation), else cap V_safe."""

    filter_class = StopInWorkspaceFilter
    label = "M-1"


class DistanceScaling(DistanceRestriction):
    """M-2: speed limit (d - D_min) / (D_max - D_min) V_safe, the direction of motion ignored."""

    filter_class = DistanceScalingFilter
    label = "M-2"
