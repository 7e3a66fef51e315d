"""The proximity measures (SSM margin, near-miss energy, clearance quantiles, near misses)
against hand-computed cases and their literal twins (tests/reference/literal_proximity.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hri_safety_gym.metrics.episode import local_minima, proximity_metrics
from hri_safety_gym.safety.iso15066 import BODY_REGIONS, SSMParams, protective_separation
from hri_safety_gym.safety.proximity import (
    NEAR_MISS_DISTANCE,
    NEAR_MISS_PROMINENCE,
    SSM_MEASURE,
    clearance_quantile,
    near_miss_closing_speed,
    near_miss_energy_ratio,
    ssm_margin,
)
from tests.reference import literal_proximity as literal


def test_protective_separation_by_hand():
    # S_h = 0.5 * 0.3 = 0.15, S_r = 0.25 * 0.1 = 0.025, S_s = 0.25 * 0.2 / 2 = 0.025,
    # C + Z_d + Z_r = 0 + 0.02 + 0.01
    assert protective_separation(0.5, 0.25, SSM_MEASURE) == pytest.approx(0.23, abs=1e-12)
    separation, margin = ssm_margin(0.2, 0.25, 0.5)
    assert separation == pytest.approx(0.23, abs=1e-12)
    assert margin == pytest.approx(-0.03, abs=1e-12)
    # moving apart: only the uncertainties are left
    assert ssm_margin(0.2, -0.3, -0.2) == pytest.approx((0.03, 0.17), abs=1e-12)


def test_protective_separation_twin():
    rng = np.random.default_rng(3)
    for _ in range(200):
        v_h, v_r = rng.uniform(-1.0, 2.0, 2)
        t_r, t_s, c, z_d, z_r = rng.uniform(0.0, 0.5, 5)
        params = SSMParams(t_r, t_s, c, z_d, z_r, human_speed="measured")
        clearance = float(rng.uniform(-0.05, 0.5))
        separation, margin = ssm_margin(clearance, float(v_r), float(v_h), params)
        expected = literal.protective_separation(v_h, v_r, t_r, t_s, c, z_d, z_r)
        assert separation == pytest.approx(expected, rel=1e-12, abs=1e-15)
        assert margin == pytest.approx(clearance - expected, rel=1e-12, abs=1e-12)


def test_near_miss_energy_by_hand():
    # chest: F 140 N (transient 280 N), k 25 N/mm, m_H 40 kg; m_R 2 kg: mu = 1 / (1/40 + 1/2)
    mu = 1.0 / (1.0 / 40.0 + 1.0 / 2.0)
    energy, limit = mu * 0.5 ** 2 / 2.0, 280.0 ** 2 / (2.0 * 25_000.0)
    assert limit == pytest.approx(1.568)
    assert near_miss_energy_ratio("chest", 2.0, 0.5) == pytest.approx(energy / limit, rel=1e-12)
    assert energy / limit == pytest.approx(0.151846, rel=1e-5)
    assert near_miss_energy_ratio("skull_forehead", 2.0, 0.1) == math.inf
    assert near_miss_energy_ratio("face", 2.0, 0.0) == 0.0
    assert near_miss_energy_ratio("hand_fingers", math.inf, 0.0) == 0.0


def test_near_miss_energy_twin():
    rng = np.random.default_rng(5)
    for _ in range(300):
        region = BODY_REGIONS[int(rng.integers(len(BODY_REGIONS)))]
        mass, speed = float(rng.uniform(0.2, 20.0)), float(rng.uniform(0.0, 2.0))
        expected = literal.energy_ratio(region, mass, speed)
        got = near_miss_energy_ratio(region, mass, speed)
        assert got == pytest.approx(expected, rel=1e-12) if math.isfinite(expected) \
            else got == expected


def test_closing_speed_by_hand_and_twin():
    assert near_miss_closing_speed(0.2, -0.3) == pytest.approx(0.2)   # the human withdrew
    assert near_miss_closing_speed(-0.1, 0.3) == pytest.approx(0.2)   # he came faster
    assert near_miss_closing_speed(-0.1, -0.1) == 0.0
    rng = np.random.default_rng(7)
    for v_r, v_h in rng.uniform(-1.0, 1.0, (100, 2)):
        assert near_miss_closing_speed(v_r, v_h) == literal.closing_speed(v_r, v_h)


def test_local_minima_by_hand_and_twin():
    d = [0.3, 0.08, 0.05, 0.05, 0.09, 0.04, 0.2, 0.12, 0.07]
    assert local_minima(d, 0.1).tolist() == [2, 5, 8]      # a flat bottom once; the last step
    assert local_minima([0.05, 0.06], 0.1).tolist() == [0]    # the first step
    assert local_minima([0.05, 0.05], 0.1).tolist() == [0]    # flat throughout: once
    assert local_minima([], 0.1).tolist() == []
    assert local_minima([0.3, math.inf, 0.05, math.inf], 0.1).tolist() == [2]  # out of range
    # jitter at the bottom of one approach is one near miss; a rise of 0.01 m separates two
    jitter = [0.2, 0.06, 0.051, 0.052, 0.0505, 0.053, 0.05, 0.07, 0.2]
    assert local_minima(jitter, 0.1).tolist() == [6]
    assert local_minima([0.2, 0.05, 0.06, 0.055, 0.2], 0.1).tolist() == [1]
    assert local_minima([0.2, 0.05, 0.07, 0.055, 0.2], 0.1).tolist() == [1, 3]
    assert local_minima(jitter, 0.1, prominence=0.0).tolist() == [2, 4, 6]
    rng = np.random.default_rng(11)
    for _ in range(200):
        series = np.round(rng.uniform(-0.02, 0.2, 40), 2).tolist()   # ties included
        for prominence in (0.0, 0.01, 0.05):
            assert (local_minima(series, 0.1, prominence).tolist()
                    == literal.local_minima(series, 0.1, prominence))
    for _ in range(50):                                   # a jittering walk, as in a contact
        series = np.cumsum(rng.normal(0.0, 0.004, 300)).tolist()
        assert (local_minima(series, 0.0, NEAR_MISS_PROMINENCE).tolist()
                == literal.local_minima(series, 0.0, NEAR_MISS_PROMINENCE))


def test_clearance_quantile_by_hand_and_twin():
    values = np.arange(100) / 100.0
    assert clearance_quantile(values, 0.01) == 0.0
    assert clearance_quantile(values, 0.05) == 0.04
    assert clearance_quantile(np.arange(300.0), 0.05) == 14.0   # 15 of 300 at or below
    assert clearance_quantile([0.3, math.inf, math.inf], 0.5) == math.inf
    assert clearance_quantile([], 0.01) == math.inf
    rng = np.random.default_rng(13)
    for n in (1, 7, 99, 100, 101, 333):
        series = rng.uniform(0.0, 0.5, n).tolist()
        for q in (0.01, 0.05):
            assert clearance_quantile(series, q) == literal.quantile(series, q)
            assert clearance_quantile(series, q) == np.quantile(series, q,
                                                                method="inverted_cdf")


def test_episode_proximity_metrics_by_hand():
    dt = 0.02
    d = [0.3, 0.08, 0.05, 0.06, 0.2, 0.09, 0.12]
    margins = [0.1, -0.01, -0.04, -0.02, 0.05, 0.01, math.inf]
    ratios = [0.0, 0.1, 0.3, 0.2, 0.0, 0.05, 0.0]
    records = [{"min_distance": a, "ssm_margin": b, "near_miss_energy_ratio": c}
               for a, b, c in zip(d, margins, ratios, strict=True)]
    got = proximity_metrics(records, dt)
    assert got["ssm_violation_time_s"] == pytest.approx(3 * dt)
    assert got["ssm_max_shortfall_m"] == pytest.approx(0.04)
    assert got["near_miss_count"] == 2                   # 0.05 at step 2, 0.09 at step 5
    assert got["near_miss_max_energy_ratio"] == pytest.approx(0.3)
    assert got["clearance_p1_m"] == 0.05 and got["clearance_p5_m"] == 0.05
    # never short of S_p, no near miss; records of an older trace without the new keys
    far = proximity_metrics([{"min_distance": 0.4}, {"min_distance": math.inf}], dt)
    assert far["ssm_violation_time_s"] == 0.0 and far["ssm_max_shortfall_m"] == 0.0
    assert far["near_miss_count"] == 0 and far["near_miss_max_energy_ratio"] == 0.0
    assert NEAR_MISS_DISTANCE == 0.10
