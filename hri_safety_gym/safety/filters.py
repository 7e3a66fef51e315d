"""The filter interface: ``scale(state, qdot_cmd, dt) -> FilterResult``, around the hook
``compute_scale(state, qdot, dt) -> (s, diagnostics)`` that every filter implements.

A filter scales the whole commanded joint velocity vector by one trajectory scaler ``s`` in [0, 1]
(Alg. 1 and 4), so the motion keeps its shape. An invalid state, a non-finite command or a
non-finite or non-positive time step gives ``s = 0`` (stop) with the reason in
``diagnostics["fault"]``, and so does a ``compute_scale`` that raises or answers a scale outside
[0, 1].
"""

from __future__ import annotations

import math
import numbers
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from hri_safety_gym import jit
from hri_safety_gym.errors import ParameterError, check_choice
from hri_safety_gym.safety import kernels
from hri_safety_gym.safety.geometry import (
    DEFAULT_GEOMETRY,
    GEOMETRIES,
    ZERO3,
    Pairs,
    build_pairs,
    closest_reference,
    dot3,
    pair_label,
    with_geometry,
)
from hri_safety_gym.safety.state import SafetyState


@dataclass(frozen=True)
class FilterResult:
    """Output of :meth:`SafetyFilter.scale`.

    Attributes:
        scale: trajectory scaler s in [0, 1].
        qdot: safe joint velocity command ``s * qdot_cmd`` (rad/s).
        diagnostics: at least ``method``, ``binding_pair`` (robot point name or index, human
            segment name or index) of the pair that set the scaler, or None when nothing
            restricted the command, ``fault`` (why the filter stopped the robot, else None) and
            ``min_distance`` (smallest surface clearance among the evaluated pairs, m; None when
            unknown).
    """

    scale: float
    qdot: np.ndarray
    diagnostics: dict[str, Any] = field(default_factory=dict)


def input_fault(state: SafetyState, qdot: np.ndarray, dt: float) -> str | None:
    """Why the inputs cannot be trusted (a stop is then the only safe answer), or None.

    Raises:
        ParameterError: if ``qdot`` does not have shape (k,) for the state's k joints.
    """
    if qdot.shape != (state.n_joints,):
        raise ParameterError(
            f"qdot_cmd must have shape ({state.n_joints},), got {qdot.shape}")
    if not state.valid:
        return f"invalid state: {state.reason or 'no reason given'}"
    if not kernels.all_finite(qdot):
        return "non-finite joint velocity command"
    if not (math.isfinite(dt) and dt > 0.0):
        return f"dt must be a finite time step > 0 s, got {dt!r}"
    return None


def limited_scale(limit: np.ndarray, speed: np.ndarray) -> np.ndarray:
    """Per-pair scaler ``min(limit / speed, 1)``, and 1 where the point does not move (Alg. 1
    lines 5-6 and 11). ``limit`` and ``speed`` in m/s."""
    moving = speed > 0.0
    return np.where(moving, np.minimum(limit / np.where(moving, speed, 1.0), 1.0), 1.0)


def output_fault(scale: object, diagnostics: object) -> str | None:
    """Why a :meth:`SafetyFilter.compute_scale` result cannot be trusted, or None: a scale that
    is not a real number in [0, 1] (NaN included), or diagnostics that are not a dict."""
    if type(scale) is not float and (isinstance(scale, bool)      # float first: the fast path
                                     or not isinstance(scale, numbers.Real)):
        return f"returned a scale of type {type(scale).__name__}, not a number in [0, 1]"
    if not 0.0 <= float(scale) <= 1.0:      # NaN fails both
        return f"returned scale {float(scale)!r}, outside [0, 1]"
    if not isinstance(diagnostics, dict):
        return f"returned diagnostics of type {type(diagnostics).__name__}, not a dict"
    return None


