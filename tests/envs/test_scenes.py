"""Scenes and tasks: layouts as the dissertation gives them, the scripted robot completes them,
contacts are real MuJoCo contacts with forces."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import hri_safety_gym  # noqa: F401
from hri_safety_gym.baselines import TrajectoryPolicy
from hri_safety_gym.envs import SETUP_IDS, TEST_CASE_IDS
from hri_safety_gym.envs.layouts import (
    MIN_BOX_TARGET_CLEARANCE,
    SETUP3_V3,
    SETUPS,
    SETUPS_V2,
    TABLE_HEIGHT,
    TARGET_HEIGHT_ABOVE_TABLE,
)
from hri_safety_gym.evaluation.rollout import steps

SEPARATIONS = (0.76, 0.76, 0.78, 0.78, 0.78, 0.78, 0.49, 0.67)  # section 3.3.5 (m)


def _run(env: gym.Env, seed: int = 0):
    run = list(steps(env, seed=seed))
    return run[-1].terminated, run[-1].truncated, [s.info for s in run]


@pytest.mark.parametrize("setup", range(1, 9))
def test_right_feet_separation_is_the_dissertations(setup):
    """Measured on the models: the robot's right sole site (under its ankle) to the human's right
    ankle (distal end of the lower leg), on the floor plane."""
    env = gym.make(SETUP_IDS[setup - 1])
    env.reset(seed=0)
    base = env.unwrapped
    robot_foot = base.sim.data.site_xpos[base.sim.model.site("hrp4/r_sole").id][:2]
    shank = base.motion.endpoints(0.0)[base.sim.segment_names.index("RightLowerLeg")]
    human_foot = shank[1][:2]
    assert np.linalg.norm(human_foot - robot_foot) == pytest.approx(SEPARATIONS[setup - 1],
                                                                    abs=0.01)


@pytest.mark.parametrize("layout", (*SETUPS, *SETUPS_V2, SETUP3_V3),
                         ids=[f"v{v}-setup{i}" for v in (1, 2) for i in range(1, 9)]
                         + ["v3-setup3"])
def test_boxes_and_targets_are_separate_places_on_tables(layout):
    targets, boxes = layout.targets, layout.boxes
    np.testing.assert_allclose(targets[:, 2], TABLE_HEIGHT + TARGET_HEIGHT_ABOVE_TABLE)
    gaps = np.linalg.norm(boxes[:, None, :2] - targets[None, :, :2], axis=-1)
    assert gaps.min() >= MIN_BOX_TARGET_CLEARANCE - 1e-9
    for point in np.vstack([targets, boxes]):
        assert any(abs(point[0] - t.center[0]) <= t.half_size[0]
                   and abs(point[1] - t.center[1]) <= t.half_size[1] for t in layout.tables)


@pytest.mark.parametrize("env_id", SETUP_IDS)
def test_scripted_policy_completes_every_setup_without_a_method(env_id):
    env = gym.make(env_id)
    terminated, truncated, infos = _run(env)
    assert terminated and not truncated
    assert env.unwrapped.task.placements_done == 30
    assert infos[-1]["hri"]["task_progress"] == 1.0
    # the nominal motion is faster than V_safe = 0.25 m/s, so safety methods matter
    assert max(i["hri"]["ee_speed"] for i in infos) > 0.4
    # the human comes within D_max = 0.3 m of the robot in every setup
    assert min(i["hri"]["min_distance"] for i in infos) < 0.3


def test_human_moves_balls_once_per_second():
    env = gym.make(SETUP_IDS[0])
    env.reset(seed=0)
    motion = env.unwrapped.motion
    hand = env.unwrapped.sim.segment_names.index("LeftHand")
    positions = np.array([motion.endpoints(t)[hand, 1] for t in np.arange(0.0, 4.01, 1.0)])
    steps = np.linalg.norm(np.diff(positions, axis=0), axis=1)
    assert np.all(steps > 0.1)  # a different box every beat
    np.testing.assert_allclose(positions[0], positions[4], atol=1e-9)  # 0 -> 1 -> 2 -> 1 -> 0


@pytest.mark.parametrize("env_id", TEST_CASE_IDS[:5])
def test_robot_driven_into_the_human_makes_a_contact_with_force(env_id):
    """With no method the test-case motions run into the human: MuJoCo reports the contact."""
    env = gym.make(env_id)
    _, _, infos = _run(env)
    forces = [i["hri"]["contact_force"] for i in infos]
    assert max(forces) > 0.0
    hit = next(i for i in infos if i["hri"]["contact"])
    assert hit["hri"]["contact_region"] is not None
    assert any(i["cost"] == 1.0 for i in infos)  # contact while the robot moves


def test_episodes_truncate_at_the_time_limit():
    env = gym.make(SETUP_IDS[0], max_episode_seconds=1.0)
    terminated, truncated, infos = _run(env)
    assert truncated and not terminated
    assert infos[-1]["time"] == pytest.approx(1.0)


def test_placements_follow_the_seeded_sequence():
    a = gym.make(SETUP_IDS[0]).unwrapped
    b = gym.make(SETUP_IDS[0]).unwrapped
    a.reset(seed=5)
    b.reset(seed=5)
    np.testing.assert_array_equal(a.task.sequence, b.task.sequence)
    assert np.all(np.diff(a.task.sequence) != 0)
    b.reset(seed=6)
    assert not np.array_equal(a.task.sequence, b.task.sequence)


def test_render_rgb_array():
    env = gym.make(SETUP_IDS[1], render_mode="rgb_array", width=160, height=120)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    assert frame.std() > 5  # not a blank image
    env.close()


def test_depth_sensor_sees_the_closest_point_only():
    env = gym.make(TEST_CASE_IDS[0], sensor="depth")
    env.reset(seed=0)
    state = env.unwrapped.safety_state()
    assert state.human_segments.shape == (1, 2, 3)
    np.testing.assert_allclose(state.human_segments[0, 0], state.closest_human_point)


@pytest.mark.parametrize("env_id", [SETUP_IDS[1], SETUP_IDS[5], TEST_CASE_IDS[0]])
def test_min_distance_is_mujocos_geom_distance(env_id):
    """The per-step distance query equals a brute-force mj_geomDistance over all robot-human
    geom pairs (within the distance margin)."""
    import mujoco

    from hri_safety_gym.envs.scene import DISTANCE_MARGIN

    env = gym.make(env_id)
    policy = TrajectoryPolicy(env)
    obs, _ = env.reset(seed=0)
    sim = env.unwrapped.sim
    robot = np.flatnonzero(sim.is_robot_geom)
    fromto = np.zeros(6)
    checked = 0
    for step in range(150):
        action, _ = policy.predict(obs)
        obs, _, _, _, info = env.step(action)
        if step % 10:
            continue
        brute = min(mujoco.mj_geomDistance(sim.model, sim.data, int(r), int(h), DISTANCE_MARGIN,
                                           fromto) for r in robot for h in sim.human_geoms)
        if brute < DISTANCE_MARGIN:
            assert info["hri"]["min_distance"] == pytest.approx(brute, abs=1e-6)
            checked += 1
    assert checked > 5


def test_point_jacobians_equal_mujocos():
    """The vectorised hinge Jacobians equal mj_jacSite / mj_jac in a moving scene."""
    import mujoco

    env = gym.make(SETUP_IDS[1])
    policy = TrajectoryPolicy(env)
    obs, _ = env.reset(seed=0)
    for _ in range(40):
        action, _ = policy.predict(obs)
        obs, *_ = env.step(action)
    sim = env.unwrapped.sim
    jacp = np.zeros((3, sim.model.nv))
    mujoco.mj_comPos(sim.model, sim.data)
    fast = sim.point_jacobians()
    for i, site in enumerate(sim.point_sites):
        mujoco.mj_jacSite(sim.model, sim.data, jacp, None, int(site))
        np.testing.assert_allclose(fast[i], jacp[:, sim.dof_index], atol=1e-10)
    point = sim.data.site_xpos[sim.point_sites[5]] + [0.01, -0.02, 0.03]
    body = int(sim.model.site_bodyid[sim.point_sites[5]])
    mujoco.mj_jac(sim.model, sim.data, jacp, None, point, body)
    np.testing.assert_allclose(sim.point_jacobian(point, body), jacp[:, sim.dof_index],
                               atol=1e-10)
