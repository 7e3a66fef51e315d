"""Compiled per-step arithmetic of the human (numba, through ``hri_safety_gym.jit.jit``).

The env reads the human's pose once per control step: cubic Hermite interpolation of the
tabulated end points and velocities (:class:`~hri_safety_gym.envs.human.motion.Table`) and the
capsules' mocap poses (:func:`~hri_safety_gym.envs.human.body.mocap_poses`). On (23, 2, 3)
arrays numpy spends its time in temporaries; these loops compute the same expressions in the
same order (tested bit for bit against the literal numpy forms in
``tests/envs/test_human_kernels.py``). Positions in m, velocities in m/s.
"""

from __future__ import annotations

import numpy as np

from hri_safety_gym.jit import jit


@jit
def hermite_points(e: np.ndarray, v: np.ndarray, k: int, s: float, dt: float) -> np.ndarray:
    """Cubic Hermite interpolant at fraction ``s`` in [0, 1] of sample interval ``k`` (of
    ``dt`` s) of the samples ``e`` (n + 1, ...) with velocities ``v`` (m, m/s): shape ``e[k]``."""
    s2, s3 = s * s, s * s * s
    a, b = 2 * s3 - 3 * s2 + 1, (s3 - 2 * s2 + s) * dt
    c, d = 3 * s2 - 2 * s3, (s3 - s2) * dt
    return _combine(e, v, k, a, b, c, d)


@jit
def hermite_velocities(e: np.ndarray, v: np.ndarray, k: int, s: float, dt: float
                       ) -> np.ndarray:
    """Time derivative (m/s) of :func:`hermite_points` at the same arguments."""
    s2 = s * s
    a, b = (6 * s2 - 6 * s) / dt, 3 * s2 - 4 * s + 1
    c, d = (6 * s - 6 * s2) / dt, 3 * s2 - 2 * s
    return _combine(e, v, k, a, b, c, d)


@jit
def table_sample(e: np.ndarray, v: np.ndarray, t: float, dt: float, periodic: bool,
                 derivative: bool) -> np.ndarray:
    """:func:`hermite_points` (``derivative`` False) or :func:`hermite_velocities` of the table
    ``e``, ``v`` (n + 1, ...) sampled every ``dt`` s, at time ``t`` (s): wrapped into the span
    when ``periodic``, else clamped to it (the caller gives a non-periodic table zero velocity
    outside it)."""
    n = e.shape[0] - 1
    x = t / dt
    if periodic:
        x %= n
    x = min(max(x, 0.0), float(n))
    k = min(int(x), n - 1)
    s = x - k
    if derivative:
        return hermite_velocities(e, v, k, s, dt)
    return hermite_points(e, v, k, s, dt)


@jit
def _combine(e: np.ndarray, v: np.ndarray, k: int, a: float, b: float, c: float, d: float
             ) -> np.ndarray:
    """``a e[k] + b v[k] + c e[k + 1] + d v[k + 1]``, summed left to right."""
    out = np.empty(e.shape[1:])  # C order: its ravel() is a view (empty_like keeps e's order)
    fe0, fv0, fe1, fv1, fo = e[k].ravel(), v[k].ravel(), e[k + 1].ravel(), v[k + 1].ravel(), \
        out.ravel()
    for i in range(fo.size):
        fo[i] = a * fe0[i] + b * fv0[i] + c * fe1[i] + d * fv1[i]
    return out


@jit
def capsule_poses(endpoints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Midpoints (n, 3) and (w, x, y, z) quaternions (n, 4) of capsules with axis end points
    ``endpoints`` (n, 2, 3): the shortest rotation taking z onto the axis a, the half-way
    quaternion (|a| + a_z, -a_y, a_x, 0) normalised; a half turn about x for an axis along -z."""
    n = endpoints.shape[0]
    pos = np.empty((n, 3))
    quat = np.empty((n, 4))
    for i in range(n):
        a0 = endpoints[i, 1, 0] - endpoints[i, 0, 0]
        a1 = endpoints[i, 1, 1] - endpoints[i, 0, 1]
        a2 = endpoints[i, 1, 2] - endpoints[i, 0, 2]
        for j in range(3):
            pos[i, j] = 0.5 * (endpoints[i, 0, j] + endpoints[i, 1, j])
        # the sums in the order of numpy's einsum on this machine (x0 + x2, then + x1; for the
        # quaternion (q0 + q2) + (q1 + q3)), so the poses equal the numpy form's bit for bit
        w = np.sqrt((a0 * a0 + a2 * a2) + a1 * a1) + a2
        x, y = -a1, a0
        norm = np.sqrt((w * w + y * y) + (x * x + 0.0 * 0.0))
        if norm < 1e-9 * (1.0 + abs(a2)):
            quat[i, 0], quat[i, 1], quat[i, 2], quat[i, 3] = 0.0, 1.0, 0.0, 0.0
        else:
            quat[i, 0], quat[i, 1], quat[i, 2], quat[i, 3] = w / norm, x / norm, y / norm, 0.0
    return pos, quat


@jit
def interpolated_poses(pos0: np.ndarray, quat0: np.ndarray, pos1: np.ndarray, quat1: np.ndarray,
                       fractions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mocap poses (positions (n, s, 3) m, (w, x, y, z) quaternions (n, s, 4)) of s bodies at
    ``fractions`` (n,) of the way from poses 0 to poses 1 ((s, 3), (s, 4)): positions linearly,
    orientations by normalised linear interpolation on the shorter arc (``quat1`` times the sign
    of ``quat0 . quat1 + 1e-12``). The sums run in numpy's order on this machine (``np.sum``
    left to right, ``einsum``'s squares as in :func:`capsule_poses`), so the poses equal the
    numpy form's bit for bit (tested)."""
    n, s = fractions.size, pos0.shape[0]
    pos = np.empty((n, s, 3))
    quat = np.empty((n, s, 4))
    end = np.empty(4)
    for b in range(s):
        dot = ((quat0[b, 0] * quat1[b, 0] + quat0[b, 1] * quat1[b, 1])
               + quat0[b, 2] * quat1[b, 2]) + quat0[b, 3] * quat1[b, 3]
        sign = np.sign(dot + 1e-12)
        for j in range(4):
            end[j] = quat1[b, j] * sign
        for i in range(n):
            a = fractions[i]
            for j in range(3):
                pos[i, b, j] = pos0[b, j] + a * (pos1[b, j] - pos0[b, j])
            q0 = quat0[b, 0] + a * (end[0] - quat0[b, 0])
            q1 = quat0[b, 1] + a * (end[1] - quat0[b, 1])
            q2 = quat0[b, 2] + a * (end[2] - quat0[b, 2])
            q3 = quat0[b, 3] + a * (end[3] - quat0[b, 3])
            norm = np.sqrt((q0 * q0 + q2 * q2) + (q1 * q1 + q3 * q3))
            quat[i, b, 0], quat[i, b, 1], quat[i, b, 2], quat[i, b, 3] = \
                q0 / norm, q1 / norm, q2 / norm, q3 / norm
    return pos, quat