class SafetyFilter(ABC):
    """Base of every filter: implement :meth:`compute_scale`; callers call :meth:`scale`.

    The hook is :meth:`compute_scale` (not :meth:`scale`) so that no filter can skip the
    guarantees :meth:`scale` gives around it: it sees valid inputs only (a valid state, a
    finite command of the state's joints, a finite ``dt`` > 0; otherwise the result is a stop
    with the reason), and its answer is checked: a scale that is not a number in [0, 1] (NaN,
    2, None) or an exception it raises gives ``s = 0`` (the command zero) with the reason in
    ``diagnostics["fault"]``, never the filter's number.

    The state (:class:`~hri_safety_gym.safety.SafetyState`, SI units, world frame) holds the
    robot's representative points (m, 3) and their linear Jacobians (m, 3, k) w.r.t. the k
    commanded joints (point velocities ``robot_jacobians @ qdot``), the human's capsules as
    axes (n, 2, 3) with radii (n,) and end point velocities (n, 2, 3), names, a timestamp, and
    the closest robot-human pair (``closest_distance``: signed surface clearance, negative in
    penetration; ``closest_normal``: unit normal from the robot to the human, the direction to
    trust in penetration; its witness points and Jacobian), when the source measured one.

    Put in the loop by :class:`~hri_safety_gym.wrappers.SafetyFilterWrapper` (or as a method
    spec, :func:`hri_safety_gym.methods.make_method`), the filter receives the command already
    scaled into the joint speed limits, a stale state stops the robot before it is asked, and
    ``info["filter"]`` reports its ``scale``, ``binding_pair``, ``min_distance`` and
    ``fault`` ("" when none).

    Attributes:
        method: the name reported in ``diagnostics["method"]`` (see :attr:`method_name`).
    """

    method: ClassVar[str] = "none"

    def scale(self, state: SafetyState, qdot_cmd: np.ndarray, dt: float) -> FilterResult:
        """Scale ``qdot_cmd`` (k,) in rad/s for one control step of ``dt`` s:
        :meth:`compute_scale` on valid inputs, a stop with the reason otherwise, or when its
        answer is not a scale in [0, 1] or it raised.

        Raises:
            ParameterError: ``qdot_cmd`` does not have shape (k,) for the state's k joints.
        """
        qdot = np.asarray(qdot_cmd, dtype=float)
        fault = input_fault(state, qdot, float(dt))
        if fault is None:
            try:
                s, diagnostics = self.compute_scale(state, qdot, float(dt))
            except Exception as err:   # a stop and the reason, never the filter's failure
                fault = f"{self.method_name} raised {type(err).__name__}: {err}"
            else:
                wrong = output_fault(s, diagnostics)
                if wrong is None:
                    s = float(s)
                    return FilterResult(s, s * qdot, {"method": self.method_name,
                                                      "fault": None, **diagnostics})
                fault = f"{self.method_name} {wrong}"
        return FilterResult(0.0, np.zeros_like(qdot), {
            "method": self.method_name, "binding_pair": None, "fault": fault,
            "min_distance": None})

    @property
    def method_name(self) -> str:
        """Name reported in ``diagnostics["method"]``."""
        return self.method

    @abstractmethod
    def compute_scale(self, state: SafetyState, qdot: np.ndarray, dt: float
                      ) -> tuple[float, dict]:
        """The scaler s in [0, 1] of ``qdot`` (k,) in rad/s for one control step of ``dt`` s,
        and diagnostics, for valid inputs (:meth:`scale` checks them and the answer).

        The diagnostics should carry ``binding_pair`` (robot point, human segment) of the pair
        that set the scaler, or None, and ``min_distance`` (m, the smallest clearance the
        filter evaluated, or None); further keys are kept in
        :attr:`FilterResult.diagnostics`.
        """


