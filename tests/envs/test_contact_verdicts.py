"""Who caused a contact, and how severe it was: the env's attribution by direction,
the robot's effective mass from MuJoCo's mass matrix, and the ISO/TS 15066 Annex A transient
assessment, against hand computations."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from hri_safety_gym.envs.simulation import NO_CONTACT, ROBOT_CAUSED_SPEED, ContactReport
from hri_safety_gym.evaluation.rollout import rollout
from hri_safety_gym.safety import transient_contact

DATA = Path(__file__).resolve().parent.parent / "data"


@cache
def _records(env_id: str, still: bool, **env_kwargs) -> tuple[dict, ...]:
    """info["hri"] and info["cost"] of every step of the scripted robot (or of a robot
    commanded to stand still) with no safety method."""
    env = gym.make(env_id, **env_kwargs)
    controller = (lambda obs: np.zeros(env.action_space.shape)) if still else None
    infos = rollout(env, controller, seed=0)
    env.close()
    return tuple({**info["hri"], "cost": info["cost"]} for info in infos)


def test_a_robot_driving_into_the_human_causes_its_contacts():
    records = _records("HRISafety/TC4-v1", still=False)
    contacts = [r for r in records if r["contact"]]
    assert len(contacts) > 50
    caused = [r for r in contacts if r["robot_caused"]]
    assert len(caused) > 0.8 * len(contacts)
    assert all(r["robot_normal_speed"] > ROBOT_CAUSED_SPEED for r in caused)
    assert all(r["cost"] == 1.0 for r in caused)
    assert all(r["cost"] == 0.0 for r in records if not r["robot_caused"])
    assert all(r["robot_caused"] for r in records if r["robot_caused_at_closest"])


def test_a_human_walking_into_a_still_robot_causes_the_contact():
    records = _records("HRISafety/Setup4-v1", still=True, human="stochastic",
                       irruption_rate=30.0, max_episode_seconds=30.0)
    contacts = [r for r in records if r["contact"]]
    assert len(contacts) > 20, "Setup 4's hurried human runs into the robot standing at home"
    assert not any(r["robot_caused"] or r["cost"] for r in contacts)
    assert max(r["human_normal_speed"] for r in contacts) > 0.1
    assert all(r["robot_normal_speed"] == 0.0 for r in contacts)
    assert all(r["iso_transient"] is None for r in records)


def test_the_transient_assessment_comes_once_per_robot_caused_contact():
    records = _records("HRISafety/TC4-v1", still=False)
    previous = False
    onsets = 0
    for r in records:
        onset = r["robot_caused"] and not previous
        assert (r["iso_transient"] is not None) == onset
        if onset:
            onsets += 1
            t = r["iso_transient"]
            assert t["region"] in ("lower_arm", "hand_fingers", "upper_arm")
            assert 0.1 < t["robot_effective_mass_kg"] < 39.0
            assert t["relative_speed_mps"] >= r["robot_normal_speed"] - 1e-12 or (
                r["human_normal_speed"] < 0.0)
            assert t["exceeded"] == (t["relative_speed_mps"] > t["permissible_speed_mps"])
        previous = r["robot_caused"]
    assert onsets >= 1


def test_v0_keeps_the_speed_based_cost():
    env = gym.make("HRISafety/TC5-v0")
    assert env.unwrapped.cost_rule == "robot_moving"
    assert gym.make("HRISafety/TC5-v1").unwrapped.cost_rule == "robot_caused"


# --- Annex A by hand ---------------------------------------------------------------------------

def test_transient_contact_hand_example():
    """Hand/fingers: F = 140 N (transient 280 N), k = 75 N/mm, m_H = 0.6 kg; a 2 kg robot:
    mu = 1 / (1/0.6 + 1/2) = 0.46154 kg, v_max = 280 / sqrt(0.46154 * 75000) = 1.50495 m/s,
    E_max = 280^2 / (2 * 75000) = 0.52267 J; at 1 m/s E = 0.23077 J."""
    t = transient_contact("hand_fingers", 2.0, 1.0)
    assert t.permissible_speed_mps == pytest.approx(1.50495, rel=1e-5)
    assert t.energy_limit_j == pytest.approx(0.52267, rel=1e-5)
    assert t.energy_j == pytest.approx(0.23077, rel=1e-4)
    assert not t.exceeded
    assert transient_contact("hand_fingers", 2.0, 1.6).exceeded


def test_transient_contact_chest_example():
    """Chest: F = 140 N (280 N), k = 25 N/mm, m_H = 40 kg; a 10 kg robot: mu = 8 kg,
    v_max = 280 / sqrt(8 * 25000) = 0.62610 m/s, E_max = 280^2 / 50000 = 1.568 J."""
    t = transient_contact("chest", 10.0, 0.7)
    assert t.permissible_speed_mps == pytest.approx(0.62610, rel=1e-5)
    assert t.energy_limit_j == pytest.approx(1.568)
    assert t.energy_j == pytest.approx(0.5 * 8.0 * 0.49)
    assert t.exceeded


def test_transient_contact_with_the_face_is_never_permitted():
    t = transient_contact("face", 1.0, 0.01)
    assert t.exceeded and t.permissible_speed_mps == 0.0


@pytest.mark.parametrize("bad", [{"robot_effective_mass": 0.0}, {"relative_speed": -1.0}])
def test_transient_contact_rejects_bad_input(bad):
    kwargs = {"region": "chest", "robot_effective_mass": 1.0, "relative_speed": 0.5, **bad}
    with pytest.raises(Exception, match=next(iter(bad))):
        transient_contact(**kwargs)


def test_effective_mass_matches_the_dense_mass_matrix():
    env = gym.make("HRISafety/TC4-v1")
    env.reset(seed=0)
    sim = env.unwrapped.sim
    m, d = sim.model, sim.data
    body = int(m.site_bodyid[sim.point_sites[-1]])
    point = sim.point_positions()[-1].copy()
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    jacp = np.zeros((3, m.nv))
    mujoco.mj_jac(m, d, jacp, None, point, body)
    for u in np.eye(3):
        row = u @ jacp
        expected = 1.0 / (row @ np.linalg.solve(full, row))
        assert sim.effective_mass(point, body, u) == pytest.approx(expected, rel=1e-9)


def test_contact_reports_merge_peak_force_and_attribution():
    a = ContactReport(force=50.0, segment=1, robot_geom=3, robot_caused=False,
                      robot_normal_speed=-0.02, robot_speed=-0.02, point=np.zeros(3),
                      normal=np.eye(3)[0],
                      robot_body=2, attributed_segment=1)
    b = ContactReport(force=20.0, segment=4, robot_geom=5, robot_caused=True,
                      robot_caused_at_closest=True, robot_normal_speed=0.3, robot_speed=0.3,
                      point=np.ones(3), normal=np.eye(3)[1], robot_body=6, attributed_segment=4)
    merged = a.merged(b)
    assert (merged.force, merged.segment, merged.robot_geom) == (50.0, 1, 3)
    assert merged.robot_caused and merged.robot_caused_at_closest
    assert (merged.robot_normal_speed, merged.robot_body, merged.attributed_segment) == (0.3, 6, 4)
    assert a.merged(NO_CONTACT) is a and NO_CONTACT.merged(b) is b


# --- attribution by the robot's actual motion (v3) ---------------------------------------------

def _spring_back_records(**env_kwargs) -> list[dict]:
    """Setup 8's stochastic human pushes the stopped arm aside (M-4 keeps the command at 0)."""
    from hri_safety_gym.methods import make_method

    env = make_method("M-4", gym.make("HRISafety/Setup8-v3", human="stochastic",
                                      irruption_rate=30.0, max_episode_seconds=20.0,
                                      **env_kwargs))
    records = [info["hri"] for info in rollout(env, None, seed=1)]
    env.close()
    return records


