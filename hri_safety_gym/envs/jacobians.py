"""Linear point Jacobians of a chain of hinges (compiled, through ``safety.kernels.jit``).

Column j of the Jacobian of a world point p is ``axis_j x (p - anchor_j)`` for every hinge j on
the point's chain, 0 for the others: MuJoCo's ``mj_jacSite`` restricted to the commanded joints
(``tests/envs/test_robot.py`` checks it against MuJoCo, ``tests/envs/test_jacobians.py`` against
the literal numpy form). Axes are unit vectors, positions in m, the result in m/rad.
"""

from __future__ import annotations

import numpy as np

from hri_safety_gym.safety.kernels import jit


@jit
def hinge_jacobians(points: np.ndarray, axes: np.ndarray, anchors: np.ndarray,
                    chain: np.ndarray) -> np.ndarray:
    """(m, 3, k) Jacobians of ``points`` (m, 3) for hinges of world ``axes`` and ``anchors``
    (k, 3), ``chain`` (m, k) 1.0 where hinge j moves point i, else 0.0."""
    m, k = points.shape[0], axes.shape[0]
    out = np.empty((m, 3, k))
    for i in range(m):
        for j in range(k):
            r0 = points[i, 0] - anchors[j, 0]
            r1 = points[i, 1] - anchors[j, 1]
            r2 = points[i, 2] - anchors[j, 2]
            c = chain[i, j]
            out[i, 0, j] = (axes[j, 1] * r2 - axes[j, 2] * r1) * c
            out[i, 1, j] = (axes[j, 2] * r0 - axes[j, 0] * r2) * c
            out[i, 2, j] = (axes[j, 0] * r1 - axes[j, 1] * r0) * c
    return out
