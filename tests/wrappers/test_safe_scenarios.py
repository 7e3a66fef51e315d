"""The filters keep the scripted robot from touching the human while it moves, in every setup;
Withdrawal retreats from a human who keeps reaching in, and comes back to finish the task."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import hri_safety_gym  # noqa: F401
from hri_safety_gym.envs import SETUP_IDS
from hri_safety_gym.envs.human.motion import KeyframeMotion
from hri_safety_gym.envs.human.skeleton import HumanPose, skeleton_for
from hri_safety_gym.envs.scenarios import SetupEnv
from hri_safety_gym.evaluation.rollout import rollout
from hri_safety_gym.methods import make_method
from hri_safety_gym.safety import AVMParams
from hri_safety_gym.wrappers import AVM, SafetyMonitor, Withdrawal

SAFE_METHODS = ("M-1", "M-2", "M-3", "M-4", "GVM-SI")


def _episode(env: gym.Env) -> tuple[dict, list[dict]]:
    infos = rollout(env, seed=1)
    return infos[-1]["hri_episode"], infos


@pytest.mark.parametrize("method", SAFE_METHODS)
@pytest.mark.parametrize("env_id", SETUP_IDS)
def test_no_contact_while_the_robot_moves(env_id, method):
    env = SafetyMonitor(make_method(method, gym.make(env_id, n_placements=8,
                                                       max_episode_seconds=60.0)))
    episode, _ = _episode(env)
    assert episode["contacts_robot_caused"] == 0
    assert episode["fault_steps"] == 0
    # the filter was put to the test: the human came within D_max of the robot ...
    assert episode["min_distance_m"] < AVMParams().d_max
    # ... and it did not buy safety by freezing the robot (only M-1, which stops whenever the
    # human is that close, may not finish; in most setups it never moves, as in the dissertation)
    assert episode["terminated"] or method == "M-1"


def _irruption_env() -> SetupEnv:
    """Setup 1 with a human who reaches onto the robot's targets and holds there 4 s."""
    env = SetupEnv(1, n_placements=6, layout_version=1)   # the reach below is set on layout 1
    layout = env.layout
    rest = HumanPose.standing().replace(trunk_flexion=np.radians(20.0))
    reach = skeleton_for().reach("left", np.array([0.30, -0.36, 0.95]), rest,
                                 layout.human_root, layout.human_yaw)
    env.motion = KeyframeMotion([rest, rest, reach, reach, rest], [0.0, 1.0, 2.0, 6.0, 7.0],
                                layout.human_root, layout.human_yaw)
    return env


def test_withdrawal_increases_the_distance_and_completes_the_task():
    avm_episode, avm = _episode(SafetyMonitor(AVM(_irruption_env())))
    wd_episode, wd = _episode(SafetyMonitor(Withdrawal(AVM(_irruption_env()))))

    def distance_in_hold(infos):
        return max(i["hri"]["min_distance"] for i in infos if 4.6 <= i["time"] <= 6.0)

    # Fig. 3.29 against Fig. 3.30: AVM only slows down, Withdrawal increases the distance
    assert distance_in_hold(wd) > distance_in_hold(avm) + 0.05
    phases = [i["filter"]["phase"] for i in wd]
    assert "takeout" in phases and "placeback" in phases
    assert phases.index("takeout") < phases.index("placeback")
    assert wd_episode["terminated"] and wd_episode["placements_done"] == 6
    assert wd_episode["contacts_robot_caused"] == 0
    assert avm_episode["terminated"]


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("env_id", SETUP_IDS[:2])
def test_m4_keeps_a_stochastic_human_safe(env_id, seed):
    """Irruptions into the workspace may touch a robot that M-4 stopped: those contacts are the
    human's; the robot never touches the human while moving."""
    env = SafetyMonitor(make_method("M-4", gym.make(env_id, human="stochastic", n_placements=10,
                                                      max_episode_seconds=60.0)))
    info = rollout(env, seed=seed)[-1]
    assert info["hri_episode"]["contacts_robot_caused"] == 0
    assert info["hri_episode"]["placements_done"] == 10


@pytest.mark.parametrize("seed", [0, 3])
def test_withdrawal_completes_setup_3(seed):
    """Setup 3's v3 layout was fitted so that M-4+Withdrawal completes it with the scripted
    human (docs/layouts.md); seed 3 is where the v2 layout locked it in a limit cycle."""
    env = SafetyMonitor(Withdrawal(AVM(gym.make("HRISafety/Setup3-v3"))))
    infos = rollout(env, seed=seed)
    episode = infos[-1]["hri_episode"]
    assert episode["terminated"] and episode["contacts_robot_caused"] == 0
    assert any(info["filter"]["phase"] != "task" for info in infos)  # Withdrawal engaged
