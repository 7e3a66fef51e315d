"""Generalized Velocity Moderation (dissertation section 4.2, Algorithm 4) over any safety metric.

A :class:`SafetyMetric` scores a state and a joint velocity command (higher is safer) and carries a
default threshold zeta. :class:`GVMFilter` returns the largest scaler of Algorithm 4's scan
``s = 1, 1 - k, 1 - 2k, ...`` (while s > 0) whose command ``s * qdot`` scores at least zeta, or 0
when none does. A metric may give the scan's answer in one pass of its own
(:meth:`PairMetric.first_passing`: the Safety Index's compiled ``kernels.gvm_si``); otherwise the
candidates are evaluated in vectorised chunks with an early exit, which gives exactly the scan's
answer (the scan stops at the first passing candidate, so does the chunk loop).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import ClassVar, Protocol, runtime_checkable

import numpy as np

from hri_safety_gym.errors import ParameterError, check_choice, check_range
from hri_safety_gym.safety.filters import SafetyFilter, input_fault
from hri_safety_gym.safety.geometry import (
    DEFAULT_GEOMETRY,
    GEOMETRIES,
    PAIR_SELECTIONS,
    Pairs,
    build_pairs,
    with_geometry,
)
from hri_safety_gym.safety.state import SafetyState

Scan = tuple[int | None, float, tuple[str | int, str | int] | None, float | None]
"""GVM's answer for a :class:`PairMetric`: the index of the first passing candidate (None if
none passes), its minimum value (of the last candidate if none passes), the binding pair's
label (``geometry.pair_label``; None if the first candidate passes) and the smallest clearance
of the pairs (m; None without pairs)."""

_CHUNKS = (1,)
"""Candidates per evaluation round: s = 1 alone (the common answer far from the human), then
all the rest at once."""


@runtime_checkable
class SafetyMetric(Protocol):
    """A human safety metric f_HSM for GVM (section 4.2.3): higher is safer."""

    name: str
    default_threshold: float

    def evaluate(self, state: SafetyState, qdot: np.ndarray, dt: float) -> float:
        """Safety of commanding ``qdot`` (k,) rad/s for ``dt`` s: the minimum over pairs."""
        ...

    def evaluate_many(self, state: SafetyState, qdots: np.ndarray, dt: float) -> np.ndarray:
        """(S,) safety of each of the candidate commands ``qdots`` (S, k)."""
        ...


class PairMetric(ABC):
    """A metric that scores every robot-point x human-point pair and takes the minimum.

    Args:
        points: ``"all"`` (every robot point x human segment plus the closest pair) or
            ``"closest"`` (closest pair only), see :func:`~hri_safety_gym.safety.geometry.
            build_pairs`.
        geometry: the distance definition (``"surface"`` or ``"axis"``, see
            :func:`~hri_safety_gym.safety.geometry.with_geometry`).
    """

    name: ClassVar[str] = "pair metric"
    default_threshold: ClassVar[float] = 0.0

    def __init__(self, points: str = "all", geometry: str = DEFAULT_GEOMETRY) -> None:
        self.points = check_choice("pair selection", points, PAIR_SELECTIONS)
        self.geometry = check_choice("geometry", geometry, GEOMETRIES)

    @abstractmethod
    def pair_values(self, state: SafetyState, pairs: Pairs, velocity: np.ndarray, dt: float,
                    threshold: float | None = None) -> np.ndarray:
        """(S, P) value of each pair for the robot point velocities ``velocity`` (S, P, 3) m/s,
        commanded for a control step of ``dt`` s.

        With a ``threshold``, a pair whose value provably stays >= threshold may get any value
        >= threshold (a lower bound) instead of the exact one, so the minimum is exact wherever
        it is below the threshold.
        """

    def scaled(self, state: SafetyState, pairs: Pairs, velocity: np.ndarray, dt: float,
               threshold: float | None = None) -> Callable[[np.ndarray], np.ndarray]:
        """Evaluator ``scales (S,) -> (S, P)`` of the pair values of the commands ``s * qdot``
        (s in (0, 1]) whose robot point velocities at s = 1 are ``velocity`` (P, 3) m/s, for a
        control step of ``dt`` s; a metric may override it to share work between the candidates
        of a scan."""
        return lambda s: self.pair_values(state, pairs, s[:, None, None] * velocity, dt,
                                          threshold)

    def first_passing(self, state: SafetyState, qdot: np.ndarray, candidates: np.ndarray,
                      dt: float, threshold: float) -> Scan | None:
        """GVM's scan of the commands ``s * qdot`` (``qdot`` (k,) rad/s, ``s`` the
        ``candidates`` in scan order, for a control step of ``dt`` s) in one pass of the
        metric's own, or None when it has none (this one), so that :class:`GVMFilter` scans
        the values of :meth:`scaled`. ``state`` has the metric's geometry."""
        return None

    def evaluate(self, state: SafetyState, qdot: np.ndarray, dt: float) -> float:
        """Minimum over pairs for one command (k,) rad/s; -inf for invalid inputs, +inf
        without pairs."""
        return float(self.evaluate_many(state, np.asarray(qdot, dtype=float)[None], dt)[0])

    def evaluate_many(self, state: SafetyState, qdots: np.ndarray, dt: float,
                      threshold: float | None = None) -> np.ndarray:
        """(S,) minimum over pairs for each command of ``qdots`` (S, k) rad/s (see
        :meth:`pair_values` for ``threshold``)."""
        qdots = np.asarray(qdots, dtype=float)
        if qdots.ndim != 2:
            raise ParameterError(f"qdots must have shape (S, k), got {qdots.shape}")
        if any(input_fault(state, q, dt) for q in qdots):
            return np.full(len(qdots), -np.inf)
        state = with_geometry(state, self.geometry)
        pairs = build_pairs(state, self.points)
        if pairs.size == 0:
            return np.full(len(qdots), np.inf)
        values = self.pair_values(state, pairs, pairs.robot_velocities(qdots), dt, threshold)
        return values.min(axis=1)


