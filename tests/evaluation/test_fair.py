"""The fair comparison of GVM-SI with AVM (hri_safety_gym.evaluation.fair)."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from hri_safety_gym.errors import ParameterError
from hri_safety_gym.evaluation import fair
from hri_safety_gym.safety import SIParams
from hri_safety_gym.safety.safety_index import FIT_FILE


def test_si_params_round_trip(tmp_path):
    params = fair.with_case_ii(SIParams(horizon=0.3, sample_selection="max_danger"), 2.5, 0.12)
    path = fair.save_si_params(tmp_path / "sub" / "si.json", params, -0.7)
    assert fair.load_si_params(path) == (params, -0.7)


@pytest.mark.parametrize("text, message", [
    ("not json", "not valid JSON (Expecting value at line 1 column 1)"),
    ('{"threshold": -0.8, ', "not valid JSON (Expecting property name"),
    ("[1, 2]", "the file must be a JSON object with the keys threshold, si_params"),
    ('{"threshold": -0.8}', "missing key si_params"),
    ('{"threshold": -0.8, "treshold": -0.7, "si_params": {}}',
     "unknown key treshold; accepted keys of the file are threshold, si_params, geometry"),
    ('{"threshold": -0.8, "si_params": {"horizn": 0.4}}',
     "unknown key si_params.horizn; accepted keys of si_params are horizon, n_samples"),
    ('{"threshold": -0.8, "si_params": {"case_ii": {"bta": 1}}}',
     "unknown key si_params.case_ii.bta; accepted keys of si_params.case_ii are beta, height"),
    ('{"threshold": -0.8, "si_params": {"case_iii": {"width": 0.1}}}',
     "missing key si_params.case_iii.beta"),
    ('{"threshold": -0.8, "si_params": {"horizon": "0.4"}}',
     "si_params.horizon must be a number, got '0.4'"),
    ('{"threshold": -0.8, "si_params": {"n_samples": 2.5}}',
     "si_params.n_samples must be an integer"),
    ('{"threshold": -0.8, "si_params": {"horizon": -1}}', "si_params: horizon must be in (0.0"),
    ('{"threshold": -0.8, "si_params": {"case_ii": {"beta": 0}}}',
     "si_params.case_ii: beta must be in (0.0"),
    ('{"threshold": 0.5, "si_params": {}}', "threshold must be in [-2.0, 0.0]"),
    ('{"threshold": -0.8, "geometry": "middle", "si_params": {}}', "unknown geometry 'middle'"),
])
def test_load_rejects_bad_files_naming_the_file_and_the_key(tmp_path, text, message):
    (tmp_path / "bad.json").write_text(text)
    with pytest.raises(ParameterError) as err:
        fair.load_si_params(tmp_path / "bad.json")
    assert str(err.value).startswith(f"{tmp_path / 'bad.json'}: ")
    assert message in str(err.value)


def test_the_shipped_fit_loads_and_a_record_takes_only_known_keys(tmp_path):
    assert fair.load_si_fit(FIT_FILE)[1:] == (-0.8, "surface")
    with pytest.raises(ParameterError, match="accepted: command, fitted"):
        fair.save_si_params(tmp_path / "si.json", SIParams(), -0.8, comment="x")
    assert not (tmp_path / "si.json").exists()


def test_profile_error_counts_an_ended_profile_as_standing_still():
    t = np.arange(1, 11) * 0.1
    reference = fair.SpeedProfile(t, np.full(10, 0.2), np.ones(10), np.ones(10))
    short = fair.SpeedProfile(t[:5], np.full(5, 0.2), np.ones(5), np.ones(5))
    assert fair.profile_error(reference, reference) == 0.0
    assert fair.profile_error(short, reference) == pytest.approx(0.2 * np.sqrt(0.5))


def test_onset_is_the_first_restricted_step():
    t = np.arange(4) * 0.1
    profile = fair.SpeedProfile(t, t, np.array([1.0, 1.0, 0.8, 0.5]), np.array([4, 3, 2, 1.0]))
    assert profile.onset == (pytest.approx(0.2), 2.0)
    assert np.isnan(fair.SpeedProfile(t, t, np.ones(4), t).onset[0])


def test_cli_arguments():
    args = fair.add_calibrate_fair_arguments(argparse.ArgumentParser()).parse_args(
        ["--out", "x.json", "--evaluations", "5"])
    assert (args.out, args.evaluations, args.seed) == ("x.json", 5, 0)
    assert (args.geometry, args.fixed_accel) == ("surface", None)


@pytest.mark.slow
def test_calibrate_fair_with_a_tiny_budget_is_no_worse_than_its_start():
    """4 short episodes (~3 s): the start, then the grid's centre and Nelder-Mead's first step."""
    fit = fair.calibrate_fair(evaluations=4)
    assert fit.evaluations == 4
    assert fit.error_after <= fit.error_before
    assert fit.error_after == pytest.approx(fair.profile_error(fit.fitted, fit.reference))
    assert fit.threshold == fair.DEFAULT_THRESHOLD
    assert fit.params.case_iii == SIParams().case_iii
    assert fit.start.speed.max() == 0.0   # the default parameters stop the robot throughout


@pytest.mark.slow
def test_shipped_fit_is_the_default_and_reproduces_its_recorded_error():
    """GVM-SI's defaults are the shipped fit; re-running its two episodes gives the recorded
    profile error, the best of the recorded candidates, with A_h inside the recorded range."""
    data = json.loads(FIT_FILE.read_text())
    params, threshold, geometry = fair.load_si_fit(FIT_FILE)
    assert params == SIParams() and threshold == fair.DEFAULT_THRESHOLD
    low, high = data["accel_range"]
    assert fair.HUMAN_ACCEL_RANGE[0] <= low <= params.max_human_accel <= high \
        <= fair.HUMAN_ACCEL_RANGE[1]
    fitted_on = data["result"]["reference"].split()[2]   # the env the fit was made on
    reference = fair.speed_profile(fair.avm(geometry=geometry), env_id=fitted_on)
    profile = fair.speed_profile(fair.gvm_si(params, threshold, geometry=geometry),
                                 max_seconds=float(reference.time[-1]) + 1e-9, env_id=fitted_on)
    error = fair.profile_error(profile, reference)
    assert error == pytest.approx(data["result"]["error_after"], abs=1e-12)
    assert min(c["rms_error"] for c in data["candidates"]) == pytest.approx(error, abs=1e-12)
    assert SIParams.figure_4_3().max_human_accel == 2.0
