"""GVM-PFL: Annex A's permissible speed and the robot's effective mass against their literal
twins, the metric against the verdict, the scan, its monotonicity and the zero push-in."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hri_safety_gym.errors import ParameterError
from hri_safety_gym.safety import (
    BODY_REGIONS,
    GVMFilter,
    PFLParams,
    PowerForceMetric,
    SafetyState,
    permissible_speed,
    transient_contact,
)
from hri_safety_gym.safety.geometry import build_pairs
from hri_safety_gym.safety.iso15066 import region_indices
from tests.reference import literal_avm as la
from tests.reference import literal_gvm as lg
from tests.reference.states import closest_pair_fields, random_state, unit_vector

DT = 0.02
MARGIN = PFLParams().contact_margin


def inverse_inertia(rng: np.random.Generator, k: int) -> np.ndarray:
    """A random (k, k) inverse joint-space inertia (1/(kg m^2)): the inverse of a symmetric
    positive definite inertia with entries of an arm's size (0.05-1 kg m^2)."""
    a = rng.normal(scale=0.3, size=(k, k))
    inertia = a @ a.T + np.diag(rng.uniform(0.05, 1.0, k))
    inverse = np.linalg.inv(inertia)
    return 0.5 * (inverse + inverse.T)


def near_state(rng: np.random.Generator, *, inertia: bool = True, clearance: float | None = None,
               human_speed: float = 1.0, moving: bool = False) -> SafetyState:
    """A state of 1-3 robot points and 1-3 capsules within 0.15 m, with a closest pair of
    clearance ``clearance`` (m; random within [-0.03, 0.05] when None), human end points up to
    ``human_speed`` m/s, with ``inertia`` a random ``robot_inverse_inertia`` and with
    ``moving`` random measured ``robot_joint_velocities`` (rad/s)."""
    state = random_state(rng, int(rng.integers(1, 4)), int(rng.integers(1, 4)), spread=0.15,
                         closest_pair=False, human_speed=human_speed)
    distance = rng.uniform(-0.03, 0.05) if clearance is None else clearance
    fields = closest_pair_fields(rng, rng.uniform(-0.05, 0.05, 3), distance, state.n_joints)
    if inertia:
        fields["robot_inverse_inertia"] = inverse_inertia(rng, state.n_joints)
    if moving:
        fields["robot_joint_velocities"] = (rng.normal(size=state.n_joints)
                                            * rng.choice([0.1, 1.0, 3.0]))
    return dataclasses.replace(state, **fields)


@settings(max_examples=200, deadline=None)
@given(region=st.sampled_from(BODY_REGIONS), mass=st.floats(0.05, 200.0),
       contact=st.sampled_from(["transient", "quasi_static"]))
def test_permissible_speed_equals_the_literal_annex_a(region, mass, contact):
    literal = lg.permissible_speed(region, mass, contact)
    assert permissible_speed(region, mass, contact) == pytest.approx(literal, rel=1e-12)
    many = permissible_speed(region_indices((region, region)), np.array([mass, math.inf]),
                             contact)
    assert many[0] == pytest.approx(literal, rel=1e-12)
    assert many[1] == pytest.approx(lg.permissible_speed(region, math.inf, contact), rel=1e-12)


@settings(max_examples=200, deadline=None)
@given(region=st.sampled_from(BODY_REGIONS), mass=st.floats(0.05, 200.0),
       speed=st.floats(0.0, 5.0))
def test_the_verdict_takes_the_permissible_speed(region, mass, speed):
    verdict = transient_contact(region, mass, speed)
    assert verdict.permissible_speed_mps == permissible_speed(region, mass)
    assert verdict.exceeded == (verdict.permissible_speed_mps == 0.0
                                or speed > verdict.permissible_speed_mps)


def test_permissible_speed_figures_and_errors():
    # hand: F_t = 2 x 140 N, k = 75 N/mm, m_H = 0.6 kg, against m_R = 2 kg
    mu = 1 / (1 / 0.6 + 1 / 2.0)
    assert permissible_speed("hand_fingers", 2.0) == pytest.approx(280 / math.sqrt(mu * 75e3))
    assert permissible_speed("face", 2.0) == permissible_speed("skull_forehead", 2.0) == 0.0
    with pytest.raises(Exception, match="hand_fingers"):
        permissible_speed("hand", 2.0)
    with pytest.raises(Exception, match="quasi_static"):
        permissible_speed("chest", 2.0, "clamping")
    with pytest.raises(ParameterError, match="contact_margin"):
        PFLParams(contact_margin=-0.001)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_the_robot_mass_equals_the_literal_one(seed):
    rng = np.random.default_rng(seed)
    state = near_state(rng)
    metric = PowerForceMetric()
    pairs = build_pairs(state)
    literal = [lg.effective_mass(q["jac"], lg._unit(q["d"]), state.robot_inverse_inertia)
               for q in la.pairs(state)]
    np.testing.assert_allclose(metric.robot_mass(state, pairs), literal, rtol=1e-9)
    without = dataclasses.replace(state, robot_inverse_inertia=None)
    p = metric.params
    np.testing.assert_array_equal(metric.robot_mass(without, pairs),
                                  0.5 * p.robot_mass + p.payload)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), inertia=st.booleans(), moving=st.booleans())
