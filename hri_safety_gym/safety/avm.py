"""Asymmetric Velocity Moderation (dissertation section 3.1): f, f_aux and the AVM scaler.

``f(d, theta)`` (eq. 3.1-3.3) is the fraction of V_safe a robot point may move at when its surface
clearance to a human point is ``d`` (m) and ``theta`` is the angle between the displacement robot
-> human and the point's velocity: theta = 0 moves straight toward the human, theta = pi straight
away. ``AVMFilter`` is Algorithm 1 over the pairs of :func:`~hri_safety_gym.safety.geometry.
build_pairs`: M-4 (every robot point x every human segment, plus the closest pair) or M-3 (the
closest pair only), optionally with the human velocity (eq. 3.4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hri_safety_gym.errors import ParameterError, check_choice, check_range
from hri_safety_gym.safety import kernels
from hri_safety_gym.safety.filters import PairSpeedFilter
from hri_safety_gym.safety.geometry import DEFAULT_GEOMETRY, PAIR_SELECTIONS, Pairs, dot3
from hri_safety_gym.safety.gvm import PairMetric
from hri_safety_gym.safety.state import SafetyState


@dataclass(frozen=True)
class AVMParams:
    """Thresholds of AVM (and of M-1, M-2), defaults from the dissertation (section 3.3.3).

    Attributes:
        d_min: D_min, below it a point may only move away, at most F_rec * V_safe (m).
        d_max: D_max, beyond it a point may move at V_safe (m).
        v_safe: V_safe, the speed cap of every point (m/s); 0.25 m/s is ISO 10218-1's
            collaborative reduced speed.
        f_rec: F_rec, recovery factor in [0, 1] (eq. 3.3).
    """

    d_min: float = 0.10
    d_max: float = 0.30
    v_safe: float = 0.25
    f_rec: float = 0.2

    def __post_init__(self) -> None:
        check_range("d_min", self.d_min, 0.0, np.inf)
        check_range("d_max", self.d_max, self.d_min, np.inf, low_open=True, high_open=True)
        check_range("v_safe", self.v_safe, 0.0, np.inf, low_open=True, high_open=True)
        check_range("f_rec", self.f_rec, 0.0, 1.0)


def restriction_from_cos(d: np.ndarray | float, cos_theta: np.ndarray | float,
                         d_min: float = 0.10, d_max: float = 0.30,
                         f_rec: float = 0.2) -> np.ndarray:
    """``f`` of eq. 3.1 from ``cos(theta)`` instead of ``theta`` (broadcast over arrays).

    Clamping the normalised distance to [0, 1] gives the three ranges of eq. 3.1: below D_min
    f = f_aux(D_min, theta), beyond D_max r = 1 and r' = 0 so f = 1.
    """
    x = np.minimum(np.maximum((np.asarray(d, dtype=float) - d_min) / (d_max - d_min), 0.0), 1.0)
    half = 0.5 * f_rec
    r = (1.0 - half) * x + half                      # eq. 3.3a
    r_prime = half * (1.0 - x)                       # eq. 3.3b
    c = r_prime * -np.asarray(cos_theta, dtype=float)  # r' cos(pi - theta)
    # eq. 3.2, with r^2 - r'^2 as (r - r')(r + r'): exactly 0 at D_min, so f(D_min, 0) = 0
    f = c + np.sqrt(np.maximum(c * c + (r - r_prime) * (r + r_prime), 0.0))
    return np.maximum(f, 0.0)   # >= 0 also after rounding (f_aux(D_min, 0) = 0 exactly)


def restriction(d: np.ndarray | float, theta: np.ndarray | float, d_min: float = 0.10,
                d_max: float = 0.30, f_rec: float = 0.2) -> np.ndarray:
    """AVM restriction ``f(d, theta)`` in [0, 1] (eq. 3.1-3.3), vectorised over arrays.

    Args:
        d: surface clearance (m).
        theta: angle (rad) between the displacement robot -> human and the robot velocity.
        d_min, d_max: D_min and D_max (m).
        f_rec: recovery factor F_rec.

    f(D_min, 0) = 0, f(D_min, pi) = F_rec and f = 1 for d >= D_max.
    """
    return restriction_from_cos(d, np.cos(theta), d_min, d_max, f_rec)


def approach_cosine(pairs: Pairs, velocity: np.ndarray, use_human_velocity: bool) -> np.ndarray:
    """cos(theta) of Alg. 1 line 9, or of eq. 3.4 with the human velocity.

    Eq. 3.4 prints ``V_h - V_j``; with V_h = 0 that would invert line 9 (a robot moving toward a
    still human would count as moving away), so the robot velocity relative to the human,
    ``V_j - V_h``, is used: it reduces to line 9 for a still human. An undefined angle (zero
    distance or zero relative velocity) counts as theta = pi/2, which gives f = 0 at d <= D_min.

    Args:
        pairs: the pairs.
        velocity: (..., P, 3) robot point velocities (m/s).
        use_human_velocity: use eq. 3.4 instead of line 9.
    """
    rel = velocity - pairs.human_velocity if use_human_velocity else velocity
    norm = np.sqrt(dot3(rel, rel))
    return dot3(rel, pairs.unit) / np.where(norm > 0.0, norm, 1.0)


class AVMFilter(PairSpeedFilter):
    """Asymmetric Velocity Moderation, Algorithm 1 (M-4 with ``points="all"``, M-3 with
    ``points="closest"``; eq. 3.4 variant with ``use_human_velocity=True``).

    For each pair the robot point's speed |V_j| = |J_j qdot| is limited to f(d, theta) V_safe,
    s_jh = min(f V_safe / |V_j|, 1) (s_jh = 1 when |V_j| = 0) and s = min s_jh. With the human
    velocity, theta is taken at the commanded (unscaled) velocity, as Alg. 1 takes it.
    """

    limit_kind = kernels.LIMIT_AVM

    def __init__(self, params: AVMParams | None = None, points: str = "all",
                 use_human_velocity: bool = False, geometry: str = DEFAULT_GEOMETRY) -> None:
        self.params = AVMParams() if params is None else params
        if not isinstance(self.params, AVMParams):
            raise ParameterError(f"params must be AVMParams, got {type(self.params).__name__}")
        super().__init__(self.params.v_safe, check_choice("AVM points", points, PAIR_SELECTIONS),
                         restrict_below=self.params.d_max, geometry=geometry)
        self.use_human_velocity = bool(use_human_velocity)

    @property
    def _kernel_params(self) -> tuple[float, float, float, bool]:
        p = self.params
        return p.d_min, p.d_max, p.f_rec, self.use_human_velocity

    @property
    def method_name(self) -> str:
        """``M-4`` or ``M-3``, with ``-hv`` for the eq. 3.4 variant."""
        name = "M-4" if self.points == "all" else "M-3"
        return name + "-hv" if self.use_human_velocity else name

    def limit(self, pairs: Pairs, velocity: np.ndarray, speed: np.ndarray) -> np.ndarray:
        """f(d_jh, theta_jh) per pair (eq. 3.1)."""
        p = self.params
        cos = approach_cosine(pairs, velocity, self.use_human_velocity)
        return restriction_from_cos(pairs.clearance, cos, p.d_min, p.d_max, p.f_rec)


class AVMMetric(PairMetric):
    """AVM as a GVM metric: min over pairs of ``f(d, theta) V_safe - |V_j|`` (m/s), threshold 0.

    GVM with this metric keeps every point under its AVM limit, so its scaler is AVM's rounded
    down to the scan grid (theta does not depend on s > 0 unless the human velocity is used,
    eq. 3.4, where theta is taken at each candidate's velocity).
    """

    name = "AVM"
    default_threshold = 0.0

    def __init__(self, params: AVMParams | None = None, points: str = "all",
                 use_human_velocity: bool = False, geometry: str = DEFAULT_GEOMETRY) -> None:
        super().__init__(points, geometry)
        self.params = AVMParams() if params is None else params
        if not isinstance(self.params, AVMParams):
            raise ParameterError(f"params must be AVMParams, got {type(self.params).__name__}")
        self.use_human_velocity = bool(use_human_velocity)

    def pair_values(self, state: SafetyState, pairs: Pairs, velocity: np.ndarray, dt: float,
                    threshold: float | None = None) -> np.ndarray:
        """(S, P) speed margin ``f V_safe - |V_j|`` (m/s) for velocities (S, P, 3) m/s (any
        ``dt``)."""
        p = self.params
        cos = approach_cosine(pairs, velocity, self.use_human_velocity)
        limit = restriction_from_cos(pairs.clearance, cos, p.d_min, p.d_max, p.f_rec)
        return limit * p.v_safe - np.sqrt(dot3(velocity, velocity))
