"""Point-segment geometry and the robot-point x human-point pairs a filter evaluates (vectorised).

Human segments are capsules: an axis from ``a`` to ``b`` with a radius. Robot points are spheres of
radius ``robot_radii`` (0 when not given). Every distance a filter compares with a threshold comes
from one definition, chosen by the filter's or metric's ``geometry`` (:data:`GEOMETRIES`):

- ``"surface"`` (the default): the surface clearance, the distance between the robot point and the
  closest point of the capsule axis minus both radii (m); the closest pair is MuJoCo's signed
  surface distance.
- ``"axis"``: the distance between the robot's representative point and the human segment's axis,
  radii not subtracted (the dissertation's "point j on the robot's joints and point h on the human
  joints", section 4.2.2); the closest pair's distance is taken to the axis of the human capsule
  it touches (``closest_distance + radius``), along MuJoCo's normal, so it stays signed.

:func:`with_geometry` turns a state into the state whose distances are the chosen ones, so every
method (and its compiled kernels) reads the same numbers.

The state's closest pair (from the collision detector) is signed: its clearance is
``closest_distance`` (negative in penetration) and its direction is ``closest_normal`` (robot ->
human), never the difference of its witness points, which swap sides in penetration. It enters the
pair arrays as a point pair with the same clearance and direction: see :func:`closest_reference`.
"""

from __future__ import annotations

import copy
from functools import cache, cached_property

import numpy as np

from hri_safety_gym import jit
from hri_safety_gym.errors import check_choice
from hri_safety_gym.safety import kernels
from hri_safety_gym.safety.state import SafetyState

PAIR_SELECTIONS = ("all", "closest")
GEOMETRIES = ("surface", "axis")
"""Values of the ``geometry`` parameter of every distance-based filter and metric."""
DEFAULT_GEOMETRY = "surface"
"""The default distance definition (docs/safety.md says why)."""
CLOSEST = "closest"
"""Label of the state's closest pair in ``binding_pair`` diagnostics (robot side)."""


_ONES3 = np.ones(3)
ZERO3 = np.zeros(3)
"""A read-only zero 3-vector (stand-in for an absent closest pair in compiled calls)."""
ZERO3.setflags(write=False)


REFERENCE_DEPTH = 0.01
"""Smallest distance (m) of the closest pair's reference point from the robot's point (see
:func:`closest_reference`): far enough that the direction to it, a difference of two points of
the scene, keeps its precision (1e-6 m lost 5e-11 of it)."""


def closest_reference(state: SafetyState) -> tuple[np.ndarray, float]:
    """The closest pair as a point pair: a human reference point (3,) in m and a radius (m).

    The reference point lies on the normal, ``closest_robot_point + r n`` with
    ``r = max(closest_distance, REFERENCE_DEPTH)``, and the radius is ``r - closest_distance``,
    so that ``|reference - robot point| - radius`` is the signed distance and the direction from
    the robot's point to the reference is the normal, in penetration too. Outside penetration
    the reference is the witness point ``closest_human_point`` and the radius 0.
    """
    reach = max(state.closest_distance, REFERENCE_DEPTH)
    return state.closest_robot_point + reach * state.closest_normal, reach - state.closest_distance


def nearest_capsule(state: SafetyState, point: np.ndarray) -> int:
    """Index of the human capsule whose surface is nearest to ``point`` (3,) m."""
    _, d2 = _grid_distances(np.asarray(point, dtype=float)[None], state.human_segments)
    return int(np.argmin(np.sqrt(d2[0]) - state.human_radii))


