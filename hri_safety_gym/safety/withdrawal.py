"""Withdrawal (dissertation section 3.2): virtual force model and the TakeOut/PlaceBack phases.

``F = F_human + F_parking`` with ``F_human = M exp(-d/R) n`` (eq. 3.6, n from the human toward the
robot) and ``F_parking = A p`` (eq. 3.7, p toward the parking position); the end-effector velocity
follows ``dV/dt = F / m``. The dissertation gives no values for M, R, A and m, nor a damping; the
defaults below are this project's choices, and a viscous term ``-b V`` plus a speed cap are added
because a constant-magnitude attraction alone makes the end-effector orbit the parking position
instead of settling there. AVM audits every velocity this produces (the wrapper's job).

Phases (:class:`WithdrawalLogic`):

- ``"task"``: follow the task. Engage (-> ``"takeout"``, remembering the end-effector position)
  when AVM's scaler is <= ``engage_scale`` (the end-effector is almost stopped) and the minimum
  distance is <= ``engage_distance``.
- ``"takeout"``: move by the virtual force. Release (-> ``"placeback"``) once the minimum distance
  is >= ``release_distance``.
- ``"placeback"``: return to the engage position at <= ``max_speed``; back to ``"task"`` within
  ``place_tolerance`` of it; re-engage TakeOut (same engage position) if the engage condition
  holds again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hri_safety_gym.errors import ParameterError, check_range

PHASES = ("task", "takeout", "placeback")


@dataclass(frozen=True)
class WithdrawalParams:
    """Withdrawal parameters (SI units). Values are this project's choices unless noted.

    Attributes:
        magnitude: M of eq. 3.6 (N).
        range: R of eq. 3.6 (m).
        parking_magnitude: A of eq. 3.7 (N).
        mass: m, the virtual mass of dV/dt = F/m (kg).
        damping: b of the added viscous force -b V (N s/m).
        max_speed: speed cap of the produced velocity (m/s), V_safe by default.
        engage_scale: engage when AVM's scaler is at most this.
        engage_distance: ... and the minimum distance is at most this (m).
        release_distance: TakeOut ends when the minimum distance reaches this (m), D_max.
        place_tolerance: PlaceBack ends within this distance of the engage position (m).
        placeback_gain: PlaceBack velocity = gain * (engage position - end-effector), capped
            (1/s).
    """

    magnitude: float = 10.0
    range: float = 0.10
    parking_magnitude: float = 2.0
    mass: float = 1.0
    damping: float = 8.0
    max_speed: float = 0.25
    engage_scale: float = 0.05
    engage_distance: float = 0.15
    release_distance: float = 0.30
    place_tolerance: float = 0.01
    placeback_gain: float = 2.0

    def __post_init__(self) -> None:
        inf = math.inf
        for name in ("magnitude", "parking_magnitude", "damping"):
            check_range(name, getattr(self, name), 0.0, inf, high_open=True)
        for name in ("range", "mass", "max_speed", "place_tolerance", "placeback_gain",
                     "engage_distance"):
            check_range(name, getattr(self, name), 0.0, inf, low_open=True, high_open=True)
        check_range("engage_scale", self.engage_scale, 0.0, 1.0)
        check_range("release_distance", self.release_distance, self.engage_distance, inf,
                    low_open=True, high_open=True)


def _unit(v: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(norm > 0.0, norm, 1.0)


def withdrawal_force(min_distance: np.ndarray | float, away: np.ndarray,
                     ee_position: np.ndarray, parking_position: np.ndarray,
                     params: WithdrawalParams | None = None) -> np.ndarray:
    """Virtual force F = F_human + F_parking (eq. 3.6-3.7) in N, vectorised over leading axes.

    Args:
        min_distance: d, minimum human-robot distance (m).
        away: (..., 3) displacement from the closest human point to the robot (normalised here;
            zero gives no repelling force).
        ee_position: (..., 3) end-effector position (m).
        parking_position: (..., 3) parking position (m).
        params: magnitudes M, A and range R.
    """
    p = WithdrawalParams() if params is None else params
    repel = p.magnitude * np.exp(-np.asarray(min_distance, dtype=float) / p.range)
    attract = np.asarray(parking_position, dtype=float) - np.asarray(ee_position, dtype=float)
    return repel[..., None] * _unit(np.asarray(away, dtype=float)) \
        + p.parking_magnitude * _unit(attract)


def _capped(v: np.ndarray, speed: float) -> np.ndarray:
    norm = float(np.linalg.norm(v))
    return v * (speed / norm) if norm > speed else v


@dataclass(frozen=True)
class WithdrawalCommand:
    """Output of :meth:`WithdrawalLogic.step`.

    Attributes:
        phase: ``"task"``, ``"takeout"`` or ``"placeback"`` after this step.
        ee_velocity: desired end-effector velocity (3,) m/s, or None in ``"task"`` (follow the
            task's own command).
        engaged_position: end-effector position where TakeOut engaged (3,), None in ``"task"``.
        fault: why the inputs were rejected (the velocity is then zero), else None.
    """

    phase: str
    ee_velocity: np.ndarray | None
    engaged_position: np.ndarray | None
    fault: str | None = None


class WithdrawalLogic:
    """TakeOut/PlaceBack phase machine with the virtual force model (no gym).

    Args:
        parking_position: (3,) parking position assumed safe (m).
        params: Withdrawal parameters.
    """

    def __init__(self, parking_position: np.ndarray, params: WithdrawalParams | None = None
                 ) -> None:
        self.parking_position = np.asarray(parking_position, dtype=float).reshape(3)
        if not np.all(np.isfinite(self.parking_position)):
            raise ParameterError("parking_position must be 3 finite coordinates (m)")
        self.params = WithdrawalParams() if params is None else params
        self.reset()

    def reset(self) -> None:
        """Back to ``"task"`` with zero virtual velocity."""
        self.phase = "task"
        self.velocity = np.zeros(3)
        self.engaged_position: np.ndarray | None = None

    def _command(self, velocity: np.ndarray | None, fault: str | None = None
                 ) -> WithdrawalCommand:
        engaged = None if self.engaged_position is None else self.engaged_position.copy()
        return WithdrawalCommand(self.phase, velocity, engaged, fault)

    def step(self, avm_scale: float, min_distance: float, away: np.ndarray,
             ee_position: np.ndarray, dt: float) -> WithdrawalCommand:
        """Advance one control step.

        Args:
            avm_scale: AVM's scaler for the task command this step, in [0, 1].
            min_distance: minimum human-robot surface distance (m).
            away: (3,) displacement from the closest human point to the closest robot point.
            ee_position: (3,) end-effector position (m).
            dt: control step (s).
        """
        away = np.asarray(away, dtype=float).reshape(3)
        ee = np.asarray(ee_position, dtype=float).reshape(3)
        values = (avm_scale, min_distance, dt, *away, *ee)
        if not all(math.isfinite(v) for v in values) or dt <= 0.0:
            self.velocity = np.zeros(3)
            return self._command(np.zeros(3), "non-finite input or dt <= 0")
        p = self.params
        engage = avm_scale <= p.engage_scale and min_distance <= p.engage_distance
        if self.phase == "task" and engage:
            self.phase, self.engaged_position, self.velocity = "takeout", ee.copy(), np.zeros(3)
        elif self.phase == "placeback" and engage:
            self.phase, self.velocity = "takeout", np.zeros(3)
        elif self.phase == "takeout" and min_distance >= p.release_distance:
            self.phase = "placeback"
        if self.phase == "task":
            return self._command(None)
        if self.phase == "takeout":
            force = withdrawal_force(min_distance, away, ee, self.parking_position, p) \
                - p.damping * self.velocity
            self.velocity = _capped(self.velocity + force / p.mass * dt, p.max_speed)
            return self._command(self.velocity.copy())
        error = self.engaged_position - ee
        if np.linalg.norm(error) <= p.place_tolerance:
            self.reset()
            return self._command(None)
        self.velocity = _capped(p.placeback_gain * error, p.max_speed)
        return self._command(self.velocity.copy())
