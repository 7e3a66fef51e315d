"""GVM-SI's release rule: a pair within the contact margin now is case (i) (eq. 4.1, Alg. 3's
present sample), so GVM holds the robot still until every pair is farther than the margin.

The states are a contact that has just separated: a robot point ``clearance`` m in front of a
human capsule whose hand recedes along the normal (and slides along it), and a command that moves
the point slowly toward the human, as in the falsified motions (docs/safety.md).
"""

from __future__ import annotations

import numpy as np
import pytest

from hri_safety_gym import jit
from hri_safety_gym.errors import ParameterError
from hri_safety_gym.safety import (
    GVMFilter,
    SafetyIndex,
    SafetyState,
    SIParams,
    safety_index,
)
from hri_safety_gym.safety.safety_index import CONTACT_MARGIN
from tests.reference import literal_gvm as lg
from tests.reference import literal_si as ls
from tests.reference.states import unit_vector

P = SIParams()
ZETA = SafetyIndex.default_threshold


def separated_state(rng: np.random.Generator, clearance: float, recede: float, slide: float,
                    approach: float) -> tuple[SafetyState, np.ndarray]:
    """A robot sphere ``clearance`` (m) in front of capsule 0, whose end points recede along the
    normal at ``recede`` m/s and slide along the axis at ``slide`` m/s, 2 more robot points and
    a capsule far away, and the command (rad/s) that moves the sphere's centre toward the
    capsule at ``approach`` m/s."""
    r_h, r_r = rng.uniform(0.03, 0.06), rng.uniform(0.02, 0.05)
    normal = unit_vector(rng)
    axis = unit_vector(rng)
    axis -= (axis @ normal) * normal
    axis /= np.linalg.norm(axis)
    p = rng.uniform(-0.3, 0.3, 3)
    centre = p + (r_r + clearance + r_h) * normal
    half = rng.uniform(0.04, 0.1)
    points = np.array([p, p + 1.0, p - 1.0])
    jac = np.stack([np.eye(3) + rng.normal(scale=0.2, size=(3, 3)) for _ in points])
    segments = np.array([[centre - half * axis, centre + half * axis],
                         [centre + 2.0, centre + 2.2]])
    velocities = np.zeros((2, 2, 3))
    velocities[0] = recede * normal + slide * axis
    witness = p + r_r * normal
    state = SafetyState(
        robot_points=points, robot_jacobians=jac, human_segments=segments,
        human_radii=np.array([r_h, 0.05]), human_velocities=velocities,
        robot_radii=np.array([r_r, 0.03, 0.03]), closest_robot_point=witness,
        closest_human_point=witness + clearance * normal, closest_jacobian=jac[0],
        closest_distance=clearance, closest_normal=normal)
    return state, np.linalg.solve(jac[0], approach * normal)


def draws(seed: int, n: int, low: float, high: float):
    """n separated states with clearances uniform in [low, high] m, hands receding at
    0.1-0.4 m/s (sliding up to 0.5 m/s) and approaches of 0.02-0.3 m/s."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        clearance = float(rng.uniform(low, high))
        yield clearance, *separated_state(rng, clearance, rng.uniform(0.1, 0.4),
                                          rng.uniform(-0.5, 0.5), rng.uniform(0.02, 0.3))


def test_within_the_margin_the_pair_is_case_i_as_the_literal_twin():
    rng = np.random.default_rng(0)
    n = 2000
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    clearance = rng.uniform(-0.001, 3 * CONTACT_MARGIN, n)
    radius = rng.uniform(0.0, 0.1, n)
    x_r = rng.uniform(-0.3, 0.3, (n, 3))
    x_h = x_r + (radius + clearance)[:, None] * d
    v_h = d * rng.uniform(0.0, 0.5, (n, 1)) + rng.normal(scale=0.2, size=(n, 3))
    v_r = d * rng.uniform(0.0, 0.3, (n, 1))
    for params in (P, SIParams(sample_selection="max_danger"), SIParams(contact_margin=0.0)):
        fast = safety_index(x_h, v_h, x_r, v_r, params, radius)
        literal = np.array([ls.si(*(list(a[i]) for a in (x_h, v_h, x_r, v_r)), params,
                                  radius[i]) for i in range(n)])
        np.testing.assert_allclose(fast, literal, atol=1e-6)
        assert np.all(fast[clearance <= params.contact_margin] == -params.ds_max)
    # the margin changes the pairs within it only, and most of those passed zeta without it
    now = safety_index(x_h, v_h, x_r, v_r, P, radius)
    without = safety_index(x_h, v_h, x_r, v_r, SIParams(contact_margin=0.0), radius)
    beyond = clearance > P.contact_margin
    np.testing.assert_array_equal(now[beyond], without[beyond])
    separated = ~beyond & (clearance > 0.0)
    assert np.mean(without[separated] >= ZETA) > 0.3


def test_gvm_holds_within_the_margin_and_releases_beyond_it(monkeypatch):
    """Within the margin the scaler is 0 (compiled pass, numpy scan and Alg. 4 written literally
    agree); the same states with a margin of 0 were released, the rule's whole point; beyond
    the margin GVM-SI releases again."""
    flt = GVMFilter(SafetyIndex())
    released_without, held, released = 0, 0, 0
    for clearance, state, qdot in draws(1, 300, 1e-5, 2 * CONTACT_MARGIN):
        compiled = flt.scale(state, qdot, 0.02).scale
        with monkeypatch.context() as m:
            m.setattr(jit, "ENABLED", False)
            assert flt.scale(state, qdot, 0.02).scale == compiled
        assert compiled == pytest.approx(lg.gvm(state, list(qdot), lg.hse_si(P), ZETA),
                                         abs=1e-9)
        if clearance <= CONTACT_MARGIN:
            assert compiled == 0.0
            held += 1
            without = GVMFilter(SafetyIndex(SIParams(contact_margin=0.0)))
            released_without += without.scale(state, qdot, 0.02).scale > 0.0
        else:
            released += compiled > 0.0
    assert held > 100 and released > 50
    assert released_without > held // 2


def test_the_pruning_bound_never_skips_a_pair_within_the_margin(monkeypatch):
    """With A_h = 0, a still hand and a creeping command, the bound's lowest clearance over the
    horizon stays > 0: the pair must still be evaluated (and hold the robot)."""
    rng = np.random.default_rng(2)
    params = SIParams(max_human_accel=0.0)
    flt = GVMFilter(SafetyIndex(params))
    for _ in range(20):
        state, qdot = separated_state(rng, 0.5 * CONTACT_MARGIN, 0.0, 0.0, 0.001)
        assert flt.scale(state, qdot, 0.02).scale == 0.0
        with monkeypatch.context() as m:
            m.setattr(jit, "ENABLED", False)
            assert flt.scale(state, qdot, 0.02).scale == 0.0
        assert lg.gvm(state, list(qdot), lg.hse_si(params), ZETA) == 0.0
        assert GVMFilter(SafetyIndex(SIParams(max_human_accel=0.0, contact_margin=0.0))) \
            .scale(state, qdot, 0.02).scale == 1.0


def test_the_margin_is_validated():
    assert SIParams().contact_margin == CONTACT_MARGIN == 0.005
    with pytest.raises(ParameterError, match="contact_margin"):
        SIParams(contact_margin=-0.001)
    with pytest.raises(ParameterError, match="contact_margin"):
        SIParams(contact_margin=float("nan"))
