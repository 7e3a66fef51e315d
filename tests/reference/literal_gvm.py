"""Algorithm 4 written literally, with per-pair metric functions written from their formulas."""

from __future__ import annotations

import math

from hri_safety_gym.safety.iso15066 import ARM_REGIONS, REGION_LIMITS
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


def permissible_speed(region, robot_mass, contact="transient"):
    """ISO/TS 15066 Annex A written out: mu = (1/m_H + 1/m_R)^-1, v_max = F_c / sqrt(mu k),
    F_c = 2 F for transient contact (none permitted with skull/forehead and face), F for
    quasi-static; k in N/mm."""
    limit = REGION_LIMITS[region]
    if contact == "transient":
        force = 2.0 * limit.force if limit.transient_allowed else 0.0
    else:
        force = limit.force
    mu = 1.0 / (1.0 / limit.mass + 1.0 / robot_mass)
    return force / math.sqrt(mu * limit.stiffness * 1000.0)


def effective_mass(jac, u, inverse_inertia):
    """m_R = 1 / (u^T J M^-1 J^T u) with loops (inf where the form is not positive)."""
    k = len(jac[0])
    row = [sum(u[a] * jac[a][i] for a in range(3)) for i in range(k)]
    form = sum(row[i] * inverse_inertia[i][j] * row[j] for i in range(k) for j in range(k))
    return 1.0 / form if form > 0.0 else math.inf


def _human_speed_bound(state, q):
    """The faster end point of the pair's segment (of any segment for the closest pair)."""
    segments = (range(state.n_human_segments) if q["row"] >= state.n_robot_points
                else [q["seg"]])
    return max(la._norm(list(v)) for h in segments for v in state.human_velocities[h])


def hse_pfl(params, dt):
    """Per pair: +inf beyond the reach c_0 + dt (max(|V_j|, |V_a|) + V_h,max) of a contact
    within the step (V_a the point's velocity at the measured joint velocities, 0 without
    them); else the allowed speed toward the human (0 at clearance <= c_0, else
    max(0, v_max(region, m_R) - max(-V_h . u, 0))) minus the closing speed max(w(V_j), w(V_a)),
    w(V) = |V| when V . u > 0, else 0."""
    def closing(v, n):
        return la._norm(v) if sum(a * b for a, b in zip(v, n, strict=True)) > 0.0 else 0.0

    def value(state, q, u):
        vj = la.velocity(q["jac"], u)
        measured = state.robot_joint_velocities
        va = [0.0, 0.0, 0.0] if measured is None else la.velocity(q["jac"], list(measured))
        fastest = max(la._norm(vj), la._norm(va))
        reach = params.contact_margin + dt * (fastest + _human_speed_bound(state, q))
        if q["clearance"] > reach:
            return math.inf
        n = _unit(q["d"])
        closes = max(closing(vj, n), closing(va, n))
        if q["clearance"] <= params.contact_margin:
            return -closes
        if state.robot_inverse_inertia is None:
            m_r = params.robot_mass / 2 + params.payload
        else:
            m_r = effective_mass(q["jac"], n, state.robot_inverse_inertia)
        region = _region(state, q, params.unknown_region)
        human = max(-sum(a * b for a, b in zip(q["vh"], n, strict=True)), 0.0)
        return max(permissible_speed(region, m_r, params.contact) - human, 0.0) - closes
    return value