class PairSpeedFilter(SafetyFilter):
    """A filter that limits the speed of each pair's robot point to ``limit * V_safe``
    (AVM, M-1, M-2: they differ only in the per-pair limit in [0, 1]).

    Distances are those of ``geometry`` (:data:`~hri_safety_gym.safety.geometry.GEOMETRIES`,
    ``"surface"`` by default), so the per-pair limits compare the same numbers in every method.
    The limit is 1 for pairs whose clearance is >= ``restrict_below`` (m), so only the V_safe
    cap applies to them and :meth:`limit` is evaluated on the nearer pairs only; the result is
    the same as evaluating every pair. A pair with clearance below :attr:`stop_below` (m)
    stops the robot (M-1). With numba (``hri_safety_gym.jit.ENABLED``) the whole of
    :meth:`scale_pairs` runs as one compiled pass (``kernels.pair_speed_scale``, selected by
    :attr:`limit_kind`).
    """

    limit_kind: ClassVar[int] = kernels.LIMIT_NONE
    """Which :meth:`limit` the compiled pass computes (a ``kernels.LIMIT_*`` constant)."""
    stop_below: float = -np.inf
    """Clearance (m) below which the filter stops (s = 0, binding the nearest pair)."""

    def __init__(self, v_safe: float, points: str, restrict_below: float,
                 geometry: str = DEFAULT_GEOMETRY) -> None:
        self._v_safe = v_safe
        self.points = points
        self._restrict_below = restrict_below
        self.geometry = check_choice("geometry", geometry, GEOMETRIES)

    @property
    def _kernel_params(self) -> tuple[float, float, float, bool]:
        """(d_min m, d_max m, f_rec, use_human_velocity) passed to the compiled pass."""
        return 0.0, 1.0, 0.0, False

    def limit(self, pairs: Pairs, velocity: np.ndarray, speed: np.ndarray) -> np.ndarray:
        """(P,) fraction of V_safe each pair's robot point may move at, given the pairs' robot
        point velocities (P, 3) and speeds (P,) in m/s; here 1, the V_safe cap alone."""
        return np.ones(pairs.size)

    def compute_scale(self, state: SafetyState, qdot: np.ndarray, dt: float
                      ) -> tuple[float, dict]:
        """Alg. 1 lines 2-15 over the pairs of :attr:`points`, in :attr:`geometry`'s distances."""
        state = with_geometry(state, self.geometry)
        if jit.ENABLED:
            return self._scale_compiled(state, qdot)
        return self.scale_pairs(build_pairs(state, self.points), qdot)

    def _scale_compiled(self, state: SafetyState, qdot: np.ndarray) -> tuple[float, dict]:
        """:meth:`scale_pairs` of ``build_pairs(state, self.points)`` in one compiled pass."""
        m, n = state.n_robot_points, state.n_human_segments
        closest = state.has_closest_pair and n > 0
        grid = self.points == "all" or not closest
        n_grid = m * n if grid else 0
        d_min, d_max, f_rec, use_hv = self._kernel_params
        reference, radius = closest_reference(state) if closest else (ZERO3, 0.0)
        out = kernels.PairSpeedScale._make(kernels.pair_speed_scale(
            state.robot_points, state.robot_jacobians,
            state.closest_jacobian if closest else np.zeros((3, state.n_joints)), qdot,
            state.human_segments, state.human_velocities,
            np.zeros(m) if state.robot_radii is None else state.robot_radii, state.human_radii,
            state.closest_robot_point if closest else ZERO3, reference, radius, grid, closest,
            self.points == "closest" and not closest, self.limit_kind, self._restrict_below,
            d_min, d_max, f_rec, self._v_safe, use_hv).tolist())
        if out.pairs == 0:
            return 1.0, {"binding_pair": None, "min_distance": None}
        closest_seg = int(out.closest_segment)

        def label(i: float) -> tuple[str | int, str | int] | None:
            if i < 0:
                return None
            row, seg = divmod(int(i), n) if i < n_grid else (m, closest_seg)
            return pair_label(state, row, seg)
        if out.min_clearance < self.stop_below:
            return 0.0, {"binding_pair": label(out.nearest),
                         "min_distance": out.min_clearance}
        return out.scale, {"binding_pair": label(out.binding), "min_distance": out.min_clearance,
                           "binding_limit": out.binding_limit,
                           "binding_speed": out.binding_speed}

    def scale_pairs(self, pairs: Pairs, qdot: np.ndarray) -> tuple[float, dict]:
        """Scaler and diagnostics of Alg. 1 lines 2-15 for the given pairs."""
        if pairs.size == 0:
            return 1.0, {"binding_pair": None, "min_distance": None}
        nearest = int(np.argmin(pairs.clearance))
        if pairs.clearance[nearest] < self.stop_below:
            return 0.0, {"binding_pair": pairs.label(nearest),
                         "min_distance": float(pairs.clearance[nearest])}
        rows = pairs.jacobians @ qdot
        row_speed = np.sqrt(dot3(rows, rows))
        cap = np.minimum(self._v_safe / np.maximum(row_speed, 1e-300), 1.0)   # V_safe cap
        pair_cap = cap.take(pairs.robot_row)
        i = int(np.argmin(pair_cap))
        s, binding, limit, speed = float(pair_cap[i]), None, self._v_safe, row_speed[
            pairs.robot_row[i]]
        if s < 1.0:   # the pair of that point nearest to the human
            same = np.flatnonzero(pairs.robot_row == pairs.robot_row[i])
            binding = pairs.label(int(same[np.argmin(pairs.clearance[same])]))
        near = np.flatnonzero(pairs.clearance < self._restrict_below)
        if near.size:
            sub = pairs.subset(near)
            velocity = rows.take(sub.robot_row, axis=0)
            near_speed = row_speed.take(sub.robot_row)
            near_limit = self.limit(sub, velocity, near_speed) * self._v_safe
            per_pair = limited_scale(near_limit, near_speed)
            j = int(np.argmin(per_pair))
            if per_pair[j] < s:
                s, binding = float(per_pair[j]), sub.label(j)
                limit, speed = near_limit[j], near_speed[j]
        return s, {"binding_pair": binding, "min_distance": float(pairs.clearance[nearest]),
                   "binding_limit": float(limit), "binding_speed": float(speed)}
