"""Human limits: how fast and how far a person's arms can move, checked on a motion's frames.

One definition for every motion that is not the project's own: falsification keeps its
perturbed motions within them (:meth:`~hri_safety_gym.envs.human.perturbed.PerturbedMotion.
violations`), and a replayed recording is refused when it breaks them (:class:`~hri_safety_gym.
envs.human.replay.ReplayMotion`, unless ``allow_superhuman=True``). :func:`frame_peaks` checks
the frames as a motion file stores them: speeds are central differences of the frames (one-sided
at the ends of a recording that does not loop), as the replay interpolates them, and the palm's
acceleration is their second difference.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hri_safety_gym.envs.human.segments import SEGMENTS, SIDES
from hri_safety_gym.envs.human.skeleton import Skeleton, joint_index
from hri_safety_gym.errors import check_range

MAX_HAND_SPEED = 2.0
"""Palm speed limit (m/s): the hand/arm approach speed of ISO 13855 (K = 2000 mm/s for
approaches within 0.5 m), which ISO/TS 15066's speed and separation monitoring also assumes for
the hand: a figure of what a person may do toward a machine, above the 1.5 m/s of natural
reaches (design appendix) that the stochastic human keeps to."""

MAX_HAND_ACCELERATION = 16.4
"""Palm acceleration limit (m/s^2): a minimum-jerk reach (Flash & Hogan 1985) over the natural
reach distance of 0.4 m that peaks at :data:`MAX_HAND_SPEED` lasts T = 1.875 d / v = 0.375 s and
peaks at 5.77 d / T^2 = 16.4 m/s^2 (the same law gives the stochastic human's 9 m/s^2 at
1.5 m/s in 0.5 s)."""

MAX_POINT_SPEED = 3.0
"""Speed limit (m/s) of every end point of an arm's segments (shoulder, upper arm, forearm,
hand): a continuity check (no teleporting, no elbow flip of the inverse kinematics), set at
1.5 x the palm's limit because the fingertips and the elbow may outrun the palm when the arm
turns."""

SHOULDER_RANGES = {"shoulder_flexion": (-60.0, 180.0), "shoulder_abduction": (-45.0, 180.0),
                   "shoulder_rotation": (-90.0, 90.0)}
"""Ranges (deg) of the shoulder angles. Clinical normal ranges (AAOS; Soucie et al. 2011,
Haemophilia 17(3)): flexion 180 and extension 60, abduction 180, horizontal adduction across the
body about 45 beyond the sagittal plane, external rotation 90 and internal 70. The skeleton's
angles are y-x-z Euler angles (``skeleton.py``), equal to the clinical ones only near the rest
pose, so internal rotation is allowed to 90 (a flexed arm's axial Euler angle exceeds its
clinical rotation)."""

TABLE_MARGIN = 0.0
"""Clearance (m) the arm's capsule surfaces keep above a table top over the table."""

ROUNDING = 1e-5
"""Relative excess (and rad beyond a range) :func:`exceeded` forgives: a motion file stores its
values to 9 digits, which moves a palm acceleration at 50 Hz by up to about 2e-7 of its limit,
so a motion exactly at a limit stays within it once written."""

ARM_PARTS = ("Shoulder", "UpperArm", "ForeArm", "Hand")
"""The segments of an arm whose end points :data:`MAX_POINT_SPEED` bounds."""


@dataclass(frozen=True)
class HumanLimits:
    """The limits a motion must keep (SI units; see the module constants' sources).

    Attributes:
        max_hand_speed: palm speed (m/s), default :data:`MAX_HAND_SPEED` (ISO 13855).
        max_hand_acceleration: palm acceleration (m/s^2), default :data:`MAX_HAND_ACCELERATION`.
        max_point_speed: every end point of the arm's segments (m/s), :data:`MAX_POINT_SPEED`.
        shoulder_ranges: (name, low, high) deg of each shoulder angle, :data:`SHOULDER_RANGES`.
        table_margin: clearance of the arm's capsules above table tops (m; falsification's
            scenes only).
    """

    max_hand_speed: float = MAX_HAND_SPEED
    max_hand_acceleration: float = MAX_HAND_ACCELERATION
    max_point_speed: float = MAX_POINT_SPEED
    shoulder_ranges: tuple[tuple[str, float, float], ...] = tuple(
        (name, low, high) for name, (low, high) in SHOULDER_RANGES.items())
    table_margin: float = TABLE_MARGIN

    def __post_init__(self) -> None:
        check_range("max_hand_speed", self.max_hand_speed, 0.0, 10.0, low_open=True)
        check_range("max_hand_acceleration", self.max_hand_acceleration, 0.0, 200.0,
                    low_open=True)
        check_range("max_point_speed", self.max_point_speed, 0.0, 20.0, low_open=True)
        check_range("table_margin", self.table_margin, 0.0, 0.5)


@dataclass(frozen=True)
class Peak:
    """The largest value of one checked quantity over a motion's frames.

    Attributes:
        check: "hand_speed", "hand_acceleration", "point_speed" or "shoulder_range".
        limit: the :class:`HumanLimits` field that bounds it.
        quantity: what reached it, e.g. "right palm speed", "RightForeArm distal end speed",
            "right_shoulder_flexion".
        frame: the frame (index) where it peaks.
        value, bound: its value there and its limit (m/s, m/s^2; an angle and the end of its
            range crossed or nearest, deg).
        unit: of ``value`` and ``bound``.
        excess: how far it breaks the limit: ``value / bound - 1`` for speeds and the
            acceleration, rad beyond the range for an angle (<= 0: within).
    """

    check: str
    limit: str
    quantity: str
    frame: int
    value: float
    bound: float
    unit: str
    excess: float

    def describe(self, rate: float) -> str:
        """A broken limit as ``"right palm speed 34.2 m/s > 2 m/s (max_hand_speed) at frame 57
        (t = 1.140 s)"``, for frames at ``rate`` (Hz)."""
        relation = "beyond" if self.check == "shoulder_range" else ">"
        return (f"{self.quantity} {self.value:.4g} {self.unit} {relation} {self.bound:g} "
                f"{self.unit} ({self.limit}) at frame {self.frame} "
                f"(t = {self.frame / rate:.3f} s)")


