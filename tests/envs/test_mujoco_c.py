"""The compiled MuJoCo calls (envs/mujoco_c.py) against the plain-Python path they replace."""

import dataclasses
import pickle

import gymnasium as gym
import numpy as np
import pytest

import hri_safety_gym  # noqa: F401
from hri_safety_gym.baselines import TrajectoryPolicy
from hri_safety_gym.envs import mujoco_c


def _plain(env):
    """``env`` with its simulation switched to the plain-Python path."""
    env.unwrapped.sim._raw = None
    return env


def test_the_probed_layout_reads_the_bindings_contacts():
    """The views laid over mjData's contacts hold what ``data.contact`` holds, and ncon."""
    env = gym.make("HRISafety/Setup1-v2").unwrapped
    env.reset(seed=0)
    sim = env.sim
    assert sim.compiled
    sim.measure(all_pairs=True)
    raw, n = sim._raw, sim.data.ncon
    assert n > 5 and raw.ncon[0] == n
    for name in mujoco_c.CONTACT_FIELDS:
        np.testing.assert_array_equal(getattr(raw, name)[:n], getattr(sim.data.contact, name))


@pytest.mark.parametrize(("env_id", "human"), [("HRISafety/TC4-v2", "scripted"),
                                               ("HRISafety/Setup1-v2", "stochastic")])
def test_compiled_and_plain_paths_give_the_same_episode(env_id, human):
    """Every observation, reward and info entry, bit for bit, along an episode that comes near,
    touches and (TC-4) penetrates the human, so the compiled substeps stop on contacts."""
    envs = [gym.make(env_id, human=human, max_episode_seconds=6.0) for _ in range(2)]
    _plain(envs[1])
    assert envs[0].unwrapped.sim.compiled and not envs[1].unwrapped.sim.compiled
    policy = TrajectoryPolicy(envs[0])
    (obs, info), (obs_b, info_b) = envs[0].reset(seed=3), envs[1].reset(seed=3)
    done, contacts, near = False, 0, 0
    while not done:
        np.testing.assert_array_equal(obs, obs_b)
        assert info == info_b
        action = policy.predict(obs)[0]
        obs, reward, terminated, truncated, info = envs[0].step(action)
        obs_b, reward_b, *_, info_b = envs[1].step(action)
        assert reward == reward_b
        contacts += info["hri"]["contact"]
        near += info["hri"]["min_distance"] < 0.15
        done = terminated or truncated
    assert near > 20
    if env_id == "HRISafety/TC4-v2":
        assert contacts > 10


def test_stale_views_fall_back_to_the_plain_path_with_a_warning():
    """A contact array that is not where the views say: nothing is read from it, the step
    says so and measures on the plain path, with the plain path's result."""
    env, plain = (gym.make("HRISafety/TC4-v2").unwrapped for _ in range(2))
    _plain(plain)
    for e in (env, plain):
        e.reset(seed=0)
    sim = env.sim
    _move_contact_array(sim)
    with pytest.warns(RuntimeWarning, match="contact array moved"):
        sim.measure()
    plain.sim.measure()
    assert not sim.compiled
    got, want = sim.closest, plain.sim.closest
    for name in ("distance", "robot_point", "human_point", "normal", "robot_geom", "segment"):
        np.testing.assert_array_equal(getattr(got, name), getattr(want, name))


def test_stale_views_stop_the_compiled_substeps():
    """The substep loop checks the views before it steps: stale, it runs nothing compiled and
    the plain path steps once."""
    env = gym.make("HRISafety/TC4-v2").unwrapped
    env.reset(seed=0)
    sim = env.sim
    _move_contact_array(sim)
    pos, quat = env._mocap
    t = sim.time
    with pytest.warns(RuntimeWarning, match="contact array moved"):
        done, touching = sim.substeps(np.stack([pos] * 3), np.stack([quat] * 3))
    assert (done, touching) == (1, True) and not sim.compiled
    assert sim.time == pytest.approx(t + sim.model.opt.timestep)


def test_a_pickled_env_binds_its_own_data():
    """The clone's compiled calls address the clone's mjData, not the original's."""
    env = gym.make("HRISafety/Setup1-v2").unwrapped
    env.reset(seed=1)
    clone = pickle.loads(pickle.dumps(env))
    assert clone.sim.compiled
    assert clone.sim._c_measure.args[2] == clone.sim.data._address != env.sim.data._address
    t = env.sim.time
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    for _ in range(5):
        obs = clone.step(action)[0]
    assert env.sim.time == t
    for _ in range(5):
        obs_original = env.step(action)[0]
    np.testing.assert_array_equal(obs, obs_original)


