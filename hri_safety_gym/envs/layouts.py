"""Placements of robot, human, table and props for setups 1..8 and test cases TC-1..TC-6.

Frames: the world frame is the robot's. The robot stands at the origin facing +x, its left on +y,
z up, the floor at z = 0. The human's root stands at ``human_root`` (x, y on the floor) facing
``human_yaw`` (rad, about +z, 0 = facing +x).

Source: dissertation section 3.3.5 and Fig. 3.16. The text gives the right-feet separations
(0.76, 0.76, 0.78 x 4, 0.49, 0.67 m) and the relative orientations; the figure with the exact poses
and the moving links is not in the text. How each setup was read is written next to its data below;
the right-feet separation is not stored but solved (:func:`place_human`) and checked by a test
against the models' foot positions.

All lengths in m, angles in rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from hri_safety_gym.envs.human.segments import SEGMENTS, HumanDimensions
from hri_safety_gym.envs.robot import RobotDimensions
from hri_safety_gym.errors import ParameterError

TABLE_HEIGHT = 0.70
"""Table top height (m), section 3.3.5."""

TARGET_HEIGHT_ABOVE_TABLE = 0.20
"""The robot's five targets lie on a plane about 0.20 m above the table (section 3.3.5)."""

ROBOT_FOOT_HALF_SPACING = RobotDimensions().hip_width / 2
"""Lateral offset of the robot's right foot (ankle) from its root (m)."""

HUMAN_FOOT_HALF_SPACING = -float(
    HumanDimensions().joint_offsets[SEGMENTS.index("RightUpperLeg")][1])
"""Lateral offset of the human's right hip, knee and ankle from its root (m)."""

ROBOT_TARGETS = np.array([
    [0.30, -0.32, TABLE_HEIGHT + TARGET_HEIGHT_ABOVE_TABLE],
    [0.38, -0.20, TABLE_HEIGHT + TARGET_HEIGHT_ABOVE_TABLE],
    [0.36, -0.04, TABLE_HEIGHT + TARGET_HEIGHT_ABOVE_TABLE],
    [0.26, -0.10, TABLE_HEIGHT + TARGET_HEIGHT_ABOVE_TABLE],
    [0.24, -0.24, TABLE_HEIGHT + TARGET_HEIGHT_ABOVE_TABLE],
])
"""The five end-effector targets of the robot's task (m, world = robot frame), for the right hand.

Chosen by this project: an arc in front of the right shoulder, 0.24..0.38 m ahead of the robot and
0.04..0.32 m to its right, on the plane 0.20 m above the table; every pair is 0.12..0.30 m apart so
each move is long enough for the nominal speed to exceed V_safe. The same in every setup (the
dissertation's robot task does not change between setups).
"""

BOXES_LOCAL = np.array([[0.30, 0.00], [0.34, -0.16], [0.28, -0.32]])
"""The human's three boxes in the human's frame (x ahead, y left; m), for the moving right arm.

An arc in front of the right shoulder (0.17 m right of the body axis), within reach of a slight
bow; mirrored in y for the left arm. The box tops are at table height plus ``BOX_HEIGHT``.
"""

BOX_HEIGHT = 0.10
"""Height of the human's boxes above the table top (m)."""

MIN_BOX_TARGET_CLEARANCE = 0.15
"""Horizontal distance (m) every box keeps from every robot target: the boxes and the robot's
targets are separate places on the table (Fig. 3.16); the arms meet on their way."""


@dataclass(frozen=True)
class Table:
    """An axis-aligned table: centre (x, y) and half sizes (m); top at ``TABLE_HEIGHT``."""

    center: tuple[float, float]
    half_size: tuple[float, float]


