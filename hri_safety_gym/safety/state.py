"""What a safety filter may know about the robot and the human at one instant.

All quantities are in SI units (m, m/s, s) and in the world frame.
"""

from __future__ import annotations

import math
from dataclasses import MISSING, dataclass, field, fields

import numpy as np

from hri_safety_gym.errors import ParameterError
from hri_safety_gym.safety.kernels import nonfinite_flags

_OPTIONAL_SHAPES = {
    "robot_radii": ("m",),
    "closest_robot_point": (3,),
    "closest_human_point": (3,),
    "closest_jacobian": (3, "k"),
    "closest_normal": (3,),
    "robot_inverse_inertia": ("k", "k"),
    "robot_joint_velocities": ("k",),
}
_CLOSEST_FIELDS = ("closest_robot_point", "closest_human_point", "closest_jacobian",
                   "closest_distance", "closest_normal")
"""The parts of the closest pair: given all together or not at all."""
NORMAL_TOLERANCE = 1e-6
"""Allowed deviation of ``|closest_normal|`` from 1."""
SYMMETRY_TOLERANCE = 1e-9
"""Allowed asymmetry of ``robot_inverse_inertia``, relative to its largest entry (a solve of
the factorised inertia on the identity is symmetric to about 1e-16)."""


def _as_array(name: str, value: object) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class SafetyState:
    """Robot representative points and human capsules seen by a safety filter.

    Attributes:
        robot_points: (m, 3) positions of the robot's representative points (m).
        robot_jacobians: (m, 3, k) linear Jacobians of those points w.r.t. the k commanded joints
            (m/rad), so that the point velocities are ``robot_jacobians @ qdot``.
        human_segments: (n, 2, 3) end points of the axes of the human's capsules (m).
        human_radii: (n,) capsule radii (m).
        human_velocities: (n, 2, 3) velocities of the segment end points (m/s).
        robot_radii: optional (m,) radii of the robot's geometry around each point (m); clearances
            subtract them when given.
        closest_robot_point: optional (3,) the robot's point of the closest pair of surface
            points between the robot's and the human's geometry (m): a witness point of the
            collision detector. In penetration the witness points swap sides (the robot's lies
            inside the human), so a filter never takes a direction from them.
        closest_human_point: optional (3,) the human's witness point of that pair (m).
        closest_jacobian: optional (3, k) linear Jacobian of the robot at ``closest_robot_point``.
        closest_distance: optional signed surface distance of the closest pair (m), negative
            when the robot and the human interpenetrate (MuJoCo's ``contact.dist``).
        closest_normal: optional (3,) unit contact normal from the robot to the human (MuJoCo's
            ``contact.frame`` normal, oriented robot -> human): moving the robot's point along
            it moves it into the human, in penetration too.
        robot_inverse_inertia: optional (k, k) inverse joint-space inertia M^-1 of the robot
            over the k commanded joints (1/(kg m^2), symmetric): the robot's effective mass at a
            point of Jacobian J along a unit direction u is ``1 / (u^T J M^-1 J^T u)`` (kg).
            None when the source does not provide it.
        robot_joint_velocities: optional (k,) measured velocities of the k commanded joints
            (rad/s, the robot's own encoders): how the robot moves now, which a servo that
            tracks the command only approaches within the next steps. None when the source
            does not provide it.
        robot_point_names: labels of the robot points.
        human_segment_names: labels of the human segments.
        human_regions: the ISO/TS 15066 body region of each segment.
        timestamp: time of the measurement (s).
        valid: False when the sensor could not deliver a trustworthy state; filters then stop.
        reason: why the state is invalid (empty when valid).
    """

    robot_points: np.ndarray
    robot_jacobians: np.ndarray
    human_segments: np.ndarray
    human_radii: np.ndarray
    human_velocities: np.ndarray
    robot_radii: np.ndarray | None = None
    closest_robot_point: np.ndarray | None = None
    closest_human_point: np.ndarray | None = None
    closest_jacobian: np.ndarray | None = None
    closest_distance: float | None = None
    closest_normal: np.ndarray | None = None
    robot_inverse_inertia: np.ndarray | None = None
    robot_joint_velocities: np.ndarray | None = None
    robot_point_names: tuple[str, ...] = ()
    human_segment_names: tuple[str, ...] = ()
    human_regions: tuple[str, ...] = ()
    timestamp: float = 0.0
    valid: bool = True
    reason: str = field(default="")

    def __post_init__(self) -> None:
        for name in _ARRAYS:
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, _as_array(name, value))
        self._check_shapes()
        self._check_closest_pair()
        if self.valid:
            for name in _ARRAYS:
                value = getattr(self, name)
                if value is not None and not np.all(np.isfinite(value)):
                    raise ParameterError(
                        f"SafetyState.{name} has non-finite values; pass valid=False with a "
                        "reason for an untrustworthy measurement")
            if np.any(self.human_radii < 0) or (
                    self.robot_radii is not None and np.any(self.robot_radii < 0)):
                raise ParameterError("SafetyState radii must be >= 0")
            self._check_inverse_inertia()

    @classmethod
    def measured(cls, **values: object) -> SafetyState:
        """A state from a sensor model that already gives float arrays of the right shapes
        (the env's own measurements): no shape or symmetry checks, arrays taken as they are
        (made read-only). A non-finite value does not raise: the state is invalid with the reason
        (filters stop the robot), as a real sensor's failed measurement would be. A sensor that
        measures again and again with the same radii and labels makes its states faster with
        :class:`MeasuredStates`.
        """
        fixed = {name: values.pop(name) for name in _FIXED if name in values}
        return MeasuredStates(**fixed)(**values)

    def _check_shapes(self) -> None:
        p, jac = self.robot_points, self.robot_jacobians
        if p.ndim != 2 or p.shape[1] != 3:
            raise ParameterError(f"SafetyState.robot_points must have shape (m, 3), got {p.shape}")
        m = p.shape[0]
        if jac.ndim != 3 or jac.shape[:2] != (m, 3):
            raise ParameterError(
                f"SafetyState.robot_jacobians must have shape ({m}, 3, k), got {jac.shape}")
        k = jac.shape[2]
        seg = self.human_segments
        if seg.ndim != 3 or seg.shape[1:] != (2, 3):
            raise ParameterError(
                f"SafetyState.human_segments must have shape (n, 2, 3), got {seg.shape}")
        n = seg.shape[0]
        expected = {"human_radii": (n,), "human_velocities": (n, 2, 3)}
        sizes = {"m": m, "k": k}
        for name, shape in _OPTIONAL_SHAPES.items():
            expected[name] = tuple(sizes.get(s, s) for s in shape)
        for name, shape in expected.items():
            value = getattr(self, name)
            if value is not None and value.shape != shape:
                raise ParameterError(
                    f"SafetyState.{name} must have shape {shape}, got {value.shape}")
        for name, size in (("robot_point_names", m), ("human_segment_names", n),
                           ("human_regions", n)):
            labels = getattr(self, name)
            if labels and len(labels) != size:
                raise ParameterError(f"SafetyState.{name} must have {size} entries, got "
                                     f"{len(labels)}")

    def _check_closest_pair(self) -> None:
        given = [name for name in _CLOSEST_FIELDS if getattr(self, name) is not None]
        if given and len(given) != len(_CLOSEST_FIELDS):
            missing = [name for name in _CLOSEST_FIELDS if name not in given]
            raise ParameterError(
                f"SafetyState's closest pair needs all of {', '.join(_CLOSEST_FIELDS)}; missing "
                f"{', '.join(missing)} (the signed distance and the robot -> human normal give "
                "its direction, also in penetration)")
        if given:
            distance = float(self.closest_distance)
            object.__setattr__(self, "closest_distance", distance)
            norm = float(np.linalg.norm(self.closest_normal))
            if self.valid and not (math.isfinite(distance)
                                   and abs(norm - 1.0) <= NORMAL_TOLERANCE):
                raise ParameterError(
                    "SafetyState.closest_normal must be a unit vector (|n| = 1 within "
                    f"{NORMAL_TOLERANCE}) and closest_distance finite, got |n| = {norm:.6g}, "
                    f"distance {distance!r}")

    def _check_inverse_inertia(self) -> None:
        """Refuse an asymmetric ``robot_inverse_inertia`` (finiteness is checked with the other
        arrays)."""
        inverse = self.robot_inverse_inertia
        if inverse is None:
            return
        scale = float(np.max(np.abs(inverse), initial=0.0))
        asymmetry = float(np.max(np.abs(inverse - inverse.T), initial=0.0))
        if asymmetry > SYMMETRY_TOLERANCE * scale:
            raise ParameterError(
                "SafetyState.robot_inverse_inertia must be symmetric (|M^-1 - M^-T| within "
                f"{SYMMETRY_TOLERANCE} of its largest entry), got an asymmetry of "
                f"{asymmetry:.3g} against {scale:.3g} 1/(kg m^2)")

    @property
    def n_robot_points(self) -> int:
        """Number m of robot representative points."""
        return self.robot_points.shape[0]

    @property
    def n_human_segments(self) -> int:
        """Number n of human capsules."""
        return self.human_segments.shape[0]

    @property
    def n_joints(self) -> int:
        """Number k of commanded joints (columns of the Jacobians)."""
        return self.robot_jacobians.shape[2]

    @property
    def has_closest_pair(self) -> bool:
        """True when the closest pair (points, Jacobian, signed distance, normal) is given."""
        return (self.closest_robot_point is not None and self.closest_human_point is not None
                and self.closest_jacobian is not None and self.closest_distance is not None
                and self.closest_normal is not None)