def test_the_metric_takes_its_limit_from_the_verdict(seed, inertia, moving):
    """Outside contact a pair's allowed speed toward the human is the verdict's permissible
    speed for the pair's effective mass less the human's approach; so neither the command GVM
    passes nor the robot's measured motion moves a point toward the human on a pair within
    reach faster, by its whole speed, than the verdict permits."""
    rng = np.random.default_rng(seed)
    state = near_state(rng, inertia=inertia, moving=moving)
    metric = PowerForceMetric()
    pairs = build_pairs(state)
    masses, allowed = metric.robot_mass(state, pairs), metric.allowed_speed(state, pairs)
    human = np.maximum(-np.einsum("pi,pi->p", pairs.human_velocity, pairs.unit), 0.0)
    regions = [state.human_regions[h] for h in pairs.segment]
    for i in range(pairs.size):
        if pairs.clearance[i] <= MARGIN:
            assert allowed[i] == 0.0
            continue
        verdict = transient_contact(regions[i], masses[i], 0.0)
        assert allowed[i] == pytest.approx(max(verdict.permissible_speed_mps - human[i], 0.0),
                                           rel=1e-12, abs=1e-15)
    qdot = rng.normal(size=state.n_joints) * 3.0
    result = GVMFilter(metric).scale(state, qdot, DT)
    if result.scale == 0.0:
        return
    measured = (np.zeros(state.n_joints) if state.robot_joint_velocities is None
                else state.robot_joint_velocities)
    for velocity in (pairs.robot_velocities(result.qdot), pairs.robot_velocities(measured)):
        toward = np.einsum("pi,pi->p", velocity, pairs.unit)
        speed = np.linalg.norm(velocity, axis=1)
        reach = MARGIN + DT * (speed + pairs.human_speed_bound)
        for i in np.flatnonzero((pairs.clearance <= reach) & (pairs.clearance > MARGIN)
                                & (toward > 0.0)):
            assert allowed[i] > 0.0
            verdict = transient_contact(regions[i], masses[i], speed[i] + human[i])
            assert speed[i] + human[i] <= verdict.permissible_speed_mps + 1e-12


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), inertia=st.booleans(), moving=st.booleans())
def test_gvm_pfl_equals_the_literal_scan(seed, inertia, moving):
    rng = np.random.default_rng(seed)
    state = near_state(rng, inertia=inertia, moving=moving)
    qdot = rng.normal(size=state.n_joints) * rng.choice([0.3, 1.0, 3.0])
    flt = GVMFilter(PowerForceMetric())
    literal = lg.gvm(state, list(qdot), lg.hse_pfl(PFLParams(), DT), flt.threshold)
    assert flt.scale(state, qdot, DT).scale == pytest.approx(literal, abs=1e-9)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), inertia=st.booleans(), moving=st.booleans())
def test_the_margin_is_monotone_in_the_scale(seed, inertia, moving):
    rng = np.random.default_rng(seed)
    state = near_state(rng, inertia=inertia, moving=moving)
    qdot = rng.normal(size=state.n_joints) * 2.0
    scales = np.linspace(0.0, 1.0, 41)
    values = PowerForceMetric().evaluate_many(state, scales[:, None] * qdot, DT)
    assert np.all(values[1:] <= values[:-1])


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), clearance=st.floats(-0.05, MARGIN),
       speed=st.floats(1e-3, 3.0), human_speed=st.floats(0.0, 2.0), inertia=st.booleans())
def test_no_push_in_at_a_clearance_within_the_margin(seed, clearance, speed, human_speed,
                                                     inertia):
    """A command that moves the closest pair's point into the human gets 0 at any clearance
    up to the contact margin, however slowly it pushes and whatever the human does."""
    rng = np.random.default_rng(seed)
    state = near_state(rng, inertia=inertia, clearance=clearance, human_speed=human_speed)
    jac, normal = state.closest_jacobian, state.closest_normal
    into = np.linalg.pinv(jac) @ (speed * normal)
    assert normal @ jac @ into > 0.0
    assert GVMFilter(PowerForceMetric()).scale(state, into, DT).scale == 0.0