@dataclass(frozen=True)
class SetupLayout:
    """One HRI scenario of Fig. 3.16.

    Attributes:
        setup: 1..8.
        description: the dissertation's words for the orientation.
        right_feet_separation: distance between the right feet of human and robot (m).
        human_yaw: facing of the human (rad, 0 = the robot's facing +x).
        bearing: direction (rad, world) from the robot's right foot to the human's right foot.
        moving_arms: the human's arm(s) that move balls: "right" and/or "left".
        boxes_offset: shift (x ahead, y left; m) of the box arc in the human's frame, so that
            every box keeps ``MIN_BOX_TARGET_CLEARANCE`` from the robot's targets.
        reading: how the layout was read from the text.
        idle_pose: joint angles (name, rad) of the human's idle arm over its rest pose (v2;
            empty: the idle arm hangs plumb, as v1).
        parking_position: where Withdrawal parks the robot's right end-effector in TakeOut
            (x, y, z in m, robot = world frame), or None for the Withdrawal wrapper's default
            (every shipped layout; ``benchmarks/parking_search.py`` passes its candidates
            this way).
    """

    setup: int
    description: str
    right_feet_separation: float
    human_yaw: float
    bearing: float
    moving_arms: tuple[str, ...]
    reading: str
    boxes_offset: tuple[float, float] = (0.0, 0.0)
    idle_pose: tuple[tuple[str, float], ...] = ()
    parking_position: tuple[float, float, float] | None = None
    human_root: np.ndarray = field(init=False, repr=False)
    boxes: np.ndarray = field(init=False, repr=False)
    tables: tuple[Table, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not 1 <= self.setup <= 8:
            raise ParameterError(f"setup must be in [1, 8], got {self.setup}")
        for arm in self.moving_arms:
            if arm not in ("right", "left"):
                raise ParameterError(f"moving_arms entries must be 'right' or 'left', got {arm!r}")
        if self.parking_position is not None:
            try:
                parking = np.asarray(self.parking_position, dtype=float)
            except (TypeError, ValueError):
                parking = np.full(0, np.nan)
            if parking.shape != (3,) or not np.all(np.isfinite(parking)):
                raise ParameterError("parking_position must be None or 3 finite coordinates "
                                     f"(x, y, z in m), got {self.parking_position!r}")
        object.__setattr__(self, "human_root",
                           place_human(self.right_feet_separation, self.bearing, self.human_yaw))
        side = 1.0 if self.moving_arms[0] == "right" else -1.0
        local = BOXES_LOCAL * np.array([1.0, side]) + np.asarray(self.boxes_offset)
        object.__setattr__(self, "boxes", human_to_world(local, self.human_root, self.human_yaw,
                                                         TABLE_HEIGHT + BOX_HEIGHT))
        object.__setattr__(self, "tables", tables_for(ROBOT_TARGETS[:, :2], self.boxes[:, :2]))

    @property
    def targets(self) -> np.ndarray:
        """The robot's five targets (5, 3) in m."""
        return ROBOT_TARGETS


def place_human(separation: float, bearing: float, yaw: float) -> np.ndarray:
    """Human root (x, y, 0) whose right foot is ``separation`` m from the robot's right foot.

    Args:
        separation: right-feet distance (m).
        bearing: world direction (rad) from the robot's right foot to the human's right foot.
        yaw: the human's facing (rad).
    """
    robot_right_foot = np.array([0.0, -ROBOT_FOOT_HALF_SPACING])
    human_right_foot = robot_right_foot + separation * np.array([math.cos(bearing),
                                                                 math.sin(bearing)])
    # The human's right foot is HUMAN_FOOT_HALF_SPACING to the right of its root.
    right = np.array([math.sin(yaw), -math.cos(yaw)])
    root = human_right_foot - HUMAN_FOOT_HALF_SPACING * right
    return np.array([root[0], root[1], 0.0])


def human_to_world(local_xy: np.ndarray, root: np.ndarray, yaw: float, z: float) -> np.ndarray:
    """Map points (k, 2) from the human's floor frame to world (k, 3) at height ``z``."""
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -s], [s, c]])
    xy = local_xy @ rot.T + root[:2]
    return np.column_stack([xy, np.full(len(xy), z)])


TABLE_MARGIN = 0.08
"""A table reaches this far (m) beyond the targets and boxes it carries."""

SHARED_TABLE_REACH = 0.8
"""Boxes within this distance (m) of the robot's targets share the robot's table."""


def _table_around(points: np.ndarray) -> Table:
    low, high = points.min(axis=0) - TABLE_MARGIN, points.max(axis=0) + TABLE_MARGIN
    return Table(center=tuple(map(float, (low + high) / 2)),
                 half_size=tuple(map(float, (high - low) / 2)))


def tables_for(targets_xy: np.ndarray, boxes_xy: np.ndarray) -> tuple[Table, ...]:
    """The tables of a setup: one around targets and boxes, or two when they are far apart.

    The dissertation's table is 0.70 m high and its size is not given; each table here is the
    rectangle around what it carries plus ``TABLE_MARGIN``. In setup 7 (back to back) the human
    works at a second table behind the robot.
    """
    gap = np.linalg.norm(boxes_xy[:, None] - targets_xy[None], axis=-1).min()
    if gap <= SHARED_TABLE_REACH:
        return (_table_around(np.vstack([targets_xy, boxes_xy])),)
    return (_table_around(targets_xy), _table_around(boxes_xy))


def right_feet_separation(human_root: np.ndarray, human_yaw: float) -> float:
    """Right-feet distance (m) of a human placed at ``human_root`` facing ``human_yaw``."""
    right = np.array([math.sin(human_yaw), -math.cos(human_yaw)])
    human_foot = np.asarray(human_root)[:2] + HUMAN_FOOT_HALF_SPACING * right
    return float(np.linalg.norm(human_foot - np.array([0.0, -ROBOT_FOOT_HALF_SPACING])))


_PI = math.pi
_FEET = ROBOT_FOOT_HALF_SPACING + HUMAN_FOOT_HALF_SPACING  # right feet lateral offset, facing

