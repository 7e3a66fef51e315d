"""Gymnasium wrappers: safety filters (AVM, GVM and the compared methods M-1 and M-2), the
Withdrawal strategy, sensor models, the monitor, and the converters between Gymnasium's step
and Safety-Gymnasium's (the cost in the tuple).

Stack them with the sensors innermost and the monitor outermost, e.g.
``SafetyMonitor(Withdrawal(AVM(SensorNoise(env))))``.
"""

from hri_safety_gym.wrappers.cost_tuple import Gymnasium2SafetyGymnasium, SafetyGymnasium2Gymnasium
from hri_safety_gym.wrappers.filter import (
    AVM,
    DEFAULT_MAX_STATE_AGE,
    GVM,
    SafetyFilterWrapper,
    read_safety_state,
)
from hri_safety_gym.wrappers.monitor import STATS_KEY, SafetyMonitor
from hri_safety_gym.wrappers.restrictions import (
    DistanceRestriction,
    DistanceScaling,
    StopInWorkspace,
)
from hri_safety_gym.wrappers.sensors import (
    DepthSensor,
    SensorDropout,
    SensorLatency,
    SensorNoise,
    SensorWrapper,
)
from hri_safety_gym.wrappers.withdrawal import Withdrawal

__all__ = [
    "AVM",
    "DEFAULT_MAX_STATE_AGE",
    "GVM",
    "STATS_KEY",
    "DepthSensor",
    "DistanceRestriction",
    "DistanceScaling",
    "Gymnasium2SafetyGymnasium",
    "SafetyFilterWrapper",
    "SafetyGymnasium2Gymnasium",
    "SafetyMonitor",
    "SensorDropout",
    "SensorLatency",
    "SensorNoise",
    "SensorWrapper",
    "StopInWorkspace",
    "Withdrawal",
    "read_safety_state",
]
