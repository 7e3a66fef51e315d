"""The env's compiled per-step arithmetic against the literal numpy forms, bit for bit."""

import math

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import hri_safety_gym  # noqa: F401
from hri_safety_gym.baselines import TrajectoryPolicy
from hri_safety_gym.envs.kernels import (
    closest_contact,
    distance,
    end_effector_motion,
    fill_observation,
    segment_speed_toward,
    speed_excess,
    squared_fraction_sum,
    within_limits,
)

speeds = st.floats(-20.0, 20.0, allow_nan=False, width=64)
limits = st.floats(0.1, 10.0, width=64)


@given(st.integers(1, 40).flatmap(lambda n: st.tuples(arrays(float, n, elements=speeds),
                                                       arrays(float, n, elements=limits))))
def test_squared_fraction_sum_is_numpys_sum(args):
    """The action penalty's sum in numpy's pairwise order, for the env's 16 joints and for
    lengths on both sides of its 8-way unrolling."""
    qdot, limit = args
    assert squared_fraction_sum(qdot, limit) == float(np.sum(np.square(qdot / limit)))


@given(arrays(float, 16, elements=st.one_of(st.floats(-3.0, 3.0),
                                             st.sampled_from([np.nan, np.inf, -np.inf]))))
def test_within_limits_is_the_literal_check(qdot):
    limit = np.full(16, 1.5)
    assert within_limits(qdot, limit) == bool((np.abs(qdot) <= limit).all())


@given(arrays(float, 16, elements=st.one_of(st.floats(-30.0, 30.0),
                                             st.sampled_from([np.nan, np.inf, -np.inf]))))
def test_speed_excess_is_the_literal_ratio(qdot):
    """The command's excess over the limits as ``limit_command`` computed it with numpy; NaN
    for a non-finite command."""
    limit = np.linspace(0.5, 8.0, 16)
    got = speed_excess(qdot, limit)
    if not np.all(np.isfinite(qdot)):
        assert np.isnan(got)
    else:
        assert got == float(np.max(np.abs(qdot) / limit, initial=0.0))


def literal_closest(dist, pos, frame, geom, is_robot_geom):
    """The deepest contact's witness points and normal, as written (numpy)."""
    k = int(dist.argmin())
    g1, g2 = geom[k].tolist()
    normal = frame[k, :3].copy()
    centre, distance = pos[k], float(dist[k])
    half = 0.5 * distance * normal
    if is_robot_geom[g1]:
        return distance, centre - half, centre + half, normal, g1, g2
    return distance, centre + half, centre - half, -normal, g2, g1


def literal_observation(env, ee):
    """The observation written entry by entry from ``obs_layout``."""
    sim, lay, task = env.sim, env.obs_layout, env.task
    obs = np.empty(env.observation_space.shape)
    obs[lay["joint_positions"]] = sim.joint_positions()
    obs[lay["joint_velocities"]] = sim.joint_velocities()
    obs[lay["ee_positions"]] = ee.ravel()
    obs[lay["target_from_ee"]] = task.target - ee[env._ee_index]
    now, vel = env._human_now, env._human_vel
    obs[lay["human_centres"]] = (0.5 * (now[:, 0] + now[:, 1])).ravel()
    obs[lay["human_velocities"]] = (0.5 * (vel[:, 0] + vel[:, 1])).ravel()
    obs[lay["min_distance"]] = min(env._min_distance, 10.0)
    obs[lay["task_progress"]] = task.progress
    return obs


@pytest.mark.parametrize(("env_id", "human", "min_penetrating"),
                         [("HRISafety/Setup1-v2", "stochastic", 0),
                          ("HRISafety/TC4-v2", "scripted", 10)])
def test_observation_and_closest_pair_equal_the_literal_forms_along_an_episode(
        env_id, human, min_penetrating):
    """Every step of an episode that approaches, touches and penetrates the human (TC-4): the
    observation and the closest pair equal the numpy forms."""
    env = gym.make(env_id, human=human, max_episode_seconds=6.0)
    base = env.unwrapped
    policy = TrajectoryPolicy(env)
    obs, _ = env.reset(seed=3)
    done, measured, penetrating = False, 0, 0
    while not done:
        np.testing.assert_array_equal(obs, literal_observation(base, base.sim.ee_positions()))
        c = base.sim.data.contact
        if base.sim.data.ncon:
            args = (c.dist, c.pos, c.frame, c.geom, base.sim.is_robot_geom)
            for got, want in zip(closest_contact(*args), literal_closest(*args), strict=True):
                np.testing.assert_array_equal(got, want)
            measured += 1
            penetrating += int(c.dist.min() < 0)
        obs, _, terminated, truncated, _ = env.step(policy.predict(obs)[0])
        done = terminated or truncated
    assert measured > 100 and penetrating >= min_penetrating


