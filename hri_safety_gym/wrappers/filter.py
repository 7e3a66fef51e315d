"""Safety filters as Gymnasium action wrappers: any policy's command passes through one.

Each wrapper holds a filter of :mod:`hri_safety_gym.safety` and, every step, reads the safety state
through the wrapper stack (so sensor wrappers below it have done their work), lets the filter scale
the command, steps the env with the safe command and reports in ``info["filter"]``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from hri_safety_gym.envs.kernels import speed_excess
from hri_safety_gym.errors import ParameterError, check_choice, check_range
from hri_safety_gym.safety import (
    AVMFilter,
    AVMParams,
    FilterResult,
    GVMFilter,
    SafetyFilter,
    SafetyMetric,
    SafetyState,
)

DEFAULT_MAX_STATE_AGE = 0.1
"""A safety state older than this (s) is stale: the filter stops the robot."""


def outermost_with(env: gym.Env, name: str) -> Any:
    """The outermost layer of ``env``'s wrapper stack that has attribute ``name`` itself (on its
    class or instance), or None: what ``env.get_wrapper_attr`` reads, found without Gymnasium's
    attribute forwarding (whose failed lookups cost tens of microseconds per step)."""
    layer = env
    while True:
        if name in vars(layer) or hasattr(type(layer), name):
            return layer
        if not isinstance(layer, gym.Wrapper):
            return None
        layer = layer.env


def read_safety_state(env: gym.Env) -> SafetyState:
    """The safety state as the outermost sensor wrapper of ``env``'s stack delivers it."""
    return outermost_with(env, "safety_state").safety_state()


def speed_limits(space: gym.Space, owner: str) -> np.ndarray:
    """The joint speed limits (rad/s) of a symmetric ``Box(-high, high)`` action space, as float.

    Raises:
        TypeError: ``space`` is not a Box.
        ParameterError: its bounds are not symmetric, finite and > 0 (the limits a command is
            scaled into must exist).
    """
    if not isinstance(space, gym.spaces.Box):
        raise TypeError(f"{owner} needs a Box action space, got {space}")
    high = np.asarray(space.high, dtype=float)
    low = np.asarray(space.low, dtype=float)
    if not (np.all(np.isfinite(high)) and np.all(high > 0.0) and np.array_equal(low, -high)):
        raise ParameterError(f"{owner} needs a Box(-high, high) action space with finite "
                             f"high > 0 (the joint speed limits), got low={low}, high={high}")
    return high


def limit_command(qdot: np.ndarray, high: np.ndarray) -> tuple[np.ndarray, float]:
    """``qdot`` scaled uniformly into ``[-high, high]``, and the factor used.

    The factor is ``min(1, min_j high_j / |qdot_j|)``: the whole vector is scaled by it, so the
    command keeps its direction (the shape of the motion), and the fastest joint relative to its
    limit ends at its limit. A non-finite ``qdot`` is returned as is with factor 1 (the filter
    stops the robot and says why in ``fault``), and so is one whose shape is not ``high``'s
    (the filter or the env raises).
    """
    if qdot.shape != high.shape:
        return qdot, 1.0
    over = speed_excess(qdot, high)
    if not over > 1.0:      # within the limits, or NaN: a non-finite command
        return qdot, 1.0
    return qdot / over, 1.0 / over


FILTER_FIELDS: dict[str, tuple[type, str]] = {
    "method": (str, "the method's name"),
    "scale": (float, "the filter's scaler in [0, 1] of the (limited) command"),
    "intervened": (bool, "scale < 1"),
    "binding_pair": (str, "\"robot point|human segment\" of the pair that set the scaler (\"\" "
                          "when none did)"),
    "fault": (str, "why the filter stopped the robot (\"\" when it did not)"),
    "min_distance": (float, "the filter's closest clearance (m; inf when it measured none)"),
    "binding_limit": (float, "the speed limit (m/s) of the robot point that set the scaler "
                             "(inf when the method reports none)"),
    "binding_speed": (float, "that point's speed under the command the filter scaled (m/s; 0.0 "
                             "when the method reports none): scale * binding_speed = "
                             "binding_limit when that limit bound"),
    "phase": (str, "Withdrawal's phase (\"task\", \"takeout\", ...; \"\" for other methods)"),
    "limited": (bool, "the command was scaled into the joint speed limits first"),
    "limit_scale": (float, "that factor (1 when it was within them)"),
}
"""``info["filter"]``: every key on every step, one type each (see :mod:`~hri_safety_gym.envs.
info`)."""


