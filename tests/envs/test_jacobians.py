"""The compiled hinge Jacobians against the literal cross-product form (bit for bit)."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from hri_safety_gym.envs.jacobians import hinge_jacobians, hinge_point_speed

coords = st.floats(-2.0, 2.0, allow_nan=False, width=64)


def literal_hinge_jacobians(points, axes, anchors, chain):
    """Column j is axis_j x (p - anchor_j) where hinge j is on the chain, else 0 (numpy)."""
    arm = points[:, None, :] - anchors[None]
    return (np.cross(axes[None], arm) * chain[..., None]).transpose(0, 2, 1)


@given(arrays(float, (5, 3), elements=coords), arrays(float, (20, 3), elements=coords),
       arrays(float, (20, 3), elements=coords), arrays(float, (5, 16), elements=st.sampled_from(
           [0.0, 1.0])))
def test_hinge_jacobians_equal_the_cross_products(points, xaxis, xanchor, chain):
    """16 of the model's 20 joints, in another order than the model's."""
    joints = np.array([19, 0, 3, 2, 5, 4, 7, 6, 9, 8, 11, 10, 13, 12, 15, 14])
    np.testing.assert_array_equal(hinge_jacobians(points, xaxis, xanchor, joints, chain),
                                  literal_hinge_jacobians(points, xaxis[joints], xanchor[joints],
                                                          chain))


@given(arrays(float, 3, elements=coords), arrays(float, 3, elements=coords),
       arrays(float, (20, 3), elements=coords), arrays(float, (20, 3), elements=coords),
       arrays(float, 16, elements=st.sampled_from([0.0, 1.0])),
       arrays(float, 24, elements=st.floats(-5.0, 5.0, width=64)))
def test_hinge_point_speed_is_the_jacobian_times_the_velocities(point, direction, xaxis, xanchor,
                                                               chain, qvel):
    """``direction @ (J @ qvel[dofs])`` with the literal J, to rounding (numpy's matrix-vector
    product may sum in another order)."""
    joints = np.array([19, 0, 3, 2, 5, 4, 7, 6, 9, 8, 11, 10, 13, 12, 15, 14])
    dofs = np.array([3, 1, 2, 0, 4, 5, 23, 7, 8, 9, 10, 11, 12, 13, 14, 15])
    jacobian = literal_hinge_jacobians(point[None], xaxis[joints], xanchor[joints],
                                       chain[None])[0]
    want = direction @ (jacobian @ qvel[dofs])
    scale = np.abs(direction) @ (np.abs(jacobian) @ np.abs(qvel[dofs]))
    got = hinge_point_speed(point, direction, xaxis, xanchor, joints, chain, qvel, dofs)
    assert abs(got - want) <= 1e-13 * scale + 1e-300
