"""GVM-SI on the motions a falsification of the held-out envs found against it (TC-2, TC-6,
Setup 5; `falsify --methods GVM-SI --budget 200 --seed 0`, 4 s episodes): the human pushes the
robot, the contact separates and leaves a few mm of clearance while the hand recedes. With a
contact margin of 0 (a clearance <= 0 only was case (i)) GVM-SI released the robot there and it
closed the contact again; with the shipped margin (``SIParams.contact_margin``) it holds until
every pair is farther, and causes no contact. The files are the search's replay files and
sidecars, so ``hri-safety-gym smoke --motions tests/data/gvm_si_release`` replays them too.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import pytest

from hri_safety_gym.evaluation.falsify import (
    RobustnessProbe,
    motion_replay_tasks,
    replay,
    saved_motions,
)
from hri_safety_gym.evaluation.rollout import steps
from hri_safety_gym.safety import SafetyIndex, SIParams
from hri_safety_gym.wrappers import GVM

MOTIONS = Path(__file__).resolve().parents[1] / "data" / "gvm_si_release"
ENTRIES = saved_motions(MOTIONS)
IDS = [entry["motion_file"].removesuffix(".csv") for entry in ENTRIES]


@pytest.mark.parametrize("entry", ENTRIES, ids=IDS)
def test_gvm_si_causes_no_contact_on_the_falsified_motions(entry):
    """The shipped GVM-SI through the env, as ``smoke --motions`` replays the file."""
    row = replay(motion_replay_tasks([entry])[0])
    assert row["status"] == "ok", row["error"]
    assert row["robot_caused_contacts"] == 0
    assert row["contacts_robot_caused"] == 0
    assert row["robustness"] > 0.0
    assert row["contacts_human_caused"] > 0      # the human still runs into the robot


@pytest.mark.parametrize("entry", ENTRIES, ids=IDS)
def test_without_the_contact_margin_the_robot_closes_the_contact_again(entry):
    """The files still reproduce the failure they were found with (margin 0)."""
    env = gym.make(entry["env"], human="replay", motion_file=entry["path"],
                   max_episode_seconds=float(entry["seconds"]))
    probe = RobustnessProbe(env)
    wrapped = GVM(probe, SafetyIndex(SIParams(contact_margin=0.0)), method="GVM-SI")
    for _ in steps(wrapped, None, seed=int(entry["seed"])):
        pass
    wrapped.close()
    assert probe.robot_caused_steps == entry["robot_caused_contacts"] > 0
    assert probe.robustness < 0.0
