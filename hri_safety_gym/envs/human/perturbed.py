"""Perturbed human motion: the env's own motion plus a perturbation of the working hand, within
human limits (the search space of falsification, :mod:`hri_safety_gym.evaluation.falsify`).

:class:`PerturbedMotion` wraps a base motion with joint angles (the scripted ball task, a test
case's held pose or keyframes) and changes two things:

- **timing**: the base motion is played on a warped clock ``w(t) = integral of r``, with the
  rate ``r`` piecewise linear through ``n_rates`` knots in [0, 2] spread over the span (r = 0
  stops the base motion, r = 2 plays it at double speed): stop-and-go, hurrying, lingering;
- **the working hand's path**: the palm target is the base palm at ``w(t)`` plus an offset
  ``o(t)``, a clamped cubic spline (zero offset and zero velocity at t = 0, so the motion starts
  from the env's own first pose) through ``n_knots`` via-points at searched times, held after
  the last one: reaches toward any robot point, a change of mind mid-reach (out and back),
  arrivals early or late.

The arm follows the palm target by the skeleton's arm inverse kinematics
(:meth:`~hri_safety_gym.envs.human.skeleton.Skeleton.reach`) with the base pose's own elbow
direction as the swivel hint, so a zero perturbation gives back the base motion; every other
joint keeps the base motion's angles. :class:`Perturbation` maps an unbounded vector (what
CMA-ES searches) onto these parameters, so every vector is a motion.

Limits (:class:`~hri_safety_gym.envs.human.limits.HumanLimits`, the ones a replayed recording is
checked against too) are enforced in two ways. By construction: the palm target is kept
within the arm's reach (between the palm distances of the most bent and of the straight elbow,
with the margins of the stochastic human's irruptions,
:func:`~hri_safety_gym.envs.human.stochastic.reach_shell`), the elbow within
:data:`~hri_safety_gym.envs.human.skeleton.ELBOW_RANGE`, and a palm target over a table is lifted
above its top. By check (:meth:`PerturbedMotion.violations`, on the frames actually written and
replayed, :func:`~hri_safety_gym.envs.human.limits.frame_peaks` for both arms): palm speed and
acceleration, the speed of every end point of the arms' segments (no teleporting), the shoulder
angles, and the working arm's capsules above every table top. A motion that breaks a checked
limit is not simulated; the search scores it by how far it breaks it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from hri_safety_gym.envs.human.limits import HumanLimits, frame_peaks
from hri_safety_gym.envs.human.motion import (
    HumanMotion,
    StaticPose,
    TabulatedMotion,
    tabulate_poses,
)
from hri_safety_gym.envs.human.segments import SEGMENTS, SIDES
from hri_safety_gym.envs.human.skeleton import HumanPose, Skeleton, skeleton_for
from hri_safety_gym.envs.human.stochastic import reach_shell
from hri_safety_gym.envs.layouts import TABLE_HEIGHT, Table
from hri_safety_gym.errors import ParameterError, check_choice, check_range

_TABLE_PARTS = ("UpperArm", "ForeArm", "Hand")
_AXIS_SAMPLES = np.linspace(0.0, 1.0, 5)


SOFT_BAND = 0.08
"""Width (m) of the band in which the palm target is eased onto a bound (the arm's reach, a
table top) instead of being cut off: a C1 saturation whose second derivative is at most
1 / SOFT_BAND, so a palm closing on a bound at 0.5 m/s gains at most about 3 m/s^2."""


def soft_upper(x: np.ndarray, limit: np.ndarray | float, band: np.ndarray | float
               ) -> np.ndarray:
    """``x`` below ``limit - band``; above it eased toward ``limit`` (never reached):
    ``limit - band exp(-(x - limit + band) / band)`` (C1)."""
    x = np.asarray(x, dtype=float)
    band = np.asarray(band, dtype=float)
    width = np.where(band > 0.0, band, 1.0)
    start = limit - band
    eased = limit - band * np.exp(-np.maximum(x - start, 0.0) / width)
    return np.where(x <= start, x, np.where(band > 0.0, eased, limit))  # band 0: a hard bound


def soft_lower(x: np.ndarray, limit: np.ndarray | float, band: np.ndarray | float
               ) -> np.ndarray:
    """The mirror of :func:`soft_upper`: ``x`` above ``limit + band``, eased toward
    ``limit`` below it."""
    return -soft_upper(-np.asarray(x, dtype=float), -np.asarray(limit), band)


def eased_into(x: np.ndarray, base: np.ndarray, low: float, high: float,
               band: float = SOFT_BAND) -> np.ndarray:
    """``x`` eased into ``[low, high]`` (:func:`soft_upper`, :func:`soft_lower` over a band of
    ``band``), the bounds widened to the base values ``base`` (which are kept exactly) and the
    bands narrowed so they start no nearer than ``base``."""
    x = np.asarray(x, dtype=float)
    high_limit = np.maximum(high, base)
    high_start = np.maximum(high_limit - band, base)
    out = soft_upper(x, high_limit, high_limit - high_start) if np.isfinite(high) else x
    low_limit = np.minimum(low, base)
    low_start = np.minimum(low_limit + band, base)
    return soft_lower(out, low_limit, low_start - low_limit)


@dataclass(frozen=True)
class Perturbation:
    """The searched parameters of a :class:`PerturbedMotion` (SI units).

    Attributes:
        knot_times: (K,) increasing times (s) of the via-points of the palm offset, in (0, span).
        offsets: (K, 3) palm offsets (m, world frame) at those times.
        rates: (R,) clock rates of the base motion in [0, 2] at R equally spaced times over the
            span (R >= 2), linear in between.
    """

    knot_times: np.ndarray
    offsets: np.ndarray
    rates: np.ndarray

    @staticmethod
    def size(n_knots: int, n_rates: int) -> int:
        """Length of the vector of :meth:`from_vector`: 3 offsets and one time per knot, one
        value per rate knot."""
        return 4 * n_knots + n_rates

    @classmethod
    def from_vector(cls, x: Sequence[float], span: float, n_knots: int, n_rates: int,
                    max_offset: float = 0.5, min_gap: float = 0.05) -> Perturbation:
        """The perturbation of an unbounded vector ``x`` (length :meth:`size`); ``x = 0`` is the
        identity (no offset, uniform knot times, rate 1).

        ``x[:3K]``: offsets ``max_offset * tanh(x)`` (m, per axis); ``x[3K:4K]``: the logits of
        the first K of K + 1 gaps between 0, the knots and ``span`` (the last logit is 0), each
        gap at least ``min_gap`` (s); ``x[4K:]``: rates ``2 sigmoid(x)``.
        """
        x = np.asarray(x, dtype=float)
        if x.shape != (cls.size(n_knots, n_rates),) or not np.all(np.isfinite(x)):
            raise ParameterError(f"a perturbation vector must be {cls.size(n_knots, n_rates)} "
                                 f"finite numbers, got shape {x.shape}")
        k = n_knots
        offsets = max_offset * np.tanh(x[:3 * k]).reshape(k, 3)
        logits = np.append(np.clip(x[3 * k:4 * k], -30.0, 30.0), 0.0)
        weights = np.exp(logits - logits.max())
        free = span - (k + 1) * min_gap
        if free <= 0:
            raise ParameterError(f"span {span} s leaves no room for {k} knots {min_gap} s apart")
        gaps = min_gap + free * weights / weights.sum()
        rates = 2.0 / (1.0 + np.exp(-np.clip(x[4 * k:], -30.0, 30.0)))
        return cls(np.cumsum(gaps)[:k], offsets, rates)


def base_poses(motion: HumanMotion) -> Callable[[np.ndarray], np.ndarray]:
    """Joint angles ``f(t)`` ((len(t), N_JOINTS) rad) of a motion that has them: ``poses(t)``
    (scripted ball task, keyframes) or a held ``pose`` (:class:`StaticPose`).

    Raises:
        ParameterError: the motion has no joint angles (a recording of end points, the
            stochastic human).
    """
    poses = getattr(motion, "poses", None)
    if callable(poses):
        return lambda t: np.asarray(poses(np.asarray(t, dtype=float)), dtype=float)
    if isinstance(motion, StaticPose):
        q = motion.pose.q
        return lambda t: np.broadcast_to(q, (len(np.atleast_1d(t)), q.size)).copy()
    raise ParameterError(f"{type(motion).__name__} has no joint angles to perturb; the base "
                         "motion must be scripted (poses(t)) or a held pose")


class PerturbedMotion(TabulatedMotion):
    """The base motion with its clock warped and the working hand's path offset (see the module
    docstring); tabulated like the scripted motions (``endpoints``/``velocities`` by cubic
    Hermite) and with joint angles ``poses(t)``, so it can be written as a motion file
    (:func:`~hri_safety_gym.envs.human.replay.write_motion`).
    """

    def __init__(self, base: HumanMotion, perturbation: Perturbation, span: float, arm: str,
                 tables: Sequence[Table] = (), limits: HumanLimits | None = None,
                 skeleton: Skeleton | None = None, sample_rate: float = 100.0) -> None:
        """
        Args:
            base: the env's own motion (needs joint angles, see :func:`base_poses`) with
                ``root_position`` and ``root_yaw``.
            perturbation: the timing and the palm offsets.
            span: the motion's length (s); after it the last pose is held.
            arm: the working arm, "right" or "left".
            tables: table tops of the scene the palm stays above.
            limits: the checked limits (:meth:`violations`).
            skeleton: the human's kinematics (default: the base's, else the reference man's).
            sample_rate: tabulation rate (Hz).
        """
        self.base = base
        self.base_poses = base_poses(base)
        self.perturbation = perturbation
        self.span = check_range("span", span, 0.0, 3600.0, low_open=True)
        self.arm = check_choice("arm side", arm, SIDES)
        self.tables = tuple(tables)
        self.limits = limits if limits is not None else HumanLimits()
        self.skeleton = skeleton or getattr(base, "skeleton", None) or skeleton_for()
        self.root_position = np.asarray(base.root_position, dtype=float)
        self.root_yaw = float(base.root_yaw)
        p = perturbation
        if p.rates.ndim != 1 or len(p.rates) < 2 or np.any(p.rates < 0):
            raise ParameterError(f"rates must be >= 2 values >= 0, got {p.rates}")
        times = np.concatenate([[0.0], p.knot_times])
        if np.any(np.diff(times) <= 0) or times[-1] > self.span:
            raise ParameterError(f"knot times must increase within (0, {span}] s, got "
                                 f"{p.knot_times}")
        values = np.concatenate([np.zeros((1, 3)), p.offsets])
        self._offset = CubicSpline(times, values, bc_type=((1, np.zeros(3)), (1, np.zeros(3))))
        self._last_knot = float(times[-1])
        self._rate_times = np.linspace(0.0, self.span, len(p.rates))
        S = self.arm.capitalize()
        self._ua = SEGMENTS.index(S + "UpperArm")
        self._fa = SEGMENTS.index(S + "ForeArm")
        self._sh = SEGMENTS.index(S + "Shoulder")
        first = HumanPose(self.base_poses(np.zeros(1))[0])
        self._shell = reach_shell(self.skeleton, first, self.arm)
        self._hand_radius = float(self.skeleton.dims.radii[SEGMENTS.index(S + "Hand")])
        self.table = tabulate_poses(self.skeleton, self.poses, self.span, sample_rate,
                                    self.root_position, self.root_yaw)

    @property
    def duration(self) -> float:
        """The span (s); the last pose is held after it."""
        return self.span

    # ------------------------------------------------------------------ the motion
    def clock(self, t: np.ndarray) -> np.ndarray:
        """Warped time ``w(t)`` (s) of the base motion: the integral of the piecewise-linear
        rate (the last rate holds after the span)."""
        t = np.asarray(t, dtype=float)
        tau, r = self._rate_times, self.perturbation.rates
        step = tau[1] - tau[0]
        cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (r[1:] + r[:-1]) * step)])
        j = np.clip(np.searchsorted(tau, t, side="right") - 1, 0, len(tau) - 2)
        u = np.clip(t, 0.0, None) - tau[j]
        slope = (r[j + 1] - r[j]) / step
        inside = cumulative[j] + r[j] * u + 0.5 * slope * u * u
        past = cumulative[-1] + r[-1] * (t - tau[-1])
        return np.where(t <= tau[-1], inside, past)

    def offset(self, t: np.ndarray) -> np.ndarray:
        """(len(t), 3) palm offset (m) at times ``t`` (s): the spline, held after its last
        knot."""
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self._last_knot)
        return self._offset(t)

    def poses(self, t: np.ndarray) -> np.ndarray:
        """(len(t), N_JOINTS) joint angles (rad) at times ``t`` (s)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        sk, root, yaw = self.skeleton, self.root_position, self.root_yaw
        q = self.base_poses(self.clock(t))
        R, origins = sk.frames(q, root, yaw)
        palm = sk.palm_position(sk.segment_endpoints(q, root, yaw), self.arm)
        shoulder = origins[:, self._ua]
        base = np.linalg.norm(palm - shoulder, axis=-1)  # the base motion's own reach stays
        target = self._within_reach(palm + self.offset(t), shoulder, base)
        target = self._within_reach(self._above_tables(target, palm[:, 2]), shoulder, base)
        # swivel hint: the base elbow's offset from its shoulder-palm line (shoulder frame), so
        # a zero offset gives back the base pose and the elbow keeps pointing the same way
        elbow = origins[:, self._fa] - shoulder
        line = (palm - shoulder) / np.maximum(base, 1e-12)[:, None]
        elbow = elbow - np.sum(elbow * line, axis=1, keepdims=True) * line
        hint = np.einsum("nji,nj->ni", R[:, self._sh], elbow)
        return sk.reach(self.arm, target, HumanPose(q), root, yaw, elbow_hint=hint).q

    def _within_reach(self, target: np.ndarray, shoulder: np.ndarray, base: np.ndarray
                      ) -> np.ndarray:
        """``target`` moved along the line from the shoulder into the reach shell (softly, see
        :func:`soft_upper`, so the palm's path keeps a bounded acceleration), the shell
        widened to the base palm's distance ``base`` where the base motion itself goes beyond
        it (a hanging, almost straight arm)."""
        near, far = self._shell
        d = target - shoulder
        n = np.linalg.norm(d, axis=-1)
        clipped = eased_into(n, base, near, far)
        return shoulder + d * (clipped / np.maximum(n, 1e-12))[:, None]

    def _above_tables(self, target: np.ndarray, base: np.ndarray) -> np.ndarray:
        """A palm target over a table eased above its top (:func:`eased_into`; the base palm
        heights ``base`` are kept)."""
        top = TABLE_HEIGHT + self._hand_radius + self.limits.table_margin + 0.01
        for tb in self.tables:
            inside = np.all(np.abs(target[:, :2] - np.asarray(tb.center))
                            <= np.asarray(tb.half_size) + self._hand_radius, axis=1)
            lifted = eased_into(target[:, 2], base, top, np.inf)
            target = np.where(inside[:, None], np.column_stack([target[:, :2], lifted]),
                              target)
        return target

    # ------------------------------------------------------------------ limits
    def violations(self, rate: float, duration: float | None = None) -> dict[str, float]:
        """How far the motion, sampled at ``rate`` (Hz) over ``duration`` (s, default the span)
        as a motion file is, breaks each checked limit: relative excess of palm speed, palm
        acceleration and arm point speed of either arm (``x / limit - 1``, 0 within), shoulder
        angles out of range (rad) and depth of the arm's capsules below table tops (m). All 0:
        the motion keeps every limit. The speeds and the acceleration are those a replay of the
        file is checked with (:func:`~hri_safety_gym.envs.human.limits.frame_peaks`)."""
        q, e = self._frames(rate, self.span if duration is None else duration)
        peaks = frame_peaks(e, rate, self.skeleton, angles=q, limits=self.limits)
        return {**{p.check: max(p.excess, 0.0) for p in peaks}, "table": self._table_depth(e)}

    def _frames(self, rate: float, duration: float) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles (rad) and segment end points (m) of the frames of a motion file of
        ``duration`` (s) at ``rate`` (Hz), at least 3."""
        t = np.arange(max(round(duration * rate), 3)) / rate
        q = self.poses(t)
        return q, self.skeleton.segment_endpoints(q, self.root_position, self.root_yaw)

    def _table_depth(self, e: np.ndarray) -> float:
        """Deepest point (m) of the arm's capsule surfaces below a table top over the table."""
        if not self.tables:
            return 0.0
        S = self.arm.capitalize()
        depth = 0.0
        for part in _TABLE_PARTS:
            i = SEGMENTS.index(S + part)
            a, b = e[:, i, 0], e[:, i, 1]
            pts = a[:, None] + _AXIS_SAMPLES[None, :, None] * (b - a)[:, None]
            r = float(self.skeleton.dims.radii[i])
            for tb in self.tables:
                over = np.all(np.abs(pts[..., :2] - np.asarray(tb.center))
                              <= np.asarray(tb.half_size), axis=-1)
                below = TABLE_HEIGHT + r + self.limits.table_margin - pts[..., 2]
                if np.any(over):
                    depth = max(depth, float(np.max(np.where(over, below, 0.0))))
        return max(depth, 0.0)

    def hand_speeds(self, rate: float) -> tuple[float, float]:
        """Peak palm speed (m/s) and acceleration (m/s^2) of the working arm in the frames at
        ``rate`` (Hz)."""
        _, e = self._frames(rate, self.span)
        peaks = {p.check: p.value for p in frame_peaks(e, rate, self.skeleton, sides=(self.arm,))}
        return peaks["hand_speed"], peaks["hand_acceleration"]
