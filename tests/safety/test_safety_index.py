"""DS (eq. 4.1-4.10), WHA (Alg. 3), SI (Alg. 2) against literal twins, brute force and figures."""

import numpy as np
import pytest

from hri_safety_gym.errors import ParameterError, UnknownNameError
from hri_safety_gym.safety import SIParams, danger_score, safety_index, worst_human_action
from hri_safety_gym.safety.calibration import (
    CALIBRATION_SPEED,
    TARGETS_CASE_II,
    TARGETS_CASE_III,
    calibrate,
    recalibrated,
)
from hri_safety_gym.safety.safety_index import FIGURE_CASE_II, FIGURE_CASE_III
from tests.reference import literal_si as ls
from tests.reference.states import point_states

P = SIParams()
FIG = SIParams.figure_4_3()
MAX_DANGER = SIParams(sample_selection="max_danger")
SELECTIONS = {"min_distance": (P, 1500), "max_danger": (MAX_DANGER, 400)}
"""Parameters and number of states of the literal comparisons per sample selection."""


def random_points(rng, n):
    return point_states(rng, n, spread=0.8)


def test_danger_score_matches_literal():
    rng = np.random.default_rng(1)
    x_h, v_h, x_r, v_r, radius = random_points(rng, 3000)
    fast = danger_score(x_h, v_h, x_r, v_r, P, radius)
    literal = [ls.ds(*(list(a[i]) for a in (x_h, v_h, x_r, v_r)), P, radius[i])
               for i in range(len(x_h))]
    np.testing.assert_allclose(fast, literal, atol=1e-12)
    assert set(np.unique(fast[fast > 1])) <= {P.ds_max}


@pytest.mark.parametrize(("targets", "approaching"), [(TARGETS_CASE_II, True),
                                                      (TARGETS_CASE_III, False)])
def test_danger_score_reproduces_fig_4_3_and_4_4(targets, approaching):
    for distance, expected in targets:
        x_h = np.array([distance, 0.0, 0.0])
        v_h = np.array([-CALIBRATION_SPEED if approaching else CALIBRATION_SPEED, 0.0, 0.0])
        assert danger_score(x_h, v_h, np.zeros(3), np.zeros(3), FIG) == pytest.approx(expected)
    # danger grows with speed at the same distance (Fig. 4.3/4.4)
    speeds = np.linspace(0.0, 1.0, 11)[:, None] * np.array([-1.0 if approaching else 1.0, 0, 0])
    ds = danger_score(np.array([0.2, 0, 0]), speeds, np.zeros(3), np.zeros(3), FIG)
    assert np.all(np.diff(ds) > 0)


def test_calibration_re_run_matches_the_stored_constants():
    case_ii, case_iii = calibrate(P.reliability, P.mass)
    for fitted, stored in ((case_ii, FIGURE_CASE_II), (case_iii, FIGURE_CASE_III)):
        for name in ("beta", "height", "center", "width"):
            assert getattr(fitted, name) == pytest.approx(getattr(stored, name), rel=1e-12)
    assert FIG.case_ii == FIGURE_CASE_II and FIG.case_iii == FIGURE_CASE_III
    assert P.case_iii == FIGURE_CASE_III     # case (iii) is not fitted
    other = recalibrated(SIParams(reliability=0.5))
    x_h = np.array([0.1, 0.0, 0.0])
    v_h = np.array([CALIBRATION_SPEED, 0.0, 0.0])
    assert danger_score(x_h, v_h, np.zeros(3), np.zeros(3), other) == pytest.approx(0.5)


@pytest.mark.parametrize("selection", list(SELECTIONS))
def test_worst_human_action_matches_gradient_descent(selection):
    params, n_states = SELECTIONS[selection]
    rng = np.random.default_rng(2)
    x_h, v_h, x_r, v_r, radius = random_points(rng, n_states)
    accel, t = worst_human_action(x_h, v_h, x_r, v_r, params, radius)
    assert np.all(np.linalg.norm(accel, axis=1) <= params.max_human_accel + 1e-9)
    for i in range(len(x_h)):
        a_lit, t_lit = ls.wha(*(list(a[i]) for a in (x_h, v_h, x_r, v_r)), params, radius[i])
        assert t[i] == pytest.approx(t_lit)
        np.testing.assert_allclose(accel[i], a_lit, atol=1e-6)