def with_geometry(state: SafetyState, geometry: str = DEFAULT_GEOMETRY) -> SafetyState:
    """``state`` with the distances of ``geometry`` (one of :data:`GEOMETRIES`).

    ``"surface"`` returns ``state`` itself. ``"axis"`` returns a copy whose robot and human radii
    are 0 (grid pairs: representative point to segment axis) and whose closest pair is moved to
    the axis of the capsule it touches: ``closest_distance + r_h`` (r_h the radius of the
    capsule whose surface is nearest to the closest human point) with the same normal, the
    robot's point unchanged. The direction of every pair is then still MuJoCo's normal (closest
    pair) or toward the axis (grid pairs), as in ``"surface"``.
    """
    if geometry == "surface":
        return state
    check_choice("geometry", geometry, GEOMETRIES)
    if not state.valid:
        return state
    axis = copy.copy(state)
    object.__setattr__(axis, "human_radii", np.zeros_like(state.human_radii))
    if state.robot_radii is not None:
        object.__setattr__(axis, "robot_radii", np.zeros_like(state.robot_radii))
    if state.has_closest_pair and state.n_human_segments:
        seg = nearest_capsule(state, state.closest_human_point)
        distance = state.closest_distance + float(state.human_radii[seg])
        object.__setattr__(axis, "closest_distance", distance)
        object.__setattr__(axis, "closest_human_point",
                           state.closest_robot_point + distance * state.closest_normal)
    return axis


