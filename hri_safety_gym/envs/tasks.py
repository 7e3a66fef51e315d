"""Robot tasks: joint-space trajectories, inverse kinematics (mink) and the placement task.

The scripted robot follows a joint-space trajectory ``q(t)`` (Algorithm 1's input). Between two
configurations it moves on a minimum-jerk profile: every joint starts and stops at zero velocity
and acceleration. Target configurations come from inverse kinematics solved with mink.
"""

from __future__ import annotations

import abc
import bisect
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import mujoco
import numpy as np

from hri_safety_gym.envs.kernels import distance
from hri_safety_gym.envs.robot import ARM_JOINTS, COMMANDED_JOINTS, build_robot, home_configuration
from hri_safety_gym.errors import ParameterError, check_range


def minimum_jerk(tau: np.ndarray | float) -> np.ndarray:
    """Minimum-jerk blend 10 tau^3 - 15 tau^4 + 6 tau^5 of a phase tau in [0, 1] (clipped)."""
    tau = np.clip(tau, 0.0, 1.0)
    return tau**3 * (10.0 + tau * (-15.0 + 6.0 * tau))


@dataclass(frozen=True)
class JointTrajectory:
    """Piecewise minimum-jerk trajectory through joint-space waypoints.

    The trajectory holds ``waypoints[0]`` for ``start_hold`` s, then for each i moves from waypoint
    i to i+1 in ``move_durations[i]`` s and holds the new waypoint for ``dwell`` s.

    Attributes:
        waypoints: (w, k) joint configurations (rad).
        move_durations: (w - 1,) duration of each move (s).
        dwell: hold time at each reached waypoint (s).
        start_hold: hold time at the first waypoint before the first move (s).
    """

    waypoints: np.ndarray
    move_durations: np.ndarray
    dwell: float = 0.0
    start_hold: float = 0.0

    def __post_init__(self) -> None:
        wp = np.asarray(self.waypoints, dtype=float)
        md = np.asarray(self.move_durations, dtype=float)
        if wp.ndim != 2 or len(wp) < 2:
            raise ParameterError(f"waypoints must have shape (w >= 2, k), got {wp.shape}")
        if md.shape != (len(wp) - 1,) or np.any(md <= 0) or not np.all(np.isfinite(md)):
            raise ParameterError(
                f"move_durations must be {len(wp) - 1} positive finite durations (s)")
        check_range("dwell", self.dwell, 0.0, np.inf)
        check_range("start_hold", self.start_hold, 0.0, np.inf)
        segment = md + self.dwell
        starts = self.start_hold + np.concatenate([[0.0], np.cumsum(segment)[:-1]])
        for name, value in (("waypoints", wp), ("move_durations", md), ("_starts", starts),
                            ("_deltas", np.diff(wp, axis=0))):
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "_start_list", starts.tolist())
        object.__setattr__(self, "_duration_list", md.tolist())

    @property
    def duration(self) -> float:
        """Total duration (s), including the last dwell."""
        return float(self._starts[-1] + self.move_durations[-1] + self.dwell)

    @property
    def n_joints(self) -> int:
        """Number k of joints."""
        return self.waypoints.shape[1]

    def segment_index(self, t: float) -> int:
        """Index of the move that is under way (or last finished) at time ``t`` (s)."""
        return min(max(bisect.bisect_right(self._start_list, t) - 1, 0),
                   len(self.move_durations) - 1)

    def __call__(self, t: float) -> np.ndarray:
        """Joint configuration q(t) (rad); held at the ends outside [0, duration]."""
        i = self.segment_index(t)
        tau = min(max((t - self._start_list[i]) / self._duration_list[i], 0.0), 1.0)
        blend = tau**3 * (10.0 + tau * (-15.0 + 6.0 * tau))  # minimum_jerk(tau), scalar
        return self.waypoints[i] + blend * self._deltas[i]


def move_duration(distance: float, peak_speed: float, min_duration: float) -> float:
    """Duration (s) of a minimum-jerk move of ``distance`` m whose peak speed is ``peak_speed``.

    A minimum-jerk profile peaks at 1.875 times its mean speed.
    """
    return max(min_duration, 1.875 * distance / peak_speed)


@dataclass(frozen=True)
class IKSettings:
    """Settings of the inverse kinematics (mink, differential IK iterated to convergence).

    Attributes:
        max_iterations: iteration cap.
        tolerance: position error at which to stop (m).
        dt: integration step of the differential IK (s).
        posture_cost: weight of the posture regulariser toward the seed configuration.
        damping: Levenberg-Marquardt damping of the QP.
    """

    max_iterations: int = 400
    tolerance: float = 5e-4
    dt: float = 0.05
    posture_cost: float = 1e-3
    damping: float = 1e-4


