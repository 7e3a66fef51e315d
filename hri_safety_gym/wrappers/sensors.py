"""Sensor models between physics truth and the safety filters (docs/concepts/safety-state.md).

A sensor wrapper sits below the filter (``AVM(SensorNoise(env))``): the filter reads
``safety_state()`` through the wrapper stack and gets what the outermost sensor delivers. The
transforms themselves are the pure functions of :mod:`hri_safety_gym.safety.perception`.
"""

from __future__ import annotations

import abc
from collections import deque
from typing import Any

import gymnasium as gym
import numpy as np

from hri_safety_gym.errors import check_choice, check_range
from hri_safety_gym.safety import SafetyState
from hri_safety_gym.safety.perception import add_noise, depth_view, mark_invalid
from hri_safety_gym.wrappers.filter import read_safety_state


def _seeded(seed: int | None, salt: int) -> np.random.Generator:
    """A sensor's own generator, seeded from the reset seed (the env's own stream is untouched)."""
    return np.random.default_rng(None if seed is None else [seed, salt])


class SensorWrapper(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Base of the sensor wrappers: ``safety_state()`` returns the transformed inner state."""

    def __init__(self, env: gym.Env, **kwargs: Any) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, **kwargs)
        gym.Wrapper.__init__(self, env)

    def safety_state(self) -> SafetyState:
        """The state as this sensor delivers it."""
        return self.transform(read_safety_state(self.env))

    def transform(self, state: SafetyState) -> SafetyState:
        """This sensor's view of the inner state (identity here)."""
        return state


class DepthSensor(SensorWrapper):
    """The depth camera of section 3.3.2: the filter sees the closest human point only."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)

    def transform(self, state: SafetyState) -> SafetyState:
        return depth_view(state)


class SensorNoise(SensorWrapper):
    """Gaussian measurement noise on the human's positions and velocities.

    The noise is drawn once per control step (every filter of the stack sees the same
    measurement) from the wrapper's own generator, seeded by ``reset(seed=...)``.

    Args:
        position_std: standard deviation of each position coordinate (m), in [0, 0.5].
        velocity_std: standard deviation of each velocity coordinate (m/s), in [0, 5].
    """

    def __init__(self, env: gym.Env, position_std: float = 0.01,
                 velocity_std: float = 0.05) -> None:
        super().__init__(env, position_std=position_std, velocity_std=velocity_std)
        self.position_std = check_range("position_std", position_std, 0.0, 0.5)
        self.velocity_std = check_range("velocity_std", velocity_std, 0.0, 5.0)
        self._rng = _seeded(None, 1)
        self._cache: tuple[float, SafetyState] | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        self._rng = _seeded(seed, 1)
        self._cache = None
        return self.env.reset(seed=seed, options=options)

    def transform(self, state: SafetyState) -> SafetyState:
        if self._cache is None or self._cache[0] != state.timestamp:
            noisy = add_noise(state, self._rng, self.position_std, self.velocity_std)
            self._cache = (state.timestamp, noisy)
        return self._cache[1]


class _HistorySensor(SensorWrapper, abc.ABC):
    """A sensor that records the inner state after every reset and step."""

    @abc.abstractmethod
    def _record(self, state: SafetyState) -> None:
        """Take the true state measured after a reset or a step."""

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        result = self.env.reset(seed=seed, options=options)
        self._start(seed)
        self._record(read_safety_state(self.env))
        return result

    def _start(self, seed: int | None) -> None:
        """Clear the history at the start of an episode."""

    def step(self, action):
        result = self.env.step(action)
        self._record(read_safety_state(self.env))
        return result


class SensorLatency(_HistorySensor):
    """Measurements arrive ``delay`` late: the filter sees the newest state at least that old.

    The state keeps its measurement timestamp, so a filter whose ``max_state_age`` is below the
    delay stops the robot (fail safe). Early in an episode the oldest state is used.

    Args:
        delay: latency (s), in [0, 2].
    """

    def __init__(self, env: gym.Env, delay: float = 0.05) -> None:
        super().__init__(env, delay=delay)
        self.delay = check_range("delay", delay, 0.0, 2.0)
        self._history: deque[SafetyState] = deque()

    def _start(self, seed: int | None) -> None:
        self._history.clear()

    def _record(self, state: SafetyState) -> None:
        self._history.append(state)
        now = state.timestamp
        while len(self._history) > 1 and now - self._history[1].timestamp >= self.delay - 1e-9:
            self._history.popleft()

    def safety_state(self) -> SafetyState:
        return self._history[0]


class SensorDropout(_HistorySensor):
    """Measurements are lost at random: with probability ``rate`` per control step.

    ``mode="hold"`` repeats the last measurement (it ages, and the filter stops once it is older
    than its ``max_state_age``); ``mode="invalid"`` delivers an invalid state (the filter stops at
    once). Drawn from the wrapper's own generator, seeded by ``reset(seed=...)``.

    Args:
        rate: probability of a lost measurement per control step, in [0, 1].
        mode: "hold" | "invalid".
    """

    def __init__(self, env: gym.Env, rate: float = 0.1, mode: str = "hold") -> None:
        super().__init__(env, rate=rate, mode=mode)
        self.rate = check_range("rate", rate, 0.0, 1.0)
        self.mode = check_choice("dropout mode", mode, ("hold", "invalid"))
        self._rng = _seeded(None, 2)
        self._delivered: SafetyState | None = None

    def _start(self, seed: int | None) -> None:
        self._rng = _seeded(seed, 2)
        self._delivered = None

    def _record(self, state: SafetyState) -> None:
        if self._delivered is not None and self._rng.random() < self.rate:
            self._delivered = (self._delivered if self.mode == "hold"
                               else mark_invalid(state, "sensor dropout"))
        else:
            self._delivered = state

    def safety_state(self) -> SafetyState:
        return self._delivered
