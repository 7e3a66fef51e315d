"""Tests of the HRP-4-like robot model (``hri_safety_gym.envs.robot``)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from dm_control import mjcf

from hri_safety_gym.envs import robot
from hri_safety_gym.errors import ParameterError

PREFIXES = ("", "hrp4/")
CAPSULE, SPHERE = int(mujoco.mjtGeom.mjGEOM_CAPSULE), int(mujoco.mjtGeom.mjGEOM_SPHERE)


def compile_model(neck: bool = False, prefix: str = "") -> mujoco.MjModel:
    """Compile the robot alone (prefix "") or attached to a scene with a floor (prefix "hrp4/")."""
    model = robot.build_robot(neck=neck)
    if prefix:
        assert prefix == robot.MODEL_NAME + "/"
        scene = mjcf.RootElement(model="scene")
        scene.worldbody.add("geom", name="floor", type="plane", size=[2, 2, 0.1])
        scene.attach(model)
        model = scene
    return mujoco.MjModel.from_xml_string(model.to_xml_string())


def set_configuration(m: mujoco.MjModel, d: mujoco.MjData, q: dict[str, float],
                      prefix: str = "") -> None:
    """Write joint angles (rad) and matching position targets (the integrated-velocity servos'
    activations, at rest), then run forward kinematics."""
    for name, value in q.items():
        d.joint(prefix + name).qpos = value
        d.act[m.actuator_actadr[m.actuator(prefix + name).id]] = value
        d.actuator(prefix + name).ctrl = 0.0
    mujoco.mj_forward(m, d)


def home_data(m: mujoco.MjModel, neck: bool = False, prefix: str = "") -> mujoco.MjData:
    d = mujoco.MjData(m)
    set_configuration(m, d, robot.home_configuration(neck=neck), prefix)
    return d


def robot_geoms(m: mujoco.MjModel, prefix: str) -> list[int]:
    return [i for i in range(m.ngeom) if m.geom(i).name.startswith(prefix) and
            m.geom(i).name != "floor"]


def site_pos(m: mujoco.MjModel, d: mujoco.MjData, name: str, prefix: str = "") -> np.ndarray:
    return d.site(prefix + name).xpos.copy()


@pytest.mark.parametrize("prefix", PREFIXES)
@pytest.mark.parametrize("neck", [False, True])
def test_compiles_and_steps_without_warnings(neck: bool, prefix: str) -> None:
    m = compile_model(neck, prefix)
    assert m.opt.timestep == pytest.approx(0.002)
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    d = home_data(m, neck, prefix)
    for _ in range(1000):
        mujoco.mj_step(m, d)
    assert [w.number for w in d.warning] == [0] * len(d.warning)
    assert np.isfinite(d.qpos).all()
    assert np.abs(d.qvel).max() < 1e-3  # holds the home pose


@pytest.mark.parametrize("neck", [False, True])
def test_joints_and_actuators_match_constants(neck: bool) -> None:
    m = compile_model(neck, "hrp4/")
    expected = robot.COMMANDED_JOINTS + (robot.NECK_JOINTS if neck else ())
    assert len(robot.COMMANDED_JOINTS) == 16
    joints = [m.joint(i).name.removeprefix("hrp4/") for i in range(m.njnt)]
    assert sorted(joints) == sorted(expected)
    actuators = [m.actuator(i).name.removeprefix("hrp4/") for i in range(m.nu)]
    assert sorted(actuators) == sorted(expected)
    for name in expected:
        joint, act = m.joint("hrp4/" + name), m.actuator("hrp4/" + name)
        np.testing.assert_allclose(joint.range, robot.JOINT_RANGES[name])
        np.testing.assert_allclose(act.actrange, robot.JOINT_RANGES[name])
        speed = robot.JOINT_SPEED_LIMITS[name]
        np.testing.assert_allclose(act.ctrlrange, (-speed, speed))
        assert m.actuator_trnid[act.id, 0] == joint.id
        assert robot.JOINT_SPEED_LIMITS[name] > 0
    assert set(robot.JOINT_RANGES) == set(robot.COMMANDED_JOINTS + robot.NECK_JOINTS)
    assert set(robot.JOINT_SPEED_LIMITS) == set(robot.JOINT_RANGES)


def test_ranges_and_speeds_are_the_design_figures() -> None:
    deg = {k: tuple(round(math.degrees(v)) for v in r) for k, r in robot.JOINT_RANGES.items()}
    assert deg["chest_pitch"] == (-12, 30) and deg["chest_yaw"] == (-35, 35)
    assert deg["neck_yaw"] == (-70, 70) and deg["neck_pitch"] == (-30, 25)
    assert deg["r_shoulder_pitch"] == deg["l_shoulder_pitch"] == (-147, 60)
    assert deg["r_shoulder_roll"] == (-89, 10) and deg["l_shoulder_roll"] == (-10, 89)
    assert deg["r_elbow_pitch"] == deg["l_elbow_pitch"] == (-123, 2)
    assert deg["r_wrist_pitch"] == (-41, 41) and deg["l_wrist_roll"] == (-92, 92)
    speeds = {"shoulder_pitch": 2.96, "shoulder_roll": 2.05, "shoulder_yaw": 2.94,
              "elbow_pitch": 2.65, "wrist_yaw": 4.12, "wrist_pitch": 4.12, "wrist_roll": 4.12}
    for side in robot.SIDES:
        for kind, v in speeds.items():
            assert robot.JOINT_SPEED_LIMITS[f"{side}_{kind}"] == v


def test_home_configuration_inside_limits() -> None:
    for neck in (False, True):
        q = robot.home_configuration(neck=neck)
        assert set(q) == set(robot.COMMANDED_JOINTS + (robot.NECK_JOINTS if neck else ()))
        for name, value in q.items():
            lo, hi = robot.JOINT_RANGES[name]
            assert lo + 0.05 < value < hi - 0.05, name


def test_home_pose_hands_above_table_in_front() -> None:
    m = compile_model()
    d = home_data(m)
    for ee in robot.END_EFFECTORS:
        x, _, z = site_pos(m, d, ee)
        assert 0.30 < x < 0.50 and 0.85 < z < 1.05, (ee, x, z)
        wrist = site_pos(m, d, f"p_{ee[0]}_wrist_yaw")
        elbow = site_pos(m, d, f"p_{ee[0]}_elbow_pitch")
        forearm = wrist - elbow
        assert abs(forearm[2]) < 0.3 * np.linalg.norm(forearm)  # roughly horizontal


def test_total_mass() -> None:
    m = compile_model(prefix="hrp4/")
    assert m.body_mass.sum() == pytest.approx(39.0, abs=1.0)
    assert sum(robot.LINK_MASSES.values()) == pytest.approx(39.0)
    for name, mass in robot.LINK_MASSES.items():
        assert m.body("hrp4/" + name).mass[0] == pytest.approx(mass)


@pytest.mark.parametrize("prefix", PREFIXES)
def test_height_and_floor_contact(prefix: str) -> None:
    m = compile_model(True, prefix)
    d = home_data(m, True, prefix)
    top, bottom = -np.inf, np.inf
    for g in robot_geoms(m, prefix):
        assert m.geom_type[g] in (CAPSULE, SPHERE)
        r = m.geom_size[g, 0]
        half = m.geom_size[g, 1] if m.geom_type[g] == CAPSULE else 0.0
        axis_z = abs(d.geom_xmat[g].reshape(3, 3)[2, 2]) * half
        top = max(top, d.geom_xpos[g, 2] + axis_z + r)
        bottom = min(bottom, d.geom_xpos[g, 2] - axis_z - r)
    assert top == pytest.approx(1.51, abs=0.02)
    assert bottom == pytest.approx(0.0, abs=1e-9)
    assert robot.RobotDimensions().height == pytest.approx(1.51)


def test_collision_filter_and_geometry() -> None:
    m = compile_model(True, "hrp4/")
    geoms = robot_geoms(m, "hrp4/")
    assert len(geoms) >= 15
    for g in geoms:
        assert (m.geom_contype[g], m.geom_conaffinity[g], m.geom_condim[g]) == (1, 2, 3)
        assert m.geom_rgba[g, 3] == 1.0
    # the robot never collides with itself: contype & conaffinity == 0
    assert all(m.geom_contype[g] & m.geom_conaffinity[h] == 0 for g in geoms for h in geoms)
    # the human's geoms (contype 2, conaffinity 1) collide with every robot geom
    assert all((m.geom_contype[g] & 1) or (2 & m.geom_conaffinity[g]) for g in geoms)
    for part in ("torso", "head", "pelvis", "r_upper_arm", "l_forearm", "r_hand", "l_thigh",
                 "r_shank"):
        assert m.geom_type[m.geom("hrp4/" + part).id] == CAPSULE


@pytest.mark.parametrize("prefix", PREFIXES)
def test_link_lengths(prefix: str) -> None:
    m = compile_model(False, prefix)
    d = home_data(m, False, prefix)
    dims = robot.RobotDimensions()
    for side in robot.SIDES:
        p = {k: site_pos(m, d, f"p_{side}_{k}", prefix) for k in robot.ARM_JOINT_TYPES}
        ee = site_pos(m, d, f"{side}_ee", prefix)
        assert np.allclose(p["shoulder_pitch"], p["shoulder_roll"])
        assert np.allclose(p["shoulder_pitch"], p["shoulder_yaw"])
        assert np.allclose(p["wrist_yaw"], p["wrist_roll"])
        assert np.allclose(p["wrist_yaw"], p["wrist_pitch"])
        assert np.linalg.norm(p["elbow_pitch"] - p["shoulder_yaw"]) == pytest.approx(0.283)
        assert np.linalg.norm(p["wrist_yaw"] - p["elbow_pitch"]) == pytest.approx(0.234)
        assert np.linalg.norm(ee - p["wrist_roll"]) == pytest.approx(0.111)
    # shoulder offset from the torso axis, at q = 0
    d0 = mujoco.MjData(m)
    mujoco.mj_forward(m, d0)
    chest = site_pos(m, d0, "p_chest_yaw", prefix)
    for side, sign in (("r", -1.0), ("l", 1.0)):
        offset = site_pos(m, d0, f"p_{side}_shoulder_pitch", prefix) - chest
        assert offset[1] == pytest.approx(sign * 0.17)
        assert offset[2] == pytest.approx(dims.chest_to_shoulder)
        assert m.geom(f"{prefix}{side}_thigh").size[1] * 2 == pytest.approx(0.358)
        assert m.geom(f"{prefix}{side}_shank").size[1] * 2 == pytest.approx(0.341)
        sole = site_pos(m, d0, f"{side}_sole", prefix)
        assert sole[2] == pytest.approx(0.0) and sole[1] == pytest.approx(sign * dims.hip_width / 2)


def test_representative_points_and_radii() -> None:
    m = compile_model(True, "hrp4/")
    assert robot.END_EFFECTORS == ("r_ee", "l_ee")
    assert set(robot.REPRESENTATIVE_POINTS) == set(robot.POINT_RADII)
    assert len(robot.REPRESENTATIVE_POINTS) == 18
    for joint in robot.COMMANDED_JOINTS:
        site = m.site(f"hrp4/p_{joint}")
        assert site.bodyid[0] == m.joint("hrp4/" + joint).bodyid[0]
        np.testing.assert_allclose(site.pos, m.joint("hrp4/" + joint).pos)
    for name in robot.REPRESENTATIVE_POINTS:
        assert m.site("hrp4/" + name).size[0] == pytest.approx(robot.POINT_RADII[name])
        assert 0.02 < robot.POINT_RADII[name] < 0.15


@pytest.mark.parametrize("neck", [False, True])
def test_site_jacobians_match_finite_differences(neck: bool) -> None:
    m = compile_model(neck, "hrp4/")
    d = home_data(m, neck, "hrp4/")
    rng = np.random.default_rng(0)
    d.qpos[:] = rng.uniform(m.jnt_range[:, 0], m.jnt_range[:, 1]) * 0.8
    mujoco.mj_forward(m, d)
    eps = 1e-6
    for name in robot.REPRESENTATIVE_POINTS:
        sid = m.site("hrp4/" + name).id
        jac = np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, jac, None, sid)
        fd = np.zeros((3, m.nv))
        for i in range(m.nv):
            d2 = mujoco.MjData(m)
            d2.qpos[:] = d.qpos
            d2.qpos[i] += eps
            mujoco.mj_kinematics(m, d2)
            d3 = mujoco.MjData(m)
            d3.qpos[:] = d.qpos
            d3.qpos[i] -= eps
            mujoco.mj_kinematics(m, d3)
            fd[:, i] = (d2.site_xpos[sid] - d3.site_xpos[sid]) / (2 * eps)
        np.testing.assert_allclose(jac, fd, atol=1e-7, err_msg=name)


def test_ramp_at_speed_limits_is_tracked() -> None:
    """All joints commanded at their speed limits follow the integrated target with a small lag."""
    m = compile_model(True)
    q0 = robot.home_configuration(neck=True)
    d = home_data(m, True)
    names = list(q0)
    jnt = [m.joint(n).id for n in names]
    act = [m.actuator(n).id for n in names]
    start = np.array([q0[n] for n in names])
    room = [(robot.JOINT_RANGES[n][1] - q0[n], q0[n] - robot.JOINT_RANGES[n][0]) for n in names]
    vel = np.array([robot.JOINT_SPEED_LIMITS[n] * (1.0 if up > down else -1.0)
                    for n, (up, down) in zip(names, room, strict=True)])
    dt, steps = m.opt.timestep, 60
    errors = []
    d.ctrl[act] = vel
    for k in range(1, steps + 1):
        mujoco.mj_step(m, d)
        target = start + vel * k * dt
        np.testing.assert_allclose(d.act[m.actuator_actadr[act]], target, atol=1e-9)
        errors.append(target - d.qpos[m.jnt_qposadr[jnt]])
    lag = np.abs(errors[-1]) / np.abs(vel)  # s
    assert lag.max() < 0.008
    # rad, transient included: the torque limits bound the start-up acceleration of a step from
    # rest to the speed limit
    assert np.abs(np.array(errors)).max() < 0.06
    assert [w.number for w in d.warning] == [0] * len(d.warning)


def test_dimensions_are_validated_and_scalable() -> None:
    with pytest.raises(ParameterError, match="upper_arm"):
        robot.RobotDimensions(upper_arm=-0.1)
    with pytest.raises(ParameterError, match="neck_to_head_top"):
        robot.RobotDimensions(neck_to_head_top=0.1)
    dims = robot.RobotDimensions(upper_arm=0.30, forearm=0.25)
    m = mujoco.MjModel.from_xml_string(robot.build_robot(dims=dims).to_xml_string())
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert np.linalg.norm(d.site("p_r_elbow_pitch").xpos - d.site("p_r_shoulder_yaw").xpos) == \
        pytest.approx(0.30)
    assert np.linalg.norm(d.site("p_r_wrist_yaw").xpos - d.site("p_r_elbow_pitch").xpos) == \
        pytest.approx(0.25)


def test_pymjcf_physics_and_named_access() -> None:
    physics = mjcf.Physics.from_mjcf_model(robot.build_robot(neck=True))
    physics.named.data.qpos["r_elbow_pitch"] = -1.0
    physics.forward()
    assert physics.named.data.site_xpos["r_ee"][0] > 0.2
    assert physics.model.nu == len(robot.COMMANDED_JOINTS) + len(robot.NECK_JOINTS)