def solve_position_ik(model, site: str, target: np.ndarray, joints: Sequence[str],
                      seed: np.ndarray, settings: IKSettings = IKSettings()) -> np.ndarray:
    """Joint positions (model.nq,) that put ``site`` at ``target`` moving only ``joints``.

    Uses mink (differential IK with joint limits, solved by daqp); all other dofs are frozen at
    ``seed``. Orientation is free.

    Raises:
        ParameterError: when the target is not reached within the tolerance (unreachable).
    """
    import mink

    movable = {int(model.jnt_dofadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)])
               for j in joints}
    frozen = [i for i in range(model.nv) if i not in movable]
    configuration = mink.Configuration(model, q=np.array(seed, dtype=float))
    task = mink.FrameTask(site, "site", position_cost=1.0, orientation_cost=0.0)
    task.set_target(mink.SE3.from_translation(np.asarray(target, dtype=float)))
    posture = mink.PostureTask(model, cost=settings.posture_cost)
    posture.set_target(np.array(seed, dtype=float))
    constraints = [mink.DofFreezingTask(model, dof_indices=frozen)] if frozen else None
    limits = [mink.ConfigurationLimit(model)]
    error = np.inf
    for _ in range(settings.max_iterations):
        velocity = mink.solve_ik(configuration, [task, posture], settings.dt, "daqp",
                                 damping=settings.damping, limits=limits,
                                 constraints=constraints)
        configuration.integrate_inplace(velocity, settings.dt)
        error = float(np.linalg.norm(configuration.get_transform_frame_to_world(
            site, "site").translation() - target))
        if error < settings.tolerance:
            return configuration.q.copy()
    raise ParameterError(f"IK: target {np.round(target, 3).tolist()} for site {site!r} is not "
                         f"reachable (residual {error:.3f} m after {settings.max_iterations} "
                         "iterations)")


@dataclass(frozen=True)
class PlacementTaskParams:
    """The robot task of the HRI scenarios (section 3.3.5).

    Attributes:
        n_placements: placements per episode (30 in the dissertation).
        tolerance: the end-effector counts as placed within this distance of the target (m).
        peak_speed: nominal peak end-effector speed of the scripted moves (m/s); above
            V_safe = 0.25 m/s so that the safety methods matter.
        min_move_duration: shortest move (s).
        dwell: time the scripted trajectory holds each target (s).
        progress_gain: reward per metre the end-effector approaches its target (1/m).
        placement_bonus: reward per placement.
    """

    n_placements: int = 30
    tolerance: float = 0.02
    peak_speed: float = 0.5
    min_move_duration: float = 0.4
    dwell: float = 0.3
    progress_gain: float = 10.0
    placement_bonus: float = 1.0

    def __post_init__(self) -> None:
        if not 1 <= int(self.n_placements) <= 10_000:
            raise ParameterError(f"n_placements must be in [1, 10000], got {self.n_placements}")
        check_range("tolerance", self.tolerance, 0.0, 0.2, low_open=True)
        check_range("peak_speed", self.peak_speed, 0.0, 3.0, low_open=True)
        check_range("min_move_duration", self.min_move_duration, 0.0, 10.0, low_open=True)
        check_range("dwell", self.dwell, 0.0, 10.0)
        check_range("progress_gain", self.progress_gain, 0.0, 1e3)
        check_range("placement_bonus", self.placement_bonus, 0.0, 1e3)


def target_sequence(rng: np.random.Generator, n_targets: int, n_placements: int) -> np.ndarray:
    """Random target indices (n_placements,) among ``n_targets``, never the same one twice in a row.

    The dissertation chooses the 30 targets at random among five; a repeat would be a move of
    length zero, so consecutive repeats are excluded.
    """
    seq = np.empty(n_placements, dtype=int)
    seq[0] = rng.integers(n_targets)
    for i in range(1, n_placements):
        step = rng.integers(1, n_targets)
        seq[i] = (seq[i - 1] + step) % n_targets
    return seq


