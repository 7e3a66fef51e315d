"""The test cases TC-1..TC-6 (``HRISafety/TC1-v1`` .. ``TC6-v1``): short dangerous motions."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import ClassVar

import numpy as np

from hri_safety_gym.envs.base import HRIEnv
from hri_safety_gym.envs.human.factory import HUMAN_KEYWORDS, make_motion
from hri_safety_gym.envs.human.motion import (
    HumanMotion,
    KeyframeMotion,
    StaticPose,
    absent_human,
)
from hri_safety_gym.envs.human.skeleton import HumanPose, skeleton_for
from hri_safety_gym.envs.layouts import (
    TEST_CASE_LAYOUTS,
    TEST_CASE_VARIANT_LAYOUTS,
    TEST_CASES,
    CaseLayout,
)
from hri_safety_gym.envs.robot import COMMANDED_JOINTS
from hri_safety_gym.envs.scene import SceneSpec
from hri_safety_gym.envs.tasks import (
    MotionTask,
    reach_configurations,
    robot_model_kinematics,
    task_home,
)
from hri_safety_gym.errors import ParameterError, check_choice

VARIANTS = ("standard", *TEST_CASE_VARIANT_LAYOUTS[max(TEST_CASE_VARIANT_LAYOUTS)])
"""``variant=`` of the test cases: the case itself, or one of the GVM-SI experiments on TC-5's
layout ("asymmetry": approach a motionless human and move away again; "approach": the fair
comparison's simple approach; "computed", v2 only: TC-5 for the scalers computed but not applied,
Fig. 4.13)."""


class CaseEnv(HRIEnv):
    """Test case TC-N: a short, a priori dangerous robot motion next to a human.

    ## Description
    The cases of sections 3.3.4 (TC-1..TC-4) and 4.3.3 (TC-5, TC-6), with the HRP-4-like robot
    and the 23-segment human of the scenarios (layouts and readings in
    :data:`hri_safety_gym.envs.layouts.TEST_CASES`):

    - TC-1: the robot bends its arm while the human's arm is right next to its elbow (crush).
    - TC-2: the robot moves its arm toward the human's body; the closest point is a non-moving
      joint, the fastest point is elsewhere.
    - TC-3: the robot turns its body (chest yaw) toward the human.
    - TC-4: the human's arm is bent 90 deg; the robot's hand moves parallel to the human's upper
      arm and hits the forearm.
    - TC-5 / TC-6: the hands of human and robot move toward a direct collision (parallel
      velocities) / a common region (perpendicular velocities).

    Without a safety method every robot motion runs into the human. The robot holds its start
    for 0.5 s, then moves on a minimum-jerk profile to its goal. In TC-5 and TC-6 the human's
    hand moves: from 0.5 s (with the robot) and back in TC5-v2 and later and in TC6-v3, from
    0.9 s to 1.9 s in the older ids; in TC-1..TC-4 the human holds its pose.

    ``variant="asymmetry"`` / ``"approach"`` (TC-5 only): the GVM-SI experiments of sections
    4.3.2 and 4.3.1, a motionless human and a robot hand that approaches to about D_min (and, for
    the asymmetry test, moves back along the same path). ``variant="computed"`` (TC5-v2 only):
    Fig. 4.13's similar case for the scalers computed but not applied (the hands pass close
    without touching).

    ## Spaces, rewards, costs
    Action and observation spaces and ``info`` as :class:`~hri_safety_gym.envs.scenarios.SetupEnv`
    (the observation's target is the end-effector position at the goal, its progress the fraction
    of the joint-space distance covered). Reward terms: ``progress`` (progress gained in the step)
    and ``action`` (as the setups), in ``info["reward_<term>"]``.

    ## Episode end
    Terminated when every joint is within 0.01 rad of the goal; truncated at
    ``max_episode_seconds`` (default 8 s).

    ## Arguments
    ``case`` (1..6, fixed by the id), ``variant``, ``layout_version`` (fixed by the id: 1 for
    v0/v1, 2 for v2, 3 for v3; default 3, the latest), ``layout`` (a custom
    :class:`~hri_safety_gym.envs.layouts.CaseLayout` instead of the id's, e.g. a candidate of
    ``benchmarks/tc6_layout_search.py``; with ``variant="standard"`` only),
    ``action_penalty`` (0.001, the weight of the reward term ``action``),
    ``human`` ("scripted" | "replay" with ``motion_file`` | "none"), ``sensor``,
    ``control_dt``, ``max_episode_seconds`` (8 s), ``render_mode``.
    The scripted test-case human takes no keywords; a replay takes those of
    :meth:`~hri_safety_gym.envs.human.replay.ReplayMotion.from_file` (``rate``, ``loop``, ...).
    Any other keyword raises ``ParameterError`` / ``UnknownNameError`` naming it.

    ## Version history
    v3: attribution by the robot's command or actual motion, servos with anti-windup, the fixed
    info schema (see :data:`~hri_safety_gym.envs.LATEST`); TC-6 re-read
    (:data:`~hri_safety_gym.envs.layouts.TC6_V3`): the human's hand rests outside D_max and
    starts moving with the robot (0.5 s), crosses the robot hand's path and goes back, so the
    case can end; the other cases' layouts as v2.
    v2: the fitted layouts (:data:`~hri_safety_gym.envs.layouts.TEST_CASES_V2`):
    every pair starts farther apart than D_min (TC-1's human hand was 0.086 m from the robot's
    elbow in v1); TC-5's human starts moving with the robot (0.5 s) and goes back after 0.5 s,
    the robot's hand goes to 0.42 m and back, and ``variant="computed"`` serves Fig. 4.13;
    ``human="none"``.
    v1: ``info["cost"]`` on robot-caused contacts only, as the setups' v1.
    v0: first release.
    """

    human_keywords: ClassVar[Mapping[str, tuple[str, ...]]] = MappingProxyType(
        {"scripted": (), "replay": HUMAN_KEYWORDS["replay"], "none": ()})
    """The test cases' humans: their own scripted poses (no keywords), a replay, or none."""

    def __init__(self, case: int, *, variant: str = "standard", max_episode_seconds: float = 8.0,
                 layout_version: int = 3, layout: CaseLayout | None = None,
                 **kwargs) -> None:
        if not isinstance(case, int | np.integer) or not 1 <= case <= len(TEST_CASES):
            raise ParameterError(f"case must be an int in [1, {len(TEST_CASES)}], got {case!r}")
        if layout_version not in TEST_CASE_LAYOUTS:
            raise ParameterError(f"layout_version must be one of {sorted(TEST_CASE_LAYOUTS)}, "
                                 f"got {layout_version!r}")
        self.layout_version = layout_version
        variants = TEST_CASE_VARIANT_LAYOUTS[layout_version]
        self.variant = check_choice("test-case variant", variant,
                                    ("standard", *variants))
        if variant != "standard" and case != 5:
            raise ParameterError(f"variant={variant!r} is an option of HRISafety/TC5 only, "
                                 f"got case {case}")
        if layout is not None and not isinstance(layout, CaseLayout):
            raise ParameterError(f"layout must be a CaseLayout or None, got {layout!r}")
        if layout is not None and variant != "standard":
            raise ParameterError(f"layout= replaces the case's layout, it takes no variant, got "
                                 f"variant={variant!r}")
        self.layout: CaseLayout = (layout if layout is not None
                                   else TEST_CASE_LAYOUTS[layout_version][case - 1]
                                   if variant == "standard" else variants[variant])
        super().__init__(max_episode_seconds=max_episode_seconds, **kwargs)

    def _scene_spec(self) -> SceneSpec:
        return SceneSpec()  # the test cases happen away from the table (Fig. 3.15)

    def _make_task(self) -> MotionTask:
        lay = self.layout
        start, _ = robot_configuration(lay.robot_start)
        goal, goal_ee = robot_configuration(lay.robot_goal)
        waypoints = [start, goal, start] if lay.robot_returns else [start, goal]
        durations = np.full(len(waypoints) - 1, lay.duration)
        return MotionTask(np.array(waypoints), durations, goal_ee, start_hold=lay.start_hold)

    def _make_motion(self) -> HumanMotion:
        lay = self.layout
        root = np.array([*lay.human_root, 0.0])
        if self.human == "none":
            return absent_human()
        if self.human == "replay":
            return make_motion("replay", root_position=root, root_yaw=lay.human_yaw,
                               motion_file=self.motion_file, **self.human_params)
        if self.human_params:
            raise ParameterError(f"unexpected keyword arguments {sorted(self.human_params)} for "
                                 "a scripted test-case human")
        if not lay.human_keyframes:
            return StaticPose(human_pose(lay), root, lay.human_yaw)
        times = [t for t, _ in lay.human_keyframes]
        poses = [human_pose(lay, reach) for _, reach in lay.human_keyframes]
        return KeyframeMotion(poses, times, root, lay.human_yaw)


def human_pose(layout: CaseLayout, reach: tuple = ()) -> HumanPose:
    """The human's pose of a test case: standing, the named angles, then the palm targets
    (``reach``, by default the layout's ``human_reach``)."""
    pose = HumanPose.standing().replace(**layout.human_angles)
    root = np.array([*layout.human_root, 0.0])
    for side, target in reach or layout.human_reach:
        pose = skeleton_for().reach(side, np.array(target), pose, root, layout.human_yaw)
    return pose


def robot_configuration(spec: dict[str, float] | tuple[float, float, float]
                        ) -> tuple[np.ndarray, np.ndarray]:
    """Commanded-joint configuration (rad) and right end-effector position (m) of a TC spec.

    ``spec`` is joint angles over :func:`task_home`, or a right end-effector position solved by
    inverse kinematics from it.
    """
    if isinstance(spec, dict):
        q = {**task_home(), **spec}
        config = np.array([q[j] for j in COMMANDED_JOINTS])
        return config, robot_model_kinematics(config)["r_ee"]
    configs, _ = reach_configurations(np.array([spec]), side="r")
    return configs[0], np.array(spec, dtype=float)

