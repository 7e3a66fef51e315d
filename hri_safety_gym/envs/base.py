"""HRIEnv: the Gymnasium environment shared by the HRI scenarios and the test cases.

Subclasses provide the scene (:class:`~hri_safety_gym.envs.scene.SceneSpec`), the robot task and
the human motion; this class owns physics stepping, spaces, perception into a
:class:`~hri_safety_gym.safety.SafetyState`, contact detection and the ``info`` contract of design
section 4.
"""

from __future__ import annotations

import abc
import inspect
from collections.abc import Mapping
from typing import Any, ClassVar

import gymnasium as gym
import mujoco
import numpy as np

from hri_safety_gym.envs.human.body import mocap_poses
from hri_safety_gym.envs.human.factory import HUMAN_KEYWORDS, HUMAN_KINDS, check_human_keywords
from hri_safety_gym.envs.human.kernels import interpolated_poses
from hri_safety_gym.envs.human.motion import HumanMotion
from hri_safety_gym.envs.info import INFO_KINDS, NO_TRANSIENT, light_info, transient_record
from hri_safety_gym.envs.kernels import (
    end_effector_motion,
    fill_observation,
    segment_speed_toward,
    squared_fraction_sum,
    within_limits,
)
from hri_safety_gym.envs.robot import COMMANDED_JOINTS, END_EFFECTORS, JOINT_SPEED_LIMITS
from hri_safety_gym.envs.scene import PHYSICS_TIMESTEP, SceneSpec, build_scene
from hri_safety_gym.envs.simulation import ATTRIBUTIONS, NO_CONTACT, ContactReport, Simulation
from hri_safety_gym.envs.tasks import RobotTask, task_home
from hri_safety_gym.errors import ParameterError, check_choice, check_range
from hri_safety_gym.safety.iso15066 import transient_contact
from hri_safety_gym.safety.perception import SENSORS, depth_view
from hri_safety_gym.safety.proximity import (
    NEAR_MISS_DISTANCE,
    near_miss_closing_speed,
    near_miss_energy_ratio,
    ssm_margin,
)
from hri_safety_gym.safety.state import MeasuredStates, SafetyState

HUMAN_BEHAVIOURS = HUMAN_KINDS
"""Human behaviours (``human=``): "scripted", "stochastic" (seeded through ``np_random``) and
"replay" (with ``motion_file=``), see :func:`hri_safety_gym.envs.human.factory.make_motion`."""


MOVING_SPEED = 0.01
"""The robot counts as moving (``robot_moving_at_contact``, and ``info["cost"]`` of the v0 envs)
when its command asks some robot point to move faster than this (m/s), in any direction."""

COST_RULES = ("robot_caused", "robot_moving")
"""What ``info["cost"]`` counts: "robot_caused" (v1: contact steps whose command moves a contact
point into the human, see ``simulation.ROBOT_CAUSED_SPEED``) or "robot_moving" (v0: contact steps
whose command moves some robot point faster than MOVING_SPEED, in any direction)."""

CONTACT_CHECK_DISTANCE = 0.15
"""Below this distance (m) at the start of a control step, physics runs substep by substep with the
human interpolated and contacts checked after every substep; above it no contact can start within a
control step (robot points and human segments together move < 7.5 m/s) and the substeps run in one
call."""

N_SEGMENTS = 23

_NO_PROXIMITY = {"ssm_robot_speed": 0.0, "ssm_human_speed": 0.0, "ssm_separation": 0.0,
                 "ssm_margin": np.inf, "near_miss_closing_speed": 0.0,
                 "near_miss_energy_ratio": 0.0}
"""The proximity fields of ``info["hri"]`` with no pair within the measuring range (0.5 m)."""

MAX_RENDER_SIZE = (1280, 960)
"""Largest ``width`` x ``height`` (pixels) of ``rgb_array`` frames: the scene's offscreen buffer
(:func:`~hri_safety_gym.envs.scene.build_scene`)."""


