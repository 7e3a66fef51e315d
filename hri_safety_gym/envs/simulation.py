"""The compiled MuJoCo scene and named access to what the env reads and writes.

``Simulation`` owns ``mujoco.MjModel``/``MjData`` and resolves every name once, so the env's hot
path indexes preallocated arrays only.
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass
from functools import cache, partial
from typing import NamedTuple

import mujoco
import numpy as np
from dm_control import mjcf

from hri_safety_gym.envs import mujoco_c
from hri_safety_gym.envs.human.body import mocap_poses
from hri_safety_gym.envs.human.segments import SEGMENT_REGIONS, SEGMENTS
from hri_safety_gym.envs.jacobians import hinge_jacobians, hinge_point_speed
from hri_safety_gym.envs.kernels import ClosestContact, closest_contact
from hri_safety_gym.envs.robot import END_EFFECTORS, POINT_RADII, REPRESENTATIVE_POINTS
from hri_safety_gym.envs.scene import DISTANCE_MARGIN, HUMAN_PREFIX, ROBOT_PREFIX

ROBOT_CAUSED_SPEED = 0.01
"""A contact is robot-caused when the robot moves its contact point into the human along the
contact normal faster than this (m/s), by its command or (``attribution="motion"``) by the
motion its servos drive: the smallest speed the env's other verdicts use for "moving"
(``MOVING_SPEED``), far below AVM's F_rec V_safe = 0.05 m/s retreat and above the numerical
noise of a stopped command (0)."""

ATTRIBUTIONS = ("motion", "command")
"""Who-caused-it rules (``attribution=``): "motion" (a contact is robot-caused when the robot's
contact point moves into the human faster than :data:`ROBOT_CAUSED_SPEED` by its command or by
the actual motion of the joints its servos drive: a servo springing back, a stale target) or
"command" (the command only; the ids up to v2).

