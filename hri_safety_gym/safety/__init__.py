"""The dissertation's safety methods as a pure-numpy library (no gymnasium, no mujoco).

Filters (``scale(state, qdot_cmd, dt) -> FilterResult``): :class:`AVMFilter` (M-4, M-3, eq. 3.4
variant), :class:`StopInWorkspaceFilter` (M-1), :class:`DistanceScalingFilter` (M-2),
:class:`GVMFilter` (Alg. 4) over any :class:`SafetyMetric`: :class:`SafetyIndex`,
:class:`AVMMetric`, :class:`SeparationMonitoringMetric`, :class:`PowerForceMetric`.
Withdrawal: :func:`withdrawal_force` and :class:`WithdrawalLogic`.
"""

from hri_safety_gym.safety import avm
from hri_safety_gym.safety.avm import AVMFilter, AVMMetric, AVMParams, restriction
from hri_safety_gym.safety.calibration import calibrate, recalibrated
from hri_safety_gym.safety.filters import FilterResult, SafetyFilter
from hri_safety_gym.safety.geometry import Pairs, build_pairs
from hri_safety_gym.safety.gvm import GVMFilter, PairMetric, SafetyMetric
from hri_safety_gym.safety.iso15066 import (
    BODY_REGIONS,
    REGION_LIMITS,
    PFLParams,
    PowerForceMetric,
    SeparationMonitoringMetric,
    SSMParams,
    TransientContact,
    max_relative_speed,
    permissible_speed,
    protective_separation,
    transient_contact,
)
from hri_safety_gym.safety.restrictions import DistanceScalingFilter, StopInWorkspaceFilter
from hri_safety_gym.safety.safety_index import (
    DSCase,
    SafetyIndex,
    SIParams,
    danger_score,
    safety_index,
    worst_human_action,
)
from hri_safety_gym.safety.state import MeasuredStates, SafetyState
from hri_safety_gym.safety.withdrawal import (
    PHASES,
    WithdrawalCommand,
    WithdrawalLogic,
    WithdrawalParams,
    withdrawal_force,
)

__all__ = [
    "BODY_REGIONS",
    "PHASES",
    "REGION_LIMITS",
    "AVMFilter",
    "AVMMetric",
    "AVMParams",
    "DSCase",
    "DistanceScalingFilter",
    "FilterResult",
    "GVMFilter",
    "MeasuredStates",
    "PFLParams",
    "PairMetric",
    "Pairs",
    "PowerForceMetric",
    "SIParams",
    "SSMParams",
    "SafetyFilter",
    "SafetyIndex",
    "SafetyMetric",
    "SafetyState",
    "SeparationMonitoringMetric",
    "StopInWorkspaceFilter",
    "TransientContact",
    "WithdrawalCommand",
    "WithdrawalLogic",
    "WithdrawalParams",
    "avm",
    "build_pairs",
    "calibrate",
    "danger_score",
    "max_relative_speed",
    "permissible_speed",
    "protective_separation",
    "recalibrated",
    "restriction",
    "safety_index",
    "transient_contact",
    "withdrawal_force",
    "worst_human_action",
]
