"""Motion sources of the human: what each segment's capsule axis does over time.

Every source follows :class:`HumanMotion`. Sampled sources (:class:`BallTaskMotion`,
:class:`KeyframeMotion`) tabulate joint angles at ``sample_rate`` (100 Hz) when built, map them
through forward kinematics once, and answer ``endpoints(t)`` / ``velocities(t)`` by cubic Hermite
interpolation of the tabulated end points and velocities (:class:`Table`), so a query costs a few
microseconds and ``velocities`` is the exact time derivative of ``endpoints``. The tabulated
velocities are central differences (h = 0.1 ms) of the end points through the kinematics.
The stochastic human (``stochastic.py``) tabulates each move the same way; replayed recordings
(``replay.py``) interpolate their frames with central-difference velocities.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from hri_safety_gym.envs.human.kernels import table_sample
from hri_safety_gym.envs.human.segments import SIDES, HumanDimensions
from hri_safety_gym.envs.human.skeleton import HumanPose, Skeleton, skeleton_for
from hri_safety_gym.errors import ParameterError, check_choice, check_range

_FD_STEP = 1e-4  # s, central-difference step of the tabulated velocities


@runtime_checkable
class HumanMotion(Protocol):
    """A source of human segment motion (world frame, SI units).

    The env calls :meth:`reset` at every episode reset, then, every control step, :meth:`observe`
    (the robot's current state) and :meth:`endpoints` / :meth:`velocities` at non-decreasing
    times (s, simulated, from 0 at each reset). :meth:`observe` is optional in spirit: sources
    that do not react to the robot leave it a no-op (subclass :class:`HumanMotion` to inherit
    the no-op).

    Sources whose motion repeats exactly, whatever the robot does, may say so with an attribute
    ``repeat_period`` (s): the motion at ``t + repeat_period`` is the motion at ``t`` for every
    ``t >= 0`` (None or absent: it does not repeat). The evaluation runner uses it to end
    episodes that are stuck in a cycle (:mod:`hri_safety_gym.evaluation.fast_forward`).
    """

    @property
    def duration(self) -> float:
        """Length of the motion (s); ``inf`` for endless (static or periodic) motions."""

    def reset(self, rng: np.random.Generator) -> None:
        """Start a new episode; stochastic sources draw their variations from ``rng``."""

    def endpoints(self, t: float) -> np.ndarray:
        """(23, 2, 3) capsule axis end points (proximal, distal) at time ``t`` (s), in m."""

    def velocities(self, t: float) -> np.ndarray:
        """(23, 2, 3) velocities of those end points at time ``t`` (s), in m/s."""

    def observe(self, robot_target: np.ndarray, robot_ee: np.ndarray) -> None:
        """The robot's current task target and task end-effector positions (3,) (world, m)."""
        return None  # the no-op subclasses inherit (so it is not abstract)


def min_jerk(tau: np.ndarray) -> np.ndarray:
    """Minimum-jerk time scaling 10 tau^3 - 15 tau^4 + 6 tau^5 of normalised time in [0, 1]."""
    tau = np.clip(tau, 0.0, 1.0)
    return tau**3 * (10.0 + tau * (-15.0 + 6.0 * tau))


def ball_path(start: np.ndarray, end: np.ndarray, tau: np.ndarray, lift: float) -> np.ndarray:
    """(len(tau), 3) palm path (m) of one ball move from ``start`` to ``end`` (..., 3) at normalised
    times ``tau`` in [0, 1]: minimum-jerk along the line plus a vertical bump
    ``lift * 64 tau^3 (1 - tau)^3`` (zero velocity and acceleration at both ends)."""
    tau = np.clip(np.atleast_1d(np.asarray(tau, dtype=float)), 0.0, 1.0)
    bump = 64.0 * tau**3 * (1.0 - tau) ** 3
    return (start + (end - start) * min_jerk(tau)[:, None]
            + lift * bump[:, None] * np.array([0.0, 0.0, 1.0]))


def _placement(root_position: np.ndarray, root_yaw: float) -> tuple[np.ndarray, float]:
    pos = np.asarray(root_position, dtype=float)
    if pos.shape != (3,) or not np.all(np.isfinite(pos)):
        raise ParameterError(f"root_position must be 3 finite numbers (m), got {root_position!r}")
    return pos, check_range("root_yaw", root_yaw, -4 * np.pi, 4 * np.pi)


class StaticPose(HumanMotion):
    """The human holding one pose."""

    def __init__(self, pose: HumanPose | None = None,
                 root_position: ArrayLike = (0.0, 0.0, 0.0), root_yaw: float = 0.0,
                 dims: HumanDimensions | None = None) -> None:
        """``pose`` default :meth:`HumanPose.standing`; the root is the floor point below the
        hips (m), ``root_yaw`` the heading about z (rad)."""
        self.pose = pose if pose is not None else HumanPose.standing()
        self.root_position, self.root_yaw = _placement(root_position, root_yaw)
        self._endpoints = skeleton_for(dims).segment_endpoints(
            self.pose, self.root_position, self.root_yaw)
        self._endpoints.setflags(write=False)
        self._zeros = np.zeros_like(self._endpoints)
        self._zeros.setflags(write=False)

    @property
    def duration(self) -> float:
        """``inf``: the pose is held forever (s)."""
        return float("inf")

    @property
    def repeat_period(self) -> float:
        """A held pose repeats after any time; 1 s is reported."""
        return 1.0

    def reset(self, rng: np.random.Generator) -> None:
        """Nothing to redraw."""

    def endpoints(self, t: float) -> np.ndarray:
        """The pose's (23, 2, 3) end points (m) at any time."""
        return self._endpoints

    def velocities(self, t: float) -> np.ndarray:
        """Zeros (m/s)."""
        return self._zeros


ABSENT_DEPTH = 20.0
"""Where ``human="none"`` parks the human (m below the floor): farther from every robot point than
any sensor threshold or distance margin of the package (0.5 m at most), and out of sight."""


def absent_human() -> StaticPose:
    """The motion of ``human="none"``: no human in the scene.

    The scene keeps its 23 human segments (spaces and the :class:`SafetyState` layout stay the
    same), but they stand still ``ABSENT_DEPTH`` below the floor, so no pair is ever measured
    near, no contact can occur and every filter sees a far, still human. The dissertation's
    reference "no method" was measured this way: without a method and without a human
    (section 3.3.3).
    """
    return StaticPose(HumanPose.standing(), np.array([0.0, 0.0, -ABSENT_DEPTH]), 0.0)


class Table:
    """End points and velocities tabulated on a uniform grid, read by cubic Hermite interpolation.

    ``endpoints(t)`` is C1 and ``velocities(t)`` is its exact derivative. A periodic table
    repeats (its last sample must equal the first); otherwise it holds its first sample before
    ``t = 0`` and its last after ``span``, with zero velocity there.
    """

    def __init__(self, e: np.ndarray, v: np.ndarray, dt: float, periodic: bool) -> None:
        """``e``, ``v``: (n + 1, 23, 2, 3) end points (m) and velocities (m/s) at times
        ``k * dt`` (s), n >= 1. Stored C-contiguous: the compiled lookup reads flat rows."""
        self.e, self.v = np.ascontiguousarray(e, dtype=float), np.ascontiguousarray(v, dtype=float)
        self.dt, self.periodic = float(dt), periodic
        self.n = len(e) - 1
        self.span = self.n * self.dt
        self._zeros = np.zeros(e.shape[1:])

    @classmethod
    def central(cls, e: np.ndarray, dt: float, periodic: bool) -> Table:
        """Table of frames ``e`` with central-difference velocities (one-sided at the ends of a
        non-periodic table; a periodic one wraps, and gets the first frame appended)."""
        if periodic:
            v = (np.roll(e, -1, axis=0) - np.roll(e, 1, axis=0)) / (2.0 * dt)
            return cls(np.concatenate([e, e[:1]]), np.concatenate([v, v[:1]]), dt, True)
        v = np.gradient(e, dt, axis=0, edge_order=1)
        return cls(e, v, dt, False)

    def endpoints(self, t: float) -> np.ndarray:
        """(23, 2, 3) end points (m) at time ``t`` (s) of the table."""
        return table_sample(self.e, self.v, float(t), self.dt, self.periodic, False)

    def velocities(self, t: float) -> np.ndarray:
        """(23, 2, 3) end-point velocities (m/s) at time ``t`` (s): the derivative of
        :meth:`endpoints` (zero before the start and after the end of a non-periodic table)."""
        if not self.periodic and not 0.0 <= t <= self.span:
            return self._zeros
        return table_sample(self.e, self.v, float(t), self.dt, self.periodic, True)


def tabulate_poses(skeleton: Skeleton, poses: Callable[[np.ndarray], np.ndarray], span: float,
                   sample_rate: float, root_position: np.ndarray, root_yaw: float,
                   periodic: bool = False, kinematic_velocities: bool = True) -> Table:
    """Tabulate joint angles ``poses(t)`` ((len(t), N_JOINTS) rad) over ``[0, span]`` (s) at
    about ``sample_rate`` (Hz) through forward kinematics.

    Velocities are central differences through the kinematics (h = 0.1 ms, exact to O(h^2))
    if ``kinematic_velocities``, else central differences of the samples (a third of the
    cost; one-sided at the ends, see :meth:`Table.central`).
    """
    n = max(int(np.ceil(span * sample_rate - 1e-9)), 1)
    dt = span / n
    t = np.arange(n + (0 if periodic and not kinematic_velocities else 1)) * dt

    def fk(times: np.ndarray) -> np.ndarray:
        return skeleton.segment_endpoints(poses(times), root_position, root_yaw)

    if not kinematic_velocities:
        return Table.central(fk(t), dt, periodic)
    return Table(fk(t), (fk(t + _FD_STEP) - fk(t - _FD_STEP)) / (2.0 * _FD_STEP), dt, periodic)


class TabulatedMotion(HumanMotion):
    """A motion read from one :class:`Table` (set ``self.table``); it does not react to the
    robot and has nothing to draw at reset."""

    table: Table

    @property
    def repeat_period(self) -> float | None:
        """The table's span (s) when it repeats, else None."""
        return self.table.span if self.table.periodic else None

    def reset(self, rng: np.random.Generator) -> None:
        """Nothing to draw: the motion is the same every episode."""

    def endpoints(self, t: float) -> np.ndarray:
        """(23, 2, 3) end points (m) at time ``t`` (s)."""
        return self.table.endpoints(t)

    def velocities(self, t: float) -> np.ndarray:
        """(23, 2, 3) end-point velocities (m/s) at time ``t`` (s): the derivative of
        :meth:`endpoints` (zero before the start and after the end of a finite motion)."""
        return self.table.velocities(t)


class _SampledMotion(TabulatedMotion, ABC):
    """Base of the tabulated scripted motions: subclasses give joint angles at times in
    ``[0, span]`` and call :meth:`_tabulate` once their parameters are set."""

    def __init__(self, root_position: np.ndarray, root_yaw: float,
                 dims: HumanDimensions | None, sample_rate: float) -> None:
        self.root_position, self.root_yaw = _placement(root_position, root_yaw)
        self.skeleton: Skeleton = skeleton_for(dims)
        self.sample_rate = check_range("sample_rate", sample_rate, 10.0, 10000.0)

    @abstractmethod
    def poses(self, t: np.ndarray) -> np.ndarray:
        """(len(t), N_JOINTS) joint angles (rad) at times ``t`` (s)."""

    def _tabulate(self, span: float, periodic: bool) -> None:
        """Tabulate ``[0, span]`` (s); a periodic motion repeats it, else holds its last pose."""
        self.span, self.periodic = span, periodic
        self.table = tabulate_poses(self.skeleton, self.poses, span, self.sample_rate,
                                    self.root_position, self.root_yaw, periodic)


class BallTaskMotion(_SampledMotion):
    """The scripted human of the dissertation's setups (section 3.3.5): it moves balls between
    three boxes on the table, one move per metronome beat (``period``, 1 s).

    Each move takes the whole beat: the palm centre follows a minimum-jerk path from one box to the
    next (``grasp_height`` above the box top) with a vertical bump of height ``lift`` in the middle
    (``64 tau^3 (1 - tau)^3``, zero velocity and acceleration at both ends), and the arm follows it
    by :meth:`Skeleton.reach`; all other joints keep ``rest_pose``.

    - One arm: its hand visits boxes 0 -> 1 -> 2 -> 1 -> 0 -> ... (cycle of 4 beats), in the order
      given.
    - Two arms: the boxes are sorted from the human's right to its left; the right hand shuttles
      between the right and middle boxes and the left hand between the middle and left boxes, both
      moving on every beat in the same direction, so the hands never meet (right hand at the middle
      box while the left is at the left box). Cycle of 2 beats.

    At ``t = k * period`` the hand(s) are at their k-th box.
    """

    def __init__(self, root_position: np.ndarray, root_yaw: float, boxes: np.ndarray,
                 arms: Sequence[str] = ("right",), period: float = 1.0,
                 rest_pose: HumanPose | None = None, lift: float = 0.10,
                 grasp_height: float = 0.05, dims: HumanDimensions | None = None,
                 sample_rate: float = 100.0,
                 idle_pose: Mapping[str, float] | None = None) -> None:
        """
        Args:
            root_position: floor point below the hips (m); root_yaw: heading about z (rad).
            boxes: (3, 3) world positions of the tops of the three boxes (m).
            arms: ("right",), ("left",) or ("right", "left").
            period: duration of one move (s).
            rest_pose: the pose of every joint the task does not drive (default: standing,
                leaning forward, half from the hips and half in the spine, in steps of 5 deg up to
                60 deg, just enough for every box to be reached with the elbow bent >= 20 deg; an
                idle arm hangs plumb).
            lift: height of the bump between boxes (m); grasp_height: palm centre above the box
                top at the boxes (m).
            idle_pose: joint angles (rad, e.g. ``{"right_shoulder_abduction": 0.3}``) set over
                the rest pose; only joints the task does not drive (a layout's idle arm).

        Raises:
            ParameterError: bad shapes or ranges, or a box (or the lift above it) out of reach.
        """
        super().__init__(root_position, root_yaw, dims, sample_rate)
        boxes = np.asarray(boxes, dtype=float)
        if boxes.shape != (3, 3) or not np.all(np.isfinite(boxes)):
            raise ParameterError(f"boxes must be a finite (3, 3) array of box tops (m), got "
                                 f"shape {boxes.shape}")
        arms = tuple(arms)
        if not arms or len(set(arms)) != len(arms) or len(arms) > 2:
            raise ParameterError(f"arms must be ('right',), ('left',) or ('right', 'left'), got "
                                 f"{arms!r}")
        for arm in arms:
            check_choice("arm side", arm, SIDES)
        self.arms = tuple(side for side in SIDES if side in arms)
        self.period = check_range("period", period, 0.1, 60.0)
        self.lift = check_range("lift", lift, 0.0, 0.5)
        self.grasp_height = check_range("grasp_height", grasp_height, -0.2, 0.5)
        self.boxes = boxes
        self.targets = boxes + np.array([0.0, 0.0, self.grasp_height])
        if len(self.arms) == 1:
            self.sequences: dict[str, tuple[int, ...]] = {self.arms[0]: (0, 1, 2, 1)}
        else:
            c, s = np.cos(self.root_yaw), np.sin(self.root_yaw)
            lateral = (boxes[:, 1] - self.root_position[1]) * c - (
                boxes[:, 0] - self.root_position[0]) * s  # y in the human's frame
            right, middle, left = np.argsort(lateral)
            self.sequences = {"right": (int(right), int(middle)), "left": (int(middle), int(left))}
        self.rest_pose = rest_pose if rest_pose is not None else self._leaning_pose()
        if idle_pose:
            driven = [n for n in idle_pose for side in self.arms if n.startswith(f"{side}_")
                      and n.split("_", 1)[1].startswith(("shoulder", "elbow", "wrist",
                                                        "forearm"))]
            if driven:
                raise ParameterError(f"idle_pose sets joints of a moving arm: {driven}")
            self.rest_pose = self.rest_pose.replace(**dict(idle_pose))
        for side, sequence in self.sequences.items():
            used = sorted(set(sequence))
            lifted = self.targets[used] + np.array([0.0, 0.0, self.lift])  # tops of the bumps
            try:
                self.skeleton.reach(side, np.concatenate([self.targets[used], lifted]),
                                    self.rest_pose, self.root_position, self.root_yaw)
            except ParameterError as err:
                raise ParameterError(f"BallTaskMotion: the {side} hand cannot reach boxes "
                                     f"{used} ({grasp_height} m above their tops, lift "
                                     f"{lift} m): {err}") from None
        self._tabulate(self.period * len(self.sequences[self.arms[0]]), periodic=True)

    def _leaning_pose(self) -> HumanPose:
        """Standing pose with the least forward lean (5 deg steps) that reaches every box."""
        for lean in np.radians(np.arange(0.0, 61.0, 5.0)):
            pose = HumanPose.standing().replace(  # idle arms hang plumb
                pelvis_tilt=lean / 2, trunk_flexion=lean / 2, right_shoulder_flexion=lean,
                left_shoulder_flexion=lean)
            try:
                bent = [self.skeleton.reach(side, self.targets[list(sequence)], pose,
                                            self.root_position, self.root_yaw)[
                                                f"{side}_elbow_flexion"]
                        for side, sequence in self.sequences.items()]
            except ParameterError:
                continue
            if np.min(bent) >= np.radians(20.0):
                break
        return pose  # at worst the steepest lean; __init__ then reports what is out of reach

    @property
    def duration(self) -> float:
        """``inf``: the task repeats (s)."""
        return float("inf")

    def hand_targets(self, side: str, t: np.ndarray) -> np.ndarray:
        """(len(t), 3) palm-centre path (m) of hand ``side`` at times ``t`` (s)."""
        sequence = np.array(self.sequences[check_choice("moving arm", side, self.sequences)])
        t = np.atleast_1d(np.asarray(t, dtype=float))
        beat = np.floor(t / self.period)
        start = self.targets[sequence[beat.astype(int) % len(sequence)]]
        end = self.targets[sequence[(beat.astype(int) + 1) % len(sequence)]]
        return ball_path(start, end, t / self.period - beat, self.lift)

    def poses(self, t: np.ndarray) -> np.ndarray:
        """(len(t), N_JOINTS) joint angles (rad) at times ``t`` (s)."""
        pose = HumanPose(np.broadcast_to(self.rest_pose.q, (len(t), self.rest_pose.q.size)))
        for side in self.arms:
            pose = self.skeleton.reach(side, self.hand_targets(side, t), pose,
                                       self.root_position, self.root_yaw)
        return pose.q


class KeyframeMotion(_SampledMotion):
    """Joint-space motion through keyframe poses: from each keyframe to the next on a
    minimum-jerk time scaling (at rest at every keyframe), holding the first pose before
    ``times[0]`` and the last after ``times[-1]``. Build keyframes with :meth:`HumanPose.replace`
    or :meth:`Skeleton.reach` (e.g. a hand moving toward a point)."""

    def __init__(self, poses: Sequence[HumanPose], times: Sequence[float],
                 root_position: ArrayLike = (0.0, 0.0, 0.0), root_yaw: float = 0.0,
                 dims: HumanDimensions | None = None, sample_rate: float = 100.0) -> None:
        """``poses`` at ``times`` (s, increasing, the first >= 0); root as :class:`StaticPose`."""
        super().__init__(root_position, root_yaw, dims, sample_rate)
        self.keyframes = np.array([p.q for p in poses])
        self.times = np.asarray(times, dtype=float)
        if len(self.keyframes) < 1 or self.times.shape != (len(self.keyframes),):
            raise ParameterError(f"KeyframeMotion needs one time per pose, got {len(poses)} "
                                 f"poses and {self.times.size} times")
        if self.times[0] < 0 or np.any(np.diff(self.times) <= 0):
            raise ParameterError(f"times must be increasing and >= 0 (s), got "
                                 f"{self.times.tolist()}")
        self._tabulate(max(float(self.times[-1]), 1.0 / self.sample_rate), periodic=False)

    @property
    def duration(self) -> float:
        """Time of the last keyframe (s)."""
        return float(self.times[-1])

    def poses(self, t: np.ndarray) -> np.ndarray:
        """(len(t), N_JOINTS) joint angles (rad) at times ``t`` (s)."""
        t = np.asarray(t, dtype=float)
        if len(self.times) == 1:
            return np.broadcast_to(self.keyframes[0], (len(t), self.keyframes.shape[1]))
        i = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 2)
        tau = (t - self.times[i]) / (self.times[i + 1] - self.times[i])
        s = min_jerk(tau)[:, None]
        return self.keyframes[i] + (self.keyframes[i + 1] - self.keyframes[i]) * s
