"""The compiled hinge Jacobians against the literal cross-product form (bit for bit)."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from hri_safety_gym.envs.jacobians import hinge_jacobians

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
