"""The controller interface: anything that maps observations to joint velocity commands.

A controller is either a callable ``obs -> action`` or an object with Stable-Baselines3's
``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)`` (SB3
models, :class:`~hri_safety_gym.baselines.TrajectoryPolicy`, the policies of
:func:`hri_safety_gym.rl.load_policy`). :func:`as_controller` turns either into the latter;
:func:`import_controller` imports one named ``package.module:attribute`` (``--controller``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np

from hri_safety_gym.baselines.policies import TrajectoryPolicy
from hri_safety_gym.errors import ParameterError
from hri_safety_gym.specs import import_spec


@runtime_checkable
class Controller(Protocol):
    """What drives an env: Stable-Baselines3's ``PolicyPredictor`` signature, joint velocities
    (rad/s) out."""

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The action for ``observation`` and the next recurrent state."""


@runtime_checkable
class LoopStateful(Protocol):
    """A controller or wrapper that states its internal state (for the fast-forward rule of
    :mod:`~hri_safety_gym.evaluation.fast_forward`): an array that is equal whenever its
    future commands are equal for equal env states."""

    def loop_state(self) -> np.ndarray:
        """The internal state as a flat float array."""


class CallableController:
    """SB3's ``predict`` around a callable ``obs -> action`` (the state passes through)."""

    def __init__(self, function: Callable[[np.ndarray], np.ndarray]) -> None:
        self.function = function

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The callable's action for ``observation``."""
        return np.asarray(self.function(observation)), state


def as_controller(controller: Any, env: gym.Env) -> Controller:
    """A ``predict``-object for ``controller`` (the scripted policy of ``env`` when None).

    Raises:
        ParameterError: ``controller`` is neither callable nor has ``predict``.
    """
    if controller is None:
        return TrajectoryPolicy(env)
    if isinstance(controller, Controller):
        return controller
    if callable(controller):
        return CallableController(controller)
    raise ParameterError(f"a controller must be a callable obs -> action or have predict(), got "
                         f"{type(controller).__name__}")


def import_controller(spec: str) -> Any:
    """The controller named ``"package.module:attribute"`` (e.g. ``my_pkg.control:policy``),
    imported with the current directory on ``sys.path``
    (:func:`hri_safety_gym.specs.import_spec`).

    Raises:
        ParameterError: a malformed spec, a module that cannot be imported, a missing
            attribute, or one that is neither callable nor has ``predict``.
    """
    controller = import_spec(spec, "controller")
    if not (isinstance(controller, Controller) or callable(controller)):
        raise ParameterError(f"controller {spec!r} is a {type(controller).__name__}; a "
                             "controller is a callable obs -> action or has predict()")
    return controller