class RobotTask(abc.ABC):
    """A robot task: a reference trajectory for the scripted robot, progress and termination.

    Attributes:
        end_effector: the robot point that does the task ("r_ee" or "l_ee").
        trajectory: the scripted reference q(t) of the current episode (set by :meth:`reset`).
    """

    end_effector: str = "r_ee"
    trajectory: JointTrajectory

    @abc.abstractmethod
    def reset(self, rng: np.random.Generator, home: np.ndarray) -> np.ndarray:
        """Start an episode; return the robot's initial commanded-joint configuration (rad)."""

    @abc.abstractmethod
    def update(self, ee_position: np.ndarray, q: np.ndarray) -> None:
        """Account for the robot's state after a control step (end-effector in m, joints in rad)."""

    @property
    @abc.abstractmethod
    def target(self) -> np.ndarray:
        """Where the end-effector should go now (3,) in m."""

    @property
    @abc.abstractmethod
    def progress(self) -> float:
        """Fraction of the task done, in [0, 1]."""

    @property
    def done(self) -> bool:
        """True once the task is complete (the episode terminates)."""
        return self.progress >= 1.0

    @abc.abstractmethod
    def reward_terms(self) -> dict[str, float]:
        """Task reward terms of the last control step (``progress``, ``placement``)."""


class PlacementTask(RobotTask):
    """Place the end-effector ``n_placements`` times at targets drawn among a few positions.

    The section 3.3.5 task. The target sequence is drawn from the env's ``np_random`` at reset; a
    placement counts when the end-effector comes within ``tolerance`` of the current target, and
    the next target becomes current. Reward terms: ``progress``, ``progress_gain`` per metre the
    end-effector came closer to the current target in the step, and ``placement``,
    ``placement_bonus`` per placement.

    Args:
        configurations: (t, k) joint configurations (rad) that put the end-effector on each target.
        targets: (t, 3) target positions (m).
        home_position: end-effector position (m) in the home configuration (sets the duration of
            the first move).
        params: task parameters.
    """

    def __init__(self, configurations: np.ndarray, targets: np.ndarray,
                 home_position: np.ndarray, params: PlacementTaskParams = PlacementTaskParams(),
                 end_effector: str = "r_ee") -> None:
        self.home_position = np.asarray(home_position, dtype=float)
        self.configurations = np.asarray(configurations, dtype=float)
        self.targets = np.asarray(targets, dtype=float)
        if self.configurations.shape[0] != self.targets.shape[0] or self.targets.shape[0] < 2:
            raise ParameterError("PlacementTask needs >= 2 targets with one configuration each")
        self.params = params
        self.end_effector = end_effector
        self.sequence = np.zeros(params.n_placements, dtype=int)
        self.placements_done = 0
        self._placed_now = 0
        self._distance: float | None = None
        self._approach = 0.0
        self._target = self.targets[0]

    def reset(self, rng: np.random.Generator, home: np.ndarray) -> np.ndarray:
        p = self.params
        self.sequence = target_sequence(rng, len(self.targets), p.n_placements)
        self._placed(0)
        self._placed_now = 0
        self._distance, self._approach = None, 0.0
        points = self.targets[self.sequence]
        starts = np.vstack([self.home_position, points[:-1]])
        lengths = np.linalg.norm(points - starts, axis=1)
        durations = [move_duration(L, p.peak_speed, p.min_move_duration) for L in lengths]
        waypoints = np.vstack([home, self.configurations[self.sequence]])
        self.trajectory = JointTrajectory(waypoints, np.array(durations), dwell=p.dwell)
        return home.copy()

    def update(self, ee_position: np.ndarray, q: np.ndarray) -> None:
        self._placed_now, self._approach = 0, 0.0
        if self.done:
            return
        away = distance(ee_position, self._target)
        if self._distance is not None:
            self._approach = self._distance - away
        if away <= self.params.tolerance:
            self._placed(self.placements_done + 1)
            self._placed_now = 1
            away = distance(ee_position, self._target)  # the next target
        self._distance = away

    def _placed(self, placements: int) -> None:
        """Set the placements done so far, and with them the current target."""
        self.placements_done = placements
        self._target = self.targets[self.sequence[min(placements, len(self.sequence) - 1)]]

    @property
    def target(self) -> np.ndarray:
        return self._target

    @property
    def progress(self) -> float:
        return self.placements_done / self.params.n_placements

    @property
    def done(self) -> bool:
        return self.placements_done >= self.params.n_placements

    def reward_terms(self) -> dict[str, float]:
        p = self.params
        return {"progress": p.progress_gain * self._approach,
                "placement": p.placement_bonus * self._placed_now}


