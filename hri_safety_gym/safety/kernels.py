"""Compiled inner loops (numba) of the pair geometry, Algorithm 1 and the Safety Index.

numba is optional (see :mod:`hri_safety_gym.jit`). When it is enabled (``jit.ENABLED``) the filters
call these kernels; otherwise they run their pure-numpy paths
(``geometry._grid_distances_numpy``, ``PairSpeedFilter.scale_pairs``,
``safety_index._si_from_scalars``), which compute the same quantities with the same formulas.
``tests/safety/test_kernels.py`` checks that both paths agree.

Conventions as in the modules that call them: positions in m, velocities in m/s, clearances are
surface clearances (distance minus both radii), pairs are ordered robot point j major, human
segment h minor (flat index ``j * n + h``), then the state's closest pair (index ``m * n``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from hri_safety_gym.jit import jit
from hri_safety_gym.jit import literal_unroll as _unroll

LIMIT_NONE, LIMIT_AVM, LIMIT_RAMP = 0, 1, 2
"""Per-pair speed limit of :func:`pair_speed_scale`: V_safe cap only (M-1), AVM's f(d, theta)
(eq. 3.1-3.3), M-2's linear ramp of the clearance."""

SELECT_MIN_F, SELECT_MAX_DS = 0, 1
"""Time sample selection of the worst human action (see ``SIParams.sample_selection``)."""


class PairSpeedScale(NamedTuple):
    """What :func:`pair_speed_scale` returns, by name: its (9,) array in this order
    (``PairSpeedScale._make(out.tolist())``). Indices are floats, -1 for none.

    Attributes:
        scale: the scaler s.
        binding: flat index of the binding pair (-1: none).
        min_clearance: the smallest clearance (m).
        nearest: flat index of that pair.
        binding_limit: the binding pair's speed limit (m/s).
        binding_speed: its robot point's speed (m/s).
        closest_segment: the segment of the closest pair's human point.
        pairs: how many pairs were evaluated (0: none, ``scale`` 1).
        cap_row: the robot row of the V_safe cap.
    """

    scale: float
    binding: float
    min_clearance: float
    nearest: float
    binding_limit: float
    binding_speed: float
    closest_segment: float
    pairs: float
    cap_row: float


(PS_SCALE, PS_BINDING, PS_MIN_CLEARANCE, PS_NEAREST, PS_LIMIT, PS_SPEED, PS_CLOSEST_SEGMENT,
 PS_PAIRS, PS_CAP_ROW) = range(len(PairSpeedScale._fields))
"""Positions of :class:`PairSpeedScale`'s fields in :func:`pair_speed_scale`'s array."""


class GVMScan(NamedTuple):
    """What :func:`gvm_si` returns, by name: its (6,) array in this order
    (``GVMScan._make(out.tolist())``). Indices are floats, -1 for none.

    Attributes:
        index: the first passing candidate (-1: none passes).
        value: its minimum value (of the last candidate if none passes).
        row, segment: robot row and segment of the binding pair (-1: the first candidate
            passes; row m: the closest pair).
        min_clearance: the smallest clearance (m).
        pairs: how many pairs were evaluated.
    """

    index: float
    value: float
    row: float
    segment: float
    min_clearance: float
    pairs: float


GVM_INDEX, GVM_VALUE, GVM_ROW, GVM_SEGMENT, GVM_MIN_CLEARANCE, GVM_PAIRS = range(
    len(GVMScan._fields))
"""Positions of :class:`GVMScan`'s fields in :func:`gvm_si`'s array."""


@jit
def all_finite(values: np.ndarray) -> bool:
    """True when every entry of ``values`` (any shape) is finite (no NaN, no +-inf)."""
    for x in values.ravel():  # noqa: SIM110 (a loop numba compiles)
        if not math.isfinite(x):
            return False
    return True