A joint's servo drives it when its force beyond the holding force (``qfrc_actuator -
(qfrc_bias - qfrc_passive)``, the holding force the servo's window was set around, within the
torque limit) points the way the joint moves, both at the start of the physics step and at its
end: positive work. The motion a contact or a
joint limit imposes on the robot while its servos hold or brake (a stopped arm thrown by a
hand driven into it, its rebound) is not the robot's doing; ``robot_actual_normal_speed``
reports it all the same. A servo drives its joint at most at its rated speed (the command's
range, ``JOINT_SPEED_LIMITS``): what a joint moves faster than that comes from elsewhere (a
human crushing the robot against its joint limits throws the waist at tens of rad/s)."""


SERVO_PUSH_TOLERANCE = 1e-6
"""A servo force within this (N m) of the holding force is holding (the rounding of the
anti-windup's window, about 1e-11 N m), not driving."""

MEASURE_SLACK = 0.03
"""How much farther than the last closest distance (m) a measurement's collision pass looks
first (see :meth:`Simulation.measure`). When the closest pair recedes by more in one control step
the pass finds nothing and the full pass runs, so the slack changes the speed, never the result.
The largest increase in one step measured over an episode is 0.018 m (Setup 1 with the
stochastic human; 0.015 m in Setup 7, 0.007 m with the scripted one): 0.03 m (1.5 m/s of
separation) needs no second pass there, and each pass has far fewer pairs to test than with a
0.15 m (7.5 m/s) slack (``benchmarks/measure_slack.py`` times the choice)."""


@dataclass(frozen=True)
class ContactReport:
    """Robot-human contacts of one physics step (or of the substeps of a control step, merged).

    Attributes:
        force: peak normal force over the contacts (N, MuJoCo's solver force), 0 without contact.
        segment: index of the human segment of the peak contact, or -1.
        robot_geom: MuJoCo geom id of the robot geom of the peak contact, or -1.
        robot_caused: some contact whose point the robot moves into the human along its
            normal faster than :data:`ROBOT_CAUSED_SPEED` (by the :attr:`Simulation.
            attribution` rule).
        robot_caused_at_closest: the same for the deepest contact (the closest pair).
        robot_normal_speed: the commanded speed (m/s) of the robot's point along the normal (into
            the human positive) at the attributed contact.
        robot_actual_normal_speed: the actual speed (m/s, ``n . J qvel``) of that point along
            the normal, at the end of the physics step.
        robot_driven_normal_speed: the part of it the servos drive (m/s): the speed the joints
            whose servo does positive work give the point (see :data:`ATTRIBUTIONS`), at most
            the actual speed (a point that recedes is not driven into the human).
        robot_speed: the speed the attribution judged at that contact (m/s): the larger of the
            commanded and the driven one with ``attribution="motion"``, the commanded one with
            "command". The attributed contact is the one where it is largest.
        point: (3,) position of that contact (m).
        normal: (3,) its unit normal, robot -> human.
        robot_body: its robot body id.
        attributed_segment: its human segment index.
    """

    force: float = 0.0
    segment: int = -1
    robot_geom: int = -1
    robot_caused: bool = False
    robot_caused_at_closest: bool = False
    robot_normal_speed: float = -np.inf
    robot_actual_normal_speed: float = -np.inf
    robot_driven_normal_speed: float = -np.inf
    robot_speed: float = -np.inf
    point: np.ndarray | None = None
    normal: np.ndarray | None = None
    robot_body: int = -1
    attributed_segment: int = -1

    @property
    def in_contact(self) -> bool:
        """True when some robot-human contact was active."""
        return self.attributed_segment >= 0

    def merged(self, other: ContactReport) -> ContactReport:
        """The report of both steps: peak force of either, robot-caused if either was, the
        attributed contact of the larger normal speed."""
        if not other.in_contact:
            return self
        if not self.in_contact:
            return other
        peak = self if self.force >= other.force else other
        attributed = self if self.robot_speed >= other.robot_speed else other
        return dataclasses.replace(
            attributed, force=peak.force, segment=peak.segment, robot_geom=peak.robot_geom,
            robot_caused=self.robot_caused or other.robot_caused,
            robot_caused_at_closest=self.robot_caused_at_closest or other.robot_caused_at_closest)


NO_CONTACT = ContactReport()


class ClosestPair(NamedTuple):
    """The closest robot-human pair of surface points (a named tuple: made once per measurement,
    it costs a third of a frozen dataclass).

    Attributes:
        distance: signed surface distance (m), negative when penetrating.
        robot_point: (3,) the robot's surface (witness) point (m).
        human_point: (3,) the human's (m); in penetration the two swap sides,
            ``human_point = robot_point + distance * normal``.
        normal: (3,) unit contact normal from the robot's geom to the human's.
        robot_body: MuJoCo body id of the robot geom.
        robot_geom: robot geom id.
        segment: human segment index.
    """

    distance: float
    robot_point: np.ndarray
    human_point: np.ndarray
    normal: np.ndarray
    robot_body: int
    robot_geom: int
    segment: int


def _rows(index: np.ndarray) -> slice | np.ndarray:
    """``index`` as a slice when it is a contiguous ascending range (a cheaper index), else
    itself."""
    first = int(index[0])
    contiguous = np.array_equal(index, np.arange(first, first + len(index)))
    return slice(first, first + len(index)) if contiguous else index


class Simulation:
    """A compiled scene with the robot's commanded joints and the human's mocap segments.

    Args:
        model_root: the scene.
        joints: the commanded joints (hinges with integrated-velocity servos).
        hold_targets: the servos' anti-windup (:func:`~hri_safety_gym.envs.mujoco_c.
            hold_targets` after every physics step): a position target never demands more than
            braking, the commanded motion and holding against gravity need, so a joint
            deflected by the human does not spring back. False: the integrator runs free (the
            ids up to v2).
        attribution: one of :data:`ATTRIBUTIONS`.
    """

    def __init__(self, model_root: mjcf.RootElement, joints: tuple[str, ...],
                 hold_targets: bool = True, attribution: str = "motion") -> None:
        if attribution not in ATTRIBUTIONS:
            raise ValueError(f"attribution must be one of {ATTRIBUTIONS}, got {attribution!r}")
        self.hold_targets = bool(hold_targets)
        self.attribution = attribution
        self.model = mujoco.MjModel.from_xml_string(model_root.to_xml_string(),
                                                    model_root.get_assets())
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.joints = joints
        jids = [self._id(mujoco.mjtObj.mjOBJ_JOINT, ROBOT_PREFIX + j) for j in joints]
        self.qpos_index = np.array([m.jnt_qposadr[j] for j in jids])
        self.dof_index = np.array([m.jnt_dofadr[j] for j in jids])
        self.actuator_index = np.array(
            [self._id(mujoco.mjtObj.mjOBJ_ACTUATOR, ROBOT_PREFIX + j) for j in joints])
        self.act_index = np.array([m.actuator_actadr[a] for a in self.actuator_index])
        self.servo_index = np.ascontiguousarray(
            np.stack([self.qpos_index, self.dof_index, self.act_index, self.actuator_index],
                     axis=1), dtype=np.int64)
        """(k, 4) qpos, dof, act and ctrl address of each commanded joint's servo."""
        a = self.actuator_index
        torque = np.where(m.actuator_forcelimited[a] > 0, m.actuator_forcerange[a, 1], np.inf)
        self.servo = np.ascontiguousarray(np.stack(
            [m.actuator_gainprm[a, 0], -m.actuator_biasprm[a, 2], torque,
             m.actuator_actrange[a, 0], m.actuator_actrange[a, 1],
             m.dof_armature[self.dof_index] / m.opt.timestep,
             np.full(len(a), m.opt.timestep)], axis=1))
        """(k, 7) each servo's kp (N m/rad), kv (N m s/rad), torque limit (N m), target range
        (rad), brake rate (N m s/rad: the joint's armature over the physics timestep) and the
        timestep (s), as :func:`~hri_safety_gym.envs.mujoco_c.hold_targets` reads them."""
        if self.hold_targets:  # the anti-windup keeps the targets in range (or at the joint)
            m.actuator_actlimited[a] = 0
        self.rated_speeds = m.actuator_ctrlrange[a, 1].copy()
        """(k,) each servo's rated speed (rad/s): the largest velocity it is commanded, the most
        it drives its joint at (:data:`ATTRIBUTIONS`)."""
        self.servo_start = np.zeros((len(a), 2))
        """(k, 2) each servo's holding force (N m) and joint velocity (rad/s) before the last
        physics step (:func:`~hri_safety_gym.envs.mujoco_c.record_servo_start`)."""
        self.point_names = REPRESENTATIVE_POINTS
        self.point_sites = np.array(
            [self._id(mujoco.mjtObj.mjOBJ_SITE, ROBOT_PREFIX + p) for p in REPRESENTATIVE_POINTS])
        self.point_radii = np.array([POINT_RADII[p] for p in REPRESENTATIVE_POINTS])
        self.ee_sites = np.array(
            [self._id(mujoco.mjtObj.mjOBJ_SITE, ROBOT_PREFIX + e) for e in END_EFFECTORS])
        bodies = [self._id(mujoco.mjtObj.mjOBJ_BODY, HUMAN_PREFIX + s) for s in SEGMENTS]
        self.mocap_index = np.array([m.body_mocapid[b] for b in bodies])
        self._mocap_rows = _rows(self.mocap_index)
        self.segment_names = SEGMENTS
        self.segment_regions = tuple(SEGMENT_REGIONS[s] for s in SEGMENTS)
        # Geom classification: robot geoms collide (contype 1), human geoms carry their segment.
        self.segment_of_geom = np.full(m.ngeom, -1)
        for i, b in enumerate(bodies):
            self.segment_of_geom[m.body_geomadr[b]:m.body_geomadr[b] + m.body_geomnum[b]] = i
        self.is_robot_geom = (m.geom_contype == 1) & (self.segment_of_geom < 0)
        self.human_geoms = np.flatnonzero(self.segment_of_geom >= 0)
        self.human_bodies = np.array(bodies)
        self._human_geom_rows = _rows(self.human_geoms)
        self._human_body_rows = _rows(self.human_bodies)
        self._actuator_rows = _rows(self.actuator_index)
        self._qpos_rows, self._dof_rows = _rows(self.qpos_index), _rows(self.dof_index)
        self.geom_body = m.geom_bodyid.copy()
        self._geom_names = tuple(
            (mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}").split("/", 1)[-1]
            for g in range(m.ngeom))
        self._joint_ids = np.array(jids)
        if np.any(m.jnt_type[self._joint_ids] != mujoco.mjtJoint.mjJNT_HINGE):
            raise ValueError("the robot's commanded joints must all be hinges")
        self._site_chain = self._ancestry(m.site_bodyid[self.point_sites])
        self._body_chains: dict[int, np.ndarray] = {}
        self.closest: ClosestPair | None = None
        """The closest robot-human pair found by the last :meth:`measure` (None beyond the
        distance margin)."""
        self.measurements = 0
        """How many :meth:`measure` calls have run (what was measured changes with it)."""
        self._force = np.zeros(6)
        self._jacobians: np.ndarray | None = None  # of the current kinematics, see _moved()
        self._points: np.ndarray | None = None  # the representative points, see _moved()
        self._out = np.empty(mujoco_c.PAIR_SIZE)
        self._out_ids = np.empty(mujoco_c.IDS_SIZE, dtype=np.int64)
        self.contact_layout = mujoco_c.probe_layout(m, self.human_geoms, self.human_bodies)
        """Where this MuJoCo keeps ``mjData``'s contacts (None: not found, the plain-Python
        path runs; see :mod:`~hri_safety_gym.envs.mujoco_c`)."""
        self._bind_compiled()

    def _bind_compiled(self) -> None:
        """Lay the contact views over this data and bind the compiled calls to them."""
        layout = self.contact_layout
        self._bind_calls(None if layout is None else mujoco_c.contact_views(self.data, layout))

    def _bind_calls(self, raw: mujoco_c.RawContacts | None) -> None:
        """The compiled calls on this model and data, through the contact views ``raw`` (None:
        the plain path; :attr:`compiled` tells), with every argument but the per-call ones
        bound (see :mod:`~hri_safety_gym.envs.mujoco_c`)."""
        self._raw = raw
        if raw is None:
            return
        m, d = self.model, self.data
        shared = (mujoco_c.FUNCTIONS, m._address, d._address, raw.ncon, raw.pointers, raw.slots,
                  raw.base, raw.dist)
        stepping = (d.mocap_pos, d.mocap_quat, self.mocap_index, raw.efc_address, d.qpos,
                    d.qvel, d.act, d.ctrl, d.qfrc_bias, d.qfrc_passive, self.servo_index,
                    self.servo, self.servo_start, self.hold_targets)
        measuring = (DISTANCE_MARGIN, m.geom_gap, m.body_margin, self.human_geoms,
                     self.human_bodies, raw.pos, raw.frame, raw.geom, self.is_robot_geom,
                     self.geom_body, self.segment_of_geom, self._out_ids)
        self._c_measure = partial(mujoco_c.measure, *shared, *measuring)
        self._c_substeps = partial(mujoco_c.substeps, *shared, *stepping)
        self._c_place_step_measure = partial(mujoco_c.place_step_and_measure, *shared,
                                             *stepping, *measuring)

    @property
    def compiled(self) -> bool:
        """True when the measurements and the env's physics steps (:meth:`place_step_and_measure`,
        :meth:`substeps`) run as compiled loops calling MuJoCo's C functions
        (:mod:`~hri_safety_gym.envs.mujoco_c`), False on the plain path. Both give the same
        results."""
        return self._raw is not None

    def _stale(self, where: str) -> None:
        """The compiled calls found their views stale: use the plain path from now on."""
        warnings.warn(f"mjData's contact array moved ({where}); the env continues on its "
                      "plain-Python path", RuntimeWarning, stacklevel=3)
        self._raw = None

    def __getstate__(self) -> dict[str, object]:
        state = self.__dict__.copy()  # addresses and raw views are of this process's data
        for name in ("_raw", "_c_measure", "_c_substeps", "_c_place_step_measure"):
            state.pop(name, None)
        return state

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)
        self._bind_compiled()

    def _ancestry(self, bodies: np.ndarray) -> np.ndarray:
        """(len(bodies), k) mask: commanded joint j moves body i (it is on i's chain)."""
        m = self.model
        mask = np.zeros((len(bodies), len(self._joint_ids)))
        joint_body = m.jnt_bodyid[self._joint_ids]
        for i, body in enumerate(bodies):
            b = int(body)
            while b > 0:
                mask[i, joint_body == b] = 1.0
                b = int(m.body_parentid[b])
        return mask

    def _id(self, kind: mujoco.mjtObj, name: str) -> int:
        index = mujoco.mj_name2id(self.model, kind, name)
        if index < 0:
            raise KeyError(f"scene has no {kind.name[6:].lower()} named {name!r}")
        return index

    # --- state ------------------------------------------------------------------------------
    def reset(self, q: np.ndarray) -> None:
        """Reset physics to rest at commanded-joint positions ``q`` (rad)."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self.qpos_index] = q
        self.data.act[self.act_index] = q
        self.forward()

    def _moved(self) -> None:
        """The kinematics changed: drop what was computed from them."""
        self._jacobians = None
        self._points = None

    def forward(self) -> None:
        """Recompute positions, contacts and forces for the current state (no time step)."""
        mujoco.mj_forward(self.model, self.data)
        self._moved()

    def measure(self, all_pairs: bool = False) -> None:
        """Kinematics of the current state and the closest robot-human pair within
        DISTANCE_MARGIN (:attr:`closest`).

        Physics steps with the geoms' contact gap at 0 (only touching pairs are found, fast). For
        the measurement the human geoms' gap (and their bodies' broad-phase margin) is raised and
        one collision pass runs: MuJoCo (>= 4.0) reports the pairs within the gap in
        ``data.contact`` with their signed distances; forces act within the margin (0) only.
        Replaces ``data.contact``: read contact forces before.

        The pass looks only as far as the last closest distance plus :data:`MEASURE_SLACK` (at
        most DISTANCE_MARGIN), which spares the narrow phase of the farther pairs. The result is
        the full margin's in every case: a pass reports every pair nearer than its gap, so when
        the closest pair is nearer it is found and is the nearest reported (robot and human
        geoms collide with each other only); when nothing is reported, the pass is repeated at
        DISTANCE_MARGIN. ``all_pairs`` runs the full margin at once, leaving every pair within
        it in ``data.contact``.
        """
        reach = self._reach(all_pairs)
        if self._raw is not None:
            found = self._c_measure(reach, self._out)
            if found != mujoco_c.STALE_VIEWS:
                self._measured(found)
                return
            self._stale("measure")
        self._moved()
        self.measurements += 1
        mujoco.mj_kinematics(self.model, self.data)
        self._collide(reach)
        if self.data.ncon == 0 and reach < DISTANCE_MARGIN:
            self._collide(DISTANCE_MARGIN)
        self.closest = self._closest_pair()

    def _reach(self, all_pairs: bool = False) -> float:
        """How far (m) the next measurement's collision pass looks (see :meth:`measure`)."""
        if all_pairs or self.closest is None:
            return DISTANCE_MARGIN
        return min(DISTANCE_MARGIN, max(self.closest.distance, 0.0) + MEASURE_SLACK)

    def _measured(self, found: int) -> None:
        """Take a compiled measurement that found the closest pair (``found`` is
        ``mujoco_c.FOUND``) or none (``mujoco_c.NOT_FOUND``)."""
        self._moved()
        self.measurements += 1
        self.closest = self._compiled_pair() if found == mujoco_c.FOUND else None

    def _collide(self, reach: float) -> None:
        """One collision pass reporting the robot-human pairs nearer than ``reach`` (m)."""
        m, geoms, bodies = self.model, self._human_geom_rows, self._human_body_rows
        m.geom_gap[geoms] = reach
        m.body_margin[bodies] = reach
        mujoco.mj_collision(m, self.data)
        m.geom_gap[geoms] = 0.0
        m.body_margin[bodies] = 0.0

    @property
    def time(self) -> float:
        """Simulated time (s)."""
        return float(self.data.time)

    def joint_positions(self) -> np.ndarray:
        """Commanded-joint positions (rad): a view of the physics state when the joints are
        contiguous in ``qpos`` (copy it to keep it)."""
        return self.data.qpos[self._qpos_rows]

    def joint_velocities(self) -> np.ndarray:
        """Commanded-joint velocities (rad/s): a view as :meth:`joint_positions`."""
        return self.data.qvel[self._dof_rows]

    def set_velocity_command(self, qdot: np.ndarray) -> None:
        """Set the integrated-velocity actuators' command (rad/s); with :attr:`hold_targets`,
        the servos' anti-windup window follows the new command at once (a stop brakes from the
        next physics step on, not one step later)."""
        d = self.data
        d.ctrl[self._actuator_rows] = qdot
        if self.hold_targets:
            mujoco_c.hold_targets(d.qpos, d.qvel, d.act, d.ctrl, d.qfrc_bias, d.qfrc_passive,
                                  self.servo_index, self.servo)

    def set_human(self, pos: np.ndarray, quat: np.ndarray) -> None:
        """Place the human's mocap segments (positions (23, 3) m, quaternions (23, 4) wxyz)."""
        self.data.mocap_pos[self._mocap_rows] = pos
        self.data.mocap_quat[self._mocap_rows] = quat

    def step(self, n: int = 1) -> None:
        """Advance physics by ``n`` steps (with the servos' anti-windup after each when
        :attr:`hold_targets`)."""
        d = self.data
        for _ in range(n):
            mujoco_c.record_servo_start(d.qvel, d.qfrc_bias, d.qfrc_passive, self.servo_index,
                                        self.servo_start)
            mujoco.mj_step(self.model, d)
            if self.hold_targets:
                mujoco_c.hold_targets(d.qpos, d.qvel, d.act, d.ctrl, d.qfrc_bias,
                                      d.qfrc_passive, self.servo_index, self.servo)
        self._moved()

    def place_step_and_measure(self, endpoints: np.ndarray, n: int, qdot: np.ndarray
                               ) -> tuple[tuple[np.ndarray, np.ndarray], ContactReport]:
        """Place the human's segments at the capsule poses of ``endpoints`` (23, 2, 3) (m),
        advance physics by ``n`` steps under the command ``qdot`` (rad/s), report the last
        step's robot-human contacts (:meth:`contact_report`) and :meth:`measure`. Returns the
        poses (positions (23, 3) m, quaternions (23, 4) wxyz) and the contact report.

        Compiled, it is one call when the last step ends without a penetrating contact in the
        solver (then there is nothing to report); otherwise the contacts are read and measured
        after it, as on the plain path."""
        if self._raw is not None:
            placed = mujoco_c.PlacedSteps(*self._c_place_step_measure(n, endpoints,
                                                                      self._reach(), self._out))
            pos, quat = placed.pos, placed.quat
            if placed.status != mujoco_c.STALE:
                if placed.found in (mujoco_c.FOUND, mujoco_c.NOT_FOUND):
                    self._measured(placed.found)
                    return (pos, quat), NO_CONTACT
                self._moved()
                report = NO_CONTACT
                if placed.status == mujoco_c.CONTACT:
                    report = self.contact_report(qdot)
                else:  # stepped, but the measurement found its views stale
                    self._stale("measure")
                self.measure()
                return (pos, quat), report
            self._stale("place_and_step")
        pos, quat = mocap_poses(endpoints)
        self.set_human(pos, quat)
        self.step(n)
        report = self.contact_report(qdot)
        self.measure()
        return (pos, quat), report

    def substeps(self, pos: np.ndarray, quat: np.ndarray, first: int = 0) -> tuple[int, bool]:
        """Run physics steps ``first``, ``first + 1``, ... with the human's segments placed at
        ``pos[i]`` (m), ``quat[i]`` (wxyz) before step i (``pos`` (n, 23, 3), ``quat``
        (n, 23, 4)), up to and including the first step that may end in a robot-human contact.
        Returns (steps done so far, whether the last one may end in contact): compiled, the
        steps run on until one ends with a penetrating contact in the solver (what
        :meth:`contact_report` reports); on the plain path one step runs and may always."""
        if self._raw is not None:
            ran = mujoco_c.Substeps(*self._c_substeps(first, pos, quat))
            self._moved()
            if ran.status != mujoco_c.STALE:
                return ran.done, ran.status == mujoco_c.CONTACT
            self._stale("substeps")
            if ran.done > first:
                return ran.done, True
        self.set_human(pos[first], quat[first])
        self.step(1)
        return first + 1, True

    # --- perception ---------------------------------------------------------------------------
    def point_positions(self) -> np.ndarray:
        """(m, 3) positions of the representative points (m), read once per kinematic state:
        the array is shared, read-only."""
        if self._points is None:
            self._points = self.data.site_xpos[self.point_sites]
            self._points.setflags(write=False)
        return self._points

    def ee_positions(self) -> np.ndarray:
        """(2, 3) positions of the right and left end-effectors (m)."""
        return self.data.site_xpos[self.ee_sites]

    def _hinge_jacobians(self, points: np.ndarray, chain: np.ndarray) -> np.ndarray:
        """(m, 3, k) linear Jacobians of world points (m, 3) on bodies whose chains are ``chain``
        (m, k), from the current hinge axes and anchors (see :mod:`~hri_safety_gym.envs.jacobians`).
        """
        d = self.data
        return hinge_jacobians(points, d.xaxis, d.xanchor, self._joint_ids, chain)

    def point_jacobians(self) -> np.ndarray:
        """(m, 3, k) linear Jacobians of the representative points w.r.t. the commanded joints.

        Computed for all points at once from the hinge axes and anchors of the current
        kinematics (equal to ``mujoco.mj_jacSite``, tested), once per kinematic state: the
        array is shared, read-only.
        """
        if self._jacobians is None:
            self._jacobians = self._hinge_jacobians(self.point_positions(), self._site_chain)
            self._jacobians.setflags(write=False)
        return self._jacobians

    def point_jacobian(self, point: np.ndarray, body: int) -> np.ndarray:
        """(3, k) linear Jacobian at a world ``point`` attached to ``body``."""
        return self._hinge_jacobians(np.asarray(point, dtype=float)[None],
                                     self._body_chain(body))[0]

    def point_speed_along(self, point: np.ndarray, body: int, direction: np.ndarray) -> float:
        """Speed (m/s) along the unit ``direction`` of a world ``point`` attached to ``body``
        under the commanded joints' current velocities: ``direction @ (point_jacobian(point,
        body) @ joint_velocities())``, in one compiled call."""
        d = self.data
        return hinge_point_speed(point, direction, d.xaxis, d.xanchor, self._joint_ids,
                                 self._body_chain(body)[0], d.qvel, self.dof_index)

    def _body_chain(self, body: int) -> np.ndarray:
        """(1, k) :meth:`_ancestry` of ``body``, computed once per body."""
        chain = self._body_chains.get(body)
        if chain is None:
            chain = self._body_chains[body] = self._ancestry(np.array([body]))
        return chain

    def _closest_pair(self) -> ClosestPair | None:
        """The closest robot-human pair within the distance margin in ``data.contact``, if any."""
        if self.data.ncon == 0:
            return None
        contacts = self.data.contact
        deepest = ClosestContact(*closest_contact(contacts.dist, contacts.pos, contacts.frame,
                                                  contacts.geom, self.is_robot_geom))
        return ClosestPair(float(deepest.distance), deepest.robot_point, deepest.human_point,
                           deepest.normal, int(self.geom_body[deepest.robot_geom]),
                           int(deepest.robot_geom), int(self.segment_of_geom[deepest.human_geom]))

    def _compiled_pair(self) -> ClosestPair:
        """The closest pair :func:`mujoco_c.measure` wrote (as :meth:`_closest_pair`)."""
        out, ids = self._out, self._out_ids.tolist()
        self._out = np.empty(mujoco_c.PAIR_SIZE)  # the pair keeps views of this one
        return ClosestPair(float(out[mujoco_c.PAIR_DISTANCE]), out[mujoco_c.PAIR_ROBOT_POINT],
                           out[mujoco_c.PAIR_HUMAN_POINT], out[mujoco_c.PAIR_NORMAL],
                           ids[mujoco_c.IDS_ROBOT_BODY], ids[mujoco_c.IDS_ROBOT_GEOM],
                           ids[mujoco_c.IDS_SEGMENT])

    def contact_report(self, qdot: np.ndarray) -> ContactReport:
        """Peak normal force of the robot-human contacts now (penetrating, with a solver force
        > 0), and who caused them: the commanded joint velocities ``qdot`` (rad/s) move each
        contact's robot point along its normal (robot -> human) at ``n . J(p) qdot`` (m/s), the
        actual ones at ``n . J(p) qvel``; the :attr:`attribution` rule judges the commanded
        speed or the larger of the two against :data:`ROBOT_CAUSED_SPEED`."""
        d = self.data
        qvel = self.joint_velocities()
        by_motion = self.attribution == "motion"
        driven_qvel = self._driven_velocities(qvel)
        if d.ncon == 0:
            return NO_CONTACT
        contacts = d.contact
        dist = contacts.dist[:d.ncon]
        active = np.flatnonzero((dist < 0) & (contacts.efc_address[:d.ncon] >= 0))
        if active.size == 0:
            return NO_CONTACT
        peak_force, peak_segment, peak_geom = 0.0, -1, -1
        caused, deepest, deepest_caused = False, np.inf, False
        best: tuple[float, np.ndarray, np.ndarray, int, int] | None = None
        for k in active:
            mujoco.mj_contactForce(self.model, d, int(k), self._force)
            if self._force[0] <= 0.0:
                continue
            g1, g2 = (int(g) for g in contacts.geom[k])
            robot, human = (g1, g2) if self.is_robot_geom[g1] else (g2, g1)
            normal = contacts.frame[k, :3] * (1.0 if robot == g1 else -1.0)
            segment = int(self.segment_of_geom[human])
            if self._force[0] > peak_force:
                peak_force, peak_segment, peak_geom = float(self._force[0]), segment, robot
            body = int(self.geom_body[robot])
            point = contacts.pos[k].copy()
            normal_jacobian = normal @ self.point_jacobian(point, body)
            commanded = float(normal_jacobian @ qdot)
            actual = float(normal_jacobian @ qvel)
            driven = min(actual, float(normal_jacobian @ driven_qvel))
            speed = max(commanded, driven) if by_motion else commanded
            caused = caused or speed > ROBOT_CAUSED_SPEED
            if dist[k] < deepest:
                deepest, deepest_caused = dist[k], speed > ROBOT_CAUSED_SPEED
            if best is None or speed > best[0]:
                best = (speed, commanded, actual, driven, point, normal.copy(), body, segment)
        if best is None:
            return NO_CONTACT
        speed, commanded, actual, driven, point, normal, body, segment = best
        return ContactReport(peak_force, peak_segment, peak_geom, caused, deepest_caused,
                             commanded, actual, driven, speed, point, normal, body, segment)

    def _driven_velocities(self, qvel: np.ndarray) -> np.ndarray:
        """The commanded joints' velocities (rad/s) where the servo drives the joint (its force
        beyond holding does positive work at the physics step's start and end, see
        :data:`ATTRIBUTIONS`), at most its rated speed; 0 elsewhere."""
        held, start = self.servo_start.T
        tau = self.servo[:, 2]
        push = self.data.qfrc_actuator[self._dof_rows] - np.clip(held, -tau, tau)
        drives = (np.abs(push) > SERVO_PUSH_TOLERANCE) & (push * qvel > 0.0) & (push * start > 0.0)
        return np.where(drives, np.clip(qvel, -self.rated_speeds, self.rated_speeds), 0.0)

    def effective_mass(self, point: np.ndarray, body: int, direction: np.ndarray) -> float:
        """The robot's effective mass (kg) at a world ``point`` on ``body`` along the unit
        ``direction``: ``1 / (u^T J M^-1 J^T u)`` with MuJoCo's joint-space inertia M (armature
        included) and the point's translational Jacobian J over every dof.

        ``mj_jac`` reads the dofs' motion axes and the subtree centres of ``mj_comPos``, which a
        measurement (kinematics only) does not refresh: they are recomputed here for the current
        pose first (they do not enter the next physics step, which computes them again)."""
        m, d = self.model, self.data
        mujoco.mj_comPos(m, d)
        jacp = np.zeros((3, m.nv))
        mujoco.mj_jac(m, d, jacp, None, np.asarray(point, dtype=float), int(body))
        row = (direction @ jacp)[None]                     # (1, nv)
        solved = np.zeros_like(row)
        mujoco.mj_solveM(m, d, solved, row)
        inverse = float(row[0] @ solved[0])
        return 1.0 / inverse if inverse > 0.0 else np.inf

    def geom_name(self, geom: int) -> str:
        """Name of a geom without the scene prefix."""
        return self._geom_names[geom]

    def inverse_inertia(self) -> np.ndarray:
        """(k, k) inverse joint-space inertia M^-1 (1/(kg m^2)) over the commanded joints, in
        their order: MuJoCo's ``mj_solveM`` on the identity with the factorised inertia
        (armature included) that :meth:`effective_mass` solves with, so that
        ``1 / (u^T J M^-1 J^T u)`` is its effective mass for a point Jacobian J over the
        commanded joints. The block of the commanded dofs of the whole M^-1: the commanded
        joints are all the model's dofs here, so it is the whole M^-1."""
        m = self.model
        inverse = np.empty((m.nv, m.nv))
        mujoco.mj_solveM(m, self.data, inverse, _identity(m.nv))
        rows = self._dof_rows
        return inverse[rows][:, rows]


@cache
def _identity(n: int) -> np.ndarray:
    """The read-only (n, n) identity (a new ``np.eye`` costs as much as the solve on it)."""
    identity = np.eye(n)
    identity.setflags(write=False)
    return identity
