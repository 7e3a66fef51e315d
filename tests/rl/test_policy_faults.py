"""RLPolicy.predict on a non-finite observation returns a zero command and says why."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

pytest.importorskip("stable_baselines3")

from hri_safety_gym.rl import load_policy

N_OBS = 181


@pytest.fixture(scope="module")
def policy():
    return load_policy()


def _visible(policy) -> np.ndarray:
    return np.setdiff1d(np.arange(N_OBS), policy.hidden)


def _obs(seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).normal(0.0, 0.3, N_OBS)


def test_a_non_finite_observation_gives_a_zero_command_a_reason_and_one_warning():
    policy = load_policy()   # a fresh one: the warning is once per policy
    obs = _obs()
    obs[3] = np.nan
    with pytest.warns(RuntimeWarning, match="non-finite entries .indices 3.*zero command"):
        action, state = policy.predict(obs)
    assert state is None
    np.testing.assert_array_equal(action, 0.0)
    assert action.shape == policy.high.shape and action.dtype == np.float32
    assert "indices 3" in policy.last_fault
    obs[3], obs[7] = 0.0, -np.inf
    with warnings.catch_warnings():
        warnings.simplefilter("error")   # no second warning
        action, _ = policy.predict(obs)
    np.testing.assert_array_equal(action, 0.0)
    assert "indices 7" in policy.last_fault
    obs[7] = 0.0
    action, _ = policy.predict(obs)
    assert policy.last_fault is None and np.any(action != 0.0)


def test_a_finite_observation_acts_as_before(policy):
    obs = _obs(1)
    action, _ = policy.predict(obs)
    normalised, _ = policy.model.predict(np.where(np.isin(np.arange(N_OBS), policy.hidden),
                                                  0.0, obs), deterministic=True)
    from hri_safety_gym.rl.envs import to_joint_velocities
    expected = to_joint_velocities(normalised, policy.high, policy.speed_fraction,
                                   policy.joints)
    np.testing.assert_allclose(action, expected, rtol=1e-6)
    assert policy.last_fault is None


def test_non_finite_hidden_entries_are_not_a_fault(policy):
    assert policy.hidden.size, "the shipped policy hides the human's entries"
    obs = _obs(2)
    clean, _ = policy.predict(obs)
    obs[policy.hidden[:5]] = np.nan
    action, _ = policy.predict(obs)
    assert policy.last_fault is None
    np.testing.assert_array_equal(action, clean)


@given(seed=st.integers(0, 2**16), n_bad=st.integers(1, 5),
       value=st.sampled_from([np.nan, np.inf, -np.inf]))
def test_any_non_finite_visible_entry_stops(policy, seed, n_bad, value):
    rng = np.random.default_rng(seed)
    obs = _obs(seed)
    bad = rng.choice(_visible(policy), n_bad, replace=False)
    obs[bad] = value
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        action, _ = policy.predict(obs)
    np.testing.assert_array_equal(action, 0.0)
    assert f"indices {min(bad)}" in policy.last_fault


def test_a_batch_stops_the_faulty_rows_only(policy):
    batch = np.stack([_obs(3), _obs(4), _obs(5)])
    singles = [policy.predict(row)[0] for row in batch]
    batch[1, _visible(policy)[0]] = np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        actions, _ = policy.predict(batch, episode_start=np.array([True, True, False]))
    assert actions.shape == (3, len(policy.high))
    np.testing.assert_array_equal(actions[1], 0.0)
    np.testing.assert_allclose(actions[0], singles[0], rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(actions[2], singles[2], rtol=1e-5, atol=1e-7)
    assert "rows [1]" in policy.last_fault
    batch[:, 0] = np.inf
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        actions, _ = policy.predict(batch)
    np.testing.assert_array_equal(actions, 0.0)