SETUPS: tuple[SetupLayout, ...] = (
    SetupLayout(
        1, "same direction", 0.76, human_yaw=0.0, bearing=-_PI / 2, moving_arms=("left",),
        boxes_offset=(-0.04, -0.02),
        reading="Side by side at one long table, both facing +x. The human stands on the robot's "
                "right (the robot works with its right hand), so the human's left arm is the one "
                "near the robot and moves the balls; boxes in front of the human, toward the "
                "robot.",
    ),
    SetupLayout(
        2, "facing each other", 0.76, human_yaw=_PI, bearing=math.asin(_FEET / 0.76),
        moving_arms=("right",), boxes_offset=(-0.04, -0.06),
        reading="Across the table, face to face, the human's root straight ahead of the robot's "
                "(right feet offset laterally by the two half foot spacings). The human moves the "
                "balls with its right arm, on the robot's left: with its left arm the boxes "
                "would lie on the robot's targets, 0.76 m apart leaves no room for both, and "
                "the scene would be a permanent collision rather than a shared table.",
    ),
    SetupLayout(
        3, "human rotated 45 deg left", 0.78, human_yaw=_PI + _PI / 4,
        bearing=math.radians(-30.0), moving_arms=("right",),
        reading="The human stands across the table, in front of the robot's right hand (bearing "
                "-30 deg from the robot's right foot), turned 45 deg to its left "
                "(counter-clockwise from above); its right arm then faces the robot's targets and "
                "moves the balls. The bearing is the one nearest to straight ahead that keeps its "
                "boxes MIN_BOX_TARGET_CLEARANCE from the targets.",
    ),
    SetupLayout(
        4, "human rotated 45 deg right", 0.78, human_yaw=_PI - _PI / 4,
        bearing=math.radians(20.0), moving_arms=("left",),
        reading="Mirror of setup 3: turned 45 deg to its right, its left arm faces the robot's "
                "targets and moves the balls; at bearing +20 deg (in front of the robot's left "
                "hand), the nearest to straight ahead that keeps its boxes clear of the targets.",
    ),
    SetupLayout(
        5, "human rotated 90 deg left", 0.78, human_yaw=_PI + _PI / 2,
        bearing=math.radians(5.0), moving_arms=("right",),
        reading="In front of the robot, turned 90 deg left so it faces -y along the table's far "
                "side; the table and the robot's workspace are on its right, so the right arm "
                "moves the balls, reaching sideways.",
    ),
    SetupLayout(
        6, "human rotated 90 deg right", 0.78, human_yaw=_PI - _PI / 2,
        bearing=0.0, moving_arms=("left",),
        reading="Mirror of setup 5: straight ahead across the table, facing +y, the table on "
                "its left; the left arm moves the balls, reaching sideways past the robot's right "
                "hand, elbow first (the dissertation notes M-3's closest point is mostly on the "
                "elbow in setup 6).",
    ),
    SetupLayout(
        7, "back to back", 0.49, human_yaw=_PI, bearing=_PI - math.asin(_FEET / 0.49),
        moving_arms=("right",),
        reading="Back to back: the human stands behind the robot facing -x and works at a second "
                "table behind it with its right arm. Every robot motion toward its targets moves "
                "away from the human, the case where the asymmetry of AVM pays off.",
    ),
    SetupLayout(
        8, "opposite directions, one to the right of the other", 0.67, human_yaw=_PI,
        bearing=math.radians(-35.0), moving_arms=("left",),
        reading="Facing in opposite directions across the table but shifted: the human stands "
                "diagonally ahead on the robot's right (bearing -35 deg from the robot's right "
                "foot), facing -x, and moves balls with its left arm, the one on the robot's "
                "side. Read as 'facing each other, offset' rather than 'facing away': the "
                "dissertation reports strong interaction in setup 8. At -26.5 deg (root 0.6 m "
                "ahead) the human's idle right arm hangs where the robot's hand rests.",
    ),
)


@dataclass(frozen=True)
class CaseLayout:
    """One test case: a short, a priori dangerous motion (sections 3.3.4 and 4.3.3).

    The robot moves its right arm (or turns its chest) from ``robot_start`` to ``robot_goal``;
    each is either joint angles (rad) that override the robot's home configuration, or a right
    end-effector position (m) solved by inverse kinematics from the home configuration.
    The human stands at ``human_root`` facing ``human_yaw`` in the pose given by joint angles
    ``human_angles`` (rad, over the relaxed standing pose) and optional palm ``human_reach``
    targets (side, world point in m) solved by the human's arm inverse kinematics. With
    ``human_keyframes`` ((time s, reach targets), ...) the hand moves between those palm targets
    (minimum-jerk, at rest at each keyframe); without, the human holds its pose. With
    ``robot_returns`` the robot goes back to its start along the same path after the goal.

    Attributes:
        case: 1..6.
        description: the dissertation's words.
        duration: duration of the robot's motion (s), minimum-jerk.
        start_hold: the robot holds its start for this long first (s).
        reading: how the case was read from the text.
    """

    case: int
    description: str
    human_root: tuple[float, float]
    human_yaw: float
    robot_start: dict[str, float] | tuple[float, float, float]
    robot_goal: dict[str, float] | tuple[float, float, float]
    duration: float
    reading: str
    human_angles: dict[str, float] = field(default_factory=dict)
    human_reach: tuple[tuple[str, tuple[float, float, float]], ...] = ()
    human_keyframes: tuple[tuple[float, tuple[tuple[str, tuple[float, float, float]], ...]],
                           ...] = ()
    robot_returns: bool = False
    start_hold: float = 0.5

    def __post_init__(self) -> None:
        if not 1 <= self.case <= 6:
            raise ParameterError(f"case must be in [1, 6], got {self.case}")
        if self.duration <= 0:
            raise ParameterError(f"duration must be > 0 s, got {self.duration}")


