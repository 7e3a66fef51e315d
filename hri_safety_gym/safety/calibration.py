"""Calibration of the danger score's Gaussian and sigmoid parameters to Fig. 4.3 and 4.4.

Each case has two targets at the relative speed 0.25 m/s: case (ii) DS = 0.1 at 0.6 m and 0.5 at
0.25 m (Fig. 4.3); case (iii) DS = 0.1 at 0.25 m and 0.5 at 0.1 m (Fig. 4.4). Only the product
beta * A matters and two targets fix two numbers, so the Gaussian is centred at contact (B = 0 m,
the most dangerous distance) with unit height (A = 1) and the fit solves for the width C and the
slope beta in closed form: with L = f_S^{-1}(DS) = ln((1 + DS) / (1 - DS)) (eq. 4.5 with beta = 1),
``ln L_i = ln(g beta m v A) - (d_i - B)^2 / (2 C^2)`` for both targets (g = 1 in case (ii),
1 - rho in case (iii), eq. 4.1).
"""

from __future__ import annotations

import math
from dataclasses import replace

from hri_safety_gym.errors import ParameterError
from hri_safety_gym.safety.safety_index import DSCase, SIParams

CALIBRATION_SPEED = 0.25
"""Relative speed of both figures (m/s)."""
TARGETS_CASE_II = ((0.6, 0.1), (0.25, 0.5))
"""(distance m, DS) pairs of Fig. 4.3."""
TARGETS_CASE_III = ((0.25, 0.1), (0.1, 0.5))
"""(distance m, DS) pairs of Fig. 4.4."""


def inverse_sigmoid(ds: float) -> float:
    """x with f_S(x) = ds for beta = 1 (eq. 4.5), ds in (0, 1)."""
    return math.log((1.0 + ds) / (1.0 - ds))


def calibrate_case(targets: tuple[tuple[float, float], tuple[float, float]], speed: float,
                   mass: float = 1.0, gain: float = 1.0, height: float = 1.0,
                   center: float = 0.0) -> DSCase:
    """DSCase through two (distance m, DS) targets at ``speed`` m/s.

    Args:
        targets: two (distance, DS) pairs, the nearer one (to ``center``) with the larger DS.
        speed: relative speed |v_rel| of the targets (m/s).
        mass: m of eq. 4.4 (kg).
        gain: factor in front of |J| (1 - rho for case (iii)).
        height, center: fixed Gaussian A and B (m).
    """
    (d_far, ds_far), (d_near, ds_near) = targets
    l_far, l_near = inverse_sigmoid(ds_far), inverse_sigmoid(ds_near)
    spread = (d_far - center) ** 2 - (d_near - center) ** 2
    if spread <= 0.0 or l_near <= l_far:
        raise ParameterError("targets must be (far, low DS), (near, high DS)")
    width = math.sqrt(spread / (2.0 * math.log(l_near / l_far)))
    peak = math.exp(-((d_near - center) ** 2) / (2.0 * width ** 2))
    beta = l_near / (gain * mass * speed * height * peak)
    return DSCase(beta=beta, height=height, center=center, width=width)


def calibrate(reliability: float = 0.2, mass: float = 1.0,
              speed: float = CALIBRATION_SPEED) -> tuple[DSCase, DSCase]:
    """(case (ii), case (iii)) parameters for the given rho and m (the shipped defaults use
    rho = 0.2 and m = 1 kg)."""
    return (calibrate_case(TARGETS_CASE_II, speed, mass),
            calibrate_case(TARGETS_CASE_III, speed, mass, gain=1.0 - reliability))


def recalibrated(params: SIParams) -> SIParams:
    """``params`` with both DS cases re-calibrated for its rho and m."""
    case_ii, case_iii = calibrate(params.reliability, params.mass)
    return replace(params, case_ii=case_ii, case_iii=case_iii)