def test_stale_views_stop_the_compiled_far_step():
    """Far from the human, too: stale views step nothing compiled; the plain path places the
    human, steps all substeps, reads the contacts itself and measures, with the plain path's
    result."""
    env, plain = (gym.make("HRISafety/Setup1-v2").unwrapped for _ in range(2))
    _plain(plain)
    for e in (env, plain):
        e.reset(seed=0)
    sim = env.sim
    _move_contact_array(sim)
    t = sim.time
    endpoints = env.motion.endpoints(t + env.control_dt)
    qdot = np.full(env.action_space.shape, 0.1)
    with pytest.warns(RuntimeWarning, match="contact array moved"):
        (pos, quat), report = sim.place_step_and_measure(endpoints, env.n_substeps, qdot)
    (plain_pos, _), plain_report = plain.sim.place_step_and_measure(endpoints, env.n_substeps,
                                                                   qdot)
    assert not sim.compiled
    _assert_same_report(report, plain_report)
    np.testing.assert_array_equal(pos, plain_pos)
    assert sim.time == pytest.approx(t + env.control_dt)
    np.testing.assert_array_equal(sim.data.mocap_pos[sim.mocap_index], pos)
    np.testing.assert_array_equal(sim.data.mocap_quat[sim.mocap_index], quat)
    np.testing.assert_array_equal(sim.data.qpos, plain.sim.data.qpos)
    assert sim.closest.distance == plain.sim.closest.distance


def test_views_going_stale_in_the_far_steps_measurement():
    """The far step's views checked again before its measurement is read: a contact array
    that moved between the physics steps and the measurement (here: moved as the compiled
    call returns) gives the plain path's measurement, with the warning."""
    env, plain = (gym.make("HRISafety/Setup1-v2").unwrapped for _ in range(2))
    _plain(plain)
    for e in (env, plain):
        e.reset(seed=0)
    sim = env.sim
    call = sim._c_place_step_measure

    def stale_measurement(*args):
        pos, quat, status, found = call(*args)
        assert status == mujoco_c.NO_CONTACT and found == 1
        _move_contact_array(sim)
        return pos, quat, status, -1

    sim._c_place_step_measure = stale_measurement
    endpoints = env.motion.endpoints(sim.time + env.control_dt)
    qdot = np.zeros(env.action_space.shape)
    with pytest.warns(RuntimeWarning, match="contact array moved"):
        _, report = sim.place_step_and_measure(endpoints, env.n_substeps, qdot)
    _, plain_report = plain.sim.place_step_and_measure(endpoints, env.n_substeps, qdot)
    assert not sim.compiled
    _assert_same_report(report, plain_report)
    for name in ("distance", "robot_point", "human_point", "normal", "robot_geom", "segment"):
        np.testing.assert_array_equal(getattr(sim.closest, name),
                                      getattr(plain.sim.closest, name))


def test_a_far_step_that_ends_in_contact_reports_it_as_the_plain_path():
    """A human put onto the robot's hand in one far step: the compiled call stops before its
    measurement, the contacts are read (forces, who caused them) and then measured, equal to
    the plain path's."""
    env, plain = (gym.make("HRISafety/Setup1-v2").unwrapped for _ in range(2))
    _plain(plain)
    for e in (env, plain):
        e.reset(seed=0)
    sim = env.sim
    hand = sim.segment_names.index("RightHand")
    endpoints = env.motion.endpoints(sim.time + env.control_dt)
    endpoints = endpoints + (sim.ee_positions()[0] - endpoints[hand].mean(axis=0))
    qdot = np.full(env.action_space.shape, 0.2)
    measured = sim.measurements
    _, report = sim.place_step_and_measure(endpoints, env.n_substeps, qdot)
    _, plain_report = plain.sim.place_step_and_measure(endpoints, env.n_substeps, qdot)
    assert sim.compiled and report.in_contact and report.force > 0
    _assert_same_report(report, plain_report)
    assert sim.measurements == measured + 1
    assert sim.closest.distance < 0
    for name in ("distance", "robot_point", "human_point", "normal", "robot_geom", "segment"):
        np.testing.assert_array_equal(getattr(sim.closest, name),
                                      getattr(plain.sim.closest, name))


def _assert_same_report(got, want):
    """Every field of two contact reports equal, bit for bit."""
    for field in dataclasses.fields(want):
        np.testing.assert_array_equal(getattr(got, field.name), getattr(want, field.name))


def _move_contact_array(sim):
    """Bind ``sim``'s compiled calls to views that expect the contact array 8 bytes away from
    where it is (as after a reallocation of the arena)."""
    raw = sim._raw
    sim._bind_calls(dataclasses.replace(raw, base=np.uint64(int(raw.base) + 8)))
