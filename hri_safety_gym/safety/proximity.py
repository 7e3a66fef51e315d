"""Proximity measures of one step at the closest robot-human pair: the ISO/TS 15066 speed and
separation monitoring (SSM) margin and the near-miss energy (pure numpy, SI units).

Both judge what a method lets the robot do near the human without a contact having happened,
so they separate methods that all avoid contact:

- **SSM margin** ``clearance - S_p`` (m): S_p is the protective separation distance of
  ISO/TS 15066 5.5.4 (:func:`~hri_safety_gym.safety.iso15066.protective_separation`) from the
  robot's actual speed toward the human at the closest pair and the human's measured speed
  toward the robot there, with the parameters of :data:`SSM_MEASURE`. A negative margin means
  the robot could not have stopped before the separation closed, had both kept their speeds.
- **near-miss energy ratio**: the ISO/TS 15066 Annex A transient energy ratio (energy over its
  limit, ``(v / v_max)^2``) that a contact at the closest pair would have had at this moment's
  closing speed (:func:`near_miss_closing_speed`) and the robot's effective mass along the
  normal; set while the clearance is below :data:`NEAR_MISS_DISTANCE`. The episode metrics take
  it at the local minima of the clearance (:mod:`hri_safety_gym.metrics.episode`).
"""

from __future__ import annotations

import math

import numpy as np

from hri_safety_gym.safety.iso15066 import SSMParams, permissible_speed, protective_separation

NEAR_MISS_DISTANCE = 0.10
"""D_min (m): the clearance below which a local minimum counts as a near miss, and the episode's
time within D_min is counted: AVM's D_min (``AVMParams.d_min``, the dissertation's 0.10 m),
where every AVM-like method has cut the robot to its recovery speed."""

NEAR_MISS_PROMINENCE = 0.01
"""How far (m) the clearance must rise on both sides of a local minimum, before it falls lower,
for the minimum to count as a near miss of its own: one approach is one near miss, however the
clearance jitters at its bottom (a chosen value; the dissertation defines no near miss)."""

SSM_MEASURE = SSMParams(human_speed="measured")
"""The SSM parameters of the measure (:class:`~hri_safety_gym.safety.iso15066.SSMParams`'s
defaults, the same as the GVM-SSM method's): T_r 0.1 s (sensing and control reaction time),
T_s 0.2 s (stopping time of a light arm), C 0 m (the tracked capsules cover the body: no
intrusion past a sensing field), Z_d 0.02 m (a suit-like tracker's position error), Z_r 0.01 m
(the robot's position error), with the human's measured speed toward the robot, v_h: ISO 13855's
constant 1.6 m/s would make S_p at least 0.51 m, beyond the envs' 0.5 m measuring range, so
every measured step of a close-proximity task would fall short whatever the robot did."""


def ssm_margin(clearance: float, robot_speed: float, human_speed: float,
               params: SSMParams = SSM_MEASURE) -> tuple[float, float]:
    """The protective separation distance S_p (m) and the margin ``clearance - S_p`` (m) of a
    pair of signed ``clearance`` (m) whose robot point moves toward the human at
    ``robot_speed`` (m/s, along the pair's normal; negative: away) and whose human point moves
    toward the robot at ``human_speed`` (m/s; negative: away). Only the approaching parts count
    (the standard's directed speeds, >= 0)."""
    separation = float(protective_separation(max(human_speed, 0.0), max(robot_speed, 0.0),
                                             params))
    return separation, clearance - separation


def near_miss_closing_speed(robot_speed: float, human_speed: float) -> float:
    """The closing speed (m/s) a contact at a pair would have had: the robot's speed toward the
    human plus the human's toward the robot (m/s, each along the normal, negative away), but
    never less than the robot's own, and at least 0 (the env's rule for a robot-caused
    contact's verdict: a human moving away does not discount what the robot brings, he may stop
    at any moment)."""
    return max(robot_speed + human_speed, robot_speed, 0.0)


def near_miss_energy_ratio(region: str, robot_effective_mass: float,
                           closing_speed: float) -> float:
    """The Annex A transient energy ratio ``E / E_max = (v / v_max)^2`` of a contact with
    ``region`` at ``closing_speed`` (m/s, >= 0) by a robot of effective mass
    ``robot_effective_mass`` (kg, > 0, inf allowed) along the normal, ``v_max``
    :func:`~hri_safety_gym.safety.iso15066.permissible_speed`: inf for a region where no
    transient contact is permitted (skull/forehead, face) at a speed > 0, 0 at speed 0."""
    if closing_speed <= 0.0:
        return 0.0
    v_max = float(permissible_speed(region, robot_effective_mass))
    return (closing_speed / v_max) ** 2 if v_max > 0.0 else math.inf


def clearance_quantile(clearances: np.ndarray, q: float) -> float:
    """The ``q`` quantile (q in (0, 1]) of the step clearances (m) by the inverted empirical
    distribution: the smallest value with at least a fraction q of the steps at or below it (a
    step's own value, so inf, a step beyond the measuring range, stays inf). Empty: inf."""
    values = np.sort(np.asarray(clearances, dtype=float))
    if values.size == 0:
        return math.inf
    rank = math.ceil(round(q * values.size, 9))   # round: 0.05 * 300 is 15.000000000000002
    return float(values[max(rank - 1, 0)])
