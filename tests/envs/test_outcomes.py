"""The dissertation's safety outcomes on the test cases (sections 3.4.1, 4.3.2, 4.3.3).

What does not reproduce is marked ``xfail(strict=True)``: it fails the suite the day it starts to
pass, so the README's statement about it cannot go stale.
"""

from __future__ import annotations

from functools import cache

import gymnasium as gym
import numpy as np
import pytest

import hri_safety_gym  # noqa: F401
from hri_safety_gym.envs import TEST_CASE_IDS
from hri_safety_gym.evaluation.rollout import rollout, steps
from hri_safety_gym.methods import make_method
from hri_safety_gym.safety import SafetyIndex, SIParams
from hri_safety_gym.safety.perception import nearest_human_point
from hri_safety_gym.wrappers import AVM, GVM, SafetyMonitor, read_safety_state


@cache
def profile(env_id: str, method: str) -> dict[str, np.ndarray | dict]:
    """One episode: per-step time (s), end-effector speed (m/s), end-effector clearance to the
    human (m) and scaler, and the episode metrics."""
    env = SafetyMonitor(make_method(method, gym.make(env_id)))
    rows = []
    for step in steps(env, seed=0):
        info = step.info
        state = read_safety_state(env)
        clearance, _ = nearest_human_point(state, state.robot_point_names.index("r_ee"))
        rows.append((info["time"], info["hri"]["ee_speed"], clearance,
                     info.get("filter", {}).get("scale", 1.0)))
    time, speed, clearance, scale = np.array(rows).T
    return {"time": time, "speed": speed, "clearance": clearance, "scale": scale,
            "hri_episode": info["hri_episode"]}


@pytest.mark.parametrize("env_id", TEST_CASE_IDS)
def test_without_a_method_every_case_hits_the_human_while_moving(env_id):
    assert profile(env_id, "none")["hri_episode"]["contacts_robot_caused"] > 0


@pytest.mark.parametrize("method", ["M-4", "GVM-SI"])
@pytest.mark.parametrize("env_id", TEST_CASE_IDS)
def test_m4_and_gvm_si_prevent_every_contact_while_moving(env_id, method):
    assert profile(env_id, method)["hri_episode"]["contacts_robot_caused"] == 0


@pytest.mark.parametrize("env_id", TEST_CASE_IDS[:4])
def test_m3_comes_faster_and_closer_than_m4(env_id):
    """Fig. 3.21-3.24: M-3 underestimates the danger (closest pair only). TC-1 v1 started
    0.086 m from the human, inside D_min, where neither moved (eq. 3.2 gives f = 0 there); v2
    starts outside D_min."""
    m3, m4 = profile(env_id, "M-3"), profile(env_id, "M-4")
    assert m3["speed"].max() > m4["speed"].max()
    assert m3["clearance"].min() <= m4["clearance"].min() + 1e-3


@pytest.mark.parametrize("env_id", TEST_CASE_IDS[4:])
def test_gvm_si_restricts_before_avm(env_id):
    """Fig. 4.11-4.12: the Safety Index anticipates the human (TC-5 v2 and TC-6 v3: the human
    starts moving with the robot, from outside D_max)."""
    def first(method):
        p = profile(env_id, method)
        return p["time"][np.argmax(p["scale"] < 1.0)]

    assert first("GVM-SI") < first("M-4")


def test_tc6_gvm_si_restricts_at_least_100_ms_before_m4():
    """Section 4.3.3: "Similarly in TC-6, the robot speed restriction starts earlier than AVM"
    (first scaler below 0.999)."""
    lead = (_first_below(profile(TEST_CASE_IDS[5], "M-4"), 0.999)
            - _first_below(profile(TEST_CASE_IDS[5], "GVM-SI"), 0.999))
    assert lead >= 0.1 - 1e-9


def test_tc6_v2_layout_decides_the_onset():
    """TC6-v2 (kept registered unchanged): the human's hand rests inside D_max before it moves
    (0.9 s), so M-4 and GVM-SI first restrict on the same step; v3 re-reads the case."""
    starts = {m: _first_below(profile("HRISafety/TC6-v2", m), 1.0) for m in ("M-4", "GVM-SI")}
    assert starts["M-4"] == starts["GVM-SI"] < 0.9


def _first_below(profile_: dict, level: float) -> float:
    return float(profile_["time"][np.argmax(profile_["scale"] < level)])


