"""Compiled per-step arithmetic of the env (numba, through ``hri_safety_gym.jit.jit``).

A control step of :class:`~hri_safety_gym.envs.base.HRIEnv` does a few dozen small array
operations around physics: checking the action, its penalty, picking the closest pair out of
MuJoCo's contacts and filling the observation. Each is a 1-5 us numpy call on (16,) to (23, 2, 3)
arrays, so the step spent most of its Python time in call overhead. These loops compute the same
expressions in the same order (bit for bit against the numpy forms in
``tests/envs/test_env_kernels.py``). Positions in m, velocities in m/s and rad/s.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from hri_safety_gym.jit import jit


class ClosestContact(NamedTuple):
    """What :func:`closest_contact` returns, by name (the kernel returns a plain tuple in this
    order; ``ClosestContact(*closest_contact(...))`` names it).

    Attributes:
        distance: signed distance of the deepest contact (m).
        robot_point, human_point: (3,) its witness points on the robot and the human (m).
        normal: (3,) unit normal from robot to human.
        robot_geom, human_geom: the contact's geoms.
    """

    distance: float
    robot_point: np.ndarray
    human_point: np.ndarray
    normal: np.ndarray
    robot_geom: int
    human_geom: int


@jit
def within_limits(qdot: np.ndarray, limits: np.ndarray) -> bool:
    """True when ``|qdot[i]| <= limits[i]`` for every i (False for NaN)."""
    for i in range(qdot.size):  # noqa: SIM110 (a loop numba compiles)
        if not abs(qdot[i]) <= limits[i]:
            return False
    return True


@jit
def speed_excess(qdot: np.ndarray, limits: np.ndarray) -> float:
    """``max(0, max_i |qdot[i]| / limits[i])``: how many times its limit the fastest joint
    asks for; NaN when some ``qdot[i]`` is not finite."""
    over = 0.0
    for i in range(qdot.size):
        if not math.isfinite(qdot[i]):
            return math.nan
        over = max(over, abs(qdot[i]) / limits[i])
    return over


@jit
def squared_fraction_sum(qdot: np.ndarray, limits: np.ndarray) -> float:
    """``np.sum(np.square(qdot / limits))`` in numpy's order: its pairwise sum of 8 running
    partial sums, combined as a tree, then the rest one by one (for up to 128 entries)."""
    n = qdot.size
    if n < 8:
        total = 0.0
        for i in range(n):
            x = qdot[i] / limits[i]
            total += x * x
        return total
    r = np.empty(8)
    for j in range(8):
        x = qdot[j] / limits[j]
        r[j] = x * x
    i = 8
    while i < n - n % 8:
        for j in range(8):
            x = qdot[i + j] / limits[i + j]
            r[j] += x * x
        i += 8
    total = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < n:
        x = qdot[i] / limits[i]
        total += x * x
        i += 1
    return total


@jit
def closest_contact(dist: np.ndarray, pos: np.ndarray, frame: np.ndarray, geom: np.ndarray,
                    is_robot_geom: np.ndarray) -> tuple[float, np.ndarray, np.ndarray,
                                                        np.ndarray, int, int]:
    """The deepest of MuJoCo's contacts (the first smallest ``dist``, m) as the fields of
    :class:`ClosestContact` in their order (distance, robot point (3,), human point (3,), unit
    normal robot -> human (3,), robot geom, human geom): the witness points are the contact
    position -+ half the distance along the normal."""
    k = 0
    for i in range(1, dist.size):
        if dist[i] < dist[k]:
            k = i
    distance = dist[k]
    g1, g2 = geom[k, 0], geom[k, 1]
    sign = 1.0 if is_robot_geom[g1] else -1.0
    half = 0.5 * distance
    robot_point, human_point, normal = np.empty(3), np.empty(3), np.empty(3)
    for j in range(3):
        n = frame[k, j]
        h = half * n
        if sign > 0:
            robot_point[j], human_point[j], normal[j] = pos[k, j] - h, pos[k, j] + h, n
        else:
            robot_point[j], human_point[j], normal[j] = pos[k, j] + h, pos[k, j] - h, -n
    if sign > 0:
        return distance, robot_point, human_point, normal, g1, g2
    return distance, robot_point, human_point, normal, g2, g1


@jit
def end_effector_motion(site_xpos: np.ndarray, ee_sites: np.ndarray, ee_index: int,
                        previous: np.ndarray, dt: float, ee: np.ndarray) -> float:
    """Write the end-effector positions ``site_xpos[ee_sites]`` (m) into ``ee`` (2, 3) and
    return the speed (m/s) of end-effector ``ee_index`` since ``previous`` (3,) (m), ``dt`` s
    ago: ``sqrt(moved @ moved) / dt``, summed in numpy's order. ``previous`` becomes its
    position now."""
    for e in range(ee_sites.size):
        for j in range(3):
            ee[e, j] = site_xpos[ee_sites[e], j]
    speed = distance(ee[ee_index], previous) / dt
    previous[:] = ee[ee_index]
    return speed


@jit
def distance(a: np.ndarray, b: np.ndarray) -> float:
    """``math.sqrt(d @ d)`` with ``d = a - b`` of two 3-vectors (m), the squares added left to
    right (numpy's ``@`` may fuse a multiply and an add and so differ in the last bit)."""
    squared = 0.0
    for j in range(3):
        d = a[j] - b[j]
        squared += d * d
    return math.sqrt(squared)


@jit
def fill_observation(obs: np.ndarray, qpos: np.ndarray, qpos_index: np.ndarray,
                     qvel: np.ndarray, dof_index: np.ndarray, ee: np.ndarray,
                     target: np.ndarray, ee_index: int, human: np.ndarray,
                     human_velocities: np.ndarray, min_distance: float,
                     progress: float) -> None:
    """Write the observation into ``obs`` in the env's layout (``HRIEnv.obs_layout``): joint
    positions ``qpos[qpos_index]`` and velocities ``qvel[dof_index]`` (k,), end-effector positions
    (2, 3), target minus the task's end-effector (3,), the human segments' centres and centre
    velocities (23, 3), the minimum distance capped at 10 m, the task progress."""
    i = 0
    for j in qpos_index:
        obs[i] = qpos[j]
        i += 1
    for j in dof_index:
        obs[i] = qvel[j]
        i += 1
    for e in range(ee.shape[0]):
        for j in range(3):
            obs[i] = ee[e, j]
            i += 1
    for j in range(3):
        obs[i] = target[j] - ee[ee_index, j]
        i += 1
    i = _write_centres(obs, i, human)
    i = _write_centres(obs, i, human_velocities)
    obs[i] = min(min_distance, 10.0)
    obs[i + 1] = progress



@jit
def _write_centres(obs: np.ndarray, i: int, ends: np.ndarray) -> int:
    """Write the centres ``0.5 (ends[s, 0] + ends[s, 1])`` (n, 3) of ``ends`` (n, 2, 3) into
    ``obs`` from index ``i``; return the index after them."""
    for s in range(ends.shape[0]):
        for j in range(3):
            obs[i] = 0.5 * (ends[s, 0, j] + ends[s, 1, j])
            i += 1
    return i


@jit
def segment_speed_toward(ends: np.ndarray, velocities: np.ndarray, segment: int,
                         point: np.ndarray, normal: np.ndarray) -> float:
    """Speed (m/s) toward the robot of a human capsule's surface near ``point`` (3,): the
    segment's axis point nearest to ``point`` (clamped to the axis), moving with the
    segment's end points (``ends`` and ``velocities`` (n, 2, 3), m and m/s, row
    ``segment``), along ``normal`` (robot -> human) reversed."""
    ab0 = ends[segment, 1, 0] - ends[segment, 0, 0]
    ab1 = ends[segment, 1, 1] - ends[segment, 0, 1]
    ab2 = ends[segment, 1, 2] - ends[segment, 0, 2]
    length2 = ab0 * ab0 + ab1 * ab1 + ab2 * ab2
    t = 0.0
    if length2 > 0.0:
        along = ((point[0] - ends[segment, 0, 0]) * ab0 + (point[1] - ends[segment, 0, 1]) * ab1
                 + (point[2] - ends[segment, 0, 2]) * ab2)
        t = min(max(along / length2, 0.0), 1.0)
    speed = 0.0
    for j in range(3):
        v0 = velocities[segment, 0, j]
        speed += (v0 + t * (velocities[segment, 1, j] - v0)) * normal[j]
    return -speed