_ARM_FORWARD = {"r_shoulder_pitch": -0.7}

TEST_CASES: tuple[CaseLayout, ...] = (
    CaseLayout(
        1, "the robot bends its arm while the human's arm is right next to the robot's elbow",
        human_root=(0.80, -0.22), human_yaw=_PI,
        human_reach=(("left", (0.30, -0.22, 1.22)),),
        robot_start={**_ARM_FORWARD, "r_elbow_pitch": -0.3},
        robot_goal={**_ARM_FORWARD, "r_elbow_pitch": -2.1}, duration=2.0,
        reading="The human faces the robot across the table and holds its left forearm and hand "
                "above the robot's right elbow, 0.09 m from it; the robot's extended forearm "
                "folds up (elbow -0.3 -> -2.1 rad) and traps the hand between forearm and upper "
                "arm (crush).",
    ),
    CaseLayout(
        2, "the robot moves its arm toward the human body; the closest point is a non-moving "
           "joint, not the fastest point",
        human_root=(-0.04, -0.68), human_yaw=0.0,
        robot_start={"r_shoulder_pitch": -0.35, "r_shoulder_roll": -0.1,
                     "r_elbow_pitch": -0.35},
        robot_goal={"r_shoulder_pitch": -0.35, "r_shoulder_roll": -1.45,
                    "r_elbow_pitch": -0.35}, duration=1.6,
        reading="The human stands beside the robot on its right, facing the same way, its arms "
                "hanging; the robot raises its nearly straight right arm sideways (shoulder roll "
                "-0.1 -> -1.45 rad) into the human's left arm and flank. The closest robot point "
                "is on the shoulder and upper arm, which hardly move, while the hand is the "
                "fastest point.",
    ),
    CaseLayout(
        3, "the robot turns its body toward the human",
        human_root=(0.28, -0.52), human_yaw=_PI / 2,
        robot_start={"chest_yaw": 0.55}, robot_goal={"chest_yaw": -0.60}, duration=1.6,
        reading="The human stands at the robot's front right, facing +y (its front toward the "
                "robot's side); the robot, arms in the home pose, turns its chest from 0.55 rad "
                "left to 0.60 rad right, sweeping its right hand into the human's hip.",
    ),
    CaseLayout(
        4, "the human's arm is bent 90 deg; the robot moves its right arm parallel to the "
           "human's upper arm and hits the forearm",
        human_root=(0.62, -0.30), human_yaw=_PI,
        human_angles={"left_elbow_flexion": _PI / 2, "left_shoulder_abduction": 0.05},
        robot_start=(0.42, -0.50, 1.50), robot_goal=(0.42, -0.50, 1.00), duration=1.6,
        reading="The human faces the robot across the table, its left upper arm hanging and the "
                "forearm horizontal toward the robot (elbow 90 deg). The robot's right hand moves "
                "straight down, parallel to the human's upper arm and 0.20 m in front of it, "
                "onto the forearm: the closest point to the hand is on the upper arm, the "
                "collision is with the forearm.",
    ),
    CaseLayout(
        5, "human and robot move their hands toward a direct collision (parallel velocities)",
        human_root=(1.00, -0.25), human_yaw=_PI, human_angles={"trunk_flexion": 0.35},
        human_reach=(("left", (0.68, -0.25, 1.05)),),
        human_keyframes=((0.9, (("left", (0.68, -0.25, 1.05)),)),
                         (1.9, (("left", (0.46, -0.25, 1.05)),))),
        robot_start=(0.22, -0.25, 1.05), robot_goal=(0.58, -0.25, 1.05), duration=1.6,
        reading="Face to face across the table, hands at the same height on one line along x. "
                "The robot's hand moves +x toward the human's left hand, from beyond D_max; from "
                "0.9 s the human's hand moves 0.22 m toward the robot in 1 s (parallel "
                "velocities, peak 0.41 m/s).",
    ),
    CaseLayout(
        6, "human and robot move their hands toward a common region (perpendicular velocities)",
        human_root=(0.45, -0.72), human_yaw=_PI / 2, human_angles={"trunk_flexion": 0.45},
        human_reach=(("right", (0.45, -0.52, 1.05)),),
        human_keyframes=((0.9, (("right", (0.45, -0.52, 1.05)),)),
                         (1.9, (("right", (0.45, -0.16, 1.05)),))),
        robot_start=(0.22, -0.25, 1.05), robot_goal=(0.58, -0.25, 1.05), duration=1.6,
        reading="The human stands at the robot's right facing +y, its right hand 0.27 m beside "
                "the robot hand's path; the robot's hand moves +x through the point (0.45, -0.25, "
                "1.05) m that the human's hand crosses moving +y from 0.9 s (perpendicular "
                "velocities).",
    ),
)


