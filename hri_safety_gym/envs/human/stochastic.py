"""The stochastic human of the setups: the metronome ball task with human variability.

:class:`StochasticBallTaskMotion` moves balls between the three boxes of a setup like
:class:`~hri_safety_gym.envs.human.motion.BallTaskMotion`, but everything that varies is drawn
from the generator given to :meth:`~StochasticBallTaskMotion.reset`: the start box and the box
order (each next box drawn among the other two), the timing of every move relative to the beat,
its duration, pauses at a box, and irruptions into the robot's workspace toward the robot's current
target (the situation the Withdrawal strategy is for). Rates and ranges are
:class:`StochasticHumanParams`.

The motion is generated lazily, one action (a move, or an irruption: out, hold, back) at a time
as the queried time passes the end of the last one, each tabulated through the arm's inverse
kinematics like the scripted task (:func:`~hri_safety_gym.envs.human.motion.tabulate_poses`), so
``endpoints(t)`` costs one Hermite interpolation. The draws come from a private generator seeded
from ``rng`` at reset: an episode depends only on the state of ``rng`` at reset and on the robot
targets passed to :meth:`~StochasticBallTaskMotion.observe`.

Human limits: natural reaches peak at about 1.5 m/s hand speed and 9 m/s^2 hand acceleration
(minimum-jerk reaching, Flash & Hogan 1985: a 0.4 m reach in 0.5 s peaks at 1.875 d / T =
1.5 m/s and 5.77 d / T^2 = 9.2 m/s^2; see docs/human_motion.md). Every action's palm path is checked
against ``max_hand_speed`` / ``max_hand_acceleration`` and slowed down (its duration lengthened)
where it would exceed them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, fields, replace
from typing import NamedTuple

import numpy as np

from hri_safety_gym.envs.human.motion import (
    BallTaskMotion,
    HumanMotion,
    Table,
    ball_path,
    min_jerk,
    tabulate_poses,
)
from hri_safety_gym.envs.human.segments import SEGMENTS, HumanDimensions
from hri_safety_gym.envs.human.skeleton import ELBOW_RANGE, HumanPose, Skeleton, joint_index
from hri_safety_gym.errors import ParameterError, UnknownNameError, check_range

MIN_IRRUPTION = 0.05
"""Shortest irruption (m): a reach that would move the hand less is not made."""

MAX_IRRUPTION_RATE = 60.0
"""Highest ``irruption_rate`` (per minute): one irruption per beat of the 1 s metronome, a hurried
person reaching into the robot's workspace between every ball. More could not be made anyway:
at the hand limits (1.5 m/s, 9 m/s^2) a 0.45 m irruption out and back takes at least 1.14 s, so
full reaches saturate near 50 a minute (see :class:`StochasticHumanParams`)."""

_REACH_MARGIN = (1.10, 0.97)  # factors on the arm's shortest and longest palm distance


def reach_shell(skeleton: Skeleton, pose: HumanPose, arm: str) -> tuple[float, float]:
    """Shortest and longest palm distance (m) from the shoulder joint of ``arm`` that the arm
    reaches with the wrist and forearm angles of ``pose``, with margins (``_REACH_MARGIN``:
    10 % beyond the most bent elbow, 3 % short of the straight arm), so that targets between
    them are solved by :meth:`~hri_safety_gym.envs.human.skeleton.Skeleton.reach` away from
    the elbow's limits."""
    ua = SEGMENTS.index(arm.capitalize() + "UpperArm")
    # palm distance from the shoulder with the elbow straight and most bent
    bent = np.repeat(pose.q[None], 2, axis=0)
    bent[:, joint_index(f"{arm}_elbow_flexion")] = ELBOW_RANGE
    palm = skeleton.palm_position(skeleton.segment_endpoints(bent), arm)
    origin = skeleton.frames(bent)[1][:, ua]
    far, near = np.linalg.norm(palm - origin, axis=-1)
    return _REACH_MARGIN[0] * near, _REACH_MARGIN[1] * far


def _check_interval(name: str, value: Sequence[float], low: float, high: float
                    ) -> tuple[float, float]:
    if len(value) != 2:
        raise ParameterError(f"{name} must be a (low, high) pair, got {value!r}")
    a, b = (check_range(name, v, low, high) for v in value)
    if a > b:
        raise ParameterError(f"{name} must have low <= high, got {value!r}")
    return a, b