def filter_info(method: str, scale: float, diagnostics: dict[str, Any],
                limit_scale: float) -> dict[str, Any]:
    """``info["filter"]`` (:data:`FILTER_FIELDS`) from a filter's result diagnostics."""
    pair = diagnostics.get("binding_pair")
    distance = diagnostics.get("min_distance")
    return {"method": method, "scale": float(scale), "intervened": scale < 1.0,
            "binding_pair": "" if pair is None else "|".join(map(str, pair)),
            "fault": diagnostics.get("fault") or "",
            "min_distance": np.inf if distance is None else float(distance),
            "binding_limit": float(diagnostics.get("binding_limit", np.inf)),
            "binding_speed": float(diagnostics.get("binding_speed", 0.0)),
            "phase": "", "limited": limit_scale < 1.0, "limit_scale": float(limit_scale)}


class SafetyFilterWrapper(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Scales every command by the trajectory scaler of a :class:`SafetyFilter`: the way to put
    a filter of your own in the loop (its :meth:`~SafetyFilter.compute_scale` is the hook).

    Each step it reads the safety state of the layer below (a sensor model, or the env), asks
    the filter (:meth:`SafetyFilter.scale`, which stops on invalid inputs and on an answer
    outside [0, 1] or an exception, saying why), and steps the env with the safe command.
    ``info["filter"]`` gets ``method``, ``scale``, ``intervened`` (scale < 1), ``binding_pair``,
    ``fault`` (why it stopped the robot, else ""), ``min_distance``, ``limited`` and
    ``limit_scale`` (:data:`FILTER_FIELDS`). A non-finite command, an invalid state or a state
    older than ``max_state_age`` stops the robot (scale 0) and says why; the episode goes on.

    Before the filter sees it, a command outside the joint speed limits (the wrapped env's
    ``action_space.high``) is scaled as a whole into them, by ``limit_scale`` =
    ``min(1, min_j high_j / |a_j|)``: the direction is kept and no joint is clipped alone.
    ``limited`` is True on the steps where that happened (``limit_scale`` < 1). ``scale`` is the
    filter's scaler of the limited command, so the env receives ``scale * limit_scale * a``.
    ``last_scale`` is the fraction of the command executed on the last step, ``scale *
    limit_scale`` (the scripted policy advances its internal time by it).

    With ``apply=False`` the filter only computes: the env receives the (limited) command
    without the filter's scaling, ``info["filter"]`` reports the scaler the filter would have
    applied and ``last_scale`` is ``limit_scale`` (1 for a command within the limits; the
    dissertation's Fig. 4.13 compares restrictions computed this way). A non-finite command
    with ``apply=False`` reaches the env, which raises ``ValueError``.

    Subclasses record their own constructor arguments before calling ``__init__`` (Gymnasium
    keeps the first record).

    Args:
        env: the env to protect (an ``HRISafety/*`` env, possibly wrapped).
        safety_filter: the filter.
        method: the name reported in ``info["filter"]["method"]``.
        max_state_age: staleness limit of the safety state (s).
        apply: scale the commands (True) or only report what the filter computes (False).

    Raises:
        TypeError: ``safety_filter`` is not a :class:`SafetyFilter`, or the action space is
            not a Box.
    """

    def __init__(self, env: gym.Env, safety_filter: SafetyFilter, method: str,
                 max_state_age: float = DEFAULT_MAX_STATE_AGE, apply: bool = True) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, safety_filter=safety_filter, method=method,
                                                 max_state_age=max_state_age, apply=apply)
        gym.Wrapper.__init__(self, env)
        if not isinstance(safety_filter, SafetyFilter):
            raise TypeError(f"safety_filter must be a SafetyFilter (implementing "
                            f"compute_scale), got {type(safety_filter).__name__}")
        self._limits = speed_limits(env.action_space, type(self).__name__)
        self._command_dtype = env.action_space.dtype
        self.safety_filter = safety_filter
        self.method = method
        self.apply = bool(apply)
        self.max_state_age = check_range("max_state_age", max_state_age, 0.0, np.inf,
                                         low_open=True)
        self.last_scale = 1.0
        self._base = env.unwrapped
        self._state_source = outermost_with(env, "safety_state")
        """The layer whose ``safety_state()`` this filter reads (:func:`read_safety_state`):
        the stack below a wrapper is fixed once the wrapper exists."""

    def reset(self, **kwargs: Any):
        self.last_scale = 1.0
        return self.env.reset(**kwargs)

    def loop_state(self) -> np.ndarray:
        """The filter's internal state: none, its command depends on the current state only."""
        return np.zeros(0)

    def filter_command(self, action: np.ndarray) -> FilterResult:
        """The filter's result for ``action`` in the current state (stop on a stale state).

        ``action`` must be within the joint speed limits (:meth:`step` scales it into them
        first, see :func:`limit_command`)."""
        qdot = np.asarray(action, dtype=float)
        base = self._base
        state = self._state_source.safety_state()
        age = base.time - state.timestamp
        if state.valid and age > self.max_state_age:
            return FilterResult(0.0, np.zeros_like(qdot),
                                {"method": self.method, "binding_pair": None, "min_distance": None,
                                 "fault": f"stale safety state: {age:.3f} s old > max_state_age "
                                          f"{self.max_state_age} s"})
        return self.safety_filter.scale(state, qdot, base.control_dt)

    def step(self, action):
        qdot, limit_scale = limit_command(np.asarray(action, dtype=float), self._limits)
        result = self.filter_command(qdot)
        scale = float(result.scale)
        if self.apply:
            self.last_scale = scale * limit_scale
            command = result.qdot.astype(self._command_dtype)
        else:
            self.last_scale = limit_scale
            command = action if limit_scale == 1.0 else qdot.astype(self._command_dtype)
        obs, reward, terminated, truncated, info = self.env.step(command)
        info["filter"] = filter_info(self.method, scale, result.diagnostics, limit_scale)
        return obs, reward, terminated, truncated, info


class AVM(SafetyFilterWrapper):
    """Asymmetric Velocity Moderation (section 3.1, Alg. 1) on every step's command.

    ``points="all"`` is M-4 (every robot point x every human segment, plus the closest pair);
    ``points="closest"`` is M-3. ``use_human_velocity`` gives the eq. 3.4 variant. Other keyword
    arguments are the fields of :class:`~hri_safety_gym.safety.AVMParams` (``d_min`` 0.10 m,
    ``d_max`` 0.30 m, ``v_safe`` 0.25 m/s, ``f_rec`` 0.2). ``geometry``: the distance definition
    (``"surface"`` or ``"axis"``, :func:`~hri_safety_gym.safety.geometry.with_geometry`).
    """

    def __init__(self, env: gym.Env, points: str = "all", use_human_velocity: bool = False,
                 max_state_age: float = DEFAULT_MAX_STATE_AGE, apply: bool = True,
                 geometry: str = "surface", **avm_params: float) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, points=points,
                                                 use_human_velocity=use_human_velocity,
                                                 max_state_age=max_state_age, apply=apply,
                                                 geometry=geometry, **avm_params)
        points = check_choice("AVM points", points, ("all", "closest"))
        avm = AVMFilter(AVMParams(**avm_params), points=points,
                        use_human_velocity=use_human_velocity, geometry=geometry)
        super().__init__(env, avm, avm.method_name, max_state_age, apply)


class GVM(SafetyFilterWrapper):
    """Generalized Velocity Moderation (section 4.2, Alg. 4) with any safety metric.

    Args:
        env: the env to protect.
        metric: a :class:`~hri_safety_gym.safety.SafetyMetric` (e.g. ``SafetyIndex()`` for
            GVM-SI, ``SeparationMonitoringMetric()``, ``PowerForceMetric()``).
        threshold: the safety constraint (the metric's default when None; -0.8 for SI).
        k: step of the scaler's linear scan.
    """

    def __init__(self, env: gym.Env, metric: SafetyMetric, threshold: float | None = None,
                 k: float = 0.05, max_state_age: float = DEFAULT_MAX_STATE_AGE,
                 method: str | None = None, apply: bool = True) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, metric=metric, threshold=threshold, k=k,
                                                 max_state_age=max_state_age, method=method,
                                                 apply=apply)
        name = method or f"GVM-{type(metric).__name__}"
        super().__init__(env, GVMFilter(metric, threshold, k=k), name, max_state_age, apply)
