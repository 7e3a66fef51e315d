"""DS (eq. 4.1-4.10), WHA (Alg. 3), SI (Alg. 2) against literal twins, brute force and figures."""

import numpy as np
import pytest

from hri_safety_gym.errors import ParameterError
from hri_safety_gym.safety import SIParams, danger_score, safety_index, worst_human_action
from hri_safety_gym.safety.calibration import (
    CALIBRATION_SPEED,
    TARGETS_CASE_II,
    TARGETS_CASE_III,
    calibrate,
    recalibrated,
)
from hri_safety_gym.safety.safety_index import CASE_II, CASE_III
from tests.reference import literal_si as ls

P = SIParams()


def random_points(rng, n, spread=0.8, human_speed=1.5, robot_speed=0.6):
    x_h = rng.uniform(-spread / 2, spread / 2, (n, 3))
    x_r = rng.uniform(-spread / 2, spread / 2, (n, 3))
    v_h = rng.normal(size=(n, 3)) * rng.uniform(0, human_speed, (n, 1)) / np.sqrt(3)
    v_r = rng.normal(size=(n, 3)) * rng.uniform(0, robot_speed, (n, 1)) / np.sqrt(3)
    return x_h, v_h, x_r, v_r, rng.uniform(0.0, 0.1, n)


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
        assert danger_score(x_h, v_h, np.zeros(3), np.zeros(3)) == pytest.approx(expected)
    # danger grows with speed at the same distance (Fig. 4.3/4.4)
    speeds = np.linspace(0.0, 1.0, 11)[:, None] * np.array([-1.0 if approaching else 1.0, 0, 0])
    ds = danger_score(np.array([0.2, 0, 0]), speeds, np.zeros(3), np.zeros(3))
    assert np.all(np.diff(ds) > 0)


def test_calibration_re_run_matches_the_stored_constants():
    case_ii, case_iii = calibrate(P.reliability, P.mass)
    for fitted, stored in ((case_ii, CASE_II), (case_iii, CASE_III)):
        for name in ("beta", "height", "center", "width"):
            assert getattr(fitted, name) == pytest.approx(getattr(stored, name), rel=1e-12)
    assert P.case_ii == CASE_II and P.case_iii == CASE_III
    other = recalibrated(SIParams(reliability=0.5))
    x_h = np.array([0.1, 0.0, 0.0])
    v_h = np.array([CALIBRATION_SPEED, 0.0, 0.0])
    assert danger_score(x_h, v_h, np.zeros(3), np.zeros(3), other) == pytest.approx(0.5)


def test_worst_human_action_matches_gradient_descent():
    rng = np.random.default_rng(2)
    x_h, v_h, x_r, v_r, _ = random_points(rng, 1500)
    accel, t = worst_human_action(x_h, v_h, x_r, v_r, P)
    assert np.all(np.linalg.norm(accel, axis=1) <= P.max_human_accel + 1e-9)
    for i in range(len(x_h)):
        a_lit, t_lit = ls.wha(*(list(a[i]) for a in (x_h, v_h, x_r, v_r)), P)
        assert t[i] == pytest.approx(t_lit)
        np.testing.assert_allclose(accel[i], a_lit, atol=1e-6)


def test_safety_index_matches_literal_alg_2():
    rng = np.random.default_rng(3)
    x_h, v_h, x_r, v_r, radius = random_points(rng, 1500)
    fast = safety_index(x_h, v_h, x_r, v_r, P, radius)
    literal = np.array([ls.si(*(list(a[i]) for a in (x_h, v_h, x_r, v_r)), P, radius[i])
                        for i in range(len(x_h))])
    np.testing.assert_allclose(fast, literal, atol=1e-6)
    assert np.all((fast >= -P.ds_max) & (fast <= 0.0))
    # the fast SI is -DS at the state the fast WHA produces
    accel, t = worst_human_action(x_h, v_h, x_r, v_r, P)
    tt = t[:, None]
    ds = danger_score(x_h + v_h * tt + 0.5 * accel * tt ** 2, v_h + accel * tt, x_r + v_r * tt,
                      v_r, P, radius)
    np.testing.assert_allclose(fast, -ds, atol=1e-9)


def test_collision_within_the_horizon_is_case_i():
    # hand 0.3 m away closing at 1 m/s: reached before 0.4 s
    si = safety_index(np.array([0.3, 0, 0]), np.array([-1.0, 0, 0]), np.zeros(3), np.zeros(3))
    assert si == -P.ds_max
    far = safety_index(np.array([2.0, 0, 0]), np.zeros(3), np.zeros(3), np.zeros(3))
    assert -1.0 < far <= 0.0


def wha_error(n_states, seed=4):
    """|DS_brute force - DS_closed form| over random states (see benchmarks/filters.py)."""
    rng = np.random.default_rng(seed)
    x_h, v_h, x_r, v_r, radius = random_points(rng, n_states, spread=1.2)
    closed = -safety_index(x_h, v_h, x_r, v_r, P, radius)
    brute = np.array([ls.ds_brute_force(x_h[i], v_h[i], x_r[i], v_r[i], P, radius[i])
                      for i in range(n_states)])
    return brute - closed


def test_closed_form_wha_is_close_to_brute_force_maximum():
    error = wha_error(150)
    print(f"WHA |DS error| over 150 states: {np.abs(error).mean():.4f} +- "
          f"{np.abs(error).std():.4f}")
    # the brute force is the maximum up to its grid resolution; Alg. 3's choice of the sample of
    # minimum F (not of maximum DS) underestimates DS, in a few states by a lot
    assert error.min() > -0.01
    assert np.abs(error).mean() < 0.1


def test_parameters_are_validated():
    with pytest.raises(ParameterError, match="horizon"):
        SIParams(horizon=0.0)
    with pytest.raises(ParameterError, match="reliability"):
        SIParams(reliability=1.5)
    with pytest.raises(ParameterError, match="n_samples"):
        SIParams(n_samples=0)
