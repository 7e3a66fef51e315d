"""ISO/TS 15066 metrics for GVM: speed and separation monitoring (SSM) and power and force
limiting (PFL).

Sources of the figures (ISO/TS 15066:2016 is not public; these are the values as reproduced in
public sources):

- Body regions, maximum permissible quasi-static contact forces and effective spring constants:
  ISO/TS 15066:2016 Annex A, Table A.2, as reproduced by Marvel & Norcross (2017), "Implementing
  speed and separation monitoring in collaborative robot workcells", Robotics and
  Computer-Integrated Manufacturing 44, and in the body-part configuration of the open SaRA
  shield (github.com/JakobThumm/sara-shield). Transient contact may reach twice the quasi-static
  force; transient contact with the skull, forehead or face is not permitted (ISO/TS 15066 5.5.5).
- Effective masses of the body regions: ISO/TS 15066:2016 Annex A, Table A.3 (same sources).
- Transferred energy ``E = F^2 / (2k) = mu v_rel^2 / 2``, ``mu = (1/m_H + 1/m_R)^-1``,
  ``m_R = M/2 + m_L``, hence ``v_rel,max = F / sqrt(mu k)``: ISO/TS 15066 Annex A.3, eq. A.3-A.6.
- Protective separation distance ``S_p = v_h (T_r + T_s) + v_r T_r + B + C + Z_d + Z_r``:
  ISO/TS 15066 5.5.4, eq. 1-2 with constant speeds.
- Human approach speed 1.6 m/s, 2.0 m/s within 0.5 m: ISO 13855:2010 clause 6 (K).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hri_safety_gym.errors import ParameterError, check_choice, check_range
from hri_safety_gym.safety.geometry import DEFAULT_GEOMETRY, Pairs, dot3
from hri_safety_gym.safety.gvm import PairMetric
from hri_safety_gym.safety.state import SafetyState

BODY_REGIONS = ("skull_forehead", "face", "neck", "back_shoulders", "chest", "abdomen", "pelvis",
                "upper_arm", "lower_arm", "hand_fingers", "thigh_knee", "lower_leg")
"""ISO/TS 15066 body regions, the values of ``SafetyState.human_regions`` (lower_leg also covers
the feet)."""


@dataclass(frozen=True)
class RegionLimit:
    """ISO/TS 15066 Annex A figures of one body region.

    Attributes:
        force: maximum permissible quasi-static contact force F (N), Table A.2.
        stiffness: effective spring constant k (N/mm), Table A.2.
        mass: effective mass m_H of the body region (kg), Table A.3.
        transient_allowed: False for skull/forehead and face (5.5.5).
    """

    force: float
    stiffness: float
    mass: float
    transient_allowed: bool = True


REGION_LIMITS: dict[str, RegionLimit] = {
    "skull_forehead": RegionLimit(130.0, 150.0, 4.4, transient_allowed=False),
    "face": RegionLimit(65.0, 75.0, 4.4, transient_allowed=False),
    "neck": RegionLimit(150.0, 50.0, 1.2),
    "back_shoulders": RegionLimit(210.0, 35.0, 40.0),
    "chest": RegionLimit(140.0, 25.0, 40.0),
    "abdomen": RegionLimit(110.0, 10.0, 40.0),
    "pelvis": RegionLimit(180.0, 25.0, 40.0),
    "upper_arm": RegionLimit(150.0, 30.0, 3.0),
    "lower_arm": RegionLimit(160.0, 40.0, 2.0),
    "hand_fingers": RegionLimit(140.0, 75.0, 0.6),
    "thigh_knee": RegionLimit(220.0, 50.0, 75.0),
    "lower_leg": RegionLimit(130.0, 60.0, 75.0),
}
ARM_REGIONS = ("upper_arm", "lower_arm", "hand_fingers")
CONTACT_TYPES = ("transient", "quasi_static")


def max_relative_speed(region: str, robot_mass: float, payload: float = 0.0,
                       contact: str = "transient") -> float:
    """Largest relative speed (m/s) at which a contact with ``region`` stays within its limit.

    ``v_rel,max = F / sqrt(mu k)`` with ``mu = (1/m_H + 1/m_R)^-1``, ``m_R = M/2 + m_L``; F is
    doubled for transient contact, which is not permitted (0 m/s) for skull/forehead and face.

    Args:
        region: one of :data:`BODY_REGIONS`.
        robot_mass: M, total mass of the moving robot parts (kg).
        payload: m_L, effective payload including the tool (kg).
        contact: ``"transient"`` or ``"quasi_static"``.
    """
    limit = REGION_LIMITS[check_choice("body region", region, BODY_REGIONS)]
    check_choice("contact type", contact, CONTACT_TYPES)
    force = limit.force
    if contact == "transient":
        if not limit.transient_allowed:
            return 0.0
        force *= 2.0
    m_robot = 0.5 * robot_mass + payload
    mu = 1.0 / (1.0 / limit.mass + 1.0 / m_robot)
    return force / math.sqrt(mu * limit.stiffness * 1e3)


@dataclass(frozen=True)
class TransientContact:
    """ISO/TS 15066 Annex A assessment of one transient contact (SI units).

    Attributes:
        region: the body region hit.
        relative_speed_mps: closing speed of robot and human along the contact normal (m/s).
        permissible_speed_mps: ``v_rel,max = F_t / sqrt(mu k)`` (m/s), 0 where transient contact
            is not permitted (skull/forehead, face).
        energy_j: transferred energy ``mu v_rel^2 / 2`` (J).
        energy_limit_j: ``F_t^2 / (2 k)`` (J), 0 where transient contact is not permitted.
        robot_effective_mass_kg: m_R (kg) along the contact normal.
        human_effective_mass_kg: m_H of the region (kg), Table A.3.
        exceeded: the relative speed is above the permissible one (equivalently, the energy
            above its limit), or the region admits no transient contact.
    """

    region: str
    relative_speed_mps: float
    permissible_speed_mps: float
    energy_j: float
    energy_limit_j: float
    robot_effective_mass_kg: float
    human_effective_mass_kg: float
    exceeded: bool

    def as_dict(self) -> dict[str, float | str | bool]:
        """The fields as a plain dict (for ``info`` and records)."""
        return dict(self.__dict__)


def transient_contact(region: str, robot_effective_mass: float,
                      relative_speed: float) -> TransientContact:
    """Annex A transient-contact verdict for a robot of effective mass ``robot_effective_mass``
    (kg) along the contact normal hitting ``region`` at ``relative_speed`` (m/s).

    ``mu = (1/m_H + 1/m_R)^-1``, ``E = mu v^2 / 2``, ``E_max = F_t^2 / (2k)``,
    ``v_max = F_t / sqrt(mu k)`` with the transient force limit ``F_t = 2 F`` (Annex A.3,
    eq. A.3-A.6). The standard approximates m_R by ``M/2 + m_L``; here it is the robot's
    effective mass at the contact point along the normal (from its mass matrix), the quantity
    that approximation stands for.

    Raises:
        UnknownNameError: an unknown region. ParameterError: a mass <= 0 or a speed < 0.
    """
    limit = REGION_LIMITS[check_choice("body region", region, BODY_REGIONS)]
    check_range("robot_effective_mass", robot_effective_mass, 0.0, math.inf, low_open=True)
    check_range("relative_speed", relative_speed, 0.0, math.inf)
    mu = 1.0 / (1.0 / limit.mass + 1.0 / robot_effective_mass)
    k = limit.stiffness * 1e3                          # N/mm -> N/m
    force = 2.0 * limit.force if limit.transient_allowed else 0.0
    permissible = force / math.sqrt(mu * k)
    return TransientContact(
        region=region, relative_speed_mps=float(relative_speed),
        permissible_speed_mps=permissible, energy_j=0.5 * mu * relative_speed ** 2,
        energy_limit_j=force ** 2 / (2.0 * k), robot_effective_mass_kg=float(robot_effective_mass),
        human_effective_mass_kg=limit.mass,
        exceeded=(not limit.transient_allowed) or relative_speed > permissible)


def _pair_regions(state: SafetyState, pairs: Pairs, unknown: str) -> list[str]:
    """Body region of each pair's segment (``unknown`` when the state has no regions)."""
    regions = state.human_regions or (unknown,) * state.n_human_segments
    for region in set(regions):
        check_choice("body region", region, BODY_REGIONS)
    return [regions[i] for i in pairs.segment]