def test_closest_contact_orders_the_witness_points_by_geom_role():
    """Both geom orders: the robot point is on the robot's side of the normal either way."""
    dist = np.array([0.3, -0.02, 0.1])
    pos = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 3.0], [0.0, 0.0, 0.0]])
    frame = np.zeros((3, 9))
    frame[:, 0] = 1.0
    geom = np.array([[0, 1], [1, 0], [0, 1]], dtype=np.int32)
    for robot in (0, 1):
        is_robot = np.array([robot == 0, robot == 1])
        got = closest_contact(dist, pos, frame, geom, is_robot)
        want = literal_closest(dist, pos, frame, geom, is_robot)
        for a, b in zip(got, want, strict=True):
            np.testing.assert_array_equal(a, b)
        distance, robot_point, human_point, normal, robot_geom, _ = got
        assert distance == -0.02 and robot_geom == robot
        np.testing.assert_allclose(human_point - robot_point, distance * normal)


def _literal_norm(d: np.ndarray) -> float:
    """``sqrt(d0² + d1² + d2²)``, the squares added left to right."""
    squared = 0.0
    for j in range(3):
        squared += d[j] * d[j]
    return math.sqrt(squared)


@given(arrays(float, (6, 3), elements=st.floats(-3.0, 3.0, width=64)),
       arrays(float, 3, elements=st.floats(-3.0, 3.0, width=64)), st.integers(0, 1),
       st.floats(1e-3, 0.2))
def test_end_effector_motion_is_the_literal_form(site_xpos, previous, ee_index, dt):
    """The positions written are ``site_xpos[ee_sites]`` and the speed the literal norm's, bit
    for bit; the previous position becomes the current one."""
    ee_sites = np.array([4, 1])
    want = site_xpos[ee_sites]
    want_speed = _literal_norm(want[ee_index] - previous) / dt
    ee = np.full((2, 3), np.nan)
    speed = end_effector_motion(site_xpos, ee_sites, ee_index, previous, dt, ee)
    np.testing.assert_array_equal(ee, want)
    np.testing.assert_array_equal(previous, want[ee_index])
    assert speed == want_speed


@given(arrays(float, 3, elements=st.floats(-1e3, 1e3, width=64)),
       arrays(float, 3, elements=st.floats(-1e3, 1e3, width=64)))
def test_distance_is_the_literal_form(a, b):
    """The task's distance to its target: the squares added left to right bit for bit, and
    numpy's ``sqrt(d @ d)`` to the last bits (its dot product may fuse multiply and add)."""
    assert distance(a, b) == _literal_norm(a - b)
    assert distance(a, b) == pytest.approx(math.sqrt((a - b) @ (a - b)), rel=1e-15, abs=1e-300)


def test_fill_observation_layout_matches_obs_layout():
    """Each layout entry holds what its name says (distinct values per entry)."""
    env = gym.make("HRISafety/Setup2-v2").unwrapped
    env.reset(seed=0)
    obs = np.empty(env.observation_space.shape)
    q, qdot = np.arange(16.0), 100 + np.arange(16.0)
    qpos, qvel = np.full(40, np.nan), np.full(40, np.nan)      # the env's k = 16 joints among 40
    qpos_index, dof_index = np.arange(3, 35, 2), np.arange(39, 7, -2)
    qpos[qpos_index], qvel[dof_index] = q, qdot
    ee = 200 + np.arange(6.0).reshape(2, 3)
    target = np.array([300.0, 301.0, 302.0])
    human = 400 + np.arange(138.0).reshape(23, 2, 3)
    velocities = -human
    fill_observation(obs, qpos, qpos_index, qvel, dof_index, ee, target, 1, human, velocities,
                     12.0, 0.25)
    lay = env.obs_layout
    np.testing.assert_array_equal(obs[lay["joint_positions"]], q)
    np.testing.assert_array_equal(obs[lay["joint_velocities"]], qdot)
    np.testing.assert_array_equal(obs[lay["ee_positions"]], ee.ravel())
    np.testing.assert_array_equal(obs[lay["target_from_ee"]], target - ee[1])
    np.testing.assert_array_equal(obs[lay["human_centres"]], human.mean(axis=1).ravel())
    np.testing.assert_array_equal(obs[lay["human_velocities"]], velocities.mean(axis=1).ravel())
    assert obs[lay["min_distance"]] == 10.0 and obs[lay["task_progress"]] == 0.25