def dot3(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Dot product over the last axis (of size 3), broadcast over the others (the product
    summed by a matrix-vector product, the fastest numpy way for small arrays)."""
    return (x * y) @ _ONES3


def _grid_distances(points: np.ndarray, segments: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Parameters t (m, n) and squared distances (m, n) in m^2 of the closest axis points
    (compiled ``kernels.grid_distances`` when numba is enabled, else numpy)."""
    if jit.ENABLED:
        return kernels.grid_distances(points, segments)
    return _grid_distances_numpy(points, segments)


def _grid_distances_numpy(points: np.ndarray, segments: np.ndarray
                          ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_grid_distances` from dot products only:
    |p - a - t ab|^2 = |p - a|^2 - t (2 (p - a).ab - t |ab|^2)."""
    n = len(segments)
    a = segments[:, 0]
    ab = segments[:, 1] - a
    len2 = dot3(ab, ab)
    both = points @ np.concatenate([a, ab]).T
    ap_ab = both[:, n:] - dot3(a, ab)
    t = np.minimum(np.maximum(ap_ab * (1.0 / np.where(len2 > 0.0, len2, 1.0)), 0.0), 1.0)
    ap2 = (dot3(points, points)[:, None] + dot3(a, a)) - 2.0 * both[:, :n]
    return t, np.maximum(ap2 - t * (2.0 * ap_ab - t * len2), 0.0)


@cache
def _layout(m: int, n: int, grid: bool, closest: bool) -> tuple[np.ndarray, np.ndarray]:
    """Flat grid index j * n + h (-1 for the closest pair) and robot row of each pair."""
    index = np.arange(m * n) if grid else np.zeros(0, dtype=int)
    rows = index // max(n, 1)
    if closest:
        index, rows = np.append(index, -1), np.append(rows, m)
    index.setflags(write=False)
    rows.setflags(write=False)
    return index, rows


_PER_PAIR_CACHE = ("_grid_parts", "displacement", "unit", "segment", "human_velocity",
                   "human_speed_bound")
"""Cached per-pair properties of :class:`Pairs`, recomputed for a subset."""


class Pairs:
    """The P robot-point x human-point pairs of one state (pair axis first in every array).

    Grid pairs are computed from dot products only (no 3-vectors), so their clearances are cheap;
    the vectors (``displacement``, ``unit``, ``human_velocity``) are computed on first use, and
    :meth:`subset` keeps only the pairs a method needs, so the vectors of pruned pairs are never
    computed.

    Attributes:
        robot_row: (P,) row of ``jacobians`` for the robot point of each pair (the closest pair
            uses row m, after the m representative points).
        distance: (P,) distance between the robot point and the human point (m).
        radius: (P,) radii subtracted to get the surface clearance (m).
        clearance: (P,) ``distance - radius`` (m).
        jacobians: (q, 3, k) linear Jacobians of the rows ``robot_row`` refers to.
        m: number of representative robot points (rows >= m are the closest pair).
    """

    def __init__(self, state: SafetyState, points: str) -> None:
        check_choice("pair selection", points, PAIR_SELECTIONS)
        self._state = state
        self.m = m = state.n_robot_points
        n = state.n_human_segments
        closest = state.has_closest_pair and n > 0
        grid = m * n if points == "all" or not closest else 0
        values = np.zeros((3, grid + closest))          # squared distance, radius, t
        if grid:
            t, d2 = _grid_distances(state.robot_points, state.human_segments)
            values[0, :grid] = d2.reshape(grid)
            values[2, :grid] = t.reshape(grid)
            robot_radii = np.zeros(m) if state.robot_radii is None else state.robot_radii
            np.add.outer(robot_radii, state.human_radii, out=values[1, :grid].reshape(m, n))
        self.jacobians = state.robot_jacobians
        self._closest_reference = ZERO3
        if closest:
            self.jacobians = np.concatenate([self.jacobians, state.closest_jacobian[None]])
            self._closest_reference, values[1, -1] = closest_reference(state)
            reach = values[1, -1] + state.closest_distance
            values[0, -1] = reach * reach
        self._index, self.robot_row = _layout(m, n, grid > 0, closest)
        self.distance, self.radius, self._t = np.sqrt(values[0]), values[1], values[2]
        self.clearance = self.distance - self.radius
        if points == "closest" and not closest and self.distance.size:
            best = np.argmin(self.clearance)[None]
            self._keep(best)
            self.robot_row = self.robot_row[best]

    def _keep(self, rows: np.ndarray) -> None:
        for name in ("_index", "distance", "radius", "_t", "clearance"):
            setattr(self, name, getattr(self, name)[rows])

    def subset(self, rows: np.ndarray) -> Pairs:
        """The pairs at positions ``rows`` (indices into the pair axis)."""
        sub = copy.copy(self)
        sub.__dict__ = {k: v for k, v in self.__dict__.items() if k not in _PER_PAIR_CACHE}
        sub._keep(rows)
        sub.robot_row = self.robot_row[rows]
        return sub

    @property
    def flat_index(self) -> np.ndarray:
        """(P,) grid position ``j * n + h`` of each pair (robot point j, segment h), -1 for the
        state's closest pair."""
        return self._index

    @property
    def axis_parameter(self) -> np.ndarray:
        """(P,) parameter t in [0, 1] of each pair's human point on its segment axis (for the
        closest pair: 0)."""
        return self._t

    @property
    def size(self) -> int:
        """Number P of pairs."""
        return self.distance.shape[0]

    @cached_property
    def _grid_parts(self) -> tuple[np.ndarray, np.ndarray]:
        """Pair positions of grid pairs and their segment indices."""
        grid = np.flatnonzero(self._index >= 0)
        return grid, self._index[grid] % self._state.n_human_segments

    @cached_property
    def _closest_segment(self) -> tuple[int, float]:
        """Segment whose capsule surface is nearest to the closest pair's reference point (see
        :func:`closest_reference`) and the parameter of its axis point nearest to it."""
        s = self._state
        t, d2 = _grid_distances(self._closest_reference[None], s.human_segments)
        seg = int(np.argmin(np.sqrt(d2[0]) - s.human_radii))
        return seg, float(t[0, seg])

    def _assemble(self, grid_values: np.ndarray, closest_value: np.ndarray) -> np.ndarray:
        """Per-pair array from the values of the grid pairs (in order) and of the closest pair."""
        grid, _ = self._grid_parts
        out = np.empty((self.size, *closest_value.shape), dtype=closest_value.dtype)
        out[grid] = grid_values
        if grid.size < self.size:
            out[self._index < 0] = closest_value
        return out

    @cached_property
    def segment(self) -> np.ndarray:
        """(P,) human segment index of each pair (for the closest pair: the nearest capsule)."""
        grid, seg = self._grid_parts
        closest = self._closest_segment[0] if grid.size < self.size else 0
        return self._assemble(seg, np.array(closest))

    @cached_property
    def displacement(self) -> np.ndarray:
        """(P, 3) vector from the robot point to the human point (m): Alg. 1's d_jh, eq. 4.7's
        d = x_h - x_r (for the closest pair: to its reference point, along the normal)."""
        s = self._state
        grid, seg = self._grid_parts
        a = s.human_segments[seg, 0]
        ab = s.human_segments[seg, 1] - a
        p = s.robot_points[self._index[grid] // max(s.n_human_segments, 1)]
        closest = (self._closest_reference - s.closest_robot_point if grid.size < self.size
                   else np.zeros(3))
        return self._assemble(a + self._t[grid, None] * ab - p, closest)

    @cached_property
    def unit(self) -> np.ndarray:
        """(P, 3) ``displacement / distance``, zero where the distance is zero."""
        return self.displacement / np.where(self.distance > 0.0, self.distance, 1.0)[:, None]

    @cached_property
    def human_velocity(self) -> np.ndarray:
        """(P, 3) velocity of each pair's human point (m/s): the closest axis point moving with
        its segment (for the closest pair: the nearest capsule's axis point)."""
        vel = self._state.human_velocities
        grid, seg = self._grid_parts
        v0 = vel[seg, 0]
        closest = np.zeros(3)
        if grid.size < self.size:
            c, tc = self._closest_segment
            closest = vel[c, 0] + tc * (vel[c, 1] - vel[c, 0])
        return self._assemble(v0 + self._t[grid, None] * (vel[seg, 1] - v0), closest)

    @cached_property
    def human_speed_bound(self) -> np.ndarray:
        """(P,) upper bound of ``|human_velocity|`` (m/s): the faster end point of the pair's
        segment (of any segment for the closest pair), without computing the velocities."""
        vel = self._state.human_velocities
        end_speed = np.sqrt(dot3(vel, vel)).max(axis=1)
        _, seg = self._grid_parts
        return self._assemble(end_speed[seg], np.array(end_speed.max(initial=0.0)))

    def robot_velocities(self, qdots: np.ndarray) -> np.ndarray:
        """Velocities (m/s) of the pairs' robot points, (P, 3) for joint velocities ``qdots``
        (k,) rad/s, or (S, P, 3) for (S, k)."""
        rows = self.jacobians @ qdots.T           # (q, 3) or (q, 3, S)
        if rows.ndim == 3:
            rows = rows.transpose(2, 0, 1)
        return rows.take(self.robot_row, axis=-2)

    def label(self, index: int) -> tuple[str | int, str | int]:
        """:func:`pair_label` of the pair at position ``index``."""
        state = self._state
        row, flat = int(self.robot_row[index]), int(self._index[index])
        seg = flat % state.n_human_segments if flat >= 0 else self._closest_segment[0]
        return pair_label(state, row, seg)


def pair_label(state: SafetyState, row: int, seg: int) -> tuple[str | int, str | int]:
    """``(robot point name or index or "closest", human segment name or index)`` of the pair of
    robot row ``row`` (row m is the closest pair) and human segment ``seg``."""
    robot: str | int = CLOSEST if row >= state.n_robot_points else (
        state.robot_point_names[row] if state.robot_point_names else row)
    human: str | int = state.human_segment_names[seg] if state.human_segment_names else seg
    return robot, human


def build_pairs(state: SafetyState, points: str = "all") -> Pairs:
    """The pairs a method evaluates.

    Args:
        state: a valid state.
        points: ``"all"``: every robot point x every human segment (closest point of the segment
            axis to the robot point) plus the state's closest pair when it has one (M-4);
            ``"closest"``: the state's closest pair only (M-3), or, when the state has no closest
            pair, the single point-segment pair of smallest clearance.
    """
    return Pairs(state, points)
