"""The human's compiled per-step arithmetic against the literal numpy forms: bit for bit, but the
quaternion to 1 ulp (the kernel adds the squares in the order numpy's einsum uses on x86-64 with
AVX2; einsum's order depends on the SIMD width numpy was built for)."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from hri_safety_gym.envs.human.body import mocap_poses
from hri_safety_gym.envs.human.kernels import (
    hermite_points,
    hermite_velocities,
    interpolated_poses,
    table_sample,
)

coords = st.floats(-3.0, 3.0, allow_nan=False, width=64)


def literal_hermite(e0, v0, e1, v1, s, dt):
    """C1 cubic Hermite interpolation and its derivative, as written (numpy)."""
    s2, s3 = s * s, s * s * s
    points = ((2 * s3 - 3 * s2 + 1) * e0 + (s3 - 2 * s2 + s) * dt * v0
              + (3 * s2 - 2 * s3) * e1 + (s3 - s2) * dt * v1)
    velocities = ((6 * s2 - 6 * s) / dt * e0 + (3 * s2 - 4 * s + 1) * v0
                  + (6 * s - 6 * s2) / dt * e1 + (3 * s2 - 2 * s) * v1)
    return points, velocities


def literal_mocap_poses(endpoints):
    """Midpoints and the half-way quaternion (|a| + a_z, -a_y, a_x, 0) / norm, as written."""
    start, end = endpoints[..., 0, :], endpoints[..., 1, :]
    axis = end - start
    quat = np.zeros((*axis.shape[:-1], 4))
    quat[..., 0] = np.sqrt(np.einsum("...i,...i->...", axis, axis)) + axis[..., 2]
    quat[..., 1] = -axis[..., 1]
    quat[..., 2] = axis[..., 0]
    norm = np.sqrt(np.einsum("...i,...i->...", quat, quat))[..., None]
    flipped = norm < 1e-9 * (1.0 + np.abs(axis[..., 2:3]))
    quat = np.where(flipped, [0.0, 1.0, 0.0, 0.0], quat / np.where(flipped, 1.0, norm))
    return 0.5 * (start + end), quat


@given(arrays(float, (4, 23, 2, 3), elements=coords), st.floats(0.0, 1.0),
       st.floats(1e-3, 0.1))
def test_hermite_kernels_equal_the_literal_form(samples, s, dt):
    e, v = samples[:2], samples[2:]      # two samples (one interval) of end points, velocities
    points, velocities = literal_hermite(e[0], v[0], e[1], v[1], s, dt)
    np.testing.assert_array_equal(hermite_points(e, v, 0, s, dt), points)
    np.testing.assert_array_equal(hermite_velocities(e, v, 0, s, dt), velocities)


def literal_locate(t, dt, n, periodic):
    """Sample interval k and fraction s of time t in a table of n intervals, as written."""
    x = float(t) / dt
    if periodic:
        x %= n
    x = min(max(x, 0.0), float(n))
    k = min(int(x), n - 1)
    return k, x - k


@given(arrays(float, (8, 23, 2, 3), elements=coords), st.floats(-1.0, 2.0), st.booleans(),
       st.floats(1e-3, 0.1))
def test_table_sample_locates_and_interpolates_as_written(samples, t, periodic, dt):
    """Wrapped (periodic) or clamped time, then the Hermite kernels: bit for bit."""
    e, v = samples[:4], samples[4:]      # a table of 3 intervals
    k, s = literal_locate(t, dt, 3, periodic)
    np.testing.assert_array_equal(table_sample(e, v, t, dt, periodic, False),
                                  hermite_points(e, v, k, s, dt))
    np.testing.assert_array_equal(table_sample(e, v, t, dt, periodic, True),
                                  hermite_velocities(e, v, k, s, dt))


@given(arrays(float, (23, 2, 3), elements=coords))
def test_mocap_poses_equal_the_literal_form(endpoints):
    pos, quat = mocap_poses(endpoints)
    want_pos, want_quat = literal_mocap_poses(endpoints)
    np.testing.assert_array_equal(pos, want_pos)
    np.testing.assert_allclose(quat, want_quat, rtol=0, atol=2e-16)  # einsum sums in its order


def test_mocap_poses_of_degenerate_and_batched_axes():
    """An axis along -z is a half turn about x; a zero-length axis too; batches keep shape."""
    down = np.array([[[0.0, 0.0, 1.0], [0.0, 0.0, 0.2]], [[1.0, 1.0, 1.0], [1.0, 1.0, 1.0]]])
    _, quat = mocap_poses(down)
    np.testing.assert_array_equal(quat, [[0.0, 1.0, 0.0, 0.0]] * 2)
    batch = np.random.default_rng(0).normal(size=(5, 23, 2, 3))
    pos, quat = mocap_poses(batch)
    assert pos.shape == (5, 23, 3) and quat.shape == (5, 23, 4)
    np.testing.assert_allclose(np.linalg.norm(quat, axis=-1), 1.0, atol=1e-12)


def literal_interpolated_poses(pos0, quat0, pos1, quat1, fractions):
    """Linear positions and normalised linear quaternions on the shorter arc, as written."""
    quat1 = quat1 * np.sign(np.sum(quat0 * quat1, axis=1, keepdims=True) + 1e-12)
    a = fractions[:, None, None]
    pos = pos0 + a * (pos1 - pos0)
    quat = quat0 + a * (quat1 - quat0)
    quat /= np.sqrt(np.einsum("...i,...i->...", quat, quat))[..., None]
    return pos, quat


@given(arrays(float, (2, 23, 3), elements=coords), arrays(float, (2, 23, 4),
       elements=st.floats(-1.0, 1.0, width=64)).filter(lambda q: np.all(np.abs(q).sum(-1) > 0.1)))
def test_interpolated_poses_equal_the_literal_form(positions, quaternions):
    """The env's 10 substeps of a control step between two poses (quaternions of any sign, the
    shorter arc taken): positions bit for bit, quaternions to 1 ulp (einsum's order, as
    :func:`test_mocap_poses_equal_the_literal_form`)."""
    quats = quaternions / np.linalg.norm(quaternions, axis=-1, keepdims=True)
    fractions = np.arange(1, 11) / 10
    pos, quat = interpolated_poses(positions[0], quats[0], positions[1], quats[1], fractions)
    want_pos, want_quat = literal_interpolated_poses(positions[0], quats[0], positions[1],
                                                     quats[1], fractions)
    np.testing.assert_array_equal(pos, want_pos)
    np.testing.assert_allclose(quat, want_quat, rtol=0, atol=2e-16)
