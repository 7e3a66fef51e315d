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
  hence ``v_rel,max = F / sqrt(mu k)``: ISO/TS 15066 Annex A.3, eq. A.3-A.6. The standard
  approximates the robot's effective mass by ``m_R = M/2 + m_L``; where the robot's inertia is
  known, m_R is its effective mass at the contact point along the normal,
  ``1 / (u^T J M^-1 J^T u)`` (Khatib 1995, "Inertial properties in robotic manipulation: an
  object-level framework", IJRR 14(1)), the quantity that approximation stands for.
- Protective separation distance ``S_p = S_h + S_r + S_s + C + Z_d + Z_r`` (ISO/TS 15066
  5.5.4, eq. 1-2) with constant speeds: ``S_h = v_h (T_r + T_s)``, ``S_r = v_r T_r`` and the
  stopping distance ``S_s = v_r T_s / 2`` at constant deceleration
  (:func:`protective_separation`).
- Human approach speed 1.6 m/s, 2.0 m/s within 0.5 m: ISO 13855:2010 clause 6 (K).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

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

_FORCE = {
    "transient": np.array([2.0 * REGION_LIMITS[r].force if REGION_LIMITS[r].transient_allowed
                           else 0.0 for r in BODY_REGIONS]),
    "quasi_static": np.array([REGION_LIMITS[r].force for r in BODY_REGIONS]),
}
"""Force limit (N) of each region of :data:`BODY_REGIONS` per contact type: transient 2 F (0
where transient contact is not permitted), quasi-static F."""
_STIFFNESS = np.array([REGION_LIMITS[r].stiffness * 1e3 for r in BODY_REGIONS])
"""Effective spring constant k of each region (N/m)."""
_HUMAN_MASS = np.array([REGION_LIMITS[r].mass for r in BODY_REGIONS])
"""Effective mass m_H of each region (kg)."""
for _table in (*_FORCE.values(), _STIFFNESS, _HUMAN_MASS):
    _table.setflags(write=False)


@lru_cache(maxsize=256)
def region_indices(regions: tuple[str, ...]) -> np.ndarray:
    """Indices into :data:`BODY_REGIONS` of the names ``regions`` (a read-only int array), the
    form :func:`permissible_speed` takes for many regions at once.

    Raises:
        UnknownNameError: a name that is not a body region.
    """
    indices = np.array([BODY_REGIONS.index(check_choice("body region", r, BODY_REGIONS))
                        for r in regions], dtype=np.intp)
    indices.setflags(write=False)
    return indices


def reduced_mass(human_mass: float | np.ndarray, robot_mass: float | np.ndarray
                 ) -> float | np.ndarray:
    """``mu = (1/m_H + 1/m_R)^-1`` (kg) of the two bodies of a contact (Annex A.3, eq. A.4);
    masses in kg, > 0, ``inf`` for a body that does not yield (element-wise on arrays)."""
    return 1.0 / (1.0 / human_mass + 1.0 / robot_mass)


def permissible_speed(region: str | int | np.ndarray, robot_effective_mass: float | np.ndarray,
                      contact: str = "transient") -> float | np.ndarray:
    """Largest closing speed (m/s) of robot and human along the contact normal at which a
    contact with ``region`` stays within its Annex A limit: ``v_max = F_c / sqrt(mu k)``
    with ``mu = (1/m_H + 1/m_R)^-1`` and the force limit F_c = 2 F for transient contact (0
    where transient contact is not permitted: skull/forehead and face, 5.5.5), F for
    quasi-static contact (Annex A.3, eq. A.3-A.6). The env's transient verdict
    (:func:`transient_contact`) and :class:`PowerForceMetric` both take it from here.

    Args:
        region: a name of :data:`BODY_REGIONS`, or an index into it, or an int array of
            indices (:func:`region_indices`) for many contacts at once.
        robot_effective_mass: m_R (kg), > 0 (``inf`` allowed), broadcast against ``region``.
        contact: ``"transient"`` or ``"quasi_static"``.

    Returns:
        v_max (m/s): a float for one region and a scalar mass, else an array.

    Raises:
        UnknownNameError: an unknown region or contact type.
    """
    force = _FORCE[check_choice("contact type", contact, CONTACT_TYPES)]
    index = (BODY_REGIONS.index(check_choice("body region", region, BODY_REGIONS))
             if isinstance(region, str) else region)
    mu = reduced_mass(_HUMAN_MASS[index], robot_effective_mass)
    return force[index] / np.sqrt(mu * _STIFFNESS[index])


def max_relative_speed(region: str, robot_mass: float, payload: float = 0.0,
                       contact: str = "transient") -> float:
    """:func:`permissible_speed` (m/s) with the standard's approximation of the robot's
    effective mass, ``m_R = M/2 + m_L``.

    Args:
        region: one of :data:`BODY_REGIONS`.
        robot_mass: M, total mass of the moving robot parts (kg).
        payload: m_L, effective payload including the tool (kg).
        contact: ``"transient"`` or ``"quasi_static"``.
    """
    return float(permissible_speed(region, 0.5 * robot_mass + payload, contact))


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
    index = BODY_REGIONS.index(check_choice("body region", region, BODY_REGIONS))
    check_range("robot_effective_mass", robot_effective_mass, 0.0, math.inf, low_open=True)
    check_range("relative_speed", relative_speed, 0.0, math.inf)
    mu = float(reduced_mass(_HUMAN_MASS[index], robot_effective_mass))
    force, k = float(_FORCE["transient"][index]), float(_STIFFNESS[index])
    permissible = float(permissible_speed(index, robot_effective_mass))
    return TransientContact(
        region=region, relative_speed_mps=float(relative_speed),
        permissible_speed_mps=permissible, energy_j=0.5 * mu * relative_speed ** 2,
        energy_limit_j=force ** 2 / (2.0 * k), robot_effective_mass_kg=float(robot_effective_mass),
        human_effective_mass_kg=float(_HUMAN_MASS[index]),
        exceeded=(not REGION_LIMITS[region].transient_allowed) or relative_speed > permissible)


def _pair_regions(state: SafetyState, pairs: Pairs, unknown: str) -> np.ndarray:
    """(P,) :data:`BODY_REGIONS` index of each pair's segment (``unknown`` when the state has
    no regions)."""
    regions = state.human_regions or (unknown,) * state.n_human_segments
    return region_indices(regions)[pairs.segment]


_ARM_INDICES = region_indices(ARM_REGIONS)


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


def protective_separation(human_speed: float | np.ndarray, robot_speed: float | np.ndarray,
                          params: SSMParams) -> float | np.ndarray:
    """The protective separation distance S_p (m) of ISO/TS 15066 5.5.4 (eq. 1-2) with
    constant speeds, element-wise:

    ``S_p = S_h + S_r + S_s + C + Z_d + Z_r`` with ``S_h = v_h (T_r + T_s)`` (the human's
    approach while the robot reacts and stops), ``S_r = v_r T_r`` (the robot's travel while it
    reacts), ``S_s = v_r T_s / 2`` (its stopping distance at constant deceleration), C the
    intrusion distance and Z_d, Z_r the position uncertainties of human and robot
    (:class:`SSMParams`).

    Args:
        human_speed: v_h, the human's directed speed toward the robot (m/s, >= 0).
        robot_speed: v_r, the robot's directed speed toward the human (m/s, >= 0).
        params: T_r, T_s, C, Z_d, Z_r.
    """
    p = params
    return (human_speed * (p.reaction_time + p.stopping_time)
            + robot_speed * (p.reaction_time + 0.5 * p.stopping_time)
            + p.intrusion + p.human_uncertainty + p.robot_uncertainty)


class SeparationMonitoringMetric(PairMetric):
    """SSM as a GVM metric: min over pairs of ``clearance - S_p`` (m), threshold 0.

    S_p is :func:`protective_separation` with v_r the robot point's speed toward the human
    (>= 0). Regions come from ``SafetyState.human_regions``; without them every segment counts
    as an arm region (the faster ISO 13855 speed within 0.5 m).
    """

    name = "SSM"
    default_threshold = 0.0

    def __init__(self, params: SSMParams | None = None, points: str = "all",
                 geometry: str = DEFAULT_GEOMETRY) -> None:
        super().__init__(points, geometry)
        self.params = SSMParams() if params is None else params
        if not isinstance(self.params, SSMParams):
            raise ParameterError(f"params must be SSMParams, got {type(self.params).__name__}")

    def pair_values(self, state: SafetyState, pairs: Pairs, velocity: np.ndarray, dt: float,
                    threshold: float | None = None) -> np.ndarray:
        """(S, P) separation margin (m) for robot point velocities (S, P, 3) m/s (the ISO
        times, whatever ``dt``)."""
        p = self.params
        v_robot = np.maximum(dot3(velocity, pairs.unit), 0.0)
        if p.human_speed == "measured":
            v_human = np.maximum(-dot3(pairs.human_velocity, pairs.unit), 0.0)
        else:
            arm = np.isin(_pair_regions(state, pairs, ARM_REGIONS[0]), _ARM_INDICES)
            v_human = np.where(arm & (pairs.clearance < 0.5), 2.0, 1.6)
        return pairs.clearance - protective_separation(v_human, v_robot, p)


@dataclass(frozen=True)
class PFLParams:
    """Power and force limiting parameters (ISO/TS 15066 5.5.5, Annex A).

    Attributes:
        robot_mass: M, moving mass of the robot arm (kg), for the standard's ``M/2 + m_L`` when
            the state gives no ``robot_inverse_inertia``; HRP-4's arm mass is not public, 4 kg is
            this project's estimate.
        payload: m_L, tool and payload (kg), e.g. a bottle; enters only ``M/2 + m_L`` (the
            inertia of a state carries what the robot's model carries).
        contact: ``"transient"`` (free body part, 2 F) or ``"quasi_static"`` (clamping, F).
        contact_margin: clearance (m) at or below which a pair counts as touching, so that its
            robot point must not move toward the human at all: 2 mm, twice the width over which
            MuJoCo's default soft contact sets in (solimp width 1 mm), so that surfaces just
            pushed apart by a contact count as touching, not as a new contact to make.
        unknown_region: region assumed when the state has no ``human_regions``; the default
            (skull/forehead) is the most conservative.
    """

    robot_mass: float = 4.0
    payload: float = 0.5
    contact: str = "transient"
    contact_margin: float = 0.002
    unknown_region: str = "skull_forehead"

    def __post_init__(self) -> None:
        check_range("robot_mass", self.robot_mass, 0.0, math.inf, low_open=True, high_open=True)
        check_range("payload", self.payload, 0.0, math.inf, high_open=True)
        check_choice("contact type", self.contact, CONTACT_TYPES)
        check_range("contact_margin", self.contact_margin, 0.0, 0.1)
        check_choice("body region", self.unknown_region, BODY_REGIONS)


class PowerForceMetric(PairMetric):
    """PFL as a GVM metric: per pair, the robot point's permissible speed toward the human
    minus its own, commanded or measured (m/s), threshold 0; the minimum over pairs.

    For a pair of clearance c (m), unit direction u (robot -> human: the contact normal for the
    closest pair), robot point velocity V_j (m/s, of the candidate command), the point's
    measured velocity V_a (m/s, from the state's ``robot_joint_velocities``; 0 without them)
    and human point velocity V_h (m/s):

    - Pairs that cannot come into contact within the control step (the filter's dt, 0.02 s in
      the envs) score +inf: those with ``c > c_0 + dt (max(|V_j|, |V_a|) + V_h,max)``, c_0
      the ``contact_margin`` and V_h,max the faster end point of the human segment (a
      clearance changes no faster than the two points' speeds add up); at 1 m/s of each that
      is 4.2 cm. The next step's call sees the pairs the step brought within reach.
    - The others score ``a - max(w(V_j), w(V_a))``, ``w(V) = |V|`` when ``V . u > 0`` and 0
      otherwise (:meth:`_closing`): the robot point may move toward the human at ``a`` at
      most, by its command and by the motion it already has, and by its whole speed, since
      the contact that begins within the step may have another normal than u. Within a
      control step the servos take the joints from their measured velocities toward the
      command, so a command alone does not bound the step's speed: an arm thrown back by a
      joint limit, or still braking from a faster command, can meet the human faster than it
      is commanded (the env's verdict judges the actual speed too). When the measured motion
      alone is too fast, no scale passes and GVM stops the robot (its servos brake hardest).
      In contact or penetration (``c <= c_0``) ``a = 0``: the robot must not push in at all
      (after a contact's onset the env judges every robot-caused step quasi-statically,
      against the solver force of a human who never yields, kN); GVM then gives 0 to a
      command that moves toward the human. Otherwise ``a = max(0, v_max - v_h)`` with
      ``v_h = max(-V_h . u, 0)`` the human's approach speed along u and
      ``v_max = permissible_speed(region, m_R)``: the env's verdict at a contact's onset
      (:func:`transient_contact`) judges the robot's normal speed plus the human's against the
      same v_max.

    The robot's effective mass along u is ``m_R = 1 / (u^T J M^-1 J^T u)`` (kg) with J the
    pair's robot point Jacobian and M^-1 the state's ``robot_inverse_inertia``, the mass the
    env's verdict uses (``Simulation.effective_mass``); a state without it (None) falls back to
    the standard's ``m_R = M/2 + m_L`` of :class:`PFLParams`. The envs give it whenever their
    closest pair is within ``CONTACT_CHECK_DISTANCE`` (0.15 m), where a contact can begin
    within a control step.

    A human whose approach alone is faster than v_max leaves ``a = 0``: the robot must not
    approach at all, the verdict's limit is out of its reach. HRP-4's effective masses at its
    closest points are 0.75-4 kg (TC-4), where v_max is 0.9-2.7 m/s for the trunk, 1.3-2.2 m/s
    for the arms, 1.4-1.8 m/s for the hand and 0.5-1.2 m/s for the lower leg, while a reaching
    hand peaks near 1.5 m/s and ISO 13855 assumes 1.6-2.0 m/s: e.g. at m_R = 2.5 kg a chest
    approaching at 1.6 m/s is beyond the chest's 1.15 m/s by itself. For the skull, forehead
    and face v_max is 0 (no transient contact permitted), so the robot never moves toward the
    head within reach of a contact. The region is the segment's ``SafetyState.human_regions``
    entry, ``unknown_region`` without them.

    The value is non-increasing in the scale of the command (a pair enters the reach and its
    speed toward the human grows as the scale grows), so GVM's scan from s = 1 down finds the
    largest passing scale.
    """

    name = "PFL"
    default_threshold = 0.0

    def __init__(self, params: PFLParams | None = None, points: str = "all",
                 geometry: str = DEFAULT_GEOMETRY) -> None:
        super().__init__(points, geometry)
        self.params = PFLParams() if params is None else params
        if not isinstance(self.params, PFLParams):
            raise ParameterError(f"params must be PFLParams, got {type(self.params).__name__}")

    def robot_mass(self, state: SafetyState, pairs: Pairs) -> np.ndarray:
        """(P,) robot effective mass m_R (kg) of each pair along its direction u:
        ``1 / (u^T J M^-1 J^T u)`` from ``state.robot_inverse_inertia`` (inf where the
        quadratic form is not positive: the point cannot move along u), or the standard's
        ``M/2 + m_L`` without it."""
        inverse_inertia = state.robot_inverse_inertia
        if inverse_inertia is None:
            p = self.params
            return np.full(pairs.size, 0.5 * p.robot_mass + p.payload)
        jacobians = pairs.jacobians[pairs.robot_row]                  # (P, 3, k)
        row = np.einsum("pi,pik->pk", pairs.unit, jacobians)           # u^T J
        inverse = np.einsum("pk,kl,pl->p", row, inverse_inertia, row)  # 1/kg
        positive = inverse > 0.0
        return np.where(positive, 1.0 / np.where(positive, inverse, 1.0), np.inf)

    def allowed_speed(self, state: SafetyState, pairs: Pairs) -> np.ndarray:
        """(P,) the speed ``a`` (m/s) at which each pair's robot point may move toward the
        human: 0 in contact (clearance <= ``contact_margin``), else
        ``max(0, v_max(region, m_R) - v_h)``."""
        p = self.params
        v_max = permissible_speed(_pair_regions(state, pairs, p.unknown_region),
                                  self.robot_mass(state, pairs), p.contact)
        human = np.maximum(-dot3(pairs.human_velocity, pairs.unit), 0.0)
        allowed = np.maximum(v_max - human, 0.0)
        return np.where(pairs.clearance <= p.contact_margin, 0.0, allowed)

    def pair_values(self, state: SafetyState, pairs: Pairs, velocity: np.ndarray, dt: float,
                    threshold: float | None = None) -> np.ndarray:
        """(S, P) speed margin ``a - max(w(V_j), w(V_a))`` (m/s, :meth:`_closing` ``w``) for
        robot point velocities (S, P, 3) m/s commanded for ``dt`` s (``V_a`` the points'
        measured velocities), +inf beyond the reach of a contact."""
        speed = np.sqrt(dot3(velocity, velocity))
        moving, actual = self._measured_motion(state, pairs)
        keep = self._within_reach(state, pairs, np.maximum(speed.max(axis=0), actual), dt)
        values = np.full(speed.shape, np.inf)
        if keep.size:
            sub = pairs.subset(keep)
            closing = np.maximum(self._closing(velocity[:, keep], speed[:, keep], sub.unit),
                                 self._closing(moving[keep], actual[keep], sub.unit))
            values[:, keep] = self._margins(sub, self.allowed_speed(state, sub),
                                            np.maximum(speed[:, keep], actual[keep]), closing,
                                            dt)
        return values

    def scaled(self, state: SafetyState, pairs: Pairs, velocity: np.ndarray, dt: float,
               threshold: float | None = None) -> Callable[[np.ndarray], np.ndarray]:
        """Scan evaluator: the pairs within reach of the fastest candidate (s = 1) or of the
        measured motion, their allowed speeds and their points' commanded and measured speeds
        and closing speeds are computed once; a candidate s scales the commanded ones."""
        speed = np.sqrt(dot3(velocity, velocity))
        moving, actual = self._measured_motion(state, pairs)
        keep = self._within_reach(state, pairs, np.maximum(speed, actual), dt)
        if not keep.size:
            return lambda s: np.full((len(s), pairs.size), np.inf)
        sub = pairs.subset(keep)
        allowed = self.allowed_speed(state, sub)
        speed = speed[keep]
        closing = self._closing(velocity[keep], speed, sub.unit)
        actual_closing = self._closing(moving[keep], actual[keep], sub.unit)
        actual = actual[keep]

        def evaluate(s: np.ndarray) -> np.ndarray:
            values = np.full((len(s), pairs.size), np.inf)
            values[:, keep] = self._margins(
                sub, allowed, np.maximum(s[:, None] * speed, actual),
                np.maximum(s[:, None] * closing, actual_closing), dt)
            return values
        return evaluate

    @staticmethod
    def _closing(velocity: np.ndarray, speed: np.ndarray, unit: np.ndarray) -> np.ndarray:
        """The speed (m/s) a robot point of ``velocity`` (..., 3) m/s and ``speed`` (...) m/s
        may meet the human with along a pair of direction ``unit`` (..., 3): its whole speed
        when it moves toward the human (``velocity . unit > 0``), else 0. The whole speed, not
        its component along u: the contact that begins within the step may have another
        normal and point than the closest pair (a forearm sliding along a hand meets it at a
        point whose normal has turned toward the motion)."""
        return np.where(dot3(velocity, unit) > 0.0, speed, 0.0)

    @staticmethod
    def _measured_motion(state: SafetyState, pairs: Pairs) -> tuple[np.ndarray, np.ndarray]:
        """The pairs' robot point velocities (P, 3) m/s at the state's measured joint
        velocities and their speeds (P,) m/s; zeros when the state does not give them."""
        qvel = state.robot_joint_velocities
        if qvel is None:
            return np.zeros((pairs.size, 3)), np.zeros(pairs.size)
        moving = pairs.robot_velocities(qvel)
        return moving, np.sqrt(dot3(moving, moving))

    def _within_reach(self, state: SafetyState, pairs: Pairs, speed: np.ndarray,
                      dt: float) -> np.ndarray:
        """Positions of the pairs whose clearance a robot point at ``speed`` (P,) m/s and the
        human's fastest end point could close within ``dt`` s (a superset of the pairs within
        reach, each of which :meth:`_margins` bounds by its own segment's speed)."""
        human = state.human_velocities
        fastest = math.sqrt(float(dot3(human, human).max(initial=0.0)))
        reach = self.params.contact_margin + dt * (speed + fastest)
        return np.flatnonzero(pairs.clearance <= reach)

    def _margins(self, pairs: Pairs, allowed: np.ndarray, speed: np.ndarray,
                 closing: np.ndarray, dt: float) -> np.ndarray:
        """(S, P) ``allowed - closing`` (m/s) of the pairs at robot point speeds ``speed`` and
        closing speeds ``closing`` (S, P) m/s, +inf where the clearance is beyond the reach
        ``contact_margin + dt (speed + V_h,max)`` of a contact within ``dt`` s."""
        reach = self.params.contact_margin + dt * (speed + pairs.human_speed_bound)
        return np.where(pairs.clearance <= reach, allowed - closing, np.inf)
