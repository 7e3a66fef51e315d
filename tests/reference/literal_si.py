"""Safety Index written literally: DS (eq. 4.1-4.10), WHA by projected gradient descent per time
sample (Alg. 3, eq. 4.13, as the dissertation did), SI (Alg. 2), and a brute-force maximisation of
DS over accelerations and times (eq. 4.11) as ground truth."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from hri_safety_gym.safety import SIParams, danger_score, safety_index

ZERO = 1e-9
"""Numerical zero of distances (m): gradient descent reaches a target only to rounding."""


def _sub(x, y):
    return [x[i] - y[i] for i in range(3)]


def _dot(x, y):
    return sum(x[i] * y[i] for i in range(3))


def _norm(x):
    return math.sqrt(_dot(x, x))


def sigmoid(x, beta):
    """Eq. 4.5."""
    return 2.0 / (1.0 + math.exp(-beta * x)) - 1.0


def gaussian(d, case):
    """Eq. 4.10."""
    return case.height * math.exp(-((d - case.center) ** 2) / (2 * case.width ** 2))


def ds(x_h, v_h, x_r, v_r, params: SIParams, radius=0.0):
    """Eq. 4.1 with |J| = m |v_h - v_r| (eq. 4.4) and phi of eq. 4.6."""
    d = _sub(x_h, x_r)
    v_rel = _sub(v_h, v_r)
    dist = _norm(d) - radius
    if dist <= ZERO:
        return params.ds_max
    impulse = params.mass * _norm(v_rel)
    if _norm(v_rel) == 0.0:
        phi = math.pi / 2
    else:
        phi = math.acos(max(-1.0, min(1.0, _dot(d, v_rel) / (_norm(d) * _norm(v_rel)))))
    if math.pi / 2 < phi <= math.pi:
        c = params.case_ii
        return sigmoid(impulse * gaussian(dist, c), c.beta)
    c = params.case_iii
    return sigmoid((1 - params.reliability) * impulse * gaussian(dist, c), c.beta)


def _minimise_f(x_h0, v_h0, x_rt, t, a_max, iterations=200):
    """Projected gradient descent on F(a) = |x_h0 + v_h0 t + a t^2/2 - x_rt|^2 / 2, |a| <= a_max."""
    a = [0.0, 0.0, 0.0]
    step = 2.0 / t ** 4          # half of 1/L, L = t^4/4 the curvature of F in a
    for _ in range(iterations):
        diff = [x_h0[i] + v_h0[i] * t + 0.5 * a[i] * t * t - x_rt[i] for i in range(3)]
        grad = [diff[i] * 0.5 * t * t for i in range(3)]
        new = [a[i] - step * grad[i] for i in range(3)]
        norm = _norm(new)
        if norm > a_max:
            new = [c * a_max / norm for c in new]
        done = _norm(_sub(new, a)) < 1e-13 * max(a_max, 1.0)
        a = new
        if done:
            break
    diff = [x_h0[i] + v_h0[i] * t + 0.5 * a[i] * t * t - x_rt[i] for i in range(3)]
    return a, 0.5 * _dot(diff, diff)


def _ds_after(a, t, x_h0, v_h0, x_r0, v_r, params, radius):
    """DS at time t of the human accelerating at a from (x_h0, v_h0) and the robot at v_r."""
    x_h = [x_h0[i] + v_h0[i] * t + 0.5 * a[i] * t * t for i in range(3)]
    v_h = [v_h0[i] + a[i] * t for i in range(3)]
    x_r = [x_r0[i] + v_r[i] * t for i in range(3)]
    return ds(x_h, v_h, x_r, v_r, params, radius)


def wha(x_h0, v_h0, x_r0, v_r, params: SIParams, radius=0.0):
    """Algorithm 3: (a_h, t) of the sample with minimum F, or of maximum DS with
    ``sample_selection="max_danger"`` (first on ties)."""
    best = None
    for i in range(1, params.n_samples + 1):
        t = params.horizon * i / params.n_samples
        x_rt = [x_r0[c] + v_r[c] * t for c in range(3)]
        a, value = _minimise_f(x_h0, v_h0, x_rt, t, params.max_human_accel)
        if params.sample_selection == "max_danger":
            value = -_ds_after(a, t, x_h0, v_h0, x_r0, v_r, params, radius)
        if best is None or value < best[2] - 1e-24:
            best = (a, t, value)
    return best[0], best[1]


def si(x_h0, v_h0, x_r0, v_r, params: SIParams, radius=0.0):
    """Algorithm 2 at the time of the chosen sample; within the contact margin now (clearance
    <= ``params.contact_margin`` at t) is case (i), whatever the velocities."""
    if math.sqrt(sum((x_h0[i] - x_r0[i]) ** 2 for i in range(3))) - radius \
            <= params.contact_margin:
        return -params.ds_max
    a, t = wha(x_h0, v_h0, x_r0, v_r, params, radius)
    return -_ds_after(a, t, x_h0, v_h0, x_r0, v_r, params, radius)


def _sphere(n):
    """n nearly uniform unit vectors (Fibonacci sphere)."""
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    phi = np.pi * (1 + 5 ** 0.5) * i
    r = np.sqrt(1 - z * z)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def _accelerations(a_max, n_dirs, n_mags):
    """The acceleration grid: 0 and n_dirs directions x n_mags magnitudes up to a_max."""
    accel = (_sphere(n_dirs)[:, None, :]
             * (a_max * np.arange(1, n_mags + 1) / n_mags)[None, :, None]).reshape(-1, 3)
    return np.vstack([np.zeros((1, 3)), accel])


def _best_of(acc, ts, x_h0, v_h0, x_r0, v_r, params, radius):
    """(max DS, its acceleration, its time) over accelerations acc (A, 3) x times ts (T,)."""
    t = ts[:, None, None]
    x_h = x_h0 + v_h0 * t + 0.5 * acc[None] * t * t
    v_h = v_h0 + acc[None] * t
    x_r = np.broadcast_to(x_r0 + v_r * t, x_h.shape)
    values = danger_score(x_h, v_h, x_r, np.broadcast_to(v_r, x_h.shape), params, radius)
    i, j = np.unravel_index(np.argmax(values), values.shape)
    return values[i, j], acc[j], ts[i]


def _refined(a, a_max, n_mags):
    """400 accelerations around a within half a magnitude step, projected into |a| <= a_max."""
    local = a + (a_max / n_mags) * 0.5 * np.random.default_rng(0).uniform(-1, 1, (400, 3))
    norms = np.linalg.norm(local, axis=1, keepdims=True)
    local = np.where(norms > a_max, local * a_max / np.maximum(norms, 1e-300), local)
    return np.vstack([local, a[None]])


def ds_brute_force(x_h0, v_h0, x_r0, v_r, params: SIParams, radius=0.0, n_dirs=400,
                   n_mags=8, n_times=80, at_time=None):
    """max DS over a grid of |a| <= A_h (directions x magnitudes) and t in (0, horizon]
    (eq. 4.11), then a finer grid around the best point; with ``at_time`` (s), over the
    accelerations only, at that time. A reachable collision scores ds_max (case (i))."""
    x_h0, v_h0, x_r0, v_r = (np.asarray(x, dtype=float) for x in (x_h0, v_h0, x_r0, v_r))
    a_max, horizon = params.max_human_accel, params.horizon
    args = (x_h0, v_h0, x_r0, v_r, params, radius)
    times = (horizon * np.arange(1, n_times + 1) / n_times if at_time is None
             else np.array([at_time]))
    value, a, t = _best_of(_accelerations(a_max, n_dirs, n_mags), times, *args)
    dt = horizon / n_times
    fine = (np.clip(t + dt * np.linspace(-1, 1, 21), 1e-6, horizon) if at_time is None
            else times)
    value2, _, _ = _best_of(_refined(a, a_max, n_mags), fine, *args)
    # a collision is found exactly: the positions reachable at t form the ball of radius
    # A_h t^2 / 2 around x_h0 + v_h0 t, so it is reachable iff that ball meets the clearance
    ts = np.concatenate([times, fine])[:, None]
    gap = np.linalg.norm(x_h0 + v_h0 * ts - x_r0 - v_r * ts, axis=1) - 0.5 * a_max * ts[:, 0] ** 2
    return params.ds_max if np.any(gap <= radius) else max(value, value2)


def wha_errors(x_h, v_h, x_r, v_r, params: SIParams, radius):
    """Signed errors brute force - closed form of DS over n states ((n, 3) arrays, radius (n,)):
    (n, n_samples) per time sample (closed form at t_i vs max over accelerations at t_i) and
    (n,) of the whole Alg. 3 with its sample selection vs max over accelerations and times."""
    closed_at = np.stack([-safety_index(x_h, v_h, x_r, v_r, replace(params, horizon=t,
                                                                     n_samples=1), radius)
                          for t in params.times], axis=1)
    brute_at = np.array([[ds_brute_force(x_h[i], v_h[i], x_r[i], v_r[i], params, radius[i],
                                         at_time=t) for t in params.times]
                         for i in range(len(x_h))])
    closed = -safety_index(x_h, v_h, x_r, v_r, params, radius)
    brute = np.array([ds_brute_force(x_h[i], v_h[i], x_r[i], v_r[i], params, radius[i])
                      for i in range(len(x_h))])
    return brute_at - closed_at, brute - closed
