"""Replayed motions are checked against the human limits falsification keeps to: refused, or
replayed and marked with ``allow_superhuman=True``; the shipped motions keep them."""

from __future__ import annotations

import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import hri_safety_gym  # noqa: F401  (registers the ids)
from hri_safety_gym.envs import TEST_CASE_IDS
from hri_safety_gym.envs.human import limits, perturbed
from hri_safety_gym.envs.human.limits import HumanLimits, frame_peaks
from hri_safety_gym.envs.human.replay import (
    ENDPOINT_COLUMNS,
    MOTIONS_DIR,
    SHIPPED_CSV,
    ReplayMotion,
)
from hri_safety_gym.envs.human.segments import SEGMENTS
from hri_safety_gym.envs.human.skeleton import JOINTS, skeleton_for
from hri_safety_gym.errors import ParameterError

SHIPPED = MOTIONS_DIR / SHIPPED_CSV


def _endpoint_file(path: Path, frames: np.ndarray, rate: float = 50.0) -> Path:
    with path.open("w") as f:
        f.write(f"# rate_hz = {rate:g}\n{','.join(ENDPOINT_COLUMNS)}\n")
        np.savetxt(f, frames.reshape(len(frames), -1), fmt="%.9g", delimiter=",")
    return path


def _shipped_endpoints() -> np.ndarray:
    return ReplayMotion.from_file(SHIPPED).table.e


@pytest.mark.parametrize("name", sorted(p.name for p in MOTIONS_DIR.iterdir()))
@pytest.mark.parametrize("loop", [False, True])
def test_the_shipped_motions_keep_the_human_limits(name, loop):
    motion = ReplayMotion.from_file(name, loop=loop)
    assert not motion.superhuman and motion.exceedances == ()


def test_limits_live_in_one_place():
    assert perturbed.HumanLimits is limits.HumanLimits
    assert HumanLimits().max_hand_speed == 2.0 and HumanLimits().max_point_speed == 3.0
    assert HumanLimits().max_hand_acceleration == 16.4


@pytest.mark.parametrize("speed", [34.0, 58.0, 77645.0])
def test_a_jump_is_refused_naming_frame_time_point_value_and_limit(tmp_path, speed):
    frames = np.repeat(_shipped_endpoints()[:1], 100, axis=0)    # standing still, 2 s
    frames[60] += [speed * 2.0 / 50.0, 0.0, 0.0]    # the whole body one frame away and back
    path = _endpoint_file(tmp_path / "jump.csv", frames)
    with pytest.raises(ParameterError) as err:
        gym.make(TEST_CASE_IDS[0], human="replay", motion_file=str(path))
    text = str(err.value)
    assert text.startswith(f"{path}: beyond the human limits: ")
    assert text.endswith("pass allow_superhuman=True to replay it anyway (marked as "
                         "superhuman)")
    found = re.findall(r"(\w+) (palm|end) speed (\S+) m/s > (\S+) m/s \((\w+)\) at frame "
                       r"(\d+) \(t = (\S+) s\)", text)
    assert [(f[1], f[3], f[4], f[5], f[6]) for f in found] == [
        ("palm", "2", "max_hand_speed", "59", "1.180"),
        ("end", "3", "max_point_speed", "59", "1.180")]
    assert [float(f[2]) for f in found] == pytest.approx([speed, speed], rel=1e-3)
    assert "palm acceleration" in text


def test_a_fast_replay_and_a_shoulder_out_of_range_are_refused(tmp_path):
    with pytest.raises(ParameterError, match=r"palm acceleration .* > 16\.4 m/s\^2"):
        ReplayMotion.from_file(SHIPPED, rate=1000.0)             # 20 times too fast
    text = SHIPPED.read_text().splitlines()
    column = text[1].split(",").index("right_shoulder_rotation")
    rows = [line.split(",") for line in text[2:]]
    for row in rows:
        row[column] = f"{np.radians(120.0):.9g}"
    bent = tmp_path / "bent.csv"
    bent.write_text("\n".join(text[:2] + [",".join(r) for r in rows]) + "\n")
    with pytest.raises(ParameterError, match=r"right_shoulder_rotation 120 deg beyond 90 deg "
                                             r"\(shoulder_ranges\) at frame 0 \(t = 0\.000 s\)"):
        ReplayMotion.from_file(bent)


def test_allow_superhuman_replays_and_marks_the_motion(tmp_path):
    frames = _shipped_endpoints().copy()
    frames[60] += [1.36, 0.0, 0.0]
    path = _endpoint_file(tmp_path / "jump.csv", frames)
    env = gym.make(TEST_CASE_IDS[0], human="replay", motion_file=str(path),
                   allow_superhuman=True)
    motion = env.unwrapped.motion
    assert motion.superhuman
    assert {p.check for p in motion.exceedances} == {"hand_speed", "hand_acceleration",
                                                     "point_speed"}
    assert "palm speed 34.05 m/s > 2 m/s (max_hand_speed) at frame 61 (t = 1.220 s)" in \
        motion.limit_report()
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    with pytest.raises(ParameterError, match="allow_superhuman must be True or False"):
        ReplayMotion.from_file(SHIPPED, allow_superhuman="yes")


def test_the_check_takes_both_arms_and_every_arm_point():
    e = np.zeros((5, 23, 2, 3))
    e[:, :, 1, 2] = 0.1                             # capsules along z
    e[2, SEGMENTS.index("LeftUpperArm"), 1] += [0.5, 0.0, 0.0]    # the left elbow, one frame
    peaks = {p.check: p for p in frame_peaks(e, 50.0, skeleton_for())}
    assert peaks["point_speed"].quantity == "LeftUpperArm distal end speed"
    assert peaks["point_speed"].frame == 1 and peaks["point_speed"].value == pytest.approx(12.5)
    assert peaks["hand_speed"].value == 0.0
    angles = np.zeros((5, len(JOINTS)))
    angles[3, JOINTS.index("left_shoulder_flexion")] = np.radians(-70.0)
    angle = frame_peaks(e, 50.0, skeleton_for(), angles=angles)[-1]
    assert (angle.quantity, angle.frame, angle.bound) == ("left_shoulder_flexion", 3, -60.0)
    assert angle.excess == pytest.approx(np.radians(10.0))