@dataclass(frozen=True)
class StochasticHumanParams:
    """Variability of the stochastic ball-task human (SI units).

    Attributes:
        move_duration: range (s) of the duration of one box-to-box move, drawn uniformly per
            move. Default (0.6, 1.0): the scripted human fills the 1 s beat; a person keeping to
            a metronome finishes early and waits at the box. 0.6 s keeps the longest move of
            the setups (0.32 m) below 1.0 m/s.
        timing_jitter: standard deviation (s) of a move's start about its beat (Gaussian,
            clipped to 2 sigma and a quarter of the beat). Default 0.05 s: the scatter of
            synchronisation with a metronome is a few tens of ms (Repp 2005, Psychon. Bull. Rev.
            12(6)); a move never starts before the hand has arrived.
        pause_probability: chance that the hand rests at a box before a move (skipping beats).
            Default 0.1 (a choice: a pause about every 10 moves).
        pause_duration: range (s) of a pause, uniform. Default (1.0, 3.0) (a choice).
        irruption_rate: irruptions per minute, a Poisson process; each starts when the hand is
            next at rest at a box. Default 2 per minute (a choice: about 13 in a 400 s episode).
            0 disables them; at most :data:`MAX_IRRUPTION_RATE` (60, a hurried person: one per
            beat). An irruption takes out + hold + back (1.3 to 2.6 s with the defaults), so
            from about 30 a minute on they come due faster than they end: they queue, and each
            starts the moment the hand is back at its box (the ball task then nearly stops).
            Back to back they keep the hand limits, since every action starts and ends with the
            palm at rest at a box (zero velocity and acceleration); the realised rate saturates
            at one per irruption span (about 30 a minute with the defaults, about 50 with
            ``irruption_duration=(0.1, 0.2)`` and ``irruption_hold=(0.0, 0.1)``, whose
            durations the limits lengthen to about 0.57 s for a 0.45 m reach).
        irruption_reach: how far (m) the hand travels from its box toward the robot's target.
            Default 0.45 m (about a natural 0.4 m reach, see the module docstring).
        irruption_margin: the hand stops at least this far (m) short of the target. Default
            0.05 m.
        irruption_duration: range (s) of the reach out and, drawn again, of the way back.
            Default (0.5, 0.8): a 0.4 m reach takes about 0.5 s (module docstring).
        irruption_hold: range (s) of the hold at the end of the reach. Default (0.3, 1.0).
        max_hand_speed: palm speed limit (m/s), default 1.5 (module docstring).
        max_hand_acceleration: palm acceleration limit (m/s^2), default 9 (module docstring).
    """

    move_duration: tuple[float, float] = (0.6, 1.0)
    timing_jitter: float = 0.05
    pause_probability: float = 0.1
    pause_duration: tuple[float, float] = (1.0, 3.0)
    irruption_rate: float = 2.0
    irruption_reach: float = 0.45
    irruption_margin: float = 0.05
    irruption_duration: tuple[float, float] = (0.5, 0.8)
    irruption_hold: tuple[float, float] = (0.3, 1.0)
    max_hand_speed: float = 1.5
    max_hand_acceleration: float = 9.0

    def __post_init__(self) -> None:
        for name, low, high in (("move_duration", 0.1, 10.0), ("pause_duration", 0.0, 60.0),
                                ("irruption_duration", 0.1, 10.0),
                                ("irruption_hold", 0.0, 60.0)):
            object.__setattr__(self, name, _check_interval(name, getattr(self, name), low,
                                                           high))
        for name, low, high in (("timing_jitter", 0.0, 1.0), ("pause_probability", 0.0, 1.0),
                                ("irruption_rate", 0.0, MAX_IRRUPTION_RATE),
                                ("irruption_reach", 0.0, 1.5),
                                ("irruption_margin", 0.0, 0.5), ("max_hand_speed", 0.1, 5.0),
                                ("max_hand_acceleration", 0.5, 50.0)):
            object.__setattr__(self, name, check_range(name, getattr(self, name), low, high))

    @classmethod
    def build(cls, params: StochasticHumanParams | None = None, **overrides: object
              ) -> StochasticHumanParams:
        """``params`` (default: the defaults) with ``overrides`` by field name.

        Raises:
            UnknownNameError: an override is not a field (the valid names are listed).
        """
        names = [f.name for f in fields(cls)]
        for name in overrides:
            if name not in names:
                raise UnknownNameError("stochastic human parameter", name, names)
        return replace(params if params is not None else cls(), **overrides)


class Action(NamedTuple):
    """One generated action of the stochastic human (times in s from the episode start, m).

    ``kind`` is "move" (box ``box`` -> box ``to``) or "irruption" (from box ``box`` toward
    ``target``, holding at ``point``, back to the same box). The hand is at rest at ``box``
    from the end of the previous action until ``start``.
    """

    kind: str
    start: float
    end: float
    box: int
    to: int
    point: np.ndarray | None = None
    target: np.ndarray | None = None


