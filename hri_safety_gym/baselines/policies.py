"""Scripted controllers with Stable-Baselines3's ``predict`` signature."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from hri_safety_gym.errors import check_range
from hri_safety_gym.wrappers.filter import outermost_with


def applied_scale(env: gym.Env) -> float:
    """The trajectory scaler the outermost safety filter applied on the last step (1.0 if none).

    Filters expose it as the attribute ``last_scale``; it is read through the wrapper stack.
    """

    layer = outermost_with(env, "last_scale")
    return 1.0 if layer is None else float(layer.last_scale)


class TrajectoryPolicy:
    """Follows the env's scripted joint trajectory q(t) with Algorithm 1's internal time.

    The policy keeps an internal time t~ (s). Each call advances t~ by ``s * dt``, with ``s`` the
    scaler the safety filter applied to the previous command (1.0 without a filter), then commands
    ``(q(t~ + dt) - q_curr) / dt`` clipped to the action bounds, so a slowed robot keeps the
    trajectory's shape. Works for every ``HRISafety/*`` env (their ``robot_trajectory``).

    A robot that is held back (blocked by the human, or commanded slower than the reference by the
    clip) lags its reference; while any joint lags by more than ``max_lag`` the internal time
    waits, so the reference never runs away from the robot and no target is skipped.

    Args:
        env: the (possibly wrapped) env the policy acts in.
        max_lag: the largest joint lag (rad) at which the internal time still advances.
    """

    def __init__(self, env: gym.Env, max_lag: float = 0.1) -> None:
        self.env = env
        self.max_lag = check_range("max_lag", max_lag, 0.0, np.pi, low_open=True)
        self.dt = float(env.unwrapped.control_dt)
        self.internal_time = 0.0
        self._trajectory = None
        self._started = False

    def reset(self) -> None:
        """Restart at the beginning of the trajectory (t~ = 0)."""
        self.internal_time = 0.0
        self._trajectory = None
        self._started = False

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """Next joint velocity command (rad/s) and the unchanged recurrent ``state``."""
        base = self.env.unwrapped
        trajectory = base.robot_trajectory
        if trajectory is not self._trajectory or (episode_start is not None
                                                  and bool(np.any(episode_start))):
            self.reset()
            self._trajectory = trajectory
        q_now = base.joint_positions()
        lag = np.max(np.abs(trajectory(self.internal_time) - q_now))
        if self._started and lag <= self.max_lag:
            self.internal_time += applied_scale(self.env) * self.dt
        self._started = True
        q_next = trajectory(self.internal_time + self.dt)
        command = (q_next - q_now) / self.dt
        space = self.env.action_space
        return np.clip(command, space.low, space.high).astype(space.dtype), state

    def loop_state(self) -> np.ndarray:
        """The internal time t~ (s) and whether the first command was given (0/1)."""
        return np.array([self.internal_time, float(self._started)])

    @property
    def finished(self) -> bool:
        """True once the internal time has passed the end of the trajectory."""
        return self._trajectory is not None and self.internal_time >= self._trajectory.duration