def frame_peaks(endpoints: np.ndarray, rate: float, skeleton: Skeleton,
                angles: np.ndarray | None = None, periodic: bool = False,
                limits: HumanLimits | None = None,
                sides: tuple[str, ...] = SIDES) -> tuple[Peak, ...]:
    """The peak of each checked quantity over the frames (the worst of both arms):

    - ``hand_speed`` and ``hand_acceleration`` of each palm,
    - ``point_speed`` of every end point of each arm's :data:`ARM_PARTS`,
    - ``shoulder_range`` of each shoulder angle, when the frames' joint ``angles`` are given.

    Args:
        endpoints: (F, 23, 2, 3) segment end points (m), F >= 2 (the acceleration needs 3, or
            a loop).
        rate: frames per second (Hz).
        skeleton: the human's kinematics (its palm offset).
        angles: (F, N_JOINTS) joint angles (rad) of the frames, or None.
        periodic: the frames loop (the first follows the last one frame later).
        limits: the limits (default :class:`HumanLimits`).
        sides: the arms checked.
    """
    limits = limits or HumanLimits()
    dt = 1.0 / rate
    palms = np.stack([skeleton.palm_position(endpoints, side) for side in sides], axis=1)
    arms = np.stack([endpoints[:, [SEGMENTS.index(s.capitalize() + p) for p in ARM_PARTS]]
                     for s in sides], axis=1)                      # (F, sides, parts, 2, 3)
    hand_speed = np.linalg.norm(_velocity(palms, dt, periodic), axis=-1)
    hand_acceleration = np.linalg.norm(_acceleration(palms, dt, periodic), axis=-1)
    point_speed = np.linalg.norm(_velocity(arms, dt, periodic), axis=-1)
    found = [
        _speed_peak("hand_speed", "max_hand_speed", hand_speed, limits.max_hand_speed, "m/s",
                    lambda i: f"{sides[i[1]]} palm speed"),
        _speed_peak("point_speed", "max_point_speed", point_speed, limits.max_point_speed,
                    "m/s", lambda i: f"{sides[i[1]].capitalize()}{ARM_PARTS[i[2]]} "
                                     f"{('proximal', 'distal')[i[3]]} end speed")]
    if hand_acceleration.size:                   # two frames that do not loop have none
        found.insert(1, _speed_peak("hand_acceleration", "max_hand_acceleration",
                                    hand_acceleration, limits.max_hand_acceleration, "m/s^2",
                                    lambda i: f"{sides[i[1]]} palm acceleration",
                                    first=0 if periodic else 1))
    if angles is not None:
        found.append(_angle_peak(np.asarray(angles, dtype=float), limits, sides))
    return tuple(found)


def exceeded(peaks: tuple[Peak, ...]) -> tuple[Peak, ...]:
    """The peaks that break their limit by more than :data:`ROUNDING`."""
    return tuple(p for p in peaks if p.excess > ROUNDING)


def _velocity(x: np.ndarray, dt: float, periodic: bool) -> np.ndarray:
    """Central differences along the frames (axis 0); one-sided at the ends unless
    ``periodic``."""
    if periodic:
        return (np.roll(x, -1, axis=0) - np.roll(x, 1, axis=0)) / (2.0 * dt)
    return np.gradient(x, dt, axis=0, edge_order=1)


def _acceleration(x: np.ndarray, dt: float, periodic: bool) -> np.ndarray:
    """Second differences along the frames: every frame if ``periodic``, else the inner ones."""
    if periodic:
        return (np.roll(x, -1, axis=0) - 2.0 * x + np.roll(x, 1, axis=0)) / dt**2
    return (x[2:] - 2.0 * x[1:-1] + x[:-2]) / dt**2


def _speed_peak(check: str, limit: str, values: np.ndarray, bound: float, unit: str,
                quantity: Callable[[tuple[int, ...]], str], first: int = 0) -> Peak:
    """The :class:`Peak` of ``values`` (frames first; ``quantity`` names an index of its
    largest entry, ``first`` is the frame of row 0)."""
    index = np.unravel_index(int(np.argmax(values)), values.shape)
    value = float(values[index])
    return Peak(check, limit, quantity(index), int(index[0]) + first, value, bound, unit,
                value / bound - 1.0)


def _angle_peak(angles: np.ndarray, limits: HumanLimits, sides: tuple[str, ...]) -> Peak:
    """The shoulder angle farthest beyond (or nearest to) an end of its range."""
    peaks = []
    for side in sides:
        for name, low, high in limits.shoulder_ranges:
            joint = f"{side}_{name}"
            value = angles[:, joint_index(joint)]
            below, above = math.radians(low) - value, value - math.radians(high)
            beyond = np.maximum(below, above)
            frame = int(np.argmax(beyond))
            end = low if below[frame] > above[frame] else high
            peaks.append(Peak("shoulder_range", "shoulder_ranges", joint, frame,
                              math.degrees(value[frame]), end, "deg", float(beyond[frame])))
    return max(peaks, key=lambda p: p.excess)