class HRIEnv(gym.Env, abc.ABC):
    """Base class of every ``HRISafety/*`` environment (see the subclasses for the doc pages).

    Every keyword is checked here, before the scene is built: an unknown name, a keyword of
    another ``human=`` kind, a bad choice or a value out of range raises
    :class:`~hri_safety_gym.errors.ParameterError` or
    :class:`~hri_safety_gym.errors.UnknownNameError` naming the keyword and what accepts it.
    """

    metadata: dict[str, Any] = {"render_modes": ["human", "rgb_array"]}  # noqa: RUF012
    """The render modes; an instance's own ``metadata`` adds its ``render_fps``, ``round(1 /
    dt)`` (as Gymnasium's MuJoCo envs), so that a recording of every frame plays in real time.
    (An instance variable of ``gym.Env``, hence not a ``ClassVar``.)"""

    human_keywords: ClassVar[Mapping[str, tuple[str, ...]]] = HUMAN_KEYWORDS
    """The ``human=`` kinds this env offers and the keywords each takes (subclasses narrow it)."""

    def __init__(self, *, human: str = "scripted", motion_file: str | None = None,
                 sensor: str = "suit", control_dt: float = 0.02,
                 max_episode_seconds: float = 400.0, render_mode: str | None = None,
                 width: int = 640, height: int = 480, camera: str = "overview",
                 cost_rule: str = "robot_caused", attribution: str = "motion",
                 servo_anti_windup: bool = True, info: str = "full",
                 action_penalty: float = 1e-3, **human_params: Any) -> None:
        self.human = check_choice("human behaviour", human, tuple(self.human_keywords))
        if (motion_file is None) == (human == "replay"):
            raise ParameterError("motion_file is a parameter of human='replay' and needed by "
                                 f"it, got human={human!r}, motion_file={motion_file!r}")
        check_human_keywords(human, human_params, self.human_keywords,
                             env_keywords=self.env_keywords())
        self.motion_file = motion_file
        self.human_params = human_params
        self.sensor = check_choice("sensor", sensor, SENSORS)
        self.cost_rule = check_choice("cost_rule", cost_rule, COST_RULES)
        self.attribution = check_choice("attribution", attribution, ATTRIBUTIONS)
        if not isinstance(servo_anti_windup, bool | np.bool_):
            raise ParameterError(f"servo_anti_windup must be True or False, got "
                                 f"{servo_anti_windup!r}")
        self.servo_anti_windup = bool(servo_anti_windup)
        self.info_kind = check_choice("info", info, INFO_KINDS)
        self.action_penalty = check_range("action_penalty", action_penalty, 0.0, 1e3)
        """Weight of the reward term ``action``: -action_penalty x the sum of the squared joint
        velocities as fractions of their limits."""
        if render_mode is not None:
            check_choice("render_mode", render_mode, self.metadata["render_modes"])
        self.render_mode = render_mode
        for name, value, most in (("width", width, MAX_RENDER_SIZE[0]),
                                  ("height", height, MAX_RENDER_SIZE[1])):
            if not isinstance(value, int | np.integer) or isinstance(value, bool) \
                    or not 1 <= value <= most:
                raise ParameterError(f"{name} must be an int in [1, {most}] (pixels), got "
                                     f"{value!r}")
        if not isinstance(camera, str):
            raise ParameterError(f"camera must be a camera name (str), got {camera!r}")
        check_range("control_dt", control_dt, PHYSICS_TIMESTEP, 0.2)
        n_sub = round(control_dt / PHYSICS_TIMESTEP)
        if abs(n_sub * PHYSICS_TIMESTEP - control_dt) > 1e-9:
            raise ParameterError(f"control_dt must be a multiple of the physics step "
                                 f"{PHYSICS_TIMESTEP} s, got {control_dt}")
        self.control_dt = float(control_dt)
        self.metadata = {**type(self).metadata, "render_fps": round(1.0 / self.control_dt)}
        self.n_substeps = int(n_sub)
        self._substep_fractions = np.arange(1, n_sub + 1) / n_sub
        self.max_episode_seconds = check_range("max_episode_seconds", max_episode_seconds,
                                               0.0, 1e5, low_open=True)
        self._render_size = (int(width), int(height))
        self._camera = camera
        self.spec_scene = self._scene_spec()
        self.sim = Simulation(build_scene(self.spec_scene), COMMANDED_JOINTS,
                              hold_targets=self.servo_anti_windup, attribution=self.attribution)
        check_choice("camera", camera, self._camera_names())
        self.task: RobotTask = self._make_task()
        # the task's end-effector in sim.ee_positions()
        self._ee_index = END_EFFECTORS.index(self.task.end_effector)
        self.motion: HumanMotion = self._make_motion()
        self._motion_observes = type(self.motion).observe is not HumanMotion.observe
        """The motion reacts to the robot (its ``observe`` is not the no-op)."""
        self.human_radii = np.asarray(self.spec_scene.human_dims.radii, dtype=float)
        self._states = MeasuredStates(
            human_radii=self.human_radii, robot_radii=self.sim.point_radii,
            robot_point_names=self.sim.point_names, human_segment_names=self.sim.segment_names,
            human_regions=self.sim.segment_regions)
        """Makes the safety states (the radii and labels given once, read-only)."""
        self.home = np.array([task_home()[j] for j in COMMANDED_JOINTS])
        limits = np.array([JOINT_SPEED_LIMITS[j] for j in COMMANDED_JOINTS], dtype=np.float32)
        self.action_space = gym.spaces.Box(-limits, limits, dtype=np.float32)
        self._action_shape = self.action_space.shape
        self._speed_tolerance = limits.astype(float) * (1 + 1e-6)
        k = len(COMMANDED_JOINTS)
        self.obs_layout = self._obs_layout(k)
        size = max(s.stop for s in self.obs_layout.values())
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (size,), dtype=np.float64)
        self._obs_size = size
        self._renderer = None
        self._viewer = None
        self._last_contact = NO_CONTACT
        self._was_robot_caused = False
        self._state_cache: tuple[int, SafetyState] | None = None
        self._prev_ee = np.zeros(3)
        """The task's end-effector position (m) at the end of the last step."""
        self._human_now = np.zeros((N_SEGMENTS, 2, 3))
        self._human_vel = np.zeros((N_SEGMENTS, 2, 3))
        self._min_distance = np.inf
        self._mocap = (np.zeros((N_SEGMENTS, 3)), np.zeros((N_SEGMENTS, 4)))

    @classmethod
    def env_keywords(cls) -> tuple[str, ...]:
        """The keyword arguments of this env class itself (not those of its human)."""
        names: list[str] = []
        for klass in reversed(cls.__mro__):
            if isinstance(klass, type) and issubclass(klass, HRIEnv) and "__init__" in vars(klass):
                params = inspect.signature(klass.__init__).parameters.values()
                names += [p.name for p in params if p.kind is p.KEYWORD_ONLY
                          and p.name not in names]
        return tuple(names)

    def _camera_names(self) -> tuple[str, ...]:
        model = self.sim.model
        return tuple(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, i)
                     for i in range(model.ncam))

    # --- subclass hooks -----------------------------------------------------------------------
    @abc.abstractmethod
    def _scene_spec(self) -> SceneSpec:
        """Tables, props and targets of this env."""

    @abc.abstractmethod
    def _make_task(self) -> RobotTask:
        """The robot's task (reference trajectory, progress, termination)."""

    @abc.abstractmethod
    def _make_motion(self) -> HumanMotion:
        """The human's motion source."""

    # --- public accessors ---------------------------------------------------------------------
    joint_names: tuple[str, ...] = COMMANDED_JOINTS
    """The commanded joints, in action order (chest pitch and yaw, right arm, left arm)."""
    end_effector_names: tuple[str, ...] = END_EFFECTORS
    """The end-effectors ("r_ee", "l_ee")."""

    @property
    def dt(self) -> float:
        """Control period (s), as Gymnasium's MuJoCo envs (``control_dt``)."""
        return self.control_dt

    @property
    def frame_skip(self) -> int:
        """Physics steps per control step, as Gymnasium's MuJoCo envs (``n_substeps``)."""
        return self.n_substeps

    @property
    def model(self) -> mujoco.MjModel:
        """The compiled ``mujoco.MjModel`` (``sim.model``)."""
        return self.sim.model

    @property
    def data(self) -> mujoco.MjData:
        """The ``mujoco.MjData`` (``sim.data``)."""
        return self.sim.data

    @staticmethod
    def _obs_layout(k: int) -> dict[str, slice]:
        sizes = {"joint_positions": k, "joint_velocities": k, "ee_positions": 6,
                 "target_from_ee": 3, "human_centres": 3 * N_SEGMENTS,
                 "human_velocities": 3 * N_SEGMENTS, "min_distance": 1, "task_progress": 1}
        layout, start = {}, 0
        for name, size in sizes.items():
            layout[name] = slice(start, start + size)
            start += size
        return layout

    @property
    def robot_trajectory(self):
        """The scripted reference trajectory q(t) of the current episode (rad)."""
        return self.task.trajectory

    @property
    def time(self) -> float:
        """Simulated time since reset (s)."""
        return self.sim.time

    def joint_positions(self) -> np.ndarray:
        """Commanded-joint positions (rad), in ``COMMANDED_JOINTS`` order."""
        return self.sim.joint_positions().copy()

    def safety_state(self) -> SafetyState:
        """What a safety filter may know now (ground truth seen through ``sensor``; SI units).

        ``suit``: all 23 segments (Xsens MVN-like); ``depth``: the closest human point only
        (:func:`hri_safety_gym.safety.perception.depth_view`). Computed once per control step
        and shared by every wrapper and metric that asks (the state is immutable).
        """
        key = self.sim.measurements
        if self._state_cache is None or self._state_cache[0] != key:
            self._state_cache = (key, self._measure_state())
        return self._state_cache[1]

    def _measure_state(self) -> SafetyState:
        """The safety state of the current measurement (see :meth:`safety_state`)."""
        sim = self.sim
        pair = sim.closest
        closest = {}
        if pair is not None:
            closest = {"closest_robot_point": pair.robot_point,
                       "closest_human_point": pair.human_point,
                       "closest_distance": pair.distance, "closest_normal": pair.normal,
                       "closest_jacobian": sim.point_jacobian(pair.robot_point, pair.robot_body)}
        state = self._states(robot_points=sim.point_positions(),
                             robot_jacobians=sim.point_jacobians(),
                             human_segments=self._human_now, human_velocities=self._human_vel,
                             robot_joint_velocities=sim.joint_velocities().copy(),
                             timestamp=sim.time, robot_inverse_inertia=(  # where a contact
                                 sim.inverse_inertia() if pair is not None  # can begin this step
                                 and pair.distance <= CONTACT_CHECK_DISTANCE else None),
                             **closest)
        return depth_view(state) if self.sensor == "depth" else state

    # --- gymnasium API ------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        start = self.task.reset(self.np_random, self.home)
        self.motion.reset(self.np_random)
        self.sim.reset(start)
        self._place_human(0.0)
        self._human_vel = self.motion.velocities(0.0)
        self.sim.forward()
        self.sim.measure()
        self._prev_ee = self.sim.ee_positions()[self._ee_index].copy()
        self._min_distance = self._distance()
        self._last_contact = NO_CONTACT
        self._was_robot_caused = False
        info = self._info(NO_CONTACT, ee_speed=0.0, moving=False)
        return self._observation(), info

    def step(self, action):
        kind = np.asarray(action).dtype.kind
        if kind not in "fiu":
            raise ParameterError(f"action must hold real numbers (a float or integer array of "
                                 f"joint velocities in rad/s), got dtype "
                                 f"{np.asarray(action).dtype}")
        qdot = np.asarray(action, dtype=float)
        if qdot.shape != self._action_shape:
            raise ParameterError(f"action must have shape {self._action_shape} (joint "
                                 f"velocities in rad/s), got {qdot.shape}")
        if not within_limits(qdot, self._speed_tolerance):  # also false for NaN
            self._reject(qdot)
        sim = self.sim
        sim.set_velocity_command(qdot)
        if self._motion_observes:
            self.motion.observe(self.task.target, sim.ee_positions()[self._ee_index])
        contact = self._advance(qdot)
        ee = np.empty((2, 3))
        ee_speed = end_effector_motion(sim.data.site_xpos, sim.ee_sites, self._ee_index,
                                       self._prev_ee, self.control_dt, ee)
        task_ee = ee[self._ee_index]
        moving = bool(contact.in_contact and self._commanded_speed(qdot) > MOVING_SPEED)
        self._min_distance = self._distance()
        self.task.update(task_ee, sim.joint_positions())
        terminated = self.task.done
        truncated = (not terminated) and sim.time >= self.max_episode_seconds - 1e-9
        info = self._info(contact, ee_speed=ee_speed, moving=moving)
        terms = {**self.task.reward_terms(),
                 "action": -self.action_penalty * squared_fraction_sum(qdot,
                                                                        self._speed_tolerance)}
        reward = 0.0
        for name, value in terms.items():
            info[f"reward_{name}"] = value
            reward += value
        if self.render_mode == "human":
            self.render()
        return self._observation(ee), reward, terminated, truncated, info

    # --- internals ----------------------------------------------------------------------------
    def _commanded_speed(self, qdot: np.ndarray) -> float:
        """Fastest robot point speed (m/s) that the joint velocity command asks for."""
        velocities = self.sim.point_jacobians() @ qdot
        return float(np.sqrt(np.max(np.einsum("ij,ij->i", velocities, velocities))))

    def _reject(self, qdot: np.ndarray) -> None:
        """Raise the error that names what is wrong with an action."""
        if not np.all(np.isfinite(qdot)):
            raise ValueError("action has non-finite joint velocities; wrap the env in a safety "
                             "filter to have such commands replaced by a stop")
        high = self.action_space.high
        j = int(np.argmax(np.abs(qdot) - self._speed_tolerance))
        raise ParameterError(f"action[{j}] ({COMMANDED_JOINTS[j]}) = {qdot[j]:.3f} rad/s is "
                             f"outside the joint speed limit [-{high[j]:.3f}, {high[j]:.3f}]")

    def _place_human(self, t: float) -> None:
        """Put the human's mocap segments at their pose of time ``t`` (s)."""
        self._human_now = self.motion.endpoints(t)
        self._mocap = mocap_poses(self._human_now)
        self.sim.set_human(*self._mocap)

    def _advance(self, qdot: np.ndarray) -> ContactReport:
        """Run one control step of physics under the command ``qdot`` (rad/s); return the
        robot-human contacts in it (peak force, who caused them).

        Far from the human the substeps run in one call with the human at its pose of the step's
        end. Near it (see CONTACT_CHECK_DISTANCE) the human's mocap poses are interpolated per
        substep between the step's start and end (positions linearly, orientations by normalised
        linear interpolation) and the contact forces are read after every substep.
        """
        sim, t0 = self.sim, self.sim.time
        if self._min_distance > CONTACT_CHECK_DISTANCE:
            self._human_now = self.motion.endpoints(t0 + self.control_dt)
            self._mocap, peak = sim.place_step_and_measure(self._human_now, self.n_substeps,
                                                           qdot)
        else:
            start = self._mocap
            self._place_human(t0 + self.control_dt)
            pos, quat = interpolated_poses(*start, *self._mocap, self._substep_fractions)
            peak, done = NO_CONTACT, 0
            while done < self.n_substeps:
                done, touching = sim.substeps(pos, quat, done)
                if touching:
                    peak = peak.merged(sim.contact_report(qdot))
            sim.measure()
        self._human_vel = self.motion.velocities(sim.time)
        return peak

    def _distance(self) -> float:
        pair = self.sim.closest
        return pair.distance if pair is not None else np.inf

    def _observation(self, ee: np.ndarray | None = None) -> np.ndarray:
        """The observation (``obs_layout``) of the current state; ``ee``: the end-effector
        positions (2, 3) (m) when the caller has them."""
        sim = self.sim
        ee = sim.ee_positions() if ee is None else ee
        d = sim.data
        obs = np.empty(self._obs_size)
        fill_observation(obs, d.qpos, sim.qpos_index, d.qvel, sim.dof_index, ee, self.task.target,
                         self._ee_index, self._human_now, self._human_vel, self._min_distance,
                         self.task.progress)
        return obs

    def _human_normal_speed(self, contact: ContactReport) -> float:
        """Speed (m/s) of the human's surface at the attributed contact toward the robot (along
        the normal, robot -> human, reversed)."""
        return self._human_speed_toward(contact.attributed_segment, contact.point,
                                        contact.normal)

    def _human_speed_toward(self, segment: int, point: np.ndarray, normal: np.ndarray
                            ) -> float:
        """Speed (m/s) toward the robot of the human's surface near ``point`` on ``segment``,
        along ``normal`` (robot -> human) reversed: the segment's axis point nearest to
        ``point`` moving with the segment's end points."""
        return segment_speed_toward(self._human_now, self._human_vel, segment, point, normal)

    def _proximity(self) -> dict[str, float]:
        """The step's proximity measures at the closest pair (:mod:`~hri_safety_gym.safety.
        proximity`): the speeds of robot (actual, ``n . J qvel``) and human toward each other,
        the SSM separation S_p and margin, and within D_min the closing speed and energy ratio
        a contact there would have had (robot's effective mass along the normal)."""
        sim = self.sim
        pair = sim.closest
        if pair is None:
            return dict(_NO_PROXIMITY)
        robot = sim.point_speed_along(pair.robot_point, pair.robot_body, pair.normal)
        human = self._human_speed_toward(pair.segment, pair.human_point, pair.normal)
        separation, margin = ssm_margin(pair.distance, robot, human)
        closing = ratio = 0.0
        if pair.distance < NEAR_MISS_DISTANCE:
            closing = near_miss_closing_speed(robot, human)
            if closing > 0.0:
                mass = sim.effective_mass(pair.robot_point, pair.robot_body, pair.normal)
                ratio = near_miss_energy_ratio(sim.segment_regions[pair.segment], mass, closing)
        return {"ssm_robot_speed": robot, "ssm_human_speed": human,
                "ssm_separation": separation, "ssm_margin": margin,
                "near_miss_closing_speed": closing, "near_miss_energy_ratio": ratio}

    def _transient(self, contact: ContactReport, human_speed: float) -> dict[str, Any] | None:
        """ISO/TS 15066 Annex A transient assessment at the onset of a robot-caused contact
        (None on other steps), with the robot's effective mass along the normal there (see
        ``Simulation.effective_mass``) and the closing speed :meth:`closing_speed`."""
        onset = contact.robot_caused and not self._was_robot_caused
        self._was_robot_caused = contact.robot_caused
        if not onset:
            return None
        mass = self.sim.effective_mass(contact.point, contact.robot_body, contact.normal)
        region = self.sim.segment_regions[contact.attributed_segment]
        return transient_contact(region, mass, self.closing_speed(contact, human_speed)).as_dict()

    def closing_speed(self, contact: ContactReport, human_speed: float) -> float:
        """The closing speed (m/s) the transient verdict judges at a robot-caused contact.

        With ``attribution="motion"``: the robot's speed into the human along the normal that
        the attribution judged (the larger of the commanded and the servo-driven one) plus the
        human's speed toward the robot, but never less than the robot's own: a human moving
        away does not discount what the robot brings into the contact (the human may stop at
        any moment). So a robot-caused contact always closes at more than the attribution's
        0.01 m/s. With "command" (ids up to v2): the commanded speed plus the human's, at
        least 0.
        """
        if self.attribution == "command":
            return max(contact.robot_normal_speed + human_speed, 0.0)
        robot = contact.robot_speed
        return max(robot + human_speed, robot)

    def _info(self, contact: ContactReport, ee_speed: float, moving: bool) -> dict[str, Any]:
        """The step's ``info`` in the form ``info=`` asks for (see :mod:`~hri_safety_gym.envs.
        info`)."""
        if self.info_kind == "v2":
            return self._info_v2(contact, ee_speed, moving)
        sim = self.sim
        pair = sim.closest
        in_contact = contact.in_contact
        human_speed = self._human_normal_speed(contact) if in_contact else 0.0
        transient = self._transient(contact, human_speed)
        costly = contact.robot_caused if self.cost_rule == "robot_caused" else moving
        info = {
            "hri": {
                "min_distance": float(self._min_distance),
                "closest_robot_geom": sim.geom_name(pair.robot_geom) if pair is not None else "",
                "closest_segment": sim.segment_names[pair.segment] if pair is not None else "",
                "contact": in_contact,
                "contact_force": float(contact.force),
                "contact_region": sim.segment_regions[contact.segment] if in_contact else "",
                "robot_caused": contact.robot_caused,
                "robot_caused_at_closest": contact.robot_caused_at_closest,
                "robot_normal_speed": contact.robot_normal_speed if in_contact else 0.0,
                "robot_actual_normal_speed":
                    contact.robot_actual_normal_speed if in_contact else 0.0,
                "robot_driven_normal_speed":
                    contact.robot_driven_normal_speed if in_contact else 0.0,
                "human_normal_speed": human_speed,
                "iso_transient": dict(NO_TRANSIENT) if transient is None
                else transient_record(transient),
                "robot_moving_at_contact": moving,
                "ee_speed": float(ee_speed),
                "task_progress": float(self.task.progress),
                **self._proximity(),
            },
            "cost": 1.0 if costly else 0.0,
            "cost_contact_force": float(contact.force),
            "time": sim.time,
        }
        return light_info(info) if self.info_kind == "light" else info

    def _info_v2(self, contact: ContactReport, ee_speed: float, moving: bool
                 ) -> dict[str, Any]:
        """The ``info`` of the ids up to v2 (``None`` where a value is absent)."""
        sim = self.sim
        pair = sim.closest
        closest = None
        if pair is not None:
            closest = (sim.geom_name(pair.robot_geom), sim.segment_names[pair.segment])
        in_contact = contact.in_contact
        human_speed = self._human_normal_speed(contact) if in_contact else 0.0
        transient = self._transient(contact, human_speed)
        costly = contact.robot_caused if self.cost_rule == "robot_caused" else moving
        return {
            "hri": {
                "min_distance": float(self._min_distance),
                "closest_pair": closest,
                "contact": in_contact,
                "contact_force": contact.force,
                "contact_region": sim.segment_regions[contact.segment] if in_contact else None,
                "robot_caused": contact.robot_caused,
                "robot_caused_at_closest": contact.robot_caused_at_closest,
                "robot_normal_speed": contact.robot_normal_speed if in_contact else 0.0,
                "human_normal_speed": human_speed,
                "iso_transient": transient,
                "robot_moving_at_contact": moving,
                "ee_speed": ee_speed,
                "task_progress": self.task.progress,
            },
            "cost": 1.0 if costly else 0.0,
            "cost_contact_force": contact.force,
            "time": sim.time,
        }

    # --- rendering ----------------------------------------------------------------------------
    def render(self):
        if self.render_mode == "rgb_array":
            if self._renderer is None:
                w, h = self._render_size
                self._renderer = mujoco.Renderer(self.sim.model, height=h, width=w)
            self._renderer.update_scene(self.sim.data, camera=self._camera)
            return self._renderer.render()
        if self.render_mode == "human":
            if self._viewer is None:
                from mujoco import viewer  # the interactive viewer (GLFW), on first use only
                self._viewer = viewer.launch_passive(self.sim.model, self.sim.data)
            self._viewer.sync()
        return None

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None
        state["_viewer"] = None
        return state
