"""A recording stub env: it echoes the action it received and serves a hand-made safety state."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np

from hri_safety_gym.safety import SafetyState

K = 3  # commanded joints of the stub


def point_state(distance: float, timestamp: float = 0.0, valid: bool = True) -> SafetyState:
    """One robot point at the origin whose joint i moves it along axis i (J = I), and one human
    capsule (radius 0) on the +x axis at ``distance`` m, standing still."""
    segment = np.array([[[distance, -0.1, 0.0], [distance, 0.1, 0.0]]])
    return SafetyState(robot_points=np.zeros((1, 3)), robot_jacobians=np.eye(3)[None],
                       human_segments=segment, human_radii=np.zeros(1),
                       human_velocities=np.zeros((1, 2, 3)), robot_point_names=("r_ee",),
                       human_segment_names=("Hand",), human_regions=("hand_fingers",),
                       timestamp=timestamp, valid=valid,
                       reason="" if valid else "stub: no measurement")


class EchoEnv(gym.Env):
    """Echoes the last action in its observation and in ``info["received"]``.

    The human's distance is set by the test (``distance``); time advances by ``control_dt``.
    """

    metadata = {"render_modes": []}  # noqa: RUF012

    def __init__(self, distance: float = 1.0) -> None:
        self.control_dt = 0.02
        self.time = 0.0
        self.distance = distance
        self.valid = True
        self.action_space = gym.spaces.Box(-1.0, 1.0, (K,), dtype=np.float32)
        self.observation_space = gym.spaces.Box(-1.0, 1.0, (K,), dtype=np.float32)
        self.received: list[np.ndarray] = []

    def safety_state(self) -> SafetyState:
        return point_state(self.distance, self.time, self.valid)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.time = 0.0
        self.received = []
        return np.zeros(K, dtype=np.float32), {}

    def step(self, action):
        action = np.array(action, dtype=np.float32)
        self.received.append(action)
        self.time += self.control_dt
        info = {"received": action, "time": self.time,
                "hri": {"min_distance": self.distance, "closest_pair": None, "contact": False,
                        "contact_force": 0.0, "contact_region": None,
                        "robot_moving_at_contact": False,
                        "ee_speed": float(np.linalg.norm(action)), "task_progress": 0.0}}
        return np.clip(action, -1, 1), 0.0, False, False, info


def replace(state: SafetyState, **changes) -> SafetyState:
    """A copy of a state with fields changed."""
    return dataclasses.replace(state, **changes)
