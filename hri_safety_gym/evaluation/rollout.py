"""One episode, step by step: the loop every runner, tool and test shares.

:func:`steps` drives an env with a controller (anything :func:`~hri_safety_gym.evaluation.
controllers.as_controller` takes; the scripted robot when None) and yields each step;
:func:`rollout` collects the ``info`` of every step.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np

from hri_safety_gym.evaluation.controllers import as_controller


class Step(NamedTuple):
    """One control step: the observation after it, the action taken (rad/s), and the rest of
    Gymnasium's 5-tuple."""

    observation: np.ndarray
    action: np.ndarray
    reward: float
    terminated: bool
    truncated: bool
    info: dict[str, Any]


def steps(env: gym.Env, controller: Any = None, seed: int | None = None,
          deterministic: bool = True, max_steps: int | None = None) -> Iterator[Step]:
    """Reset ``env`` with ``seed`` and yield every step until the episode ends (or after
    ``max_steps``). The controller gets SB3's ``predict(obs, state, episode_start,
    deterministic)``; stopping the iteration early leaves the episode where it is."""
    policy = as_controller(controller, env)
    obs, _ = env.reset(seed=seed)
    state, start, count = None, True, 0
    while max_steps is None or count < max_steps:
        action, state = policy.predict(obs, state, np.array([start]), deterministic)
        obs, reward, terminated, truncated, info = env.step(action)
        start, count = False, count + 1
        yield Step(obs, action, float(reward), bool(terminated), bool(truncated), info)
        if terminated or truncated:
            return


def rollout(env: gym.Env, controller: Any = None, seed: int | None = None,
            max_steps: int | None = None) -> list[dict[str, Any]]:
    """The ``info`` of every step of one episode (see :func:`steps`)."""
    return [step.info for step in steps(env, controller, seed, max_steps=max_steps)]
