"""Sensor models as pure functions over :class:`~hri_safety_gym.safety.SafetyState` (numpy only).

The env's ground truth passes through these before a safety filter sees it: the depth camera of
section 3.3.2 (closest point only), measurement noise, and the marking of a lost measurement.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hri_safety_gym.safety.state import SafetyState

SENSORS = ("suit", "depth")
"""The env's ``sensor=`` models: ``suit``, all 23 segments (Xsens MVN-like); ``depth``, the
closest point only (:func:`depth_view`, section 3.3.2)."""


def _segment_parameter(point: np.ndarray, segments: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Closest parameters t in [0, 1] on each segment axis (n,) and the distances (n,) (m)."""
    a, b = segments[:, 0], segments[:, 1]
    ab = b - a
    length2 = np.einsum("ij,ij->i", ab, ab)
    t = np.clip(np.einsum("ij,ij->i", point - a, ab) / np.maximum(length2, 1e-18), 0.0, 1.0)
    closest = a + t[:, None] * ab
    return t, np.linalg.norm(point - closest, axis=1)


def nearest_human_point(state: SafetyState, point: int) -> tuple[float, np.ndarray]:
    """Surface clearance (m) from robot point ``point`` to the human, and the human's surface
    point nearest to it (3,); (inf, the robot point) when the state has no human segment."""
    position = state.robot_points[point]
    if state.n_human_segments == 0:
        return float("inf"), position.copy()
    t, axis_distance = _segment_parameter(position, state.human_segments)
    k = int(np.argmin(axis_distance - state.human_radii))
    a, b = state.human_segments[k]
    on_axis = a + t[k] * (b - a)
    direction = position - on_axis
    norm = float(np.linalg.norm(direction))
    surface = on_axis + (direction / norm * state.human_radii[k] if norm > 0 else 0.0)
    robot_radius = 0.0 if state.robot_radii is None else float(state.robot_radii[point])
    return float(axis_distance[k] - state.human_radii[k] - robot_radius), surface


def depth_view(state: SafetyState) -> SafetyState:
    """The human as a depth camera sees it: the closest human point only (section 3.3.2).

    The human becomes one zero-radius segment at the closest human point, moving with the
    velocity of the capsule surface it lies on (interpolated along the segment); the signed
    closest pair is kept as it is. The point is ``closest_robot_point + max(d, 0) n`` (signed
    distance d, normal n): outside penetration the human's witness point, in penetration the
    robot's point of deepest contact, never a point behind the robot's surface (the human's
    witness point lies inside the robot there, and robot points would see it on the wrong side).
    Without a closest pair (nothing within the sensing range) the human has no segment at all.
    """
    if not state.has_closest_pair or state.n_human_segments == 0:
        return dataclasses.replace(state, human_segments=np.zeros((0, 2, 3)),
                                   human_radii=np.zeros(0), human_velocities=np.zeros((0, 2, 3)),
                                   human_segment_names=(), human_regions=())
    point = (state.closest_robot_point
             + max(state.closest_distance, 0.0) * state.closest_normal)
    t, axis_distance = _segment_parameter(point, state.human_segments)
    k = int(np.argmin(np.abs(axis_distance - state.human_radii)))  # the capsule it lies on
    velocity = (1.0 - t[k]) * state.human_velocities[k, 0] + t[k] * state.human_velocities[k, 1]
    names = (state.human_segment_names[k],) if state.human_segment_names else ()
    regions = (state.human_regions[k],) if state.human_regions else ()
    return dataclasses.replace(
        state, human_segments=np.repeat(point[None, None], 2, axis=1), human_radii=np.zeros(1),
        human_velocities=np.repeat(velocity[None, None], 2, axis=1),
        human_segment_names=names, human_regions=regions)


def add_noise(state: SafetyState, rng: np.random.Generator, position_std: float,
              velocity_std: float) -> SafetyState:
    """Gaussian noise on the human's measured positions (m) and velocities (m/s), per end point.

    The closest human point gets independent noise of the same size (its correlation with the
    noise of the segment it lies on is not modelled); the closest pair's signed distance moves
    with it by the noise's component along the normal (the normal itself is kept).
    """
    if not state.valid:
        return state
    n = state.n_human_segments
    noisy = {
        "human_segments": state.human_segments + rng.normal(0.0, position_std, (n, 2, 3)),
        "human_velocities": state.human_velocities + rng.normal(0.0, velocity_std, (n, 2, 3)),
    }
    if state.has_closest_pair:
        shift = rng.normal(0.0, position_std, 3)
        noisy["closest_human_point"] = state.closest_human_point + shift
        noisy["closest_distance"] = state.closest_distance + float(shift @ state.closest_normal)
    return dataclasses.replace(state, **noisy)


def mark_invalid(state: SafetyState, reason: str) -> SafetyState:
    """The same state flagged as untrustworthy (filters then stop the robot)."""
    return dataclasses.replace(state, valid=False, reason=reason)
