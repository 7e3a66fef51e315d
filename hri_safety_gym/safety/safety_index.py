"""Safety Index (dissertation section 4.1): danger score DS, worst human action WHA, SI.

Conventions (all vectorised over leading axes; positions in m, velocities in m/s):

- ``d = x_h - x_r`` and ``v_rel = v_h - v_r`` (eq. 4.7). The distance DS attenuates with is the
  surface clearance ``|d| - radius`` (``radius`` = sum of the capsule radii, 0 for points); a
  clearance <= 0 is a collision, case (i), and scores ``ds_max`` (eq. 4.1).
- Case (ii), approaching (pi/2 < phi <= pi, i.e. ``d . v_rel < 0``), and case (iii), separating
  (``d . v_rel >= 0``, eq. 4.8-4.9), have their own Gaussian (eq. 4.10) and sigmoid (eq. 4.5)
  parameters; case (iii) is scaled by ``1 - rho`` (eq. 4.1).
- Impulse of a perfectly inelastic collision ``|J| = m |v_rel|`` (eq. 4.4).
- WHA (Alg. 3, eq. 4.13): at each time sample t_i = i * horizon / n_samples (i = 1..n) the
  acceleration of norm <= A_h that minimises F = |x_h(t_i) - x_r(t_i)|^2 / 2 is closed form: full
  A_h toward the robot's future position, or exactly onto it when it is within reach
  (``|e| <= A_h t_i^2 / 2``, e = the unaccelerated displacement). The sample of minimum F (the first
  one on ties) is the worst human action.
- SI (Alg. 2) = -DS of the human state the WHA produces and the robot's state, both at the time of
  the chosen sample. Alg. 2 writes the horizon Delta t there; eq. 4.11 maximises DS over t, and at
  the horizon a human who reached the robot earlier would already have passed it, so the sample's
  own time is used.
- Contact margin (the release rule): a pair whose clearance *now* is <= ``contact_margin``
  (5 mm) is case (i) and scores ``ds_max`` whatever the velocities, so GVM holds the robot
  still (s = 0) while any pair is that close, and releases it only once every pair is farther.
  The text: case (i) is "A collision will occur in the worst case" and "reflects situations
  where the distance between human and robot is zero before the time horizon, which constitutes
  a very dangerous situation for the human"; Alg. 3 samples "each t_i in [t, t + Delta t]", the
  present t included; and (section 1.1) "If a collision occurs, that collision should occur
  while the robot is completely stopped." With a margin of 0 (a clearance <= 0 now, the
  contact itself) a contact the human makes and breaks leaves a clearance of a few mm in the
  step after it separates; there the point pair extrapolates the receding hand (the WHA slows
  it by only A_h t_1, 0.03 m/s, by the first sample), so SI passes a slow approach (s 0.05-0.4)
  while the arm the human pushed springs back toward the hand, and the robot closed the
  contact again within one step (held-out falsification, docs/safety.md). The margin is this
  project's choice, as the text leaves "zero" to the measurement: 5 mm is one 20 ms control
  step at 0.25 m/s (V_safe, ISO 10218's reduced speed), the clearance a contact separating at
  that relative speed leaves at the next step. The future samples keep eq. 4.1's zero, so
  wherever every pair is farther than the margin SI is the fitted one.

A_h is not given in the dissertation; the defaults (:class:`SIParams`) are the fair comparison's
fit, A_h included (``hri_safety_gym/data/si_params_fair.json``); ``SIParams.figure_4_3()`` is the
Fig. 4.3/4.4 calibration with A_h = 2 m/s^2.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from hri_safety_gym import jit
from hri_safety_gym.errors import ParameterError, check_choice, check_range
from hri_safety_gym.safety import kernels
from hri_safety_gym.safety.geometry import (
    DEFAULT_GEOMETRY,
    REFERENCE_DEPTH,
    ZERO3,
    Pairs,
    closest_reference,
    dot3,
    pair_label,
)
from hri_safety_gym.safety.gvm import PairMetric, Scan
from hri_safety_gym.safety.state import SafetyState


@dataclass(frozen=True)
class DSCase:
    """Sigmoid (eq. 4.5) and Gaussian (eq. 4.10) parameters of one DS case.

    Attributes:
        beta: sigmoid slope beta (1/(N s), it multiplies the impulse-like argument).
        height: Gaussian peak A (dimensionless).
        center: Gaussian centre B (m).
        width: Gaussian width C (m).
    """

    beta: float
    height: float = 1.0
    center: float = 0.0
    width: float = 0.3

    def __post_init__(self) -> None:
        check_range("beta", self.beta, 0.0, math.inf, low_open=True, high_open=True)
        check_range("height", self.height, 0.0, math.inf, low_open=True, high_open=True)
        check_range("center", self.center, -math.inf, math.inf, low_open=True, high_open=True)
        check_range("width", self.width, 0.0, math.inf, low_open=True, high_open=True)

    def attenuation(self, distance: np.ndarray) -> np.ndarray:
        """f_G(distance) of eq. 4.10 (distance in m)."""
        return self.height * np.exp(-((distance - self.center) ** 2) / (2.0 * self.width ** 2))

    def peak_beyond(self, distance: np.ndarray) -> np.ndarray:
        """Upper bound of f_G over [distance, inf)."""
        return np.where(distance <= self.center, self.height, self.attenuation(distance))


# Calibrated by hri_safety_gym.safety.calibration.calibrate() (B = 0, A = 1, m = 1 kg, rho = 0.2):
# case (ii) DS(0.6 m) = 0.1 and DS(0.25 m) = 0.5, case (iii) DS(0.25 m) = 0.1 and DS(0.1 m) = 0.5,
# both at |v_rel| = 0.25 m/s (Fig. 4.3, 4.4). tests/safety/test_calibration.py re-runs the fit.
FIGURE_CASE_II = DSCase(beta=6.280904575661253, height=1.0, center=0.0,
                        width=0.29579199476258655)
FIGURE_CASE_III = DSCase(beta=7.593719510118073, height=1.0, center=0.0,
                         width=0.12425749178429019)

FIT_FILE = Path(__file__).resolve().parent.parent / "data" / "si_params_fair.json"
"""The fair comparison's fit (section 4.3.1), GVM-SI's default parameters: written by
``hri-safety-gym calibrate-fair --out hri_safety_gym/data/si_params_fair.json`` (the file
records the command, the profile errors and every candidate evaluated)."""


def _fitted_values() -> dict:
    data = json.loads(FIT_FILE.read_text())
    values = dict(data["si_params"])
    return {"max_human_accel": float(values["max_human_accel"]),
            "case_ii": DSCase(**values["case_ii"]), "case_iii": DSCase(**values["case_iii"])}


_FITTED = _fitted_values()
CASE_II = _FITTED["case_ii"]
"""Case (ii) of the fair fit (beta and width fitted; A = 1, B = 0)."""
CASE_III = _FITTED["case_iii"]
"""Case (iii): the Fig. 4.4 calibration (not identified by the fit's motion)."""
FITTED_MAX_HUMAN_ACCEL = _FITTED["max_human_accel"]
"""A_h of the fair fit (m/s^2), within ``evaluation.fair.HUMAN_ACCEL_RANGE``."""


CONTACT_MARGIN = 0.005
"""Default ``SIParams.contact_margin`` (m): one 20 ms control step at 0.25 m/s (V_safe), see the
module docstring."""


SAMPLE_SELECTIONS = ("min_distance", "max_danger")
"""Values of ``SIParams.sample_selection``, in the order of ``kernels.SELECT_MIN_F`` and
``kernels.SELECT_MAX_DS``."""


@dataclass(frozen=True)
class SIParams:
    """Parameters of the Safety Index (defaults from the dissertation unless noted).

    The defaults are the fair comparison's fit (section 4.3.1; "the parameters of the fair
    comparison are used", 4.3.4): case (ii)'s beta and width and A_h, fitted by
    ``calibrate-fair`` and shipped in :data:`FIT_FILE`; case (iii) keeps the Fig. 4.4
    calibration. :meth:`figure_4_3` is the Fig. 4.3/4.4 calibration with A_h = 2 m/s^2.

    Attributes:
        horizon: prediction horizon Delta t (s), 0.4 s.
        n_samples: number of time samples t_i of Alg. 3 in (0, horizon].
        max_human_accel: A_h, the norm of the largest humanly feasible acceleration (m/s^2);
            not given in the dissertation: fitted by the fair comparison (:data:`FIT_FILE`).
        reliability: rho, reliability of the human estimation in [0, 1], 0.2.
        ds_max: danger score of a collision, case (i), 2.
        mass: m of eq. 4.4 (kg); the figures give DS over speed, so the default 1 kg makes |J|
            numerically the relative speed; the calibrated betas assume it.
        case_ii: approaching case parameters (fitted; the Fig. 4.3 calibration in
            :meth:`figure_4_3`).
        case_iii: separating case parameters (narrow bell, fast sigmoid), calibrated with the
            default ``reliability``; re-run :func:`~hri_safety_gym.safety.calibration.
            calibrate` after changing ``reliability`` or ``mass``.
        sample_selection: which time sample of Alg. 3 gives the worst human action.
            ``"min_distance"`` (default, the dissertation's rule): the sample whose closed-form
            action minimises F = |x_h(t_i) - x_r(t_i)|^2 / 2 (eq. 4.13), first on ties.
            ``"max_danger"``: the sample whose closed-form action has the largest DS (first on
            ties), i.e. eq. 4.11's maximisation over t restricted to the samples; DS is never
            smaller than with ``"min_distance"`` (an option of this project, see
            docs/safety.md for the error figures of both).
        contact_margin: clearance (m) at or below which a pair is case (i) now, whatever the
            velocities (the release rule of the module docstring); 5 mm, this project's
            choice (not fitted: the fit's approach never comes that close); 0 is a contact
            only.
    """

    horizon: float = 0.4
    n_samples: int = 10
    max_human_accel: float = FITTED_MAX_HUMAN_ACCEL
    reliability: float = 0.2
    ds_max: float = 2.0
    mass: float = 1.0
    case_ii: DSCase = field(default=CASE_II)
    case_iii: DSCase = field(default=CASE_III)
    sample_selection: str = "min_distance"
    contact_margin: float = CONTACT_MARGIN

    def __post_init__(self) -> None:
        check_range("horizon", self.horizon, 0.0, math.inf, low_open=True, high_open=True)
        if not isinstance(self.n_samples, int) or isinstance(self.n_samples, bool) \
                or self.n_samples < 1:
            raise ParameterError(f"n_samples must be an int in [1, inf), got {self.n_samples!r}")
        check_range("max_human_accel", self.max_human_accel, 0.0, math.inf, high_open=True)
        check_range("reliability", self.reliability, 0.0, 1.0)
        check_range("ds_max", self.ds_max, 1.0, math.inf, high_open=True)
        check_range("mass", self.mass, 0.0, math.inf, low_open=True, high_open=True)
        for name in ("case_ii", "case_iii"):
            if not isinstance(getattr(self, name), DSCase):
                raise ParameterError(f"{name} must be a DSCase")
        check_choice("sample_selection", self.sample_selection, SAMPLE_SELECTIONS)
        check_range("contact_margin", self.contact_margin, 0.0, math.inf, high_open=True)

    @classmethod
    def figure_4_3(cls, **overrides: object) -> SIParams:
        """The Fig. 4.3/4.4 preset: both DS cases calibrated to the figures' points
        (:mod:`~hri_safety_gym.safety.calibration`) and A_h = 2 m/s^2 (this project's first
        choice; the text gives none). It stops the robot within about 0.5 m of a motionless
        human (docs/safety.md), so it is not GVM-SI's default."""
        return cls(**{"max_human_accel": 2.0, "case_ii": FIGURE_CASE_II,
                      "case_iii": FIGURE_CASE_III, **overrides})

    @classmethod
    def from_dict(cls, values: dict) -> SIParams:
        """SIParams from :func:`dataclasses.asdict`'s form (the cases as dicts)."""
        fields = dict(values)
        cases = {k: DSCase(**fields.pop(k)) for k in ("case_ii", "case_iii") if k in fields}
        return cls(**fields, **cases)

    @cached_property
    def case_vectors(self) -> np.ndarray:
        """(2, 4) beta, height, center (m), width (m) of case (ii) (row 0) and case (iii)."""
        return np.array([[c.beta, c.height, c.center, c.width]
                         for c in (self.case_ii, self.case_iii)])

    @cached_property
    def scan_arguments(self) -> tuple:
        """The parameters as ``kernels.gvm_si`` takes them last: horizon (s), A_h (m/s^2), mass
        (kg), rho, ds_max, :attr:`case_vectors` (two rows), :attr:`times`, :attr:`reach`,
        :attr:`case_table`, :attr:`selection_code` and the contact margin (m)."""
        return (self.horizon, self.max_human_accel, self.mass, self.reliability, self.ds_max,
                *self.case_vectors, self.times, self.reach, self.case_table, self.selection_code,
                self.contact_margin)

    @property
    def selection_code(self) -> int:
        """``sample_selection`` as the ``kernels.SELECT_*`` constant."""
        return SAMPLE_SELECTIONS.index(self.sample_selection)

    @cached_property
    def times(self) -> np.ndarray:
        """(n_samples,) time samples t_i = i * horizon / n_samples, i = 1..n (s)."""
        return self.horizon * np.arange(1, self.n_samples + 1) / self.n_samples

    @cached_property
    def case_table(self) -> np.ndarray:
        """(3, 2) per case (column 0: case (iii), 1: case (ii)) of eq. 4.1: beta m A g / 2
        (g = 1 - rho for case (iii)), B (m) and -1 / (2 C^2) (1/m^2)."""
        cases = (self.case_iii, self.case_ii)
        gains = (1.0 - self.reliability, 1.0)
        return np.array([[0.5 * g * c.beta * self.mass * c.height for c, g in zip(cases, gains,
                                                                                strict=True)],
                         [c.center for c in cases],
                         [-0.5 / c.width ** 2 for c in cases]])

    @cached_property
    def reach(self) -> np.ndarray:
        """(n_samples,) distance A_h t_i^2 / 2 the worst human covers by each sample (m)."""
        return 0.5 * self.max_human_accel * self.times ** 2


def _danger(clearance: np.ndarray, speed: np.ndarray, approaching: np.ndarray,
            params: SIParams) -> np.ndarray:
    """DS (eq. 4.1) from the clearance (m), |v_rel| (m/s) and the case (ii) flag; f_S of eq. 4.5
    is tanh(beta x / 2)."""
    gain, center, spread = params.case_table[:, approaching.astype(np.intp)]
    x = gain * speed * np.exp(spread * (clearance - center) ** 2)
    return np.where(clearance <= 0.0, params.ds_max, np.tanh(x))


def danger_score(x_h: np.ndarray, v_h: np.ndarray, x_r: np.ndarray, v_r: np.ndarray,
                 params: SIParams | None = None, radius: np.ndarray | float = 0.0) -> np.ndarray:
    """Danger score DS (eq. 4.1-4.10) of a (hypothetical) collision between these states.

    Args:
        x_h, v_h: human point position (m) and velocity (m/s), (..., 3).
        x_r, v_r: robot point position (m) and velocity (m/s), (..., 3).
        params: SI parameters.
        radius: radii subtracted from |d| (m), broadcast over the leading axes.

    Returns:
        (...) DS in [0, 1], or ``ds_max`` when the clearance is <= 0.
    """
    params = SIParams() if params is None else params
    d = np.asarray(x_h, dtype=float) - np.asarray(x_r, dtype=float)
    v_rel = np.asarray(v_h, dtype=float) - np.asarray(v_r, dtype=float)
    clearance = np.sqrt(dot3(d, d)) - radius
    return _danger(clearance, np.sqrt(dot3(v_rel, v_rel)), dot3(d, v_rel) < 0.0, params)


def _si_at(dd: np.ndarray, dw: np.ndarray, ww: np.ndarray, t: np.ndarray, gap: np.ndarray,
           reach: np.ndarray, radius: np.ndarray | float, params: SIParams) -> np.ndarray:
    """SI (Alg. 2) of the closed-form worst human action at time t (s), from the scalars of
    :func:`_wha_sample`, the remaining distance ``gap`` (m) and the ``reach`` A_h t^2 / 2 (m).

    The human displacement keeps the direction of e and shrinks by the reach, and
    v_rel' = w - A_h t e/|e|, so only dot products of d0 and w are needed.
    """
    at = params.max_human_accel * t
    toward = (dw + t * ww) / np.maximum(gap + reach, 1e-300)      # w . e/|e|
    speed2 = ww - 2.0 * at * toward + at * at                     # |v_rel'|^2
    # clearance gap - radius <= 0 is case (i); d' . v_rel' < 0 is case (ii)
    return -_danger(gap - radius, np.sqrt(np.maximum(speed2, 0.0)), toward < at, params)


def _wha_sample(dd: np.ndarray, dw: np.ndarray, ww: np.ndarray, radius: np.ndarray | float,
                params: SIParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Time sample of the WHA (Alg. 3) from the scalars ``dd = |d0|^2``, ``dw = d0 . w``,
    ``ww = |w|^2`` (d0 = x_h0 - x_r0, w = v_h0 - v_r): its time t (s), the remaining point
    distance ``max(|e(t)| - A_h t^2 / 2, 0)`` (m, e = d0 + w t, 0 when the human can reach the
    robot's point) and the reach ``A_h t^2 / 2`` (m). The sample is chosen by
    ``params.sample_selection``."""
    t, reach = params.times, params.reach
    dd, dw, ww = dd[..., None], dw[..., None], ww[..., None]
    e = np.sqrt(np.maximum(dd + t * (2.0 * dw + t * ww), 0.0))
    gap = np.maximum(e - reach, 0.0)            # sqrt(2 F) at each sample
    if params.sample_selection == "min_distance":
        index = gap.argmin(axis=-1)
    else:
        index = _si_at(dd, dw, ww, t, gap, reach, np.asarray(radius)[..., None],
                       params).argmin(axis=-1)
    return t[index], np.take_along_axis(gap, index[..., None], axis=-1)[..., 0], reach[index]


def _si_from_scalars(dd: np.ndarray, dw: np.ndarray, ww: np.ndarray, radius: np.ndarray | float,
                     params: SIParams) -> np.ndarray:
    """SI (Alg. 2 with the closed-form Alg. 3) from the scalars of :func:`_wha_sample`; a pair
    within the contact margin now (clearance <= ``contact_margin`` at t, the first instant of
    Alg. 3's [t, t + Delta t]) is case (i)."""
    t, gap, reach = _wha_sample(dd, dw, ww, radius, params)
    si = _si_at(dd, dw, ww, t, gap, reach, radius, params)
    return np.where(np.sqrt(dd) - radius <= params.contact_margin, -params.ds_max, si)


def _relative(x_h0: np.ndarray, v_h0: np.ndarray, x_r0: np.ndarray,
              v_r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    d0 = np.asarray(x_h0, dtype=float) - np.asarray(x_r0, dtype=float)
    return d0, np.asarray(v_h0, dtype=float) - np.asarray(v_r, dtype=float)


def _dots(d0: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return dot3(d0, d0), dot3(d0, w), dot3(w, w)


def worst_human_action(x_h0: np.ndarray, v_h0: np.ndarray, x_r0: np.ndarray, v_r: np.ndarray,
                       params: SIParams | None = None, radius: np.ndarray | float = 0.0
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Worst human action (Alg. 3 with the closed-form solution of eq. 4.13 per sample).

    Args:
        x_h0, v_h0: current human point position (m) and velocity (m/s), (..., 3).
        x_r0: current robot point position (m), (..., 3).
        v_r: commanded robot point velocity (m/s), (..., 3).
        params: SI parameters.
        radius: radii subtracted from the distance (m) as in :func:`danger_score`; only the
            ``"max_danger"`` sample selection depends on it.

    Returns:
        ``(a_h, t)``: the acceleration (..., 3) in m/s^2 with |a_h| <= A_h and the time (...) in s
        of the sample it was chosen at.
    """
    params = SIParams() if params is None else params
    d0, w = _relative(x_h0, v_h0, x_r0, v_r)
    t, gap, reach = _wha_sample(*_dots(d0, w), radius, params)
    e = d0 + w * t[..., None]
    onto = -2.0 * e / (t * t)[..., None]
    full = -params.max_human_accel * e / np.maximum(gap + reach, 1e-300)[..., None]
    return np.where((gap <= 0.0)[..., None], onto, full), t


def safety_index(x_h0: np.ndarray, v_h0: np.ndarray, x_r0: np.ndarray, v_r: np.ndarray,
                 params: SIParams | None = None, radius: np.ndarray | float = 0.0) -> np.ndarray:
    """Safety Index SI = -DS at the worst human action (Alg. 2), higher is safer.

    Args as :func:`worst_human_action`, plus ``radius`` (m) as in :func:`danger_score`.

    Returns:
        (...) SI in [-ds_max, 0].
    """
    params = SIParams() if params is None else params
    return _si_from_scalars(*_dots(*_relative(x_h0, v_h0, x_r0, v_r)), radius, params)


class SafetyIndex(PairMetric):
    """The Safety Index as a GVM metric: the minimum SI over the robot-point x human-point pairs
    (human point: the closest point of the capsule axis, moving with the segment; radius: the
    capsule's plus the robot point's). Default threshold zeta = -0.8 (section 4.3.4).

    With a threshold, pairs that cannot reach DS > -zeta within the horizon (the clearance now
    is above the contact margin, a lower bound of the clearance stays > 0 and an upper bound of
    DS stays below -zeta for every candidate speed, every human action and every sample) are
    not evaluated; they get the bound -DS_ub.
    """

    name = "SI"
    default_threshold = -0.8

    def __init__(self, params: SIParams | None = None, points: str = "all",
                 geometry: str = DEFAULT_GEOMETRY) -> None:
        super().__init__(points, geometry)
        self.params = SIParams() if params is None else params
        if not isinstance(self.params, SIParams):
            raise ParameterError(f"params must be SIParams, got {type(self.params).__name__}")

    def danger_bound(self, pairs: Pairs, robot_speed: np.ndarray) -> np.ndarray:
        """(P,) upper bound of DS over the horizon for robot point speeds up to ``robot_speed``
        (P,) m/s, or ds_max where a collision cannot be ruled out or the pair is within the
        contact margin."""
        p = self.params
        closing = pairs.human_speed_bound + robot_speed
        lowest = pairs.clearance - closing * p.horizon - 0.5 * p.max_human_accel * p.horizon ** 2
        fastest = (closing + p.max_human_accel * p.horizon) * p.mass
        x = np.maximum(p.case_ii.beta * p.case_ii.peak_beyond(lowest),
                       (1.0 - p.reliability) * p.case_iii.beta * p.case_iii.peak_beyond(lowest))
        beyond = (lowest > 0.0) & (pairs.clearance > p.contact_margin)
        return np.where(beyond, np.tanh(0.5 * x * fastest), p.ds_max)

    def pair_values(self, state: SafetyState, pairs: Pairs, velocity: np.ndarray, dt: float,
                    threshold: float | None = None) -> np.ndarray:
        """(S, P) SI of each pair for robot point velocities (S, P, 3) in m/s (over the SI's own
        horizon, whatever ``dt``)."""
        speed2 = dot3(velocity, velocity)
        bound, keep, sub = self._prune(pairs, np.sqrt(speed2.max(axis=0)), threshold)
        values = np.broadcast_to(bound, speed2.shape).copy()
        if keep.size:
            v = velocity[:, keep]
            values[:, keep] = self._si(self._pair_dots(sub), sub.radius, np.ones(len(v)),
                                       dot3(v, sub.displacement), dot3(v, sub.human_velocity),
                                       speed2[:, keep])
        return values

    def scaled(self, state: SafetyState, pairs: Pairs, velocity: np.ndarray, dt: float,
               threshold: float | None = None) -> Callable[[np.ndarray], np.ndarray]:
        """Scan evaluator: the pruning and the dot products are computed once; a candidate s
        scales them (d0.V by s, |V|^2 by s^2)."""
        if jit.ENABLED:
            bound, keep, terms = self._compiled_terms(state, pairs, velocity, threshold)
            dv, hv, vv, pair_dots, radius = *terms[:3, None], terms[3:], pairs.radius[keep]
        else:
            vv = dot3(velocity, velocity)
            bound, keep, sub = self._prune(pairs, np.sqrt(vv), threshold)
            v = velocity[keep]
            dv, hv, vv = (dot3(v, sub.displacement)[None], dot3(v, sub.human_velocity)[None],
                          vv[keep][None])
            pair_dots, radius = self._pair_dots(sub), sub.radius

        def evaluate(s: np.ndarray) -> np.ndarray:
            values = np.broadcast_to(bound, (len(s), pairs.size)).copy()
            if keep.size:
                values[:, keep] = self._si(pair_dots, radius, s, dv, hv, vv)
            return values
        return evaluate

    def first_passing(self, state: SafetyState, qdot: np.ndarray, candidates: np.ndarray,
                      dt: float, threshold: float) -> Scan | None:
        """GVM's scan in one compiled pass (``kernels.gvm_si``: the pairs, the pruning, the
        dot products and the candidates in order, each dropped at its first pair below the
        threshold); the same values as :meth:`scaled`'s, so the same answer as
        ``GVMFilter._scan`` on them. None without numba."""
        if not jit.ENABLED:
            return None
        n = state.n_human_segments
        closest = state.has_closest_pair and n > 0
        if closest:
            robot, normal = state.closest_robot_point, state.closest_normal
            distance = state.closest_distance
            velocity = state.closest_jacobian @ qdot
        else:
            robot, normal, distance, velocity = ZERO3, ZERO3, 0.0, ZERO3
        radii = state.robot_radii
        scan = kernels.GVMScan._make(kernels.gvm_si(
            state.robot_points, np.zeros(state.n_robot_points) if radii is None else radii,
            state.robot_jacobians @ qdot, state.human_segments, state.human_velocities,
            state.human_radii, self.points == "all" or not closest, closest,
            self.points == "closest" and not closest, robot, normal, distance,
            max(distance, REFERENCE_DEPTH), velocity, candidates, threshold,
            *self.params.scan_arguments).tolist())
        if scan.pairs == 0:
            return 0, math.inf, None, None
        return (None if scan.index < 0 else int(scan.index), scan.value,
                None if scan.row < 0 else pair_label(state, int(scan.row), int(scan.segment)),
                scan.min_clearance)

    def _compiled_terms(self, state: SafetyState, pairs: Pairs, velocity: np.ndarray,
                        threshold: float | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``kernels.si_terms``: the bounds -DS_ub (P,), the kept pairs (K,) and their (6, K)
        dot products d0.V, v_h.V, |V|^2, |d0|^2, d0.v_h, |v_h|^2."""
        p = self.params
        closest = state.has_closest_pair
        reference = closest_reference(state)[0] if closest else ZERO3
        return kernels.si_terms(
            state.robot_points, state.human_segments, state.human_velocities, state.human_radii,
            state.closest_robot_point if closest else ZERO3, reference, pairs.flat_index,
            pairs.axis_parameter, pairs.clearance, velocity,
            math.nan if threshold is None else threshold, p.horizon, p.max_human_accel, p.mass,
            p.reliability, p.ds_max, *p.case_vectors, p.contact_margin)

    def _prune(self, pairs: Pairs, speed: np.ndarray, threshold: float | None
               ) -> tuple[np.ndarray, np.ndarray, Pairs]:
        """Lower bounds -DS_ub (P,), the pairs to evaluate exactly and their subset."""
        bound = -self.danger_bound(pairs, speed)
        keep = np.arange(pairs.size) if threshold is None else np.flatnonzero(bound < threshold)
        return bound, keep, pairs.subset(keep)

    @staticmethod
    def _pair_dots(pairs: Pairs) -> np.ndarray:
        """(3, P) |d0|^2, d0.v_h, |v_h|^2 of the pairs (m^2, m^2/s, m^2/s^2)."""
        d0, vh = pairs.displacement, pairs.human_velocity
        return np.stack([dot3(d0, d0), dot3(d0, vh), dot3(vh, vh)])

    def _si(self, pair_dots: np.ndarray, radius: np.ndarray, scales: np.ndarray,
            dv: np.ndarray, hv: np.ndarray, vv: np.ndarray) -> np.ndarray:
        """(S, P) SI for the robot velocities ``s V`` of the candidates ``scales`` (S,), from
        the :meth:`_pair_dots` (3, P), the radii (P,) in m and the dot products d0.V, v_h.V and
        |V|^2 (S or 1, P) of the pairs' robot velocities V (m/s): w = v_h - s V, so
        d0.w = d0.v_h - s d0.V and |w|^2 = |v_h|^2 - 2 s v_h.V + s^2 |V|^2."""
        dd, dh, hh = pair_dots
        p = self.params
        if jit.ENABLED:
            return kernels.si_scaled(scales, dv, hv, vv, dd, dh, hh, radius, p.times, p.reach,
                                     p.max_human_accel, p.ds_max, p.case_table,
                                     p.selection_code, p.contact_margin)
        c = scales[:, None]
        return _si_from_scalars(np.broadcast_to(dd, (len(scales), len(dd))), dh - c * dv,
                                hh - 2.0 * c * hv + (c * c) * vv, radius, p)