_MOTIONLESS_HAND = dict(human_root=(1.00, -0.25), human_yaw=_PI,
                        human_angles={"trunk_flexion": 0.35},
                        human_reach=(("left", (0.68, -0.25, 1.05)),))

TEST_CASE_VARIANTS: dict[str, CaseLayout] = {
    "asymmetry": CaseLayout(
        5, "the robot approaches a motionless human until nearly stopped, then moves away "
           "along the same path (section 4.3.2)",
        robot_start=(0.22, -0.25, 1.05), robot_goal=(0.45, -0.25, 1.05), duration=1.5,
        robot_returns=True,
        reading="TC-5's layout with the human holding its hand still; the robot's hand goes "
                "+x to about 0.10 m from the human's fingers (D_min, where AVM stops an "
                "approach) and back.", **_MOTIONLESS_HAND),
    "approach": CaseLayout(
        5, "a simple approach to a motionless human (the fair comparison, section 4.3.1)",
        robot_start=(0.22, -0.25, 1.05), robot_goal=(0.45, -0.25, 1.05), duration=1.5,
        reading="TC-5's layout with the human holding its hand still; the robot's hand goes "
                "+x to about 0.10 m from the human's fingers.", **_MOTIONLESS_HAND),
}
"""The two GVM-SI experiments of sections 4.3.1-4.3.2, as ``variant=`` of ``HRISafety/TC5-v1``."""


_TC5_REACH = (("left", (0.68, -0.25, 1.05)),)
TC5_V2_TIMING = dict(human_start=0.5, human_reach_time=1.0, human_hold=0.5)
"""TC-5 v2's human timing (s): the hand starts moving with the robot (0.5 s, the end of the
robot's start hold), reaches in 1 s, holds 0.5 s and goes back in 1 s."""


def _tc5_v2_keyframes(target_x: float) -> tuple:
    t0, reach, hold = (TC5_V2_TIMING[k] for k in ("human_start", "human_reach_time",
                                                  "human_hold"))
    target = (("left", (target_x, -0.25, 1.05)),)
    return ((t0, _TC5_REACH), (t0 + reach, target), (t0 + reach + hold, target),
            (t0 + 2 * reach + hold, _TC5_REACH))


TC5_V2 = CaseLayout(
        5, "human and robot move their hands toward a direct collision (parallel velocities)",
        human_root=(1.00, -0.25), human_yaw=_PI, human_angles={"trunk_flexion": 0.35},
        human_reach=_TC5_REACH, human_keyframes=_tc5_v2_keyframes(0.46),
        robot_start=(0.22, -0.25, 1.05), robot_goal=(0.42, -0.25, 1.05), duration=1.6,
        robot_returns=True,
        reading="v2. Face to face across the table, hands at the same height on one "
                "line along x. Both hands start moving at 0.5 s, when the robot's start hold "
                "ends: section 4.3.3 has human and robot 'moving their hands toward a direct "
                "collision', and Fig. 4.12's profiles are the same for both methods 'before the "
                "human moves', so the human must start while neither method restricts (in v1 "
                "the hand started at 0.9 s, after M-4's restriction at 0.88 s, so the layout, "
                "not the method, decided the onset). The robot's hand goes +x from 0.22 to "
                "0.42 m and back (1.6 s each way); the human's left hand goes 0.22 m toward the "
                "robot (0.68 -> 0.46 m) in 1 s, holds 0.5 s and goes back in 1 s: 'the human "
                "and the robot start to move away' (Fig. 4.13's text). The robot's goal is "
                "short of v1's 0.58 m so that, once the hand is back, the goal is more than "
                "D_max from the human and the case can end (v1's goal is within D_min of the "
                "resting hand, so a method never lets it finish). Without a method the hands "
                "collide at about 1.2 s.")
"""TC-5 of the v2 ids (the human starts moving with the robot)."""