@pytest.mark.parametrize("selection", list(SELECTIONS))
def test_safety_index_matches_literal_alg_2(selection):
    params, n_states = SELECTIONS[selection]
    rng = np.random.default_rng(3)
    x_h, v_h, x_r, v_r, radius = random_points(rng, n_states)
    fast = safety_index(x_h, v_h, x_r, v_r, params, radius)
    literal = np.array([ls.si(*(list(a[i]) for a in (x_h, v_h, x_r, v_r)), params, radius[i])
                        for i in range(len(x_h))])
    np.testing.assert_allclose(fast, literal, atol=1e-6)
    assert np.all((fast >= -params.ds_max) & (fast <= 0.0))
    # the fast SI is -DS at the state the fast WHA produces
    accel, t = worst_human_action(x_h, v_h, x_r, v_r, params, radius)
    tt = t[:, None]
    ds = danger_score(x_h + v_h * tt + 0.5 * accel * tt ** 2, v_h + accel * tt, x_r + v_r * tt,
                      v_r, params, radius)
    # case (i) at t: within the contact margin now
    contact_now = np.linalg.norm(x_h - x_r, axis=1) - radius <= params.contact_margin
    assert np.all(fast[contact_now] == -params.ds_max)
    np.testing.assert_allclose(fast[~contact_now], -ds[~contact_now], atol=1e-9)


def test_max_danger_selection_is_the_worst_sample():
    rng = np.random.default_rng(9)
    x_h, v_h, x_r, v_r, radius = random_points(rng, 3000)
    worst = safety_index(x_h, v_h, x_r, v_r, MAX_DANGER, radius)
    per_sample = np.stack([safety_index(x_h, v_h, x_r, v_r, SIParams(horizon=t, n_samples=1),
                                        radius) for t in P.times])
    np.testing.assert_allclose(worst, per_sample.min(axis=0), atol=1e-12)
    assert np.all(worst <= safety_index(x_h, v_h, x_r, v_r, P, radius) + 1e-12)


def test_collision_within_the_horizon_is_case_i():
    # hand 0.3 m away closing at 1 m/s: reached before 0.4 s
    si = safety_index(np.array([0.3, 0, 0]), np.array([-1.0, 0, 0]), np.zeros(3), np.zeros(3))
    assert si == -P.ds_max
    far = safety_index(np.array([2.0, 0, 0]), np.zeros(3), np.zeros(3), np.zeros(3))
    assert -1.0 < far <= 0.0


@pytest.mark.parametrize("kind", ["cube", "near"])
def test_closed_form_wha_is_close_to_brute_force_maximum(kind):
    """Mean |DS error| of the closed form against the brute force (eq. 4.11) on 60 states,
    (a) per time sample and (b) for the whole Alg. 3 with each sample selection. The bounds are
    the means over 1,000 states (docs/safety.md, benchmarks/filters.py) plus four standard
    errors of a 60-state mean (the errors are heavy-tailed), with the default (fitted)
    parameters: ``python benchmarks/filters.py --states 0 --wha 200 --wha-params fitted``."""
    x_h, v_h, x_r, v_r, radius = point_states(np.random.default_rng(4), 60, kind)
    per_sample, whole = ls.wha_errors(x_h, v_h, x_r, v_r, P, radius)
    whole_max = ls.wha_errors(x_h, v_h, x_r, v_r, MAX_DANGER, radius)[1]
    # the brute force is the maximum up to its grid resolution: Alg. 3 never exceeds it; at a
    # fixed time the acceleration grid alone can miss the closed form's exact action
    assert min(whole.min(), whole_max.min()) > -0.01
    assert np.mean(per_sample < -0.01) < 0.02
    bounds = WHA_BOUNDS[kind]
    assert np.abs(per_sample).mean() < bounds[0]
    assert np.abs(whole).mean() < bounds[1]
    assert np.abs(whole_max).mean() < bounds[2]
    assert np.abs(whole_max).mean() <= np.abs(whole).mean() + 1e-3


WHA_BOUNDS = {"cube": (0.010, 0.023, 0.020), "near": (0.039, 0.069, 0.060)}
"""Bounds of the mean |DS error|: (a) per sample, (b) Alg. 3 min_distance, (b) max_danger."""


def test_parameters_are_validated():
    with pytest.raises(ParameterError, match="horizon"):
        SIParams(horizon=0.0)
    with pytest.raises(ParameterError, match="reliability"):
        SIParams(reliability=1.5)
    with pytest.raises(ParameterError, match="n_samples"):
        SIParams(n_samples=0)
    with pytest.raises(UnknownNameError, match="max_danger"):
        SIParams(sample_selection="max_ds")