def test_a_servo_springing_back_into_the_human_is_robot_caused():
    """Without anti-windup the arm springs back into the receding hand under a zero command:
    the actual normal speed says so, and those contacts are the robot's."""
    records = _spring_back_records(servo_anti_windup=False)
    springs = [r for r in records if r["contact"] and r["robot_actual_normal_speed"] > 0.01
               and r["human_normal_speed"] <= 0.01]
    assert len(springs) > 5
    assert all(r["robot_caused"] and r["robot_normal_speed"] <= ROBOT_CAUSED_SPEED
               for r in springs)
    for r in records:
        t = r["iso_transient"]
        if t["onset"]:
            assert t["relative_speed_mps"] > ROBOT_CAUSED_SPEED


def test_the_servo_holds_a_deflected_arm_where_it_is():
    """With the v3 servo the same pushes leave nothing that the servos drive into the human."""
    records = _spring_back_records()
    assert sum(r["contact"] for r in records) > 30
    assert not any(r["robot_caused"] for r in records)
    assert max(r["robot_driven_normal_speed"] for r in records) <= ROBOT_CAUSED_SPEED


def test_a_stopped_arm_thrown_by_a_hand_driven_into_it_is_not_robot_caused():
    """A falsified motion drives a hand 10 cm into the stopped robot (setup 1, GVM-SI): the
    solver throws the arm (up to 5.8 m/s at its contact point) while every servo holds or
    brakes, so the contacts are the human's; the actual speed still reports the motion."""
    from hri_safety_gym.evaluation.falsify import motion_replay_tasks, replay, saved_motions
    from hri_safety_gym.evaluation.runner import load_controller

    entries = saved_motions(DATA / "thrown_arm")
    row = replay(motion_replay_tasks(entries, None)[0], load_controller(None, None))
    assert int(row["contacts"]) > 10
    assert int(row["contacts_robot_caused"]) == 0
    assert int(row["actual_push_steps"]) > 0


