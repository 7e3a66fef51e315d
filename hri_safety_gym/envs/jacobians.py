"""Linear point Jacobians of a chain of hinges (compiled, through ``hri_safety_gym.jit.jit``).

Column j of the Jacobian of a world point p is ``axis_j x (p - anchor_j)`` for every hinge j on
the point's chain, 0 for the others: MuJoCo's ``mj_jacSite`` restricted to the commanded joints
(``tests/envs/test_robot.py`` checks it against MuJoCo, ``tests/envs/test_jacobians.py`` against
the literal numpy form). Axes are unit vectors, positions in m, the result in m/rad.
"""

from __future__ import annotations

import numpy as np

from hri_safety_gym.jit import jit


@jit
def hinge_jacobians(points: np.ndarray, xaxis: np.ndarray, xanchor: np.ndarray,
                    joints: np.ndarray, chain: np.ndarray) -> np.ndarray:
    """(m, 3, k) Jacobians of ``points`` (m, 3) for the k hinges ``joints`` of MuJoCo's world
    axes ``xaxis`` and anchors ``xanchor`` (njnt, 3) (read in place), ``chain`` (m, k) 1.0 where
    hinge j moves point i, else 0.0."""
    m, k = points.shape[0], joints.size
    out = np.empty((m, 3, k))
    for i in range(m):
        for j in range(k):
            h = joints[j]
            r0 = points[i, 0] - xanchor[h, 0]
            r1 = points[i, 1] - xanchor[h, 1]
            r2 = points[i, 2] - xanchor[h, 2]
            c = chain[i, j]
            out[i, 0, j] = (xaxis[h, 1] * r2 - xaxis[h, 2] * r1) * c
            out[i, 1, j] = (xaxis[h, 2] * r0 - xaxis[h, 0] * r2) * c
            out[i, 2, j] = (xaxis[h, 0] * r1 - xaxis[h, 1] * r0) * c
    return out


@jit
def hinge_point_speed(point: np.ndarray, direction: np.ndarray, xaxis: np.ndarray,
                      xanchor: np.ndarray, joints: np.ndarray, chain: np.ndarray,
                      qvel: np.ndarray, dofs: np.ndarray) -> float:
    """Speed (m/s) along ``direction`` (3,) of a world ``point`` (3,) moved by the k hinges
    ``joints`` at their velocities ``qvel[dofs]`` (rad/s): ``direction @ (J @ qvel[dofs])``
    with J the point's Jacobian of :func:`hinge_jacobians` (``chain`` its (k,) row), the
    products of J's rows summed over the hinges in order."""
    v0 = v1 = v2 = 0.0
    for j in range(joints.size):
        h = joints[j]
        r0 = point[0] - xanchor[h, 0]
        r1 = point[1] - xanchor[h, 1]
        r2 = point[2] - xanchor[h, 2]
        c = chain[j]
        q = qvel[dofs[j]]
        v0 += (xaxis[h, 1] * r2 - xaxis[h, 2] * r1) * c * q
        v1 += (xaxis[h, 2] * r0 - xaxis[h, 0] * r2) * c * q
        v2 += (xaxis[h, 0] * r1 - xaxis[h, 1] * r0) * c * q
    return direction[0] * v0 + direction[1] * v1 + direction[2] * v2
