"""The proximity measures written literally from their formulas: plain loops, math, no numpy.

ISO/TS 15066 5.5.4 (eq. 1-2, constant speeds) and Annex A.3 (eq. A.3-A.6); the body region
figures are Table A.2 / A.3 as in ``hri_safety_gym.safety.iso15066``'s sources.
"""

from __future__ import annotations

import math

TABLE_A2_A3 = {  # region: (F quasi-static N, k N/mm, m_H kg, transient allowed)
    "skull_forehead": (130.0, 150.0, 4.4, False), "face": (65.0, 75.0, 4.4, False),
    "neck": (150.0, 50.0, 1.2, True), "back_shoulders": (210.0, 35.0, 40.0, True),
    "chest": (140.0, 25.0, 40.0, True), "abdomen": (110.0, 10.0, 40.0, True),
    "pelvis": (180.0, 25.0, 40.0, True), "upper_arm": (150.0, 30.0, 3.0, True),
    "lower_arm": (160.0, 40.0, 2.0, True), "hand_fingers": (140.0, 75.0, 0.6, True),
    "thigh_knee": (220.0, 50.0, 75.0, True), "lower_leg": (130.0, 60.0, 75.0, True),
}


def protective_separation(v_h, v_r, t_r=0.1, t_s=0.2, c=0.0, z_d=0.02, z_r=0.01):
    """S_p = S_h + S_r + S_s + C + Z_d + Z_r (m) with directed speeds clipped at 0."""
    v_h = v_h if v_h > 0 else 0.0
    v_r = v_r if v_r > 0 else 0.0
    s_h = v_h * (t_r + t_s)        # the human's approach while the robot reacts and stops
    s_r = v_r * t_r                # the robot's travel during its reaction time
    s_s = v_r * t_s / 2.0          # its stopping distance at constant deceleration
    return s_h + s_r + s_s + c + z_d + z_r


def energy_ratio(region, m_r, v):
    """E / E_max of a transient contact: E = mu v^2 / 2, E_max = (2F)^2 / (2k)."""
    force, k_n_per_mm, m_h, allowed = TABLE_A2_A3[region]
    if v <= 0.0:
        return 0.0
    if not allowed:
        return math.inf
    mu = 1.0 / (1.0 / m_h + 1.0 / m_r)
    energy = mu * v * v / 2.0
    limit = (2.0 * force) ** 2 / (2.0 * k_n_per_mm * 1000.0)
    return energy / limit


def closing_speed(v_r, v_h):
    """The robot's and the human's approach, never below the robot's own, at least 0."""
    best = 0.0
    for candidate in (v_r + v_h, v_r):
        if candidate > best:
            best = candidate
    return best


def local_minima(d, below, prominence):
    """Indices t of local minima (d[t] < d[t-1], the first step of a flat bottom, d[t] <=
    d[t+1]; inf beyond both ends) with d[t] < below whose prominence is at least
    ``prominence``: walking away from t on each side until a value lower than d[t] or the end,
    the highest value passed (inf at an end) exceeds d[t] by that much on both sides."""
    out = []
    n = len(d)
    for t in range(n):
        prev = d[t - 1] if t > 0 else math.inf
        end = t
        while end + 1 < n and d[end + 1] == d[t]:
            end += 1
        nxt = d[end + 1] if end + 1 < n else math.inf
        if not (d[t] < prev and d[t] < nxt and d[t] < below):
            continue
        ridges = []
        for step, start in ((-1, t), (1, end)):
            j, ridge = start + step, -math.inf
            while 0 <= j < n and d[j] >= d[t]:
                ridge = max(ridge, d[j])
                j += step
            ridges.append(math.inf if not 0 <= j < n else ridge)
        if min(ridges) - d[t] >= prominence:
            out.append(t)
    return out


def quantile(values, q):
    """The smallest value with at least a fraction q of the values at or below it."""
    ordered = sorted(values)
    n = len(ordered)
    for value in ordered:
        at_or_below = 0
        for other in ordered:
            if other <= value:
                at_or_below += 1
        if at_or_below * 100 >= round(q * 100 * n):
            return value
    return math.inf
