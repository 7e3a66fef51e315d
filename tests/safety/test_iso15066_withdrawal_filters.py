"""ISO/TS 15066 figures, Withdrawal (eq. 3.6-3.7 and phases), filter faults and the import rule."""

import math
import subprocess
import sys

import numpy as np
import pytest

from hri_safety_gym.errors import ParameterError, UnknownNameError
from hri_safety_gym.safety import (
    BODY_REGIONS,
    REGION_LIMITS,
    AVMFilter,
    DistanceScalingFilter,
    GVMFilter,
    PowerForceMetric,
    SafetyIndex,
    SafetyState,
    StopInWorkspaceFilter,
    WithdrawalLogic,
    WithdrawalParams,
    max_relative_speed,
    withdrawal_force,
)
from tests.reference.states import random_state

ALL_FILTERS = [AVMFilter(), AVMFilter(points="closest"), StopInWorkspaceFilter(),
               DistanceScalingFilter(), GVMFilter(SafetyIndex()), GVMFilter(PowerForceMetric())]


def test_body_regions_and_table():
    assert BODY_REGIONS == ("skull_forehead", "face", "neck", "back_shoulders", "chest",
                            "abdomen", "pelvis", "upper_arm", "lower_arm", "hand_fingers",
                            "thigh_knee", "lower_leg")
    assert set(REGION_LIMITS) == set(BODY_REGIONS)
    assert (REGION_LIMITS["chest"].force, REGION_LIMITS["chest"].stiffness,
            REGION_LIMITS["chest"].mass) == (140.0, 25.0, 40.0)


def test_max_relative_speed_formula():
    # hand: F = 2 x 140 N, k = 75 N/mm, m_H = 0.6 kg, m_R = 4/2 + 0.5 kg
    mu = 1 / (1 / 0.6 + 1 / 2.5)
    assert max_relative_speed("hand_fingers", 4.0, 0.5) == pytest.approx(280 / math.sqrt(mu * 75e3))
    assert max_relative_speed("face", 4.0, 0.5) == 0.0
    assert max_relative_speed("face", 4.0, 0.5, "quasi_static") > 0.0
    with pytest.raises(UnknownNameError, match="hand_fingers"):
        max_relative_speed("hand", 4.0)


def test_withdrawal_force_eq_3_6_and_3_7():
    p = WithdrawalParams()
    force = withdrawal_force(0.1, np.array([0.0, 0.0, 2.0]), np.zeros(3),
                             np.array([3.0, 0.0, 0.0]), p)
    np.testing.assert_allclose(force, [p.parking_magnitude, 0.0, p.magnitude * math.exp(-1.0)])


def test_withdrawal_phases():
    logic = WithdrawalLogic(np.array([-0.3, 0.0, 1.0]))
    ee, away = np.array([0.3, 0.0, 1.0]), np.array([-1.0, 0.0, 0.0])
    assert logic.step(0.5, 0.10, away, ee, 0.01).phase == "task"
    cmd = logic.step(0.0, 0.10, away, ee, 0.01)
    assert cmd.phase == "takeout" and cmd.ee_velocity[0] < 0.0
    np.testing.assert_allclose(cmd.engaged_position, ee)
    for _ in range(200):
        cmd = logic.step(0.0, 0.2, away, ee, 0.01)
        assert np.linalg.norm(cmd.ee_velocity) <= logic.params.max_speed + 1e-12
    back = logic.step(1.0, 0.35, away, ee - np.array([0.2, 0, 0]), 0.01)
    assert back.phase == "placeback" and back.ee_velocity[0] > 0.0
    assert logic.step(1.0, 0.35, away, ee + np.array([0.005, 0, 0]), 0.01).phase == "task"
    fault = logic.step(float("nan"), 0.3, away, ee, 0.01)
    assert fault.fault and not np.any(fault.ee_velocity)
    with pytest.raises(ParameterError, match="release_distance"):
        WithdrawalParams(release_distance=0.1)


@pytest.mark.parametrize("flt", ALL_FILTERS, ids=lambda f: f.method_name)
def test_faults_stop_the_robot(flt):
    rng = np.random.default_rng(0)
    state = random_state(rng, 2, 3)
    qdot = np.ones(state.n_joints)
    ok = flt.scale(state, qdot, 0.01)
    assert {"method", "binding_pair", "fault", "min_distance"} <= set(ok.diagnostics)
    assert ok.diagnostics["fault"] is None
    bad = SafetyState(state.robot_points, state.robot_jacobians,
                      np.full_like(state.human_segments, np.nan), state.human_radii,
                      state.human_velocities, valid=False, reason="suit dropout")
    for args in ((bad, qdot, 0.01), (state, np.full(state.n_joints, np.inf), 0.01),
                 (state, qdot, float("nan")), (state, qdot, 0.0)):
        result = flt.scale(*args)
        assert result.scale == 0.0 and not np.any(result.qdot)
        assert result.diagnostics["fault"]
    assert "suit dropout" in flt.scale(bad, qdot, 0.01).diagnostics["fault"]
    with pytest.raises(ParameterError, match="qdot_cmd"):
        flt.scale(state, np.ones(state.n_joints + 1), 0.01)


def test_no_human_means_no_restriction():
    state = SafetyState(np.zeros((2, 3)), np.ones((2, 3, 2)), np.zeros((0, 2, 3)), np.zeros(0),
                        np.zeros((0, 2, 3)))
    for flt in ALL_FILTERS:
        assert flt.scale(state, np.ones(2), 0.01).scale == 1.0


def test_the_library_imports_neither_gymnasium_nor_mujoco():
    # hri_safety_gym/__init__.py registers the envs (gymnasium); load the safety package alone
    code = (
        "import sys, types, importlib.util\n"
        "spec = importlib.util.find_spec('hri_safety_gym')\n"
        "pkg = types.ModuleType('hri_safety_gym')\n"
        "pkg.__path__ = spec.submodule_search_locations\n"
        "sys.modules['hri_safety_gym'] = pkg\n"
        "import hri_safety_gym.safety\n"
        "bad = [k for k in sys.modules if k.split('.')[0] in ('gymnasium', 'mujoco')]\n"
        "assert not bad, bad\n")
    subprocess.run([sys.executable, "-c", code], check=True)