_DEFAULTS = {f.name: f.default for f in fields(SafetyState)}
"""Every field's default (``dataclasses.MISSING`` for the required ones)."""
_REQUIRED = tuple(name for name, default in _DEFAULTS.items() if default is MISSING)
"""The fields without a default."""
_NO_ARRAY = np.zeros(0)
"""Stands in for an absent optional array in the finiteness check."""
_ARRAYS = ("robot_points", "robot_jacobians", "human_segments", "human_radii", "human_velocities",
           *_OPTIONAL_SHAPES)
_FIXED = ("human_radii", "robot_radii", "robot_point_names", "human_segment_names",
          "human_regions")
"""The fields a sensor model keeps from one measurement to the next (:class:`MeasuredStates`)."""
_MEASURED = frozenset(_DEFAULTS) - frozenset(_FIXED)
"""The fields of each measurement."""
_MEASURED_ARRAYS = tuple(name for name in _ARRAYS if name not in _FIXED)


class MeasuredStates:
    """Makes the :meth:`SafetyState.measured` states of one sensor model whose radii and labels
    stay the same: those are given (and made read-only, and checked for finiteness) once, each
    call gives the rest.

    Args:
        fixed: any of ``human_radii``, ``robot_radii``, ``robot_point_names``,
            ``human_segment_names`` and ``human_regions`` (see :class:`SafetyState`).

    Raises:
        TypeError: another field is given.
    """

    def __init__(self, **fixed: object) -> None:
        if not fixed.keys() <= set(_FIXED):
            raise TypeError(f"MeasuredStates takes the fixed fields {', '.join(_FIXED)}, not "
                            f"{', '.join(sorted(fixed.keys() - set(_FIXED)))}")
        self._fields = {**_DEFAULTS, **fixed}
        self._fixed_bad = set()
        for name in ("human_radii", "robot_radii"):
            value = self._fields[name]
            if value is not MISSING and value is not None:
                value.setflags(write=False)
                if nonfinite_flags((value,)):
                    self._fixed_bad.add(name)

    def __call__(self, **values: object) -> SafetyState:
        """The state of one measurement: the fields of :class:`SafetyState` but the fixed
        ones (see :meth:`SafetyState.measured`).

        Raises:
            TypeError: an unknown or a fixed field is given, or a required one is missing.
        """
        if not values.keys() <= _MEASURED:
            raise TypeError(f"SafetyState has no fields {sorted(values.keys() - _MEASURED)} "
                            "to measure (the fixed fields go to MeasuredStates)")
        state = object.__new__(SafetyState)
        fields_ = state.__dict__
        fields_.update(self._fields)
        fields_.update(values)
        missing = [name for name in _REQUIRED if fields_[name] is MISSING]
        if missing:
            raise TypeError(f"SafetyState.measured() needs {', '.join(missing)}")
        arrays = tuple(_NO_ARRAY if fields_[name] is None else fields_[name]
                       for name in _MEASURED_ARRAYS)
        for value in arrays:
            value.setflags(write=False)
        flags = nonfinite_flags(arrays)
        distance = state.closest_distance
        bad_distance = distance is not None and not math.isfinite(distance)
        if (flags or self._fixed_bad or bad_distance) and state.valid:
            bad = self._fixed_bad | {name for i, name in enumerate(_MEASURED_ARRAYS)
                                     if flags >> i & 1}
            named = [name for name in _ARRAYS if name in bad]
            if bad_distance:
                named.append("closest_distance")
            fields_["valid"] = False
            fields_["reason"] = f"non-finite measurement in {', '.join(named)}"
        return state
