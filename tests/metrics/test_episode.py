"""Episode metrics: who caused the contacts and the ISO/TS 15066 verdicts of the robot's."""

from __future__ import annotations

import math

import pytest

from hri_safety_gym.metrics import EpisodeRecorder, summarize
from hri_safety_gym.metrics.episode import contact_verdicts, energy_ratio
from tests.metrics.conftest import record, transient

DT = 0.02


def test_contacts_split_by_cause_and_only_the_robots_are_judged(records):
    episode = summarize(records, DT, terminated=False, truncated=True)
    assert episode["contacts"] == 6
    assert episode["contacts_robot_caused"] == 4
    assert episode["contacts_human_caused"] == 2
    assert episode["contacts_robot_caused_closest"] == 3
    assert episode["peak_contact_force_n"] == 5000.0           # solver force, any contact
    assert episode["contact_region"] == "chest"
    assert episode["peak_robot_caused_force_n"] == 200.0
    assert episode["iso_transient_exceedances"] == 1           # step 6
    assert episode["iso_quasi_static_exceedances"] == 1        # step 3; 1 and 7 are the human's
    assert episode["iso_exceedance_steps"] == 2
    assert episode["iso_limit_exceeded"] is True
    assert episode["robot_speed_exceedances"] == 1          # step 6: 0.8 m/s > 0.5 by itself
    assert episode["peak_relative_speed_mps"] == pytest.approx(0.8)
    assert episode["max_energy_ratio"] == pytest.approx(2.0)
    assert "contacts_robot_moving" not in episode
    assert episode["min_distance_m"] == pytest.approx(-0.002)


def test_a_huge_human_caused_solver_force_does_not_count(records):
    human_only = [records[0], records[1], records[5], records[7]]
    episode = summarize(human_only, DT, terminated=False, truncated=False)
    assert episode["contacts"] == 2 and episode["contacts_human_caused"] == 2
    assert episode["contacts_robot_caused"] == episode["contacts_robot_caused_closest"] == 0
    assert episode["peak_contact_force_n"] == 5000.0
    assert episode["peak_robot_caused_force_n"] == 0.0
    assert episode["iso_limit_exceeded"] is False
    assert episode["iso_exceedance_steps"] == 0
    assert episode["iso_transient_exceedances"] == episode["iso_quasi_static_exceedances"] == 0
    assert episode["peak_relative_speed_mps"] == 0.0 and episode["max_energy_ratio"] == 0.0


def test_the_onset_is_judged_by_its_transient_verdict_not_its_solver_force():
    # 500 N at the onset (over the hand's 140 N) with a transient verdict that passed
    steps = [record(0.02), record(0.04, 500.0, "hand_fingers", robot=True,
                                  iso=transient("hand_fingers", 0.2, 0.05, 0.2, False))]
    verdicts = contact_verdicts(steps)
    assert verdicts["iso_quasi_static_exceedances"] == 0
    assert verdicts["iso_limit_exceeded"] is False
    assert verdicts["peak_robot_caused_force_n"] == 500.0


def test_old_records_blame_by_speed_and_are_judged_quasi_statically():
    old = [record(0.02), record(0.04, 200.0, "hand_fingers"), record(0.06, 5000.0, "chest")]
    for r in old:
        for key in ("robot_caused", "robot_caused_at_closest", "robot_normal_speed",
                    "human_normal_speed", "iso_transient"):
            del r[key]
    old[2]["robot_moving_at_contact"] = False       # the human pushed into a still robot
    episode = summarize(old, DT, terminated=False, truncated=False)
    assert episode["contacts_robot_caused"] == episode["contacts_robot_caused_closest"] == 1
    assert episode["contacts_human_caused"] == 1
    assert episode["iso_transient_exceedances"] == 0
    assert episode["iso_quasi_static_exceedances"] == 1     # no transient verdict: quasi-static
    assert episode["peak_robot_caused_force_n"] == 200.0


def test_the_robots_own_speed_over_the_limit_counts_the_command_or_the_servos_drive():
    """An onset over the limit counts as the robot's own when its commanded or its servo-driven
    normal speed alone is above the permissible speed (0.5 m/s here), not when the human's
    approach made the closing speed."""
    def onset(t: float, commanded: float, driven: float, human: float) -> dict:
        step = record(t, 30.0, "hand_fingers", robot=True, robot_speed=commanded,
                      human_speed=human, iso=transient("hand_fingers", commanded + human,
                                                       0.5, 0.25, True))
        step["robot_driven_normal_speed"] = driven
        return step
    steps = [onset(0.02, 0.6, 0.0, 0.0), onset(0.04, 0.1, 0.7, 0.0),
             onset(0.06, 0.3, 0.2, 0.9), record(0.08)]
    verdicts = contact_verdicts(steps)
    assert verdicts["iso_transient_exceedances"] == 3
    assert verdicts["robot_speed_exceedances"] == 2


def test_robot_caused_without_contact_is_ignored():
    steps = [record(0.02, robot=True)]          # a flag without a contact: not a contact
    assert contact_verdicts(steps)["contacts_robot_caused"] == 0


def test_energy_ratio_where_transient_contact_is_not_permitted():
    assert energy_ratio(transient("face", 0.1, 0.02, 0.0, True)) == math.inf
    assert energy_ratio(transient("face", 0.0, 0.0, 0.0, False)) == 0.0
    assert energy_ratio(transient("chest", 0.5, 1.0, 4.0, False)) == pytest.approx(0.25)


def test_the_recorder_keeps_the_new_keys(records):
    recorder = EpisodeRecorder(DT)
    for r in records:
        hri = {k: v for k, v in r.items() if k not in ("time", "scale", "binding_pair", "fault")}
        recorder.record({"hri": hri, "time": r["time"], "cost": float(r["robot_caused"])})
    assert recorder.summary(False, True) == summarize(records, DT, False, True)


def test_quasi_static_ratio_is_the_force_over_the_region_limit():
    from hri_safety_gym.metrics.episode import quasi_static_ratio

    assert quasi_static_ratio(280.0, "hand_fingers") == pytest.approx(2.0)   # F = 140 N
    assert quasi_static_ratio(65.0, None) == pytest.approx(0.5)              # skull: 130 N
    assert quasi_static_ratio(-1.0, "chest") == 0.0