def test_a_servo_drives_its_joint_at_most_at_its_rated_speed():
    """A joint that moves faster than its servo's rated speed while the servo pushes the same
    way counts as driven at the rated speed only: the rest comes from elsewhere."""
    env = gym.make("HRISafety/TC1-v3")
    env.reset(seed=0)
    sim = env.unwrapped.sim
    rated = sim.rated_speeds
    np.testing.assert_allclose(rated, env.action_space.high, rtol=1e-6)  # float32 space
    sign = np.where(np.arange(len(rated)) % 2 == 0, 1.0, -1.0)
    d, rows = sim.data, sim.dof_index
    for factor, driven in ((3.0, rated), (0.5, 0.5 * rated)):
        d.qvel[rows] = factor * sign * rated
        sim.servo_start[:] = np.stack([np.zeros_like(rated), d.qvel[rows]], axis=1)
        d.qfrc_actuator[rows] = 0.5 * sign * sim.servo[:, 2]
        np.testing.assert_allclose(sim._driven_velocities(sim.joint_velocities()),
                                   sign * driven)
    d.qfrc_actuator[rows] = -d.qfrc_actuator[rows]                  # braking: not driven
    assert not sim._driven_velocities(sim.joint_velocities()).any()


def test_a_stopped_robot_does_not_drift():
    env = gym.make("HRISafety/TC1-v3")
    env.reset(seed=0)
    start = env.unwrapped.joint_positions()
    for _ in range(250):
        env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    assert np.abs(env.unwrapped.joint_positions() - start).max() < 1e-6


def test_the_closing_speed_never_discounts_the_robot():
    env = gym.make("HRISafety/TC1-v3").unwrapped
    report = ContactReport(robot_caused=True, robot_normal_speed=0.0,
                           robot_actual_normal_speed=0.05, robot_speed=0.05,
                           attributed_segment=0)
    assert env.closing_speed(report, human_speed=-0.3) == 0.05   # the human recedes
    assert env.closing_speed(report, human_speed=0.2) == pytest.approx(0.25)
    v2 = gym.make("HRISafety/TC1-v2").unwrapped
    assert v2.closing_speed(report, human_speed=-0.3) == 0.0    # the command only, as v2


def test_a_stop_command_brakes_from_the_next_physics_step():
    """The servos' window follows a new command at once: right after a stop is commanded to a
    moving arm, every servo's force beyond holding brakes its joint (or holds it), none drives."""
    env = gym.make("HRISafety/TC1-v3")
    env.reset(seed=0)
    sim = env.unwrapped.sim
    action = np.asarray(env.action_space.high, dtype=np.float32) * 0.5
    env.step(action)
    sim.set_velocity_command(np.asarray(env.action_space.high))  # faster than the arm moves
    sim.step(1)
    qvel = sim.joint_velocities().copy()
    assert np.abs(qvel).max() > 0.1
    sim.set_velocity_command(np.zeros_like(qvel))
    d, rows = sim.data, sim.dof_index
    kp, kv = sim.servo[:, 0], sim.servo[:, 1]
    force = kp * (d.act[sim.act_index] - d.qpos[sim.qpos_index]) - kv * d.qvel[rows]
    push = force - (d.qfrc_bias[rows] - d.qfrc_passive[rows])
    assert np.all(push * qvel <= 1e-6)
