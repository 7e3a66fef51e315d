"""The compared methods as wrappers, and the method registry (section 3.3.3, design section 6)."""

from __future__ import annotations

from collections.abc import Callable
from typing import ClassVar

import gymnasium as gym

from hri_safety_gym.errors import check_choice
from hri_safety_gym.safety import (
    AVMParams,
    DistanceScalingFilter,
    PowerForceMetric,
    SafetyIndex,
    SeparationMonitoringMetric,
    StopInWorkspaceFilter,
)
from hri_safety_gym.wrappers import AVM, DEFAULT_MAX_STATE_AGE, GVM, SafetyFilterWrapper, Withdrawal


class _DistanceRestriction(SafetyFilterWrapper):
    """A compared method whose filter takes :class:`~hri_safety_gym.safety.AVMParams` and a
    pair selection; keyword arguments are the fields of ``AVMParams``."""

    filter_class: ClassVar[type]
    label: ClassVar[str]

    def __init__(self, env: gym.Env, points: str = "closest",
                 max_state_age: float = DEFAULT_MAX_STATE_AGE, apply: bool = True,
                 **avm_params: float) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, points=points, max_state_age=max_state_age,
                                                 apply=apply, **avm_params)
        super().__init__(env, self.filter_class(AVMParams(**avm_params), points=points),
                         self.label, max_state_age, apply)


class StopInWorkspace(_DistanceRestriction):
    """M-1: stop whenever the human is closer than D_max (partial isolation), else cap V_safe."""

    filter_class = StopInWorkspaceFilter
    label = "M-1"


class DistanceScaling(_DistanceRestriction):
    """M-2: speed limit (d - D_min) / (D_max - D_min) V_safe, the direction of motion ignored."""

    filter_class = DistanceScalingFilter
    label = "M-2"


METHODS: dict[str, Callable[..., gym.Env]] = {
    "none": lambda env: env,
    "M-1": StopInWorkspace,
    "M-2": DistanceScaling,
    "M-3": lambda env, **kw: AVM(env, points="closest", **kw),
    "M-4": AVM,
    "GVM-SI": lambda env, **kw: GVM(env, SafetyIndex(), method="GVM-SI", **kw),
    "M-4+Withdrawal": lambda env: Withdrawal(AVM(env)),
    "GVM-SSM": lambda env, **kw: GVM(env, SeparationMonitoringMetric(), method="GVM-SSM", **kw),
    "GVM-PFL": lambda env, **kw: GVM(env, PowerForceMetric(), method="GVM-PFL", **kw),
}
"""Every method of the benchmark by name, with the dissertation's default parameters. The
filters (all but "none" and "M-4+Withdrawal") take the wrappers' keyword arguments, e.g.
``apply=False`` to compute without acting."""

METHOD_NAMES = tuple(METHODS)


def make_method(name: str, env: gym.Env, **kwargs: object) -> gym.Env:
    """``env`` wrapped in method ``name`` (one of :data:`METHOD_NAMES`; "none" returns it as is);
    ``kwargs`` go to the filter wrapper (e.g. ``apply=False``).

    Raises:
        UnknownNameError: for a name not in :data:`METHOD_NAMES` (the message lists them).
    """
    return METHODS[check_choice("method", name, METHOD_NAMES)](env, **kwargs)
