"""The controller interface: anything that maps observations to joint velocity commands.

A controller is either a callable ``obs -> action`` or an object with Stable-Baselines3's
``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)`` (SB3
models, :class:`~hri_safety_gym.baselines.TrajectoryPolicy`, the policies of
:func:`hri_safety_gym.rl.load_policy`). :func:`as_controller` turns either into the latter;
:func:`import_controller` imports one named ``package.module:attribute`` (``--controller``);
:func:`load_saved_policy` loads a saved policy (``--policy DIR/model.zip``) with the loader
:func:`set_policy_loader` installed, by default :data:`DEFAULT_POLICY_LOADER`.
"""

from __future__ import annotations

import importlib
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


PolicyLoader = Callable[[str], Any]
"""A function that loads the saved policy at a path (``DIR/model.zip`` or ``DIR``) and returns
a controller."""

DEFAULT_POLICY_LOADER = "hri_safety_gym.rl.policy:load_policy"
"""The loader of :func:`load_saved_policy` while :func:`set_policy_loader` installed none:
Stable-Baselines3's (:func:`hri_safety_gym.rl.load_policy`), named here rather than imported (the
``rl`` package is a layer above this one and runs its episodes through the runner) and imported
on the first saved policy loaded. Importing it imports neither torch nor Stable-Baselines3;
loading a policy does."""

_policy_loader: PolicyLoader | None = None


def set_policy_loader(loader: PolicyLoader | None) -> PolicyLoader | None:
    """Install ``loader`` as the loader of saved policies in this process (None: back to
    :data:`DEFAULT_POLICY_LOADER`); returns the one installed before (None for the default).

    The setting is this process's: worker processes that do not inherit it by ``fork`` (the
    ``spawn`` start method, Ray) load with the default unless they install their own."""
    global _policy_loader
    previous, _policy_loader = _policy_loader, loader
    return previous


def load_saved_policy(path: str) -> Any:
    """The saved policy at ``path``, loaded by the installed loader (:func:`set_policy_loader`)
    or else by :data:`DEFAULT_POLICY_LOADER`; the loader's errors pass through unchanged
    (SB3's: a :class:`~hri_safety_gym.errors.ParameterError` for a missing model, an
    ``ImportError`` without the optional extra ``rl``)."""
    loader = _policy_loader
    if loader is None:
        module, _, attribute = DEFAULT_POLICY_LOADER.partition(":")
        loader = getattr(importlib.import_module(module), attribute)
    return loader(path)