class StochasticBallTaskMotion(HumanMotion):
    """The ball task of the setups with random box order, timing, pauses, speeds and irruptions.

    One arm moves (the setups' ball task uses one). At rest between actions the palm is
    ``grasp_height`` above a box top; moves follow the scripted path (minimum-jerk with a
    ``lift`` bump, :func:`~hri_safety_gym.envs.human.motion.ball_path`), the other joints keep
    the scripted task's ``rest_pose``. An irruption reaches in a straight minimum-jerk line from
    the box toward the robot's latest observed target (``default_target`` until
    :meth:`observe` is called), ``irruption_reach`` far but ``irruption_margin`` short of the
    target and within the arm's reach, holds, and returns to the box; the task then goes on at
    the next beat.
    """

    def __init__(self, root_position: np.ndarray, root_yaw: float, boxes: np.ndarray, *,
                 default_target: np.ndarray, arm: str = "right", period: float = 1.0,
                 params: StochasticHumanParams | None = None, rest_pose: HumanPose | None = None,
                 lift: float = 0.10, grasp_height: float = 0.05,
                 dims: HumanDimensions | None = None, sample_rate: float = 100.0,
                 idle_pose: Mapping[str, float] | None = None,
                 **overrides: float | tuple[float, float]) -> None:
        """
        Args:
            root_position, root_yaw, boxes, period, rest_pose, lift, grasp_height, dims,
                sample_rate, idle_pose: as :class:`~hri_safety_gym.envs.human.motion.BallTaskMotion`
                (period: the metronome beat, s).
            default_target: (3,) world point (m) irruptions head for until :meth:`observe` is
                called (e.g. the centroid of the robot's targets).
            arm: the moving arm, "right" or "left".
            params: rates and ranges; ``overrides`` replace single fields by name (e.g.
                ``irruption_rate=4.0``).

        Raises:
            ParameterError: bad shapes or ranges, or boxes out of reach.
            UnknownNameError: an unknown override or arm.
        """
        self.params = StochasticHumanParams.build(params, **overrides)
        self.task = BallTaskMotion(root_position, root_yaw, boxes, arms=(arm,), period=period,
                                   rest_pose=rest_pose, lift=lift, grasp_height=grasp_height,
                                   dims=dims, sample_rate=sample_rate, idle_pose=idle_pose)
        target = np.asarray(default_target, dtype=float)
        if target.shape != (3,) or not np.all(np.isfinite(target)):
            raise ParameterError(f"default_target must be 3 finite numbers (m), got "
                                 f"{default_target!r}")
        self.default_target = target
        self.arm = arm
        task = self.task
        ua = SEGMENTS.index(arm.capitalize() + "UpperArm")
        sk = task.skeleton
        self._shoulder = sk.frames(task.rest_pose, task.root_position, task.root_yaw)[1][ua]
        self._reach_shell = reach_shell(sk, task.rest_pose, arm)
        self.actions: list[Action] = []
        self._tables: list[Table] = []
        self.reset(np.random.default_rng(0))

    @property
    def duration(self) -> float:
        """``inf``: the task goes on (s)."""
        return float("inf")

    @property
    def targets(self) -> np.ndarray:
        """(3, 3) palm positions (m) at rest over the boxes."""
        return self.task.targets

    # ------------------------------------------------------------------ episode
    def reset(self, rng: np.random.Generator) -> None:
        """Start a new episode drawn from ``rng`` (one draw seeds a private generator)."""
        self._rng = np.random.default_rng(int(rng.integers(0, 2**63 - 1)))
        self._observed: np.ndarray | None = None
        self._box = int(self._rng.integers(3))
        self._beat = -1
        self._next_irruption = self._irruption_interval()
        self.actions.clear()
        self._tables.clear()
        self._i = 0
        self._extend()

    def observe(self, robot_target: np.ndarray, robot_ee: np.ndarray) -> None:
        """Remember the robot's current target (3,) (world, m); irruptions head for the latest
        one when they start. ``robot_ee`` is not used."""
        self._observed = np.array(robot_target, dtype=float)

    def endpoints(self, t: float) -> np.ndarray:
        """(23, 2, 3) end points (m) at time ``t`` (s)."""
        i = self._locate(t)
        return self._tables[i].endpoints(t - self.actions[i].start)

    def velocities(self, t: float) -> np.ndarray:
        """(23, 2, 3) end-point velocities (m/s) at time ``t`` (s)."""
        i = self._locate(t)
        return self._tables[i].velocities(t - self.actions[i].start)

    def _locate(self, t: float) -> int:
        """Index of the action whose span (from the previous action's end) holds ``t``."""
        i = self._i
        while t > self.actions[i].end:
            i += 1
            if i == len(self.actions):
                self._extend()
        while i > 0 and t <= self.actions[i - 1].end:
            i -= 1
        self._i = i
        return i

    # ------------------------------------------------------------------ generation
    def _irruption_interval(self) -> float:
        rate = self.params.irruption_rate
        return float(self._rng.exponential(60.0 / rate)) if rate > 0 else math.inf

    def _extend(self) -> None:
        """Append the next action, starting when the hand is at rest after the last one."""
        now = self.actions[-1].end if self.actions else 0.0
        if self._next_irruption <= now:
            self._next_irruption += self._irruption_interval()
            if self._add_irruption(now):
                return
        p, rng, period = self.params, self._rng, self.task.period
        rest = now
        if rng.random() < p.pause_probability:
            rest += float(rng.uniform(*p.pause_duration))
        # the next beat, or the one nearest to the end of a pause or of a late arrival
        self._beat = max(self._beat + 1, math.ceil(rest / period - 0.5))
        bound = min(2.0 * p.timing_jitter, period / 4.0)
        jitter = float(np.clip(rng.normal(0.0, p.timing_jitter), -bound, bound))
        start = max(self._beat * period + jitter, rest)
        box, to = self._box, (self._box + 1 + int(rng.integers(2))) % 3
        a, b, lift = self.targets[box], self.targets[to], self.task.lift

        def path(tau: np.ndarray) -> np.ndarray:
            return ball_path(a, b, tau, lift)

        duration = self._limited(path, float(rng.uniform(*p.move_duration)))
        self._append(Action("move", start, start + duration, box, to),
                     lambda t: path(t / duration), duration)
        self._box = to

    def _add_irruption(self, start: float) -> bool:
        """Append an irruption from the current box; False if the target leaves no room."""
        p, rng = self.params, self._rng
        target = self._observed if self._observed is not None else self.default_target
        home = self.targets[self._box]
        gap = float(np.linalg.norm(target - home))
        if gap < 1e-9:
            return False
        u = (target - home) / gap
        distance = min(p.irruption_reach, gap - p.irruption_margin, self._line_reach(home, u))
        if distance < MIN_IRRUPTION:
            return False
        point = home + distance * u

        def out(tau: np.ndarray) -> np.ndarray:
            return home + (point - home) * min_jerk(tau)[:, None]

        t_out = self._limited(out, float(rng.uniform(*p.irruption_duration)))
        t_back = self._limited(out, float(rng.uniform(*p.irruption_duration)))
        hold = float(rng.uniform(*p.irruption_hold))

        def path(t: np.ndarray) -> np.ndarray:
            back = out(1.0 - (t - t_out - hold) / t_back)
            return np.where((t < t_out + hold)[:, None], out(t / t_out), back)

        span = t_out + hold + t_back
        self._append(Action("irruption", start, start + span, self._box, self._box, point,
                            target.copy()), path, span)
        return True

    def _append(self, action: Action, path: Callable[[np.ndarray], np.ndarray],
                span: float) -> None:
        task = self.task

        def poses(t: np.ndarray) -> np.ndarray:
            return task.skeleton.reach(self.arm, path(t), task.rest_pose, task.root_position,
                                       task.root_yaw).q

        self._tables.append(tabulate_poses(task.skeleton, poses, span, task.sample_rate,
                                           task.root_position, task.root_yaw,
                                           kinematic_velocities=False))
        self.actions.append(action)

    def _limited(self, path: Callable[[np.ndarray], np.ndarray], duration: float) -> float:
        """``duration`` (s), lengthened if needed so the palm path ``path(tau)``, tau in
        [0, 1], stays within the speed and acceleration limits."""
        tau = np.linspace(0.0, 1.0, 401)
        d1 = np.gradient(path(tau), tau, axis=0)
        d2 = np.gradient(d1, tau, axis=0)
        p = self.params
        shortest = max(np.linalg.norm(d1, axis=1).max() / p.max_hand_speed,
                       math.sqrt(np.linalg.norm(d2, axis=1).max() / p.max_hand_acceleration))
        return max(duration, 1.01 * shortest)

    def _line_reach(self, start: np.ndarray, u: np.ndarray) -> float:
        """Longest distance (m) along unit ``u`` from ``start`` that keeps the palm within the
        arm's reach (between the shortest and longest palm distance from the shoulder, with
        margins); 0 if ``start`` is not."""
        near, far = self._reach_shell
        w = start - self._shoulder
        b, c = float(w @ u), float(w @ w)
        if not near**2 <= c <= far**2:
            return 0.0
        limit = -b + math.sqrt(b * b - c + far**2)
        if b < 0 and c - b * b < near**2:  # the line passes closer to the shoulder than near
            limit = min(limit, -b - math.sqrt(b * b - c + near**2))
        return limit
