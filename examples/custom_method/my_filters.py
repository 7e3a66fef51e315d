"""Two safety filters and a controller of one's own, for hri-safety-gym.

- ``my_filters:Half``: half speed, always (it protects nobody; a floor to compare with);
- ``my_filters:StopWithin``: a stop while any robot point is within ``distance`` (0.2 m) of
  the human, full speed otherwise;
- ``my_filters:reach``: a controller that moves the right arm to a forward reach and holds it.

Run from this folder (the current directory is importable) or after ``pip install -e .``::

    hri-safety-gym evaluate --envs TC1 --methods M-4,my_filters:Half,my_filters:StopWithin
    hri-safety-gym smoke --method my_filters:StopWithin --controller my_filters:reach --envs TC1
"""

from __future__ import annotations

import numpy as np

from hri_safety_gym.safety import SafetyFilter, SafetyState, build_pairs


class Half(SafetyFilter):
    """Half speed, always."""

    method = "half"

    def compute_scale(self, state: SafetyState, qdot: np.ndarray, dt: float
                      ) -> tuple[float, dict]:
        return 0.5, {"binding_pair": None, "min_distance": None}


class StopWithin(SafetyFilter):
    """A stop while any robot point is within ``distance`` (m) of the human's surface."""

    method = "stop-within"

    def __init__(self, distance: float = 0.2) -> None:
        if not distance >= 0.0:
            raise ValueError(f"distance must be >= 0 m, got {distance!r}")
        self.distance = float(distance)

    def compute_scale(self, state: SafetyState, qdot: np.ndarray, dt: float
                      ) -> tuple[float, dict]:
        pairs = build_pairs(state, "all")       # every robot point x human capsule, + closest
        if pairs.size == 0:
            return 1.0, {"binding_pair": None, "min_distance": None}
        nearest = int(np.argmin(pairs.clearance))
        clearance = float(pairs.clearance[nearest])
        near = clearance < self.distance
        return (0.0 if near else 1.0), {"binding_pair": pairs.label(nearest) if near else None,
                                        "min_distance": clearance}


# --8<-- [start:controller]
REACH = np.zeros(16)
"""The reach pose (rad) of the 16 commanded joints (chest pitch, yaw; right arm shoulder
pitch, roll, yaw, elbow, wrist yaw, pitch, roll; the left arm likewise)."""
REACH[2], REACH[5] = -0.9, -0.6      # right shoulder pitch, right elbow


def reach(obs: np.ndarray) -> np.ndarray:
    """Joint velocities (rad/s) toward :data:`REACH`: a proportional step, at most 0.5 rad/s
    per joint (the observation starts with the 16 joint positions)."""
    return np.clip(2.0 * (REACH - obs[:16]), -0.5, 0.5)
# --8<-- [end:controller]