class GVMFilter(SafetyFilter):
    """Algorithm 4: the largest s in {1, 1 - k, ...} (s > 0) with metric(s * qdot) >= zeta, else 0.

    Args:
        metric: any :class:`SafetyMetric`; a :class:`PairMetric` also reports the binding pair.
        threshold: zeta; None takes ``metric.default_threshold`` (-0.8 for the Safety Index).
        k: scan step in (0, 1] (0.05 in the dissertation).
    """

    method = "GVM"

    def __init__(self, metric: SafetyMetric, threshold: float | None = None,
                 k: float = 0.05) -> None:
        if not isinstance(metric, (SafetyMetric, PairMetric)):
            raise ParameterError("metric must implement evaluate(state, qdot, dt) and "
                                 "evaluate_many(state, qdots, dt) and carry default_threshold")
        self.metric = metric
        self.threshold = float(metric.default_threshold if threshold is None else threshold)
        if math.isnan(self.threshold):
            raise ParameterError("threshold must not be NaN")
        self.k = check_range("k", k, 0.0, 1.0, low_open=True)
        n = math.ceil(1.0 / self.k - 1e-9)
        self.candidates = 1.0 - self.k * np.arange(n)

    @property
    def method_name(self) -> str:
        """``GVM-<metric name>``, e.g. ``GVM-SI``."""
        return f"GVM-{self.metric.name}"

    def compute_scale(self, state: SafetyState, qdot: np.ndarray, dt: float
                      ) -> tuple[float, dict]:
        """Alg. 4: the first candidate scaler whose metric passes the threshold."""
        if isinstance(self.metric, PairMetric):
            state = with_geometry(state, self.metric.geometry)
            scan = self.metric.first_passing(state, qdot, self.candidates, dt, self.threshold)
            index, value, binding, min_distance = (self._scan_pairs(state, qdot, dt)
                                                   if scan is None else scan)
        else:
            def values(s: np.ndarray) -> np.ndarray:
                return np.asarray(self.metric.evaluate_many(state, s[:, None] * qdot, dt),
                                  dtype=float)[:, None]
            index, value, _ = self._scan(values)
            binding, min_distance = None, None
        s = 0.0 if index is None else float(self.candidates[index])
        return s, {"binding_pair": binding, "min_distance": min_distance, "value": value,
                   "threshold": self.threshold}

    def _scan_pairs(self, state: SafetyState, qdot: np.ndarray, dt: float) -> Scan:
        """:meth:`_scan` of a :class:`PairMetric`'s :meth:`~PairMetric.scaled` values, with the
        binding pair (the minimum of the candidate rejected before the answer) and the
        smallest clearance (m); s = 1 without pairs."""
        pairs = build_pairs(state, self.metric.points)
        if pairs.size == 0:
            return 0, math.inf, None, None
        values = self.metric.scaled(state, pairs, pairs.robot_velocities(qdot), dt,
                                    self.threshold)
        index, value, rejected = self._scan(values)
        binding = None if rejected is None else pairs.label(int(np.argmin(rejected)))
        return index, value, binding, float(pairs.clearance.min())

    def _scan(self, values: Callable[[np.ndarray], np.ndarray]
              ) -> tuple[int | None, float, np.ndarray | None]:
        """First candidate index whose minimum value >= zeta (None if none), its value, and the
        per-pair values of the candidate rejected just before it (None if s = 1 passed)."""
        start, rejected, chunks = 0, None, list(_CHUNKS)
        n = len(self.candidates)
        while start < n:
            stop = n if not chunks else min(n, start + chunks.pop(0))
            v = values(self.candidates[start:stop])
            lowest = v.min(axis=1)
            passing = np.flatnonzero(lowest >= self.threshold)
            if passing.size:
                i = int(passing[0])
                if i > 0:
                    rejected = v[i - 1]
                return start + i, float(lowest[i]), rejected
            rejected = v[-1]
            start = stop
        return None, float(lowest[-1]), rejected
