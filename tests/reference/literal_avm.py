"""AVM (eq. 3.1-3.3, Alg. 1), M-1 and M-2 written literally: Python loops over pairs, math."""

from __future__ import annotations

import math


def closest_point_on_segment(p, a, b):
    """Closest point to p on the segment a-b and its parameter t (projection, clamped)."""
    ab = [b[i] - a[i] for i in range(3)]
    len2 = sum(c * c for c in ab)
    t = 0.0 if len2 == 0.0 else sum((p[i] - a[i]) * ab[i] for i in range(3)) / len2
    t = min(max(t, 0.0), 1.0)
    return [a[i] + t * ab[i] for i in range(3)], t


def f_aux(d, theta, d_min, d_max, f_rec):
    """Eq. 3.2 with r, r' of eq. 3.3."""
    r = (1 - f_rec / 2) * (d - d_min) / (d_max - d_min) + f_rec / 2
    rp = f_rec / 2 * (d_max - d) / (d_max - d_min)
    c = math.cos(math.pi - theta)
    return rp * c + math.sqrt(max(rp ** 2 * c ** 2 + r ** 2 - rp ** 2, 0.0))


def f(d, theta, d_min=0.10, d_max=0.30, f_rec=0.2):
    """Eq. 3.1."""
    if d <= d_min:
        return f_aux(d_min, theta, d_min, d_max, f_rec)
    if d <= d_max:
        return f_aux(d, theta, d_min, d_max, f_rec)
    return 1.0


def pairs(state, points="all", geometry="surface"):
    """Every (robot point, segment) pair and the closest pair, as dicts of plain floats.

    ``geometry="axis"``: no radius is subtracted (robot point to segment axis), and the closest
    pair's distance is to the axis of the capsule whose surface is nearest to its human point
    (the signed distance plus that capsule's radius), along the same normal."""
    axis = geometry == "axis"
    out = []
    n = state.n_human_segments
    has_closest = state.has_closest_pair and n > 0
    if points == "all" or not has_closest:
        for j in range(state.n_robot_points):
            p = list(state.robot_points[j])
            for h in range(n):
                a, b = state.human_segments[h]
                c, t = closest_point_on_segment(p, list(a), list(b))
                v0, v1 = state.human_velocities[h]
                radius = 0.0 if axis else state.human_radii[h] + (
                    0.0 if state.robot_radii is None else state.robot_radii[j])
                out.append({"row": j, "seg": h, "p": p, "c": c, "radius": float(radius),
                            "vh": [v0[i] + t * (v1[i] - v0[i]) for i in range(3)],
                            "jac": state.robot_jacobians[j]})
        if points == "closest" and not has_closest and out:
            out = [min(out, key=lambda q: _norm(_sub(q["c"], q["p"])) - q["radius"])]
    if has_closest:
        # the signed closest pair: direction = the normal (robot -> human), clearance = the signed
        # distance; as a point pair, a reference point on the normal at max(distance, 0.01 m) from
        # the robot's point and the radius that gives back the signed distance
        p = list(state.closest_robot_point)
        distance = float(state.closest_distance)
        if axis:   # to the axis of the capsule whose surface is nearest to the human point
            touched, touched_gap = 0, math.inf
            for h in range(n):
                a, b = state.human_segments[h]
                c, _ = closest_point_on_segment(list(state.closest_human_point), list(a), list(b))
                gap = _norm(_sub(c, list(state.closest_human_point))) - state.human_radii[h]
                if gap < touched_gap:
                    touched, touched_gap = h, gap
            distance += float(state.human_radii[touched])
        reach = max(distance, 0.01)
        hpt = [p[i] + reach * state.closest_normal[i] for i in range(3)]
        best, best_gap, best_t = 0, math.inf, 0.0
        for h in range(n):
            a, b = state.human_segments[h]
            c, t = closest_point_on_segment(hpt, list(a), list(b))
            gap = _norm(_sub(c, hpt)) - (0.0 if axis else state.human_radii[h])
            if gap < best_gap:
                best, best_gap, best_t = h, gap, t
        v0, v1 = state.human_velocities[best]
        out.append({"row": state.n_robot_points, "seg": best, "p": p, "c": hpt,
                    "radius": reach - distance,
                    "vh": [v0[i] + best_t * (v1[i] - v0[i]) for i in range(3)],
                    "jac": state.closest_jacobian})
    for q in out:
        q["d"] = _sub(q["c"], q["p"])
        q["clearance"] = _norm(q["d"]) - q["radius"]
    return out


def _sub(x, y):
    return [x[i] - y[i] for i in range(3)]


def _norm(x):
    return math.sqrt(sum(c * c for c in x))


def velocity(jac, qdot):
    """J qdot with loops."""
    return [sum(jac[i][c] * qdot[c] for c in range(len(qdot))) for i in range(3)]


def angle(d, v):
    """Angle between d and v (pi/2 when undefined)."""
    nd, nv = _norm(d), _norm(v)
    if nd == 0.0 or nv == 0.0:
        return math.pi / 2
    return math.acos(max(-1.0, min(1.0, sum(d[i] * v[i] for i in range(3)) / (nd * nv))))


def avm(state, qdot, d_min=0.10, d_max=0.30, v_safe=0.25, f_rec=0.2, points="all",
        use_human_velocity=False, geometry="surface"):
    """Algorithm 1 lines 2-15 (theta from V_j - V_h with the human velocity)."""
    s_hat = 1.0
    for q in pairs(state, points, geometry):
        vj = velocity(q["jac"], qdot)
        speed = _norm(vj)
        if speed == 0.0:
            s = 1.0
        else:
            rel = _sub(vj, q["vh"]) if use_human_velocity else vj
            theta = angle(q["d"], rel)
            v_limit = f(q["clearance"], theta, d_min, d_max, f_rec) * v_safe
            s = min(v_limit / speed, 1.0)
        s_hat = min(s_hat, s)
    return s_hat


def m1(state, qdot, d_max=0.30, v_safe=0.25, points="closest", geometry="surface"):
    """M-1: stop if any pair is inside D_max, else cap every pair's point at V_safe."""
    s_hat = 1.0
    for q in pairs(state, points, geometry):
        if q["clearance"] < d_max:
            return 0.0
        speed = _norm(velocity(q["jac"], qdot))
        if speed > 0.0:
            s_hat = min(s_hat, v_safe / speed)
    return s_hat


def m2(state, qdot, d_min=0.10, d_max=0.30, v_safe=0.25, points="closest",
       geometry="surface"):
    """M-2: v_limit = clip((d - D_min)/(D_max - D_min)) V_safe."""
    s_hat = 1.0
    for q in pairs(state, points, geometry):
        speed = _norm(velocity(q["jac"], qdot))
        if speed > 0.0:
            ramp = min(max((q["clearance"] - d_min) / (d_max - d_min), 0.0), 1.0)
            s_hat = min(s_hat, min(ramp * v_safe / speed, 1.0))
    return s_hat