TEST_CASE_VARIANTS_V2: dict[str, CaseLayout] = {
    **TEST_CASE_VARIANTS,
    "computed": replace(
        TC5_V2,
        description="TC-5 with the scalers computed but not applied (section 4.3.3, Fig. 4.13)",
        human_keyframes=_tc5_v2_keyframes(0.52), robot_goal=(0.38, -0.25, 1.05),
        reading="v2's TC-5 with both hands stopping 0.04 m (robot) and 0.06 m (human) earlier "
                "so that the hands pass close (about 0.02 m) without touching: with the "
                "scalers computed but not applied the robot runs its whole trajectory, and a "
                "collision with the human, who never yields, would throw the arm about and make "
                "the rest of the scalers meaningless. 'A similar test case is used, the only "
                "difference is that the robot speed restriction is not applied' (section "
                "4.3.3); run it with apply=False."),
}
"""``variant=`` of ``HRISafety/TC5-v2``: v1's two and ``"computed"`` (Fig. 4.13)."""

TEST_CASE_VARIANT_LAYOUTS: dict[int, dict[str, CaseLayout]] = {1: TEST_CASE_VARIANTS,
                                                               2: TEST_CASE_VARIANTS_V2,
                                                               3: TEST_CASE_VARIANTS_V2}
"""``variant=`` layouts of TC-5 by layout version (3: as 2; TC-6 has none, its text gives no
GVM-SI experiment on it)."""

# --- v2 -----------------------------------------------------------------------------------------

TEST_CASES_V2: tuple[CaseLayout, ...] = (
    CaseLayout(
        1, TEST_CASES[0].description, human_root=(0.80, -0.22), human_yaw=_PI,
        human_reach=(("left", (0.30, -0.22, 1.26)),),
        robot_start={**_ARM_FORWARD, "r_elbow_pitch": -0.3},
        robot_goal={**_ARM_FORWARD, "r_elbow_pitch": -2.1}, duration=2.0,
        reading="As v1, with the human's left hand 0.04 m higher above the robot's right elbow, "
                "so the case starts outside D_min (v1: 0.086 m, where M-1 and M-2 never move); "
                "the folding forearm still traps the hand against the upper arm (crush).",
    ),
    *TEST_CASES[1:4], TC5_V2, TEST_CASES[5],
)
"""The test cases of the v2 ids: TC-1 re-laid (it started inside D_min), TC-5 re-read
(the human starts moving with the robot), the others as v1 (they satisfy
:func:`hri_safety_gym.envs.validity.check_test_case`)."""

# --- v3 -----------------------------------------------------------------------------------------

TC6_PATH_Y = -0.25
"""y (m) of the robot hand's path in TC-6 (+x at 1.05 m height, as v1/v2)."""
TC6_V3_TIMING = dict(human_start=0.5, human_hold=0.5)
"""TC-6 v3's human timing (s): the hand starts moving with the robot (0.5 s, the end of the
robot's start hold), holds 0.5 s at its target and goes back in its reach time."""


def tc6_layout(rest_distance: float, crossing_x: float, reach_time: float, reading: str,
               root_offset: tuple[float, float] = (0.0, 0.47), beyond: float = 0.09,
               trunk_flexion: float = 0.45, height: float = 1.05) -> CaseLayout:
    """A TC-6 layout of the v3 kind (the candidates of ``benchmarks/tc6_layout_search.py`` and
    the chosen :data:`TC6_V3`).

    The human stands at the robot's right facing +y, its root ``root_offset`` = (a, b) m from
    the crossing point (a short of it in x, b beside the path), its trunk bent ``trunk_flexion``
    rad; its right palm rests ``rest_distance`` m beside the robot hand's path (at x =
    ``crossing_x``), moves +y from ``TC6_V3_TIMING["human_start"]`` for ``reach_time`` s
    (minimum-jerk, in joint space) to ``beyond`` m past the path, holds there and goes back in
    ``reach_time``. The robot's hand moves +x from 0.22 to 0.58 m at ``height`` (1.6 s, after
    the 0.5 s start hold), through the crossing point (``crossing_x``, -0.25, ``height``) m.
    """
    t0, hold = TC6_V3_TIMING["human_start"], TC6_V3_TIMING["human_hold"]
    rest = (("right", (crossing_x, TC6_PATH_Y - rest_distance, height)),)
    target = (("right", (crossing_x, TC6_PATH_Y + beyond, height)),)
    return CaseLayout(
        6, TEST_CASES[5].description,
        human_root=(crossing_x - root_offset[0], TC6_PATH_Y - root_offset[1]),
        human_yaw=_PI / 2, human_angles={"trunk_flexion": trunk_flexion}, human_reach=rest,
        human_keyframes=((t0, rest), (t0 + reach_time, target), (t0 + reach_time + hold, target),
                         (t0 + 2 * reach_time + hold, rest)),
        robot_start=(0.22, TC6_PATH_Y, height), robot_goal=(0.58, TC6_PATH_Y, height),
        duration=1.6, reading=reading)


_SEARCH = ("Chosen by the layout search (benchmarks/layout_search.py, docs/layouts.md) among the "
           "valid candidates, fitted to the dissertation's qualitative claims only: ")

