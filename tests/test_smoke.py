"""`hri-safety-gym smoke` and the pytest plugin fail on safety regressions."""

from __future__ import annotations

import json

import numpy as np

import hri_safety_gym  # noqa: F401
from hri_safety_gym.cli import main
from hri_safety_gym.smoke import run_smoke, write_baseline

pytest_plugins = ["pytester"]

FAST = ["HRISafety/TC1-v1", "HRISafety/Setup1-v1"]


def test_an_unsafe_controller_fails_naming_the_case_and_the_criterion(capsys, tmp_path):
    code = main(["smoke", "--method", "none", "--envs", "TC1", "--json",
                 str(tmp_path / "s.json")])
    assert code == 1
    err = capsys.readouterr().err
    assert "FAIL TC1-v1 (none, scripted human, seed 0):" in err
    assert "while the robot moved" in err
    assert json.loads((tmp_path / "s.json").read_text())["passed"] is False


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