@jit
def nonfinite_flags(arrays: tuple) -> int:
    """Bit i set when ``arrays[i]`` (a tuple of arrays of any shapes) has a non-finite entry:
    :func:`all_finite` of each, in one call."""
    flags, bit = 0, 1
    for values in _unroll(arrays):
        if not all_finite(values):
            flags |= bit
        bit <<= 1
    return flags


@jit
def _segment_point(p: np.ndarray, seg: np.ndarray) -> tuple[float, float]:
    """Parameter t in [0, 1] of the point of the axis ``seg`` (2, 3) nearest to ``p`` (3,) and
    the squared distance to it (m^2)."""
    ab0, ab1, ab2 = seg[1, 0] - seg[0, 0], seg[1, 1] - seg[0, 1], seg[1, 2] - seg[0, 2]
    ap0, ap1, ap2 = p[0] - seg[0, 0], p[1] - seg[0, 1], p[2] - seg[0, 2]
    len2 = ab0 * ab0 + ab1 * ab1 + ab2 * ab2
    t = (ap0 * ab0 + ap1 * ab1 + ap2 * ab2) / len2 if len2 > 0.0 else 0.0
    t = min(max(t, 0.0), 1.0)
    e0, e1, e2 = ap0 - t * ab0, ap1 - t * ab1, ap2 - t * ab2
    return t, e0 * e0 + e1 * e1 + e2 * e2