SETUPS_V2: tuple[SetupLayout, ...] = (
    SetupLayout(
        1, "same direction", 0.76, human_yaw=0.0, bearing=math.radians(-120.0),
        moving_arms=("left",), boxes_offset=(0.08, -0.05),
        reading="Side by side, both facing +x, the human on the robot's right and a little behind "
                "(bearing -120 deg from the robot's right foot), moving the balls with its left "
                "arm, the one near the robot, at boxes shifted 0.08 m ahead and 0.05 m toward "
                "the robot. " + _SEARCH + "candidate S1-b-120-l-o11-plumb, 4 of 4 claims in the "
                "short runs.",
    ),
    SetupLayout(
        2, "facing each other", 0.76, human_yaw=_PI, bearing=math.radians(10.0),
        moving_arms=("right",), boxes_offset=(-0.08, -0.05),
        idle_pose=(("left_shoulder_abduction", 0.35),),
        reading="Across the table, face to face, the human's right foot at bearing +10 deg (its "
                "body a little to the robot's left); it moves the balls with its right arm, on "
                "the robot's left, at boxes drawn 0.08 m toward itself; its idle left arm is "
                "abducted 0.35 rad, away from the robot's right hand, which it faces. "
                + _SEARCH + "candidate S2-b+10-r-o1-abducted (the only valid one of the first "
                "pass), 3 of 4 claims in the short runs (M-3 not significantly faster than M-4).",
    ),
    SetupLayout(
        3, "human rotated 45 deg left", 0.78, human_yaw=_PI + _PI / 4,
        bearing=math.radians(20.0), moving_arms=("right",), boxes_offset=(-0.08, -0.10),
        reading="In front of the robot, a little to its left (bearing +20 deg), turned 45 deg to "
                "its left; its right arm faces the robot's targets and moves the balls at boxes "
                "drawn 0.08 m toward it and 0.10 m to its right. " + _SEARCH + "candidate "
                "S3-b+20-r-o0-plumb, 3 of 3 claims in the short runs.",
    ),
    SetupLayout(
        4, "human rotated 45 deg right", 0.78, human_yaw=_PI - _PI / 4,
        bearing=math.radians(-40.0), moving_arms=("right",), boxes_offset=(-0.12, 0.15),
        reading="In front of the robot's right hand (bearing -40 deg), turned 45 deg to its "
                "right; it moves the balls with its right arm at boxes drawn 0.12 m toward it "
                "and 0.15 m to its left, between the two. No first-pass candidate was valid "
                "(the box arc left the human's idle arm or body nearest the robot); "
                + _SEARCH + "candidate S4-b-40-r-w7-plumb of the wide pass, 3 of 3 claims in "
                "the short runs.",
    ),
    SetupLayout(
        5, "human rotated 90 deg left", 0.78, human_yaw=_PI + _PI / 2,
        bearing=math.radians(40.0), moving_arms=("right",), boxes_offset=(0.0, 0.05),
        reading="In front of the robot and to its left (bearing +40 deg), turned 90 deg left so "
                "it faces -y, the robot's workspace on its right; its right arm moves the balls, "
                "reaching sideways toward the robot, at boxes shifted 0.05 m to its left. "
                + _SEARCH + "candidate S5-b+40-r-o8-plumb, 3 of 3 claims in the short runs, and "
                "M-1 finishes (the claim that M-1 is cut 'in some robot configurations' only).",
    ),
    SetupLayout(
        6, "human rotated 90 deg right", 0.78, human_yaw=_PI - _PI / 2,
        bearing=math.radians(10.0), moving_arms=("left",), boxes_offset=(-0.08, 0.0),
        reading="In front of the robot (bearing +10 deg), turned 90 deg right so it faces +y, the "
                "table on its left; the left arm moves the balls, reaching sideways past the "
                "robot's right hand, at boxes drawn 0.08 m back toward its body. " + _SEARCH
                + "candidate S6-b+10-l-o2-plumb, 3 of 4 claims in the short runs (M-3 not "
                "significantly faster than M-4).",
    ),
    SetupLayout(
        7, "back to back", 0.49, human_yaw=_PI, bearing=math.radians(230.0),
        moving_arms=("right",), boxes_offset=(-0.12, -0.05),
        reading="Back to back: the human stands behind the robot and to its right (bearing "
                "230 deg, i.e. -130 deg, from the robot's right foot), facing -x, and works at a "
                "second table behind the robot with its right arm, the one on the robot's side, "
                "at boxes drawn 0.12 m toward its body. Every robot motion toward its targets "
                "moves away from the human. No first-pass candidate was valid (the working hand "
                "never came within D_max of the robot's arm); " + _SEARCH + "candidate "
                "S7-b+230-r-w3-plumb of the wide pass (6 valid of 994), 3 of 4 claims in the "
                "short runs (M-3 and M-4 not clearly faster than M-2).",
    ),
    SetupLayout(
        8, "opposite directions, one to the right of the other", 0.67, human_yaw=_PI,
        bearing=math.radians(-70.0), moving_arms=("right",), boxes_offset=(0.0, -0.10),
        reading="Facing opposite directions, side by side: the human stands on the robot's right, "
                "slightly ahead (bearing -70 deg), facing -x, so each is to the right of the "
                "other; it moves the balls with its right arm, the one on the robot's side, at "
                "boxes shifted 0.10 m to its right (toward the robot). " + _SEARCH + "candidate "
                "S8-b-70-r-o5-plumb, 3 of 4 claims in the short runs (M-3 not significantly "
                "faster than M-4).",
    ),
)
"""The setups of the v2 ids: valid by construction
(:mod:`hri_safety_gym.envs.validity`) and chosen by the layout search; the distances,
orientations, table, targets and clearances are v1's (the dissertation's)."""

