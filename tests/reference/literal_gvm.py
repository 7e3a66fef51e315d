"""Algorithm 4 written literally, with per-pair metric functions written from their formulas."""

from __future__ import annotations

import math

from hri_safety_gym.safety.iso15066 import ARM_REGIONS, max_relative_speed
from tests.reference import literal_avm as la
from tests.reference import literal_si as ls


def gvm(state, qdot, hse, zeta, k=0.05, points="all", geometry="surface"):
    """Alg. 4: s from 1 down by k while min_jh hse_jh(s qdot) < zeta (s > 0, to rounding)."""
    pair_list = la.pairs(state, points, geometry)
    s = 1.0
    while s > 1e-9:
        u = [s * c for c in qdot]
        values = [hse(state, q, u) for q in pair_list]
        if not values or min(values) >= zeta:
            return s
        s -= k
    return 0.0


def hse_si(params):
    def value(state, q, u):
        return ls.si(q["c"], q["vh"], q["p"], la.velocity(q["jac"], u), params, q["radius"])
    return value


def hse_avm(params, use_human_velocity=False):
    def value(state, q, u):
        vj = la.velocity(q["jac"], u)
        rel = la._sub(vj, q["vh"]) if use_human_velocity else vj
        f = la.f(q["clearance"], la.angle(q["d"], rel), params.d_min, params.d_max, params.f_rec)
        return f * params.v_safe - la._norm(vj)
    return value


def _unit(d):
    n = la._norm(d)
    return [0.0, 0.0, 0.0] if n == 0.0 else [c / n for c in d]


def _region(state, q, unknown):
    return state.human_regions[q["seg"]] if state.human_regions else unknown


def hse_ssm(params):
    def value(state, q, u):
        n = _unit(q["d"])
        v_r = max(sum(a * b for a, b in zip(la.velocity(q["jac"], u), n, strict=True)), 0.0)
        if params.human_speed == "measured":
            v_h = max(-sum(a * b for a, b in zip(q["vh"], n, strict=True)), 0.0)
        else:
            arm = _region(state, q, "upper_arm") in ARM_REGIONS
            v_h = 2.0 if arm and q["clearance"] < 0.5 else 1.6
        s_p = (v_h * (params.reaction_time + params.stopping_time) + v_r * params.reaction_time
               + v_r * params.stopping_time / 2 + params.intrusion + params.human_uncertainty
               + params.robot_uncertainty)
        return q["clearance"] - s_p
    return value


def hse_pfl(params):
    def value(state, q, u):
        if q["clearance"] >= params.contact_distance:
            return math.inf
        n = _unit(q["d"])
        rel = la._sub(la.velocity(q["jac"], u), q["vh"])
        closing = max(sum(a * b for a, b in zip(rel, n, strict=True)), 0.0)
        region = _region(state, q, params.unknown_region)
        return max_relative_speed(region, params.robot_mass, params.payload,
                                  params.contact) - closing
    return value