def test_tc5_gvm_si_falls_below_0_2_between_100_and_400_ms_before_m4():
    """Fig. 4.12 (about 200 ms), with the default (fair-fitted) parameters, filters applied."""
    lead = (_first_below(profile(TEST_CASE_IDS[4], "M-4"), 0.2)
            - _first_below(profile(TEST_CASE_IDS[4], "GVM-SI"), 0.2))
    assert 0.1 <= lead <= 0.4 + 1e-9   # whole control steps of 20 ms: 5 to 20


@cache
def _computed_scales(method: str) -> tuple[np.ndarray, np.ndarray, int]:
    env = make_method(method, gym.make(TEST_CASE_IDS[4], variant="computed"), apply=False)
    rows = [(i["time"], i["filter"]["scale"], i["hri"]["contact"]) for i in rollout(env, seed=0)]
    time, scale, contact = np.array(rows).T
    return time, scale, int(contact.sum())


def test_tc5_computed_gvm_si_restricts_earlier_and_relaxes_later_than_avm():
    """Fig. 4.13: the scalers computed but not applied (the hands pass without touching)."""
    (t, si, si_contacts), (_, avm, avm_contacts) = (_computed_scales("GVM-SI"),
                                                    _computed_scales("M-4"))
    assert si_contacts == avm_contacts == 0
    assert t[np.argmax(si < 1.0)] < t[np.argmax(avm < 1.0)]
    assert t[np.argmax(si < 0.2)] < t[np.argmax(avm < 0.2)]
    last = {name: t[np.flatnonzero(s < 0.2)[-1]] for name, s in (("si", si), ("avm", avm))}
    assert last["si"] > last["avm"]


def _scales_along_the_asymmetry_path(make_filter) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Scalers computed but not applied on the asymmetry motion: (clearance, scale, approaching)."""
    env = make_filter(gym.make(TEST_CASE_IDS[4], variant="asymmetry"))
    rows = []
    for step in steps(env, seed=0):
        info = step.info
        state = read_safety_state(env)
        clearance, _ = nearest_human_point(state, state.robot_point_names.index("r_ee"))
        rows.append((clearance, info["filter"]["scale"], env.unwrapped.task.progress < 0.5,
                     info["hri"]["ee_speed"]))
    clearance, scale, approaching, speed = np.array(rows).T
    moving = speed > 0.05
    return clearance[moving], scale[moving], approaching[moving].astype(bool)


def _approach_minus_away(make_filter) -> list[float]:
    clearance, scale, approaching = _scales_along_the_asymmetry_path(make_filter)
    differences = []
    for d in (0.20, 0.15, 0.12):
        toward = scale[approaching][np.argmin(np.abs(clearance[approaching] - d))]
        away = scale[~approaching][np.argmin(np.abs(clearance[~approaching] - d))]
        differences.append(away - toward)
    return differences


def test_avm_restricts_approaching_more_than_moving_away():
    assert all(diff > 0.0 for diff in _approach_minus_away(lambda e: AVM(e, apply=False)))


def test_gvm_si_restricts_approaching_more_than_moving_away():
    """Fig. 4.8 with the default (fair-fitted) parameters; with the Fig. 4.3/4.4 preset and
    A_h = 2 m/s^2 GVM-SI computes s = 0 on the whole path (the next test)."""
    differences = _approach_minus_away(lambda e: GVM(e, SafetyIndex(), apply=False))
    assert all(diff > 0.0 for diff in differences)


def test_gvm_si_applied_approaches_stops_and_moves_away():
    """Fig. 4.8 applied: the robot approaches the motionless hand, stops, moves back to its
    start; the mean applied scaler is lower on the approach than on the way back."""
    env = make_method("GVM-SI", gym.make(TEST_CASE_IDS[4], variant="asymmetry"))
    rows = []
    for step in steps(env, seed=0):
        rows.append((step.info["filter"]["scale"], env.unwrapped.task.progress < 0.5,
                     step.info["cost"]))
    scale, approaching, cost = np.array(rows).T
    approaching = approaching.astype(bool)
    assert step.terminated and cost.sum() == 0.0
    assert scale[approaching].mean() < scale[~approaching].mean()


def test_figure_preset_freezes_the_asymmetry_motion():
    """The Fig. 4.3/4.4 preset (A_h = 2 m/s^2) computes s = 0 on the
    whole asymmetry path."""
    _, scale, _ = _scales_along_the_asymmetry_path(
        lambda e: GVM(e, SafetyIndex(SIParams.figure_4_3()), apply=False))
    assert scale.max() == 0.0