TC6_V3 = tc6_layout(
    0.40, 0.45, 1.0, root_offset=(0.17, 0.62), beyond=0.0,
    reading="v3. The human stands at the robot's right facing +y, its right shoulder above the "
            "crossing point (0.45, -0.25, 1.05) m of the robot hand's path; its right palm "
            "rests 0.40 m beside the path, in front of its right hip. Both hands start moving "
            "at 0.5 s, when the robot's start hold ends: section 4.3.3 has 'The human and the "
            "robot are moving their hands toward a common region. In this dangerous situation, "
            "the velocity vectors are perpendicular' and 'Similarly in TC-6, the robot speed "
            "restriction starts earlier than AVM' (as Fig. 4.12's TC-5, whose profiles are the "
            "same for both methods 'before the human moves'), so the human must start while "
            "neither method restricts (in v1 and v2 the palm rested 0.27 m beside the path, "
            "within D_max, and moved from 0.9 s, after M-4 and GVM-SI had both restricted at "
            "0.74 s: the layout, not the method, decided the onset). The robot's hand goes +x "
            "from 0.22 to 0.58 m (1.6 s); the palm goes +y to the crossing point in 1 s (peak "
            "0.83 m/s), holds 0.5 s and goes back in 1 s, so the case can end. Every pair starts "
            "0.316 m apart, beyond D_max. Without a method the robot's hand meets the moving "
            "palm at 1.24 s, the velocities 101 deg apart. Fitted: the rest distance, the root's "
            "distance from the path, how far past it the palm goes, the crossing x and the "
            "reach time were chosen by "
            "benchmarks/tc6_layout_search.py (docs/layouts.md), GVM-SI's first restriction at "
            "least 0.1 s before M-4's being one of its criteria.")
"""TC-6 of the v3 ids (the human starts moving with the robot, from outside D_max)."""

TEST_CASES_V3: tuple[CaseLayout, ...] = (*TEST_CASES_V2[:5], TC6_V3)
"""The test cases of the v3 ids: v2's, TC-6 re-read (:data:`TC6_V3`)."""

SETUP3_V3 = SetupLayout(
    3, "human rotated 45 deg left", 0.78, human_yaw=_PI + _PI / 4,
    bearing=math.radians(30.0), moving_arms=("left",), boxes_offset=(-0.06, -0.10),
    idle_pose=(("right_shoulder_abduction", 0.35),),
    reading="v3. In front of the robot and to its left (bearing +30 deg), turned 45 deg to its "
            "left; it moves the balls with its left arm at boxes drawn 0.06 m toward it and "
            "0.10 m to its right, its idle right arm abducted 0.35 rad. Fitted, openly: chosen "
            "by the setup 3 pass of the layout search (benchmarks/layout_search.py --setup3, "
            "docs/layouts.md), candidate S3-b+30-l-t11-abducted, among the valid layouts the "
            "text allows, with 'M-4+Withdrawal completes setup 3 in the scripted full protocol' "
            "added to the claims the v2 layouts were fitted to (v2's layout, bearing +20 deg "
            "with the right arm, kept the robot's target 3 within Withdrawal's engage distance "
            "of the human for most of its cycle, and M-4+Withdrawal was cut at 400 s in every "
            "episode).")
"""Setup 3 of the v3 ids (re-fitted so that M-4+Withdrawal completes it)."""

SETUPS_V3: tuple[SetupLayout, ...] = (*SETUPS_V2[:2], SETUP3_V3, *SETUPS_V2[3:])
"""The setups of the v3 ids: v2's, setup 3 re-fitted (:data:`SETUP3_V3`)."""

SETUP_LAYOUTS: dict[int, tuple[SetupLayout, ...]] = {1: SETUPS, 2: SETUPS_V2, 3: SETUPS_V3}
"""The setups' layouts by ``layout_version``: 1 for the v0 and v1 ids, 2 for the v2 ids, 3 for
the v3 ids (layout version 3 changes setup 3 and TC-6)."""

TEST_CASE_LAYOUTS: dict[int, tuple[CaseLayout, ...]] = {1: TEST_CASES, 2: TEST_CASES_V2,
                                                        3: TEST_CASES_V3}
"""The test cases' layouts by ``layout_version``: 1 for the v0 and v1 ids, 2 for the v2 ids, 3
for the v3 ids."""