@dataclass(frozen=True)
class SSMParams:
    """Speed and separation monitoring parameters (ISO/TS 15066 5.5.4).

    Attributes:
        reaction_time: T_r, sensing and controller reaction time (s); this project's choice.
        stopping_time: T_s, robot stopping time (s); this project's choice for a light arm.
        intrusion: C, intrusion distance (m); 0 because tracked capsules already cover the body.
        human_uncertainty: Z_d, human position uncertainty (m), a suit-like tracker's error.
        robot_uncertainty: Z_r, robot position uncertainty (m).
        human_speed: ``"iso13855"`` (1.6 m/s, 2.0 m/s for arm regions within 0.5 m) or
            ``"measured"`` (the human point's measured speed toward the robot).
    """

    reaction_time: float = 0.1
    stopping_time: float = 0.2
    intrusion: float = 0.0
    human_uncertainty: float = 0.02
    robot_uncertainty: float = 0.01
    human_speed: str = "iso13855"

    def __post_init__(self) -> None:
        for name in ("reaction_time", "stopping_time", "intrusion", "human_uncertainty",
                     "robot_uncertainty"):
            check_range(name, getattr(self, name), 0.0, math.inf, high_open=True)
        check_choice("human_speed", self.human_speed, ("iso13855", "measured"))