@jit
def grid_distances(points: np.ndarray, segments: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Axis parameters t (m, n) and squared distances (m, n) in m^2 of the closest axis points
    of the segments (n, 2, 3) to the points (m, 3)."""
    m, n = points.shape[0], segments.shape[0]
    t = np.empty((m, n))
    d2 = np.empty((m, n))
    for j in range(m):
        for h in range(n):
            t[j, h], d2[j, h] = _segment_point(points[j], segments[h])
    return t, d2


@jit
def _nearest_capsule(point: np.ndarray, segments: np.ndarray,
                     human_radii: np.ndarray) -> tuple[int, float]:
    """Segment whose capsule surface is nearest to ``point`` (first on ties) and the axis
    parameter of its point nearest to ``point``."""
    best, best_gap, best_t = 0, np.inf, 0.0
    for h in range(segments.shape[0]):
        t, d2 = _segment_point(point, segments[h])
        gap = math.sqrt(d2) - human_radii[h]
        if gap < best_gap:
            best, best_gap, best_t = h, gap, t
    return best, best_t


@jit
def _restriction(d: float, cos_theta: float, d_min: float, d_max: float, f_rec: float) -> float:
    """f of eq. 3.1-3.3 from cos(theta), as ``avm.restriction_from_cos``."""
    x = min(max((d - d_min) / (d_max - d_min), 0.0), 1.0)
    half = 0.5 * f_rec
    r = (1.0 - half) * x + half
    r_prime = half * (1.0 - x)
    c = r_prime * -cos_theta
    return max(c + math.sqrt(max(c * c + (r - r_prime) * (r + r_prime), 0.0)), 0.0)


@jit
def _velocity(jacobian: np.ndarray, qdot: np.ndarray, out: np.ndarray) -> None:
    """``out[:] = jacobian @ qdot`` for a (3, k) Jacobian (m/rad) and (k,) rad/s."""
    for a in range(3):
        acc = 0.0
        for c in range(qdot.shape[0]):
            acc += jacobian[a, c] * qdot[c]
        out[a] = acc


@jit
def pair_speed_scale(points: np.ndarray, jacobians: np.ndarray, closest_jacobian: np.ndarray,
                     qdot: np.ndarray, segments: np.ndarray, seg_velocities: np.ndarray,
                     robot_radii: np.ndarray, human_radii: np.ndarray,
                     closest_robot: np.ndarray, closest_human: np.ndarray,
                     closest_radius: float, grid: bool, closest: bool, nearest_only: bool,
                     limit_kind: int,
                     restrict_below: float, d_min: float, d_max: float, f_rec: float,
                     v_safe: float, use_human_velocity: bool) -> np.ndarray:
    """Algorithm 1 lines 2-15 over the pairs of ``geometry.build_pairs`` in one pass.

    Args:
        points: (m, 3) robot points (m); jacobians: (m, 3, k) their linear Jacobians (m/rad);
            closest_jacobian: (3, k) the closest pair's; qdot: (k,) command (rad/s).
        segments, seg_velocities: (n, 2, 3) capsule axes (m) and end point velocities (m/s).
        robot_radii (m,), human_radii (n,): radii (m).
        closest_robot, closest_human, closest_radius: the closest pair as a point pair (m), used
            when ``closest``: the robot's point, the human reference point and the radius of
            ``geometry.closest_reference``.
        grid: evaluate the m x n point-segment pairs; closest: the closest pair;
            nearest_only: keep only the grid pair of smallest clearance (M-3 without a closest
            pair).
        limit_kind: ``LIMIT_NONE``, ``LIMIT_AVM`` or ``LIMIT_RAMP``; restrict_below: clearance
            (m) from which the limit is 1 (only the V_safe cap applies).
        d_min, d_max, f_rec, v_safe: AVM parameters (m, m, -, m/s).
        use_human_velocity: theta from V_j - V_h (eq. 3.4).

    Returns:
        (9,) the fields of :class:`PairSpeedScale` in order (``[s, binding pair or -1, min
        clearance (m), its pair, binding limit (m/s), binding speed (m/s), closest pair's
        segment, number of pairs, cap row]``, at the ``PS_*`` positions) with the semantics of
        ``PairSpeedFilter.scale_pairs`` (first pair on ties).
    """
    m, n = points.shape[0], segments.shape[0]
    n_grid = m * n if grid else 0
    n_pairs = n_grid + (1 if closest else 0)
    out = np.full(PS_CAP_ROW + 1, -1.0)
    out[PS_PAIRS] = n_pairs if not nearest_only else min(n_pairs, 1)
    if n_pairs == 0:
        out[PS_SCALE] = 1.0
        return out
    clearance = np.empty(n_pairs)
    tpar = np.empty(n_pairs)
    pair_row = np.empty(n_pairs, dtype=np.int64)   # the robot row of each pair (m: closest)
    for j in range(m if grid else 0):
        for h in range(n):
            t, d2 = _segment_point(points[j], segments[h])
            clearance[j * n + h] = math.sqrt(d2) - robot_radii[j] - human_radii[h]
            tpar[j * n + h] = t
            pair_row[j * n + h] = j
    c_seg, c_t = 0, 0.0
    if closest:
        c_seg, c_t = _nearest_capsule(closest_human, segments, human_radii)
        g0 = closest_human[0] - closest_robot[0]
        g1 = closest_human[1] - closest_robot[1]
        g2 = closest_human[2] - closest_robot[2]
        clearance[n_grid] = math.sqrt(g0 * g0 + g1 * g1 + g2 * g2) - closest_radius
        tpar[n_grid] = c_t
        pair_row[n_grid] = m
    out[PS_CLOSEST_SEGMENT] = c_seg
    first, last = 0, n_pairs
    if nearest_only:
        first = int(np.argmin(clearance))
        last = first + 1
    rows = np.zeros((m + 1, 3))       # point velocities J qdot (m/s), the closest pair's last
    speed = np.zeros(m + 1)
    caps = np.zeros(m + 1)            # each row's V_safe cap
    done = np.zeros(m + 1, dtype=np.bool_)
    for i in range(first, last):
        row = pair_row[i]
        if not done[row]:
            done[row] = True
            if row < m:
                _velocity(jacobians[row], qdot, rows[row])
            else:
                _velocity(closest_jacobian, qdot, rows[row])
            speed[row] = math.sqrt(rows[row, 0] ** 2 + rows[row, 1] ** 2 + rows[row, 2] ** 2)
            caps[row] = min(v_safe / max(speed[row], 1e-300), 1.0)
    # V_safe cap: first pair of smallest cap, binding the nearest pair of its row
    s, cap_row = np.inf, -1
    best_min, best_min_i = np.inf, -1
    for i in range(first, last):
        row = pair_row[i]
        cap = caps[row]
        if cap < s:
            s, cap_row = cap, row
        if clearance[i] < best_min:
            best_min, best_min_i = clearance[i], i
    out[PS_MIN_CLEARANCE], out[PS_NEAREST], out[PS_CAP_ROW] = best_min, best_min_i, cap_row
    limit, bind_speed, binding = v_safe, speed[cap_row], -1
    if s < 1.0:
        near = np.inf
        for i in range(first, last):
            row = pair_row[i]
            if row == cap_row and clearance[i] < near:
                near, binding = clearance[i], i
    best, best_i = np.inf, -1
    best_limit = 0.0
    for i in range(first, last):
        if not clearance[i] < restrict_below:
            continue
        row = pair_row[i]
        f = 1.0
        if limit_kind == LIMIT_RAMP:
            f = min(max((clearance[i] - d_min) / (d_max - d_min), 0.0), 1.0)
        elif limit_kind == LIMIT_AVM:
            if i < n_grid:
                h = i - row * n
                seg, vel, t = segments[h], seg_velocities[h], tpar[i]
                d0 = seg[0, 0] + t * (seg[1, 0] - seg[0, 0]) - points[row, 0]
                d1 = seg[0, 1] + t * (seg[1, 1] - seg[0, 1]) - points[row, 1]
                d2 = seg[0, 2] + t * (seg[1, 2] - seg[0, 2]) - points[row, 2]
            else:
                vel, t = seg_velocities[c_seg], c_t
                d0 = closest_human[0] - closest_robot[0]
                d1 = closest_human[1] - closest_robot[1]
                d2 = closest_human[2] - closest_robot[2]
            dist = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            scale = 1.0 / dist if dist > 0.0 else 1.0
            r0, r1, r2 = rows[row, 0], rows[row, 1], rows[row, 2]
            if use_human_velocity:
                r0 -= vel[0, 0] + t * (vel[1, 0] - vel[0, 0])
                r1 -= vel[0, 1] + t * (vel[1, 1] - vel[0, 1])
                r2 -= vel[0, 2] + t * (vel[1, 2] - vel[0, 2])
            norm = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
            cos = (r0 * d0 + r1 * d1 + r2 * d2) * scale / (norm if norm > 0.0 else 1.0)
            f = _restriction(clearance[i], cos, d_min, d_max, f_rec)
        lim = f * v_safe
        per = min(lim / speed[row], 1.0) if speed[row] > 0.0 else 1.0
        if per < best:
            best, best_i, best_limit = per, i, lim
    if best_i >= 0 and best < s:
        s, binding, limit = best, best_i, best_limit
        bind_speed = speed[pair_row[best_i]]
    out[PS_SCALE], out[PS_BINDING], out[PS_LIMIT], out[PS_SPEED] = s, binding, limit, bind_speed
    return out


@jit
def _danger(clearance: float, speed: float, approaching: bool, table: np.ndarray,
            ds_max: float) -> float:
    """DS (eq. 4.1) as ``safety_index._danger``: ``table`` is ``SIParams.case_table``."""
    if clearance <= 0.0:
        return ds_max
    c = 1 if approaching else 0
    x = table[0, c] * speed * math.exp(table[2, c] * (clearance - table[1, c]) ** 2)
    return math.tanh(x)


@jit
def _si_sample(dd: float, dw: float, ww: float, radius: float, t: float, reach: float,
               a_h: float, ds_max: float, table: np.ndarray) -> tuple[float, float]:
    """(remaining distance (m), SI) of the closed-form worst human action at time t (s), as
    ``safety_index._wha_sample`` and ``_si_at``."""
    e = math.sqrt(max(dd + t * (2.0 * dw + t * ww), 0.0))
    gap = max(e - reach, 0.0)
    at = a_h * t
    toward = (dw + t * ww) / max(gap + reach, 1e-300)
    speed2 = ww - 2.0 * at * toward + at * at
    return gap, -_danger(gap - radius, math.sqrt(max(speed2, 0.0)), toward < at, table, ds_max)


@jit
def _si_one(dd: float, dw: float, ww: float, radius: float, times: np.ndarray,
            reach: np.ndarray, a_h: float, ds_max: float, table: np.ndarray,
            selection: int, margin: float) -> float:
    """SI of one pair from ``dd = |d0|^2``, ``dw = d0 . w``, ``ww = |w|^2`` (m^2, m^2/s,
    m^2/s^2), as ``safety_index._si_from_scalars``."""
    if math.sqrt(dd) - radius <= margin:    # within the contact margin now: case (i)
        return -ds_max
    if selection == SELECT_MAX_DS:
        result = 0.0
        for i in range(times.shape[0]):
            result = min(result, _si_sample(dd, dw, ww, radius, times[i], reach[i], a_h, ds_max,
                                            table)[1])
        return result
    best, best_i = np.inf, 0
    for i in range(times.shape[0]):      # the sample of minimum F, first on ties
        t = times[i]
        gap = max(math.sqrt(max(dd + t * (2.0 * dw + t * ww), 0.0)) - reach[i], 0.0)
        if gap < best:
            best, best_i = gap, i
    return _si_sample(dd, dw, ww, radius, times[best_i], reach[best_i], a_h, ds_max, table)[1]


@jit
def _si_scaled(c: float, dv: float, hv: float, vv: float, dd: float, dh: float, hh: float,
               radius: float, times: np.ndarray, reach: np.ndarray, a_h: float, ds_max: float,
               table: np.ndarray, selection: int, margin: float) -> float:
    """SI of one pair for the robot velocity ``c V`` (as :func:`_si_one`): w = v_h - c V, so
    d0.w = d0.v_h - c d0.V and |w|^2 = |v_h|^2 - 2 c v_h.V + c^2 |V|^2."""
    return _si_one(dd, dh - c * dv, hh - 2.0 * c * hv + c * c * vv, radius, times, reach, a_h,
                   ds_max, table, selection, margin)


@jit
def si_scaled(scales: np.ndarray, dv: np.ndarray, hv: np.ndarray, vv: np.ndarray,
              dd: np.ndarray, dh: np.ndarray, hh: np.ndarray, radius: np.ndarray,
              times: np.ndarray, reach: np.ndarray, a_h: float, ds_max: float,
              table: np.ndarray, selection: int, margin: float) -> np.ndarray:
    """(S, P) SI of P pairs for the robot velocities ``s V`` of the candidates ``scales`` (S,),
    as ``SafetyIndex._si``: from the dot products d0.V, v_h.V, |V|^2 (S or 1, P), |d0|^2,
    d0.v_h, |v_h|^2 (P,) and the radii (P,) in m; times (s) and reach (m) per sample, A_h
    (m/s^2), ds_max, ``SIParams.case_table``, a ``SELECT_*`` constant and the contact margin
    (m)."""
    out = np.empty((scales.shape[0], dd.shape[0]))
    for k in range(scales.shape[0]):
        row = k if dv.shape[0] > 1 else 0
        for p in range(dd.shape[0]):
            out[k, p] = _si_scaled(scales[k], dv[row, p], hv[row, p], vv[row, p], dd[p], dh[p],
                                   hh[p], radius[p], times, reach, a_h, ds_max, table,
                                   selection, margin)
    return out


@jit
def _peak_beyond(distance: float, height: float, center: float, width: float) -> float:
    """Upper bound of f_G (eq. 4.10) over [distance, inf), as ``DSCase.peak_beyond``."""
    if distance <= center:
        return height
    return height * math.exp(-((distance - center) ** 2) / (2.0 * width ** 2))


@jit
def si_terms(points: np.ndarray, segments: np.ndarray, seg_velocities: np.ndarray,
             human_radii: np.ndarray, closest_robot: np.ndarray, closest_human: np.ndarray,
             flat_index: np.ndarray, axis_t: np.ndarray, clearance: np.ndarray,
             velocity: np.ndarray, threshold: float, horizon: float, a_h: float, mass: float,
             reliability: float, ds_max: float, case_ii: np.ndarray, case_iii: np.ndarray,
             margin: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pruning bound and dot products of ``SafetyIndex.scaled`` for the pairs of a ``Pairs``.

    Args:
        points, segments, seg_velocities, human_radii: the state's arrays (m, m/s);
            closest_robot, closest_human: the closest pair's robot point and human reference
            point (``geometry.closest_reference``), used by pairs with flat index -1.
        flat_index, axis_t, clearance: ``Pairs.flat_index``, ``Pairs.axis_parameter`` and
            ``Pairs.clearance`` (P,).
        velocity: (P, 3) the pairs' robot point velocities at s = 1 (m/s).
        threshold: zeta (NaN: keep every pair).
        horizon, a_h, mass, reliability, ds_max: ``SIParams`` fields (s, m/s^2, kg, -, -).
        case_ii, case_iii: (beta, height, center, width) of each ``DSCase``.
        margin: ``SIParams.contact_margin`` (m).

    Returns:
        ``(bound, keep, terms)``: -DS_ub (P,) as ``SafetyIndex.danger_bound``, the positions of
        the pairs with -DS_ub < zeta (K,), and (6, K) rows d0.V, v_h.V, |V|^2, |d0|^2, d0.v_h,
        |v_h|^2 of those pairs (d0 = human point - robot point, m; v_h = human point velocity).
    """
    n_pairs, n = flat_index.shape[0], segments.shape[0]
    end_speed = np.zeros(n)
    fastest_end = 0.0
    for h in range(n):
        for e in range(2):
            v = seg_velocities[h, e]
            end_speed[h] = max(end_speed[h], math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2))
        fastest_end = max(fastest_end, end_speed[h])
    c_seg, c_t = 0, 0.0
    if n_pairs and flat_index[n_pairs - 1] < 0:
        c_seg, c_t = _nearest_capsule(closest_human, segments, human_radii)
    bound = np.empty(n_pairs)
    keep = np.empty(n_pairs, dtype=np.int64)
    terms = np.empty((6, n_pairs))
    k = 0
    for i in range(n_pairs):
        flat = flat_index[i]
        vr = velocity[i]
        vv = vr[0] * vr[0] + vr[1] * vr[1] + vr[2] * vr[2]
        robot_speed = math.sqrt(vv)
        closing = (end_speed[flat % n] if flat >= 0 else fastest_end) + robot_speed
        lowest = clearance[i] - closing * horizon - 0.5 * a_h * horizon ** 2
        fastest = (closing + a_h * horizon) * mass
        x = max(case_ii[0] * _peak_beyond(lowest, case_ii[1], case_ii[2], case_ii[3]),
                (1.0 - reliability) * case_iii[0]
                * _peak_beyond(lowest, case_iii[1], case_iii[2], case_iii[3]))
        beyond = lowest > 0.0 and clearance[i] > margin
        bound[i] = -(math.tanh(0.5 * x * fastest) if beyond else ds_max)
        if not (math.isnan(threshold) or bound[i] < threshold):
            continue
        # d = human point - robot point, vh = human point velocity (scalars: no temporaries)
        if flat >= 0:
            h, t = flat % n, axis_t[i]
            seg, vel, p = segments[h], seg_velocities[h], points[flat // n]
            d0 = seg[0, 0] + t * (seg[1, 0] - seg[0, 0]) - p[0]
            d1 = seg[0, 1] + t * (seg[1, 1] - seg[0, 1]) - p[1]
            d2 = seg[0, 2] + t * (seg[1, 2] - seg[0, 2]) - p[2]
        else:
            vel, t = seg_velocities[c_seg], c_t
            d0 = closest_human[0] - closest_robot[0]
            d1 = closest_human[1] - closest_robot[1]
            d2 = closest_human[2] - closest_robot[2]
        h0 = vel[0, 0] + t * (vel[1, 0] - vel[0, 0])
        h1 = vel[0, 1] + t * (vel[1, 1] - vel[0, 1])
        h2 = vel[0, 2] + t * (vel[1, 2] - vel[0, 2])
        terms[0, k] = d0 * vr[0] + d1 * vr[1] + d2 * vr[2]
        terms[1, k] = h0 * vr[0] + h1 * vr[1] + h2 * vr[2]
        terms[2, k] = vv
        terms[3, k] = d0 * d0 + d1 * d1 + d2 * d2
        terms[4, k] = d0 * h0 + d1 * h1 + d2 * h2
        terms[5, k] = h0 * h0 + h1 * h1 + h2 * h2
        keep[k] = i
        k += 1
    return bound, keep[:k], terms[:, :k]


@jit
def _si_row(c: float, bound: np.ndarray, keep: np.ndarray, terms: np.ndarray,
            radius: np.ndarray, times: np.ndarray, reach: np.ndarray, a_h: float,
            ds_max: float, table: np.ndarray, selection: int, margin: float) -> np.ndarray:
    """(P,) values of ``SafetyIndex.scaled``'s evaluator for one candidate ``c``: the bound
    -DS_ub of each pair, the SI (as :func:`si_scaled`) of the kept pairs ``keep`` (K,) from
    :func:`si_terms`'s (6, K) ``terms`` and their radii (K,) in m."""
    row = bound.copy()
    for j in range(keep.shape[0]):
        row[keep[j]] = _si_scaled(c, terms[0, j], terms[1, j], terms[2, j], terms[3, j],
                                  terms[4, j], terms[5, j], radius[j], times, reach, a_h,
                                  ds_max, table, selection, margin)
    return row


@jit
def gvm_si(points: np.ndarray, robot_radii: np.ndarray, point_velocities: np.ndarray,
           segments: np.ndarray, seg_velocities: np.ndarray, human_radii: np.ndarray,
           grid: bool, closest: bool, nearest_only: bool, closest_robot: np.ndarray,
           closest_normal: np.ndarray, closest_distance: float, closest_reach: float,
           closest_velocity: np.ndarray, candidates: np.ndarray, threshold: float,
           horizon: float, a_h: float, mass: float, reliability: float, ds_max: float,
           case_ii: np.ndarray, case_iii: np.ndarray, times: np.ndarray, reach: np.ndarray,
           table: np.ndarray, selection: int, margin: float) -> np.ndarray:
    """GVM-SI's answer (``GVMFilter`` with a ``SafetyIndex``) in one pass: the pairs of
    ``geometry.build_pairs``, :func:`si_terms`, and Alg. 4's scan to the first passing
    candidate, each candidate dropped at its first pair below the threshold (pairs in order of
    their bound, most dangerous first).

    Args:
        points, robot_radii, point_velocities: (m, 3) robot points (m), (m,) radii (m) and
            (m, 3) velocities ``robot_jacobians @ qdot`` (m/s).
        segments, seg_velocities, human_radii: the state's (n, 2, 3) capsule axes (m), end
            point velocities (m/s) and (n,) radii (m).
        grid, closest, nearest_only: evaluate the m x n grid pairs, the closest pair, only the
            grid pair of smallest clearance (``points="closest"`` without a closest pair).
        closest_robot, closest_normal, closest_distance: the closest pair's robot point (m),
            normal and signed distance (m); closest_reach: ``max(closest_distance,
            geometry.REFERENCE_DEPTH)`` (m), its human reference point is ``closest_robot +
            closest_reach * closest_normal`` and its radius ``closest_reach -
            closest_distance``, as ``geometry.closest_reference``; closest_velocity: (3,) its
            robot point's velocity (m/s).
        candidates: (S,) scalers in scan order; threshold: zeta.
        horizon ... margin: ``SIParams`` as :func:`si_terms` and :func:`si_scaled` take them.

    Returns:
        (6,) the fields of :class:`GVMScan` in order (``[index of the first passing candidate
        or -1, its minimum value (of the last candidate if none passes), robot row and segment
        of the binding pair (the minimum of the candidate rejected before the answer; -1 if the
        first passes; row m: the closest pair), min clearance (m), number of pairs]``, at the
        ``GVM_*`` positions), first pair on ties.
    """
    m, n = points.shape[0], segments.shape[0]
    n_grid = m * n if grid else 0
    n_pairs = n_grid + (1 if closest else 0)
    out = np.full(GVM_PAIRS + 1, -1.0)
    out[GVM_PAIRS] = min(n_pairs, 1) if nearest_only else n_pairs
    if n_pairs == 0:
        return out
    flat = np.empty(n_pairs, dtype=np.int64)
    axis_t = np.zeros(n_pairs)
    radius = np.empty(n_pairs)
    clearance = np.empty(n_pairs)
    velocity = np.empty((n_pairs, 3))
    for j in range(m if grid else 0):
        for h in range(n):
            i = j * n + h
            axis_t[i], d2 = _segment_point(points[j], segments[h])
            flat[i] = i
            radius[i] = robot_radii[j] + human_radii[h]
            clearance[i] = math.sqrt(d2) - radius[i]
            velocity[i] = point_velocities[j]
    closest_human = np.empty(3)
    for a in range(3):
        closest_human[a] = closest_robot[a] + closest_reach * closest_normal[a]
    if closest:
        flat[n_grid] = -1
        radius[n_grid] = closest_reach - closest_distance
        r = radius[n_grid] + closest_distance
        clearance[n_grid] = math.sqrt(r * r) - radius[n_grid]
        velocity[n_grid] = closest_velocity
    if nearest_only:
        i = np.argmin(clearance)
        flat, axis_t, radius = flat[i:i + 1], axis_t[i:i + 1], radius[i:i + 1]
        clearance, velocity = clearance[i:i + 1], velocity[i:i + 1]
    bound, keep, terms = si_terms(points, segments, seg_velocities, human_radii, closest_robot,
                                  closest_human, flat, axis_t, clearance, velocity, threshold,
                                  horizon, a_h, mass, reliability, ds_max, case_ii, case_iii,
                                  margin)
    kept_radius = radius[keep]
    order = np.argsort(bound[keep], kind="mergesort")
    current = np.empty(keep.shape[0])      # the SI of the candidate under test, kept pairs
    index = -1
    for k in range(candidates.shape[0]):
        passing = True
        for j in order:
            current[j] = _si_scaled(candidates[k], terms[0, j], terms[1, j], terms[2, j],
                                    terms[3, j], terms[4, j], terms[5, j], kept_radius[j],
                                    times, reach, a_h, ds_max, table, selection, margin)
            if current[j] < threshold:
                passing = False
                break
        if passing:
            index = k
            break
    if index >= 0:
        row = bound.copy()
        row[keep] = current
    else:
        row = _si_row(candidates[-1], bound, keep, terms, kept_radius, times, reach, a_h,
                      ds_max, table, selection, margin)
    out[GVM_INDEX], out[GVM_VALUE], out[GVM_MIN_CLEARANCE] = index, row.min(), clearance.min()
    if index != 0:
        rejected = row if index < 0 else _si_row(candidates[index - 1], bound, keep, terms,
                                                 kept_radius, times, reach, a_h, ds_max, table,
                                                 selection, margin)
        f = flat[np.argmin(rejected)]
        out[GVM_ROW], out[GVM_SEGMENT] = (f // n, f % n) if f >= 0 else (
            m, _nearest_capsule(closest_human, segments, human_radii)[0])
    return out