def lower_arm_state(rng: np.random.Generator, human_velocity: np.ndarray,
                    measured: np.ndarray | None = None) -> tuple[SafetyState, float]:
    """A closest pair 0.01 m from a still or moving (``human_velocity`` (3,) m/s) lower arm
    along a random normal, the robot's other point far away, optional measured joint
    velocities; and the lower arm's permissible speed at the standard's robot mass (m/s)."""
    normal = unit_vector(rng)
    jac = rng.normal(scale=0.3, size=(3, 3)) + np.eye(3)
    limit = float(permissible_speed("lower_arm", PFLParams().robot_mass / 2
                                    + PFLParams().payload))
    human_point, half = 0.01 * normal, np.array([0.0, 0.0, 0.1])
    segment = np.array([human_point - half, human_point + half])
    state = SafetyState(
        robot_points=np.full((1, 3), -1.0), robot_jacobians=jac[None],
        human_segments=segment[None], human_radii=np.zeros(1),
        human_velocities=np.repeat(human_velocity[None, None], 2, axis=1),
        human_regions=("lower_arm",), robot_joint_velocities=measured,
        **closest_pair_fields(rng, np.zeros(3), 0.01, 3, normal) | {"closest_jacobian": jac})
    return state, limit


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), excess=st.floats(0.01, 1.0))
def test_a_human_faster_than_the_limit_leaves_the_robot_no_approach(seed, excess):
    """The human's approach alone above v_max: no approach of the robot's point passes
    however slow, while it may still move away."""
    rng = np.random.default_rng(seed)
    probe, limit = lower_arm_state(rng, np.zeros(3))
    normal = probe.closest_normal
    state, _ = lower_arm_state(np.random.default_rng(seed), -(limit + excess) * normal)
    into = np.linalg.solve(state.closest_jacobian, 0.01 * normal)
    assert GVMFilter(PowerForceMetric()).scale(state, into, DT).scale == 0.0
    assert GVMFilter(PowerForceMetric()).scale(state, -into, DT).scale == 1.0


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), excess=st.floats(0.01, 1.0),
       away=st.floats(0.01, 5.0))
def test_a_robot_already_moving_in_faster_than_the_limit_is_stopped(seed, excess, away):
    """The robot's measured motion moves its point toward the human above v_max: no command
    passes, however slow (the servos still take the joints toward the command within the
    step); the same motion away from the human restricts nothing."""
    rng = np.random.default_rng(seed)
    probe, limit = lower_arm_state(rng, np.zeros(3))
    normal, jac = probe.closest_normal, probe.closest_jacobian
    into = np.linalg.solve(jac, normal)
    moving_in, _ = lower_arm_state(np.random.default_rng(seed), np.zeros(3),
                                   (limit + excess) * into)
    moving_away, _ = lower_arm_state(np.random.default_rng(seed), np.zeros(3), -away * into)
    metric = PowerForceMetric()
    for command in (0.01 * into, -0.01 * into):
        assert GVMFilter(metric).scale(moving_in, command, DT).scale == 0.0
        assert GVMFilter(metric).scale(moving_away, command, DT).scale == 1.0


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), slant=st.floats(1e-3, 1.0), speed=st.floats(1.05, 5.0))
def test_a_point_sliding_toward_the_human_is_judged_by_its_whole_speed(seed, slant, speed):
    """A command whose point moves toward the human mostly sideways passes only at a scale
    where its whole speed is within v_max: the contact that begins within the step can have
    a normal turned toward the motion."""
    rng = np.random.default_rng(seed)
    state, limit = lower_arm_state(rng, np.zeros(3))
    normal, jac = state.closest_normal, state.closest_jacobian
    side = np.cross(normal, unit_vector(rng))
    side /= np.linalg.norm(side)
    direction = (side + slant * normal) / np.linalg.norm(side + slant * normal)
    command = np.linalg.solve(jac, speed * limit * direction)
    result = GVMFilter(PowerForceMetric()).scale(state, command, DT)
    assert result.scale < 1.0
    assert np.linalg.norm(jac @ result.qdot) <= limit + 1e-9


def test_a_state_refuses_an_asymmetric_inverse_inertia():
    rng = np.random.default_rng(0)
    state = near_state(rng)
    bad = state.robot_inverse_inertia.copy()
    bad[0, -1] += 1e-3 * np.abs(bad).max()
    with pytest.raises(ParameterError, match="robot_inverse_inertia must be symmetric"):
        dataclasses.replace(state, robot_inverse_inertia=bad)
    with pytest.raises(ParameterError, match="robot_inverse_inertia must have shape"):
        dataclasses.replace(state, robot_inverse_inertia=np.eye(state.n_joints + 1))
    nonfinite = state.robot_inverse_inertia.copy()
    nonfinite[0, 0] = np.nan
    measured = SafetyState.measured(**{**{f.name: getattr(state, f.name)
                                          for f in dataclasses.fields(state)},
                                       "robot_inverse_inertia": nonfinite})
    assert not measured.valid and "robot_inverse_inertia" in measured.reason
