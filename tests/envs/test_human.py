"""Tests of the kinematic human: segments, skeleton FK/IK, MJCF body, motion sources."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hri_safety_gym.envs.human.body import (
    HUMAN_CONAFFINITY,
    HUMAN_CONTYPE,
    build_human,
    mocap_poses,
)
from hri_safety_gym.envs.human.motion import (
    BallTaskMotion,
    HumanMotion,
    KeyframeMotion,
    StaticPose,
)
from hri_safety_gym.envs.human.segments import (
    REGIONS,
    SEGMENT_REGIONS,
    SEGMENTS,
    HumanDimensions,
)
from hri_safety_gym.envs.human.skeleton import JOINTS, N_JOINTS, HumanPose, Skeleton
from hri_safety_gym.errors import ParameterError, UnknownNameError

SK = Skeleton()
BOXES = np.array([[0.40, -0.18, 0.78], [0.40, 0.0, 0.78], [0.40, 0.18, 0.78]])
ROOT, YAW = np.array([0.3, -0.2, 0.0]), 0.6


def _boxes_world() -> np.ndarray:
    c, s = np.cos(YAW), np.sin(YAW)
    return ROOT + BOXES @ np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])


def test_segments_and_regions() -> None:
    assert len(SEGMENTS) == 23 == len(set(SEGMENTS))
    assert SEGMENTS[:7] == ("Pelvis", "L5", "L3", "T12", "T8", "Neck", "Head")
    assert SEGMENTS[-1] == "LeftToe"
    assert set(SEGMENT_REGIONS) == set(SEGMENTS)
    assert set(SEGMENT_REGIONS.values()) <= set(REGIONS)
    assert SEGMENT_REGIONS["Head"] == "skull_forehead"
    assert SEGMENT_REGIONS["RightToe"] == SEGMENT_REGIONS["LeftFoot"] == "lower_leg"
    assert SEGMENT_REGIONS["LeftForeArm"] == "lower_arm"


def test_dimensions_defaults_and_scaling() -> None:
    dims = HumanDimensions()
    assert dims.masses.sum() == pytest.approx(73.0)
    assert np.all(dims.radii > 0) and np.all(dims.lengths > 0)
    assert dims.segment("RightUpperArm").length == pytest.approx(0.2817)  # de Leva
    assert dims.segment("LeftLowerLeg").length == pytest.approx(0.4340)
    assert dims.hip_height == pytest.approx(0.924, abs=0.002)
    tall = HumanDimensions(height=1.90, mass=90.0)
    assert tall.lengths == pytest.approx(dims.lengths * 1.90 / 1.741)
    assert tall.masses.sum() == pytest.approx(90.0)
    with pytest.raises(ParameterError, match="height"):
        HumanDimensions(height=3.0)
    with pytest.raises(UnknownNameError, match="RightHand"):
        dims.segment("Hand")


def test_standing_height_and_floor() -> None:
    dims = SK.dims
    e = SK.segment_endpoints(HumanPose.zeros(), ROOT, YAW)
    top = (e[..., 2] + dims.radii[:, None]).max()
    bottom = (e[..., 2] - dims.radii[:, None]).min()
    assert top == pytest.approx(1.741, abs=1e-6)
    assert bottom == pytest.approx(0.0, abs=1e-6)
    pelvis = e[SEGMENTS.index("Pelvis")].mean(axis=0)
    assert pelvis[:2] == pytest.approx(ROOT[:2])
    # facing: toes ahead along the yaw direction, left foot on the left
    forward = np.array([np.cos(YAW), np.sin(YAW), 0])
    left = np.array([-np.sin(YAW), np.cos(YAW), 0])
    toe = e[SEGMENTS.index("LeftToe"), 1] - ROOT
    assert toe @ forward > 0.15 and toe @ left > 0.05


def test_fk_keeps_lengths_and_batches() -> None:
    q = np.random.default_rng(0).uniform(-1.5, 1.5, (64, N_JOINTS))
    e = SK.segment_endpoints(q, ROOT, YAW)
    assert e.shape == (64, 23, 2, 3)
    assert np.linalg.norm(e[..., 1, :] - e[..., 0, :], axis=-1) == pytest.approx(
        np.broadcast_to(SK.dims.lengths, (64, 23)), abs=1e-12)
    assert e[5] == pytest.approx(SK.segment_endpoints(HumanPose(q[5]), ROOT, YAW))
    # children start at their parent's joint: the forearm starts where the upper arm ends
    ua, fa = SEGMENTS.index("RightUpperArm"), SEGMENTS.index("RightForeArm")
    assert e[:, fa, 0] == pytest.approx(e[:, ua, 1])


@pytest.mark.parametrize(("name", "segment", "direction"), [
    ("right_shoulder_flexion", "RightForeArm", (1, 0, 0)),  # arm raised forward
    ("left_shoulder_abduction", "LeftForeArm", (0, 1, 0)),  # raised to the left side
    ("right_shoulder_abduction", "RightForeArm", (0, -1, 0)),
    ("trunk_flexion", "Neck", (1, 0, 0)),
    ("pelvis_tilt", "Neck", (1, 0, 0)),
    ("right_knee_flexion", "RightFoot", (-1, 0, 0)),
    ("left_hip_flexion", "LeftLowerLeg", (1, 0, 0)),
])
def test_joint_sign_conventions(name: str, segment: str, direction: tuple) -> None:
    i = SEGMENTS.index(segment)
    rest = SK.segment_endpoints(HumanPose.zeros())[i, 0]
    moved = SK.segment_endpoints(HumanPose.from_angles(**{name: 0.5}))[i, 0]
    assert (moved - rest) @ np.array(direction, float) > 0.02


def test_pelvis_tilt_keeps_legs() -> None:
    e0 = SK.segment_endpoints(HumanPose.zeros())
    e1 = SK.segment_endpoints(HumanPose.from_angles(pelvis_tilt=0.6))
    legs = [SEGMENTS.index(s) for s in SEGMENTS if "Leg" in s or "Foot" in s or "Toe" in s]
    assert e1[legs] == pytest.approx(e0[legs])


def test_pose_named_access() -> None:
    pose = HumanPose.standing().replace(right_elbow_flexion=1.0)
    assert pose["right_elbow_flexion"] == 1.0
    assert set(pose.as_dict()) == set(JOINTS)
    with pytest.raises(UnknownNameError, match="right_elbow_flexion"):
        pose.replace(right_elbow=1.0)
    with pytest.raises(ParameterError):
        HumanPose(np.zeros(3))


@pytest.mark.parametrize("side", ["right", "left"])
def test_reach_hits_targets(side: str) -> None:
    rng = np.random.default_rng(1)
    pose = HumanPose.standing().replace(pelvis_tilt=0.3, trunk_flexion=0.3,
                                        **{f"{side}_wrist_flexion": 0.4,
                                           f"{side}_forearm_pronation": 0.5})
    shoulder = SK.segment_endpoints(pose, ROOT, YAW)[SEGMENTS.index(side.capitalize()
                                                                   + "UpperArm"), 0]
    d = rng.normal(size=(200, 3))
    targets = shoulder + d / np.linalg.norm(d, axis=1, keepdims=True) * rng.uniform(
        0.25, 0.55, (200, 1))
    solved = SK.reach(side, targets, pose, ROOT, YAW)
    palm = SK.palm_position(SK.segment_endpoints(solved, ROOT, YAW), side)
    assert np.abs(palm - targets).max() < 1e-3
    other = [j for j in JOINTS if not (j.startswith(side) and ("shoulder" in j or "elbow" in j))]
    idx = [JOINTS.index(j) for j in other]
    assert solved.q[:, idx] == pytest.approx(np.broadcast_to(pose.q[idx], (200, len(idx))))
    # natural elbow: below the shoulder-palm line for table-height targets
    table = SK.reach(side, _boxes_world()[1] + np.array([0, 0, 0.05]), pose, ROOT, YAW)
    e = SK.segment_endpoints(table, ROOT, YAW)
    elbow = e[SEGMENTS.index(side.capitalize() + "ForeArm"), 0]
    assert elbow[2] < shoulder[2] and table[f"{side}_elbow_flexion"] > 0


def test_reach_out_of_range_errors() -> None:
    pose = HumanPose.standing()
    with pytest.raises(ParameterError, match=r"out of reach.*0\.6\d\d m"):
        SK.reach("right", ROOT + np.array([1.5, 0, 1.0]), pose, ROOT, YAW)
    shoulder = SK.segment_endpoints(pose)[SEGMENTS.index("RightUpperArm"), 0]
    with pytest.raises(ParameterError, match="out of reach"):
        SK.reach("right", shoulder + np.array([0.02, 0, 0]), pose)
    with pytest.raises(UnknownNameError, match="right, left"):
        SK.reach("middle", shoulder, pose)


def test_mocap_poses_put_capsules_on_segments() -> None:
    model = mujoco.MjModel.from_xml_string(build_human().to_xml_string())
    data = mujoco.MjData(model)
    assert model.nmocap == 23 and model.ngeom == 23
    assert [model.body(i + 1).name for i in range(23)] == list(SEGMENTS)
    assert list(model.body_mocapid[1:]) == list(range(23))
    assert np.all(model.geom_contype == HUMAN_CONTYPE)
    assert np.all(model.geom_conaffinity == HUMAN_CONAFFINITY)
    pose = HumanPose(np.random.default_rng(2).uniform(-1, 1, N_JOINTS))
    e = SK.segment_endpoints(pose, ROOT, YAW)
    data.mocap_pos[:], data.mocap_quat[:] = mocap_poses(e)
    mujoco.mj_forward(model, data)
    half = model.geom_size[:, 1, None]
    z = data.geom_xmat.reshape(-1, 3, 3)[:, :, 2]
    assert data.geom_xpos - half * z == pytest.approx(e[:, 0], abs=1e-9)
    assert data.geom_xpos + half * z == pytest.approx(e[:, 1], abs=1e-9)
    assert model.geom_size[:, 0] == pytest.approx(SK.dims.radii)
    # an axis pointing straight down (the degenerate quaternion case)
    down = np.array([[[0, 0, 1.0], [0, 0, 0.5]]])
    _, quat = mocap_poses(down)
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, quat[0])
    assert rot.reshape(3, 3)[:, 2] == pytest.approx([0, 0, -1])


def test_human_model_steps_without_warnings() -> None:
    model = mujoco.MjModel.from_xml_string(build_human().to_xml_string())
    data = mujoco.MjData(model)
    motion = BallTaskMotion(ROOT, YAW, _boxes_world(), arms=("right", "left"))
    for k in range(200):
        e = motion.endpoints(k * model.opt.timestep)
        data.mocap_pos[:], data.mocap_quat[:] = mocap_poses(e)
        mujoco.mj_step(model, data)
    assert data.warning.number.sum() == 0


@pytest.mark.parametrize("arms", [("right",), ("left",), ("right", "left")])
def test_ball_task_visits_boxes_each_period(arms: tuple[str, ...]) -> None:
    boxes = _boxes_world()
    motion = BallTaskMotion(ROOT, YAW, boxes, arms=arms, period=1.0)
    assert isinstance(motion, HumanMotion) and motion.duration == np.inf
    visited: dict[str, list[int]] = {side: [] for side in motion.arms}
    for k in range(8):
        e = motion.endpoints(float(k))
        for side in motion.arms:
            palm = SK.palm_position(e, side)
            dist = np.linalg.norm(motion.targets - palm, axis=1)
            assert dist.min() < 1e-3
            visited[side].append(int(dist.argmin()))
    if len(arms) == 1:
        assert visited[arms[0]] == [0, 1, 2, 1, 0, 1, 2, 1]
    else:  # the right hand serves the right and middle boxes, the left the middle and left
        assert visited["right"] == [0, 1] * 4 and visited["left"] == [1, 2] * 4
    # between boxes the hand lifts by about `lift`
    palm = SK.palm_position(motion.endpoints(0.5), motion.arms[0])
    assert palm[2] == pytest.approx(boxes[0, 2] + motion.grasp_height + motion.lift, abs=0.01)
    motion.reset(np.random.default_rng(5))
    assert motion.endpoints(2.3) == pytest.approx(
        BallTaskMotion(ROOT, YAW, boxes, arms=arms).endpoints(2.3))


def test_ball_task_velocities_match_finite_differences() -> None:
    motion = BallTaskMotion(ROOT, YAW, _boxes_world())
    h = 1e-5
    for t in np.linspace(0.013, 7.9, 41):
        fd = (motion.endpoints(t + h) - motion.endpoints(t - h)) / (2 * h)
        assert np.abs(motion.velocities(t) - fd).max() < 1e-4
    speeds = [np.linalg.norm(motion.velocities(t), axis=-1).max() for t in np.linspace(0, 4, 81)]
    assert 0.2 < max(speeds) < 2.0  # m/s, a human reach (peak ~0.5 m/s for a 0.18 m move)


def test_ball_task_errors() -> None:
    with pytest.raises(ParameterError, match="boxes"):
        BallTaskMotion(ROOT, YAW, np.zeros((2, 3)))
    with pytest.raises(ParameterError, match="cannot reach"):
        BallTaskMotion(ROOT, YAW, _boxes_world() + np.array([2.0, 0, 0]))
    with pytest.raises(UnknownNameError):
        BallTaskMotion(ROOT, YAW, _boxes_world(), arms=("middle",))


def test_static_and_keyframe_motions() -> None:
    static = StaticPose(HumanPose.standing(), ROOT, YAW)
    assert isinstance(static, HumanMotion)
    assert static.endpoints(3.0) == pytest.approx(
        SK.segment_endpoints(HumanPose.standing(), ROOT, YAW))
    assert not static.velocities(1.0).any()
    bent = HumanPose.standing().replace(right_elbow_flexion=np.pi / 2)
    motion = KeyframeMotion([HumanPose.standing(), bent, bent], [0.5, 1.5, 2.0], ROOT, YAW)
    assert isinstance(motion, HumanMotion) and motion.duration == 2.0
    assert motion.endpoints(0.2) == pytest.approx(static.endpoints(0.0), abs=1e-9)
    assert motion.endpoints(9.0) == pytest.approx(
        SK.segment_endpoints(bent, ROOT, YAW), abs=1e-9)
    assert not motion.velocities(9.0).any()
    h = 1e-5
    for t in (0.7, 1.0, 1.3):
        fd = (motion.endpoints(t + h) - motion.endpoints(t - h)) / (2 * h)
        assert np.abs(motion.velocities(t) - fd).max() < 1e-4
    with pytest.raises(ParameterError, match="increasing"):
        KeyframeMotion([bent, bent], [1.0, 1.0])