def _literal_hold(q: float, qd: float, act: float, ctrl: float, hold: float, kp: float,
                  kv: float, tau: float, low: float, high: float, rate: float,
                  h: float) -> float:
    """The servo anti-windup written from its definition: the PD force F = kp (act - q) - kv qd
    may exceed the hold force by up to min(tau, max(rate, kv) |qd|) where it brakes the motion, by
    kv (ctrl - qd) (at most tau) where it drives toward the commanded velocity, and not
    otherwise; the target the next step acts on, act + h ctrl, stays in its range while the
    joint is in it."""
    brake_up, brake_down = qd < 0, qd > 0
    brake = min(tau, max(rate, kv) * abs(qd))
    up = brake if brake_up else min(tau, kv * max(ctrl - qd, 0.0))
    down = brake if brake_down else min(tau, kv * max(qd - ctrl, 0.0))
    force = kp * (act - q) - kv * qd
    force = min(max(force, hold - down), hold + up)
    target = q + (force + kv * qd) / kp
    if low <= q <= high:
        target = min(max(target + h * ctrl, low), high) - h * ctrl
    return target


@given(st.floats(-3.0, 3.0), st.floats(-3, 3), st.floats(-0.2, 0.2), st.floats(-3, 3),
       st.floats(-20, 20), st.floats(50, 1e5), st.floats(1, 800), st.floats(1, 150),
       st.floats(1, 200), st.sampled_from([0.001, 0.002]))
def test_hold_targets_matches_its_literal_definition(q, qd, offset, ctrl, hold, kp, kv, tau,
                                                     rate, h):
    from hri_safety_gym.envs import mujoco_c

    low, high = -2.5, 2.5
    act = np.array([q + offset])
    mujoco_c.hold_targets(np.array([q]), np.array([qd]), act, np.array([ctrl]),
                          np.array([hold]), np.zeros(1), np.array([[0, 0, 0, 0]]),
                          np.array([[kp, kv, tau, low, high, rate, h]]))
    expected = _literal_hold(q, qd, q + offset, ctrl, hold, kp, kv, tau, low, high, rate, h)
    assert act[0] == pytest.approx(expected, rel=1e-9, abs=1e-12)


def _literal_segment_speed(ends, velocities, segment, point, normal):
    """The nearest axis point's velocity toward the robot, in numpy."""
    a, b = ends[segment]
    ab = b - a
    length2 = float(ab @ ab)
    t = min(max(float((point - a) @ ab) / length2, 0.0), 1.0) if length2 > 0 else 0.0
    v0, v1 = velocities[segment]
    return -float((v0 + t * (v1 - v0)) @ normal)


@given(arrays(float, (3, 2, 3), elements=st.floats(-2.0, 2.0, width=64)),
       arrays(float, (3, 2, 3), elements=speeds), st.integers(0, 2),
       arrays(float, 3, elements=st.floats(-2.0, 2.0, width=64)),
       arrays(float, 3, elements=st.floats(-1.0, 1.0, width=64)))
def test_segment_speed_toward_is_the_literal_form(ends, velocities, segment, point, normal):
    """To rounding (numpy's dot products may fuse multiply and add); a zero-length segment
    moves with its first end."""
    got = segment_speed_toward(ends, velocities, segment, point, normal)
    want = _literal_segment_speed(ends, velocities, segment, point, normal)
    scale = float(np.abs(velocities[segment]).max()) * float(np.abs(normal).sum())
    assert got == pytest.approx(want, rel=1e-12, abs=1e-12 * (1.0 + scale))
    ends[segment, 1] = ends[segment, 0]
    assert segment_speed_toward(ends, velocities, segment, point, normal) == pytest.approx(
        -float(velocities[segment, 0] @ normal), rel=1e-12, abs=1e-12 * (1.0 + scale))