class SeparationMonitoringMetric(PairMetric):
    """SSM as a GVM metric: min over pairs of ``clearance - S_p`` (m), threshold 0.

    ``S_p = v_h (T_r + T_s) + v_r T_r + B + C + Z_d + Z_r`` with v_r the robot point's speed
    toward the human (>= 0) and B = v_r T_s / 2, the stopping distance at constant deceleration.
    Regions come from ``SafetyState.human_regions``; without them every segment counts as an arm
    region (the faster ISO 13855 speed within 0.5 m).
    """

    name = "SSM"
    default_threshold = 0.0

    def __init__(self, params: SSMParams | None = None, points: str = "all",
                 geometry: str = DEFAULT_GEOMETRY) -> None:
        super().__init__(points, geometry)
        self.params = SSMParams() if params is None else params
        if not isinstance(self.params, SSMParams):
            raise ParameterError(f"params must be SSMParams, got {type(self.params).__name__}")

    def pair_values(self, state: SafetyState, pairs: Pairs, velocity: np.ndarray,
                    threshold: float | None = None) -> np.ndarray:
        """(S, P) separation margin (m) for robot point velocities (S, P, 3) m/s."""
        p = self.params
        v_robot = np.maximum(dot3(velocity, pairs.unit), 0.0)
        if p.human_speed == "measured":
            v_human = np.maximum(-dot3(pairs.human_velocity, pairs.unit), 0.0)
        else:
            arm = np.isin(_pair_regions(state, pairs, ARM_REGIONS[0]), ARM_REGIONS)
            v_human = np.where(arm & (pairs.clearance < 0.5), 2.0, 1.6)
        separation = (v_human * (p.reaction_time + p.stopping_time)
                      + v_robot * (p.reaction_time + 0.5 * p.stopping_time)
                      + p.intrusion + p.human_uncertainty + p.robot_uncertainty)
        return pairs.clearance - separation


@dataclass(frozen=True)
class PFLParams:
    """Power and force limiting parameters (ISO/TS 15066 5.5.5, Annex A).

    Attributes:
        robot_mass: M, moving mass of the robot arm (kg); HRP-4's arm mass is not public, 4 kg
            is this project's estimate.
        payload: m_L, tool and payload (kg), e.g. a bottle.
        contact: ``"transient"`` (free body part, 2 F) or ``"quasi_static"`` (clamping, F).
        contact_distance: pairs closer than this clearance (m) count as possible contacts.
        unknown_region: region assumed when the state has no ``human_regions``; the default
            (skull/forehead) is the most conservative.
    """

    robot_mass: float = 4.0
    payload: float = 0.5
    contact: str = "transient"
    contact_distance: float = 0.30
    unknown_region: str = "skull_forehead"

    def __post_init__(self) -> None:
        check_range("robot_mass", self.robot_mass, 0.0, math.inf, low_open=True, high_open=True)
        check_range("payload", self.payload, 0.0, math.inf, high_open=True)
        check_choice("contact type", self.contact, CONTACT_TYPES)
        check_range("contact_distance", self.contact_distance, 0.0, math.inf, high_open=True)
        check_choice("body region", self.unknown_region, BODY_REGIONS)


class PowerForceMetric(PairMetric):
    """PFL as a GVM metric: min over pairs of ``v_rel,max(region) - v_approach`` (m/s), threshold
    0, where v_approach = max((V_j - V_h) . u, 0) is the closing speed along the pair direction
    u. Pairs farther than ``contact_distance`` cannot be in contact and score +inf.
    """

    name = "PFL"
    default_threshold = 0.0

    def __init__(self, params: PFLParams | None = None, points: str = "all",
                 geometry: str = DEFAULT_GEOMETRY) -> None:
        super().__init__(points, geometry)
        self.params = PFLParams() if params is None else params
        if not isinstance(self.params, PFLParams):
            raise ParameterError(f"params must be PFLParams, got {type(self.params).__name__}")
        p = self.params
        self.speed_limits = {r: max_relative_speed(r, p.robot_mass, p.payload, p.contact)
                             for r in BODY_REGIONS}

    def pair_values(self, state: SafetyState, pairs: Pairs, velocity: np.ndarray,
                    threshold: float | None = None) -> np.ndarray:
        """(S, P) speed margin (m/s) for robot point velocities (S, P, 3) m/s."""
        regions = _pair_regions(state, pairs, self.params.unknown_region)
        limit = np.array([self.speed_limits[r] for r in regions])
        closing = dot3(velocity - pairs.human_velocity, pairs.unit)
        margin = limit - np.maximum(closing, 0.0)
        return np.where(pairs.clearance < self.params.contact_distance, margin, np.inf)