class MotionTask(RobotTask):
    """Follow a joint-space motion through waypoints (the test cases' robot motions).

    The robot goes from ``waypoints[0]`` through each waypoint in turn (minimum-jerk moves of
    ``move_durations``). A waypoint counts as reached when every commanded joint is within
    ``tolerance`` rad of it; the task is done at the last one. A motion blocked by a safety method
    (or by the human) is not done and the episode truncates. Progress is (waypoints reached +
    fraction of the joint-space distance of the current move covered) / moves; the reward term
    ``progress`` is the progress gained in the step. ``goal_position`` is the end-effector
    position (m) the observation reports as the target.
    """

    def __init__(self, waypoints: np.ndarray, move_durations: np.ndarray,
                 goal_position: np.ndarray, start_hold: float = 0.0, end_effector: str = "r_ee",
                 tolerance: float = 0.01) -> None:
        self.end_effector = end_effector
        self.tolerance = check_range("tolerance", tolerance, 0.0, 0.5, low_open=True)
        self.trajectory = JointTrajectory(waypoints, move_durations, start_hold=start_hold)
        self.waypoints = self.trajectory.waypoints
        self._spans = np.maximum(np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1), 1e-9)
        self._goal_ee = np.asarray(goal_position, dtype=float)
        self._reset_progress()

    def _reset_progress(self) -> None:
        self._next, self._progress, self._gain = 1, 0.0, 0.0

    def reset(self, rng: np.random.Generator, home: np.ndarray) -> np.ndarray:
        self._reset_progress()
        return self.waypoints[0].copy()

    def update(self, ee_position: np.ndarray, q: np.ndarray) -> None:
        moves = len(self._spans)
        if self._next <= moves and np.max(np.abs(self.waypoints[self._next] - q)) \
                <= self.tolerance:
            self._next += 1
        if self._next > moves:
            progress = 1.0
        else:
            remaining = np.linalg.norm(self.waypoints[self._next] - q) / self._spans[self._next - 1]
            progress = (self._next - 1 + float(np.clip(1.0 - remaining, 0.0, 1.0))) / moves
        self._gain = progress - self._progress
        self._progress = progress

    @property
    def target(self) -> np.ndarray:
        return self._goal_ee

    @property
    def progress(self) -> float:
        return self._progress

    def reward_terms(self) -> dict[str, float]:
        return {"progress": self._gain, "placement": 0.0}


def task_home() -> dict[str, float]:
    """The robot's start configuration in every env (rad): the home pose with the idle left arm
    lowered beside the body (shoulder pitch 0, roll 0.1 rad outward, elbow -0.4 rad), so that
    only the working right arm reaches over the table."""

    return {**home_configuration(), "l_shoulder_pitch": 0.0, "l_shoulder_roll": 0.1,
            "l_elbow_pitch": -0.4}


def reach_configurations(targets: np.ndarray, side: str = "r") -> tuple[np.ndarray, np.ndarray]:
    """Arm configurations that put one end-effector on each target, from :func:`task_home`.

    Solved once per target set on the robot-only model (the robot stands at the world origin in
    every scene, so its frame is the world frame) and cached.

    Args:
        targets: (t, 3) end-effector targets (m).
        side: "r" or "l", the arm that moves (the chest and the other arm keep the home pose).

    Returns:
        (t, k) configurations in ``COMMANDED_JOINTS`` order (rad) and the end-effector position in
        the home configuration (3,) in m.
    """
    key = tuple(map(tuple, np.round(np.asarray(targets, dtype=float), 9)))
    configs, home_ee = _reach_configurations(key, side)
    return configs.copy(), home_ee.copy()


@lru_cache(maxsize=1)
def _robot_model():
    """The robot-only model (compiled once) and the qpos address of each commanded joint."""


    root = build_robot()
    model = mujoco.MjModel.from_xml_string(root.to_xml_string(), root.get_assets())
    qadr = np.array([model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)]
                     for j in COMMANDED_JOINTS])
    return model, qadr


def robot_model_kinematics(config: np.ndarray) -> dict[str, np.ndarray]:
    """World positions (m) of the robot's sites at a commanded-joint configuration (rad)."""

    model, qadr = _robot_model()
    data = mujoco.MjData(model)
    data.qpos[qadr] = config
    mujoco.mj_kinematics(model, data)
    return {model.site(i).name: data.site_xpos[i].copy() for i in range(model.nsite)}


@lru_cache(maxsize=16)
def _reach_configurations(targets: tuple, side: str) -> tuple[np.ndarray, np.ndarray]:
    model, qadr = _robot_model()
    home = task_home()
    seed = model.qpos0.copy()
    seed[qadr] = [home[j] for j in COMMANDED_JOINTS]
    site = f"{side}_ee"
    home_ee = robot_model_kinematics(seed[qadr])[site]
    configs = [solve_position_ik(model, site, np.array(t), ARM_JOINTS[side], seed)[qadr]
               for t in targets]
    return np.array(configs), home_ee
