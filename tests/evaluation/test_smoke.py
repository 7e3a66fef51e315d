"""`hri-safety-gym smoke` and the pytest plugin fail on safety regressions."""

from __future__ import annotations

import json

import numpy as np

import hri_safety_gym  # noqa: F401
from hri_safety_gym.cli import main
from hri_safety_gym.envs import latest_id
from hri_safety_gym.evaluation.runner import ROW_FIELDS
from hri_safety_gym.evaluation.smoke import check, run_smoke, write_baseline

pytest_plugins = ["pytester"]

FAST = ["HRISafety/TC1-v1", "HRISafety/Setup1-v1"]


def test_an_unsafe_controller_fails_naming_the_case_and_the_criterion(capsys, tmp_path):
    code = main(["smoke", "--method", "none", "--envs", "TC1", "--json",
                 str(tmp_path / "s.json")])
    assert code == 1
    err = capsys.readouterr().err
    assert f"FAIL {latest_id('TC1').split('/')[1]} (none, scripted human, seed 0):" in err
    assert "robot-caused contact steps (max 0)" in err
    assert json.loads((tmp_path / "s.json").read_text())["passed"] is False


def _row(**values) -> dict:
    row = {k: "" for k in ROW_FIELDS}
    row.update(env="Setup1-v1", human="stochastic", seed=0, status="ok", completion_time_s=20.0,
               contacts=0, contacts_robot_caused=0, contacts_human_caused=0,
               iso_exceedance_steps=0, iso_transient_exceedances=0,
               iso_quasi_static_exceedances=0, peak_robot_caused_force_n=0.0,
               peak_relative_speed_mps=0.0, max_energy_ratio=0.0, peak_contact_force_n=0.0)
    row.update(values)
    return row


def test_human_caused_contacts_do_not_fail_whatever_their_solver_force():
    human = _row(contacts=12, contacts_human_caused=12, peak_contact_force_n=5000.0,
                 contact_region="chest")
    assert check([human], "M-4", {}, max_contacts=0, max_slowdown=0.1) == []


def test_robot_caused_contacts_and_their_iso_exceedances_fail():
    robot = _row(contacts=3, contacts_robot_caused=2, contacts_human_caused=1,
                 iso_exceedance_steps=2, iso_transient_exceedances=1,
                 iso_quasi_static_exceedances=1, peak_robot_caused_force_n=210.0,
                 peak_relative_speed_mps=0.8, max_energy_ratio=2.0)
    failures = check([robot], "none", {}, max_contacts=2, max_slowdown=0.1)
    assert failures == ["Setup1-v1 (none, stochastic human, seed 0): robot-caused contacts over "
                        "the ISO/TS 15066 limits: 1 transient (at the onset, peak relative speed "
                        "0.80 m/s, energy up to 2.00 x the limit), 1 quasi-static steps (peak "
                        "robot-caused solver force 210 N)"]
    failures = check([robot], "none", {}, max_contacts=1, max_slowdown=0.1)
    assert failures[0].endswith("2 robot-caused contact steps (max 1)")


def test_the_scripted_policy_under_m4_passes():
    result = run_smoke(method="M-4", envs=FAST)
    assert result.passed, result.failures
    assert len(result.rows) == 3  # TC1, Setup1 with a scripted and a stochastic human


def test_baseline_round_trip_and_slowdown(tmp_path):
    envs = ["HRISafety/Setup1-v1"]
    baseline = write_baseline(run_smoke(method="M-4", envs=envs), tmp_path / "base.json")
    again = run_smoke(method="M-4", envs=envs, baseline=baseline)
    assert again.passed, again.failures

    def still(obs):
        return np.zeros(16, dtype=np.float32)  # never places: slower than any baseline

    result = run_smoke(still, method="M-4", envs=envs, baseline=baseline, max_slowdown=0.10)
    assert not result.passed
    assert any("slower than the baseline" in f for f in result.failures)


def test_bad_controller_spec_is_one_clear_line(capsys):
    assert main(["smoke", "--controller", "no_such_module:f", "--envs", "TC1"]) == 2
    assert "cannot import" in capsys.readouterr().err


def test_the_plugin_fixture_in_a_users_test_file(pytester):
    pytester.makepyfile(test_user="""
        import numpy as np
        import pytest

        def still(obs):
            return np.zeros(16, dtype=np.float32)

        @pytest.mark.hri_smoke
        def test_still_robot_is_safe(hri_smoke):
            result = hri_smoke(still, envs=["HRISafety/TC1-v1"])
            assert result.passed, result.failures
    """)
    outcome = pytester.runpytest("-m", "hri_smoke", "-p", "no:cacheprovider")
    outcome.assert_outcomes(passed=1)
