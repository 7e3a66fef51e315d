"""Kinematic skeleton of the 23-segment human: named joint angles, forward and arm inverse
kinematics.

Conventions (SI units, angles in rad, world frame z up):

- The human stands with its root on the floor: the root is the floor point below the hip joint
  centres; ``root_yaw`` turns the body about z; at yaw 0 it faces +x with its left on +y.
- Every segment frame is aligned with the pelvis frame in the rest pose (all angles 0: upright,
  arms hanging, palms facing the thighs, thumbs forward). A segment's rotation relative to its
  parent is ``Ry(a) @ Rx(b) @ Rz(c)`` (intrinsic y-x-z: flexion, then ab/adduction or lateral bend,
  then axial rotation); each named joint angle drives one of these with a sign, so that positive
  angles mean the anatomical names below (trunk angles are spread evenly over L5, L3, T12, T8).
- ``pelvis_tilt`` pitches the upper body forward about the hip joints with the legs still (a bow
  from the hips). Trunk and neck: ``flexion`` bends forward, ``lateral`` bends to the left,
  ``rotation`` turns to the left. Per side (``right_``/``left_``): ``shoulder_flexion`` raises
  the arm forward, ``shoulder_abduction`` raises it sideways, ``shoulder_rotation`` is internal
  rotation, ``elbow_flexion``, ``forearm_pronation``, ``wrist_flexion`` (toward the palm),
  ``wrist_deviation`` (radial, toward the thumb), ``hip_flexion``, ``hip_abduction``,
  ``hip_rotation`` (internal), ``knee_flexion``, ``ankle_flexion`` (dorsiflexion, toes up).
- The pelvis keeps its standing height: bending the knees does not lower the body.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike

from hri_safety_gym.envs.human.segments import SEGMENTS, SIDES, HumanDimensions
from hri_safety_gym.errors import ParameterError, check_choice

_Y, _X, _Z = 0, 1, 2  # column of each elementary rotation in the per-segment angle triple
_TRUNK = ("L5", "L3", "T12", "T8")


def _joint_table() -> dict[str, tuple[tuple[str, int, float], ...]]:
    """Named joint angle -> ((segment, rotation axis column, coefficient), ...)."""
    # pelvis_tilt pitches the pelvis (and all above it) forward about the hip joint centres; the
    # hips counter-rotate so the legs stay put
    table: dict[str, tuple[tuple[str, int, float], ...]] = {
        "pelvis_tilt": (("Pelvis", _Y, 1.0), ("RightUpperLeg", _Y, -1.0),
                        ("LeftUpperLeg", _Y, -1.0))}
    for name, axis, sign in (("flexion", _Y, 1.0), ("lateral", _X, -1.0),
                             ("rotation", _Z, 1.0)):
        table[f"trunk_{name}"] = tuple((s, axis, sign / len(_TRUNK)) for s in _TRUNK)
        table[f"neck_{name}"] = (("Neck", axis, sign),)
    for side in SIDES:
        S = side.capitalize()
        m = 1.0 if side == "right" else -1.0  # mirror sign of the rotations about x and z
        for name, segment, axis, sign in (
                ("shoulder_flexion", "UpperArm", _Y, -1.0),
                ("shoulder_abduction", "UpperArm", _X, -m),
                ("shoulder_rotation", "UpperArm", _Z, m),
                ("elbow_flexion", "ForeArm", _Y, -1.0),
                ("forearm_pronation", "ForeArm", _Z, m),
                ("wrist_flexion", "Hand", _X, m),
                ("wrist_deviation", "Hand", _Y, -1.0),
                ("hip_flexion", "UpperLeg", _Y, -1.0),
                ("hip_abduction", "UpperLeg", _X, -m),
                ("hip_rotation", "UpperLeg", _Z, m),
                ("knee_flexion", "LowerLeg", _Y, 1.0),
                ("ankle_flexion", "Foot", _Y, -1.0)):
            table[f"{side}_{name}"] = ((S + segment, axis, sign),)
    return table


_JOINT_TABLE = _joint_table()
JOINTS: tuple[str, ...] = tuple(_JOINT_TABLE)
"""Names of the joint angles, in the order of :attr:`HumanPose.q`."""
N_JOINTS = len(JOINTS)

ELBOW_RANGE = (0.0, np.radians(150.0))
"""Elbow flexion range (rad) accepted by :meth:`Skeleton.reach`."""


@dataclass(frozen=True, eq=False)
class HumanPose:
    """Joint angles of the human (rad), with named access.

    Attributes:
        q: (..., N_JOINTS) angles in the order of :data:`JOINTS`; leading dimensions make a batch
            of poses (e.g. a trajectory), which every function here accepts.
    """

    q: np.ndarray

    def __post_init__(self) -> None:
        q = np.array(self.q, dtype=float)
        if q.ndim < 1 or q.shape[-1] != N_JOINTS:
            raise ParameterError(f"HumanPose.q must have shape (..., {N_JOINTS}), got {q.shape}")
        if not np.all(np.isfinite(q)):
            raise ParameterError("HumanPose.q must be finite")
        q.setflags(write=False)
        object.__setattr__(self, "q", q)

    @classmethod
    def zeros(cls) -> HumanPose:
        """The rest pose: upright, arms hanging, all angles 0."""
        return cls(np.zeros(N_JOINTS))

    @classmethod
    def standing(cls) -> HumanPose:
        """A relaxed standing pose: arms 6 deg away from the trunk, elbows bent 10 deg."""
        return cls.from_angles(**{f"{s}_{j}": np.radians(a) for s in SIDES
                                  for j, a in (("shoulder_abduction", 6.0),
                                               ("elbow_flexion", 10.0))})

    @classmethod
    def from_angles(cls, **angles: float) -> HumanPose:
        """Pose with the named angles (rad) set and all others 0."""
        return cls.zeros().replace(**angles)

    def __getitem__(self, name: str) -> float | np.ndarray:
        """Angle ``name`` (rad): a float, or an array for a batch of poses."""
        value = self.q[..., joint_index(name)]
        return float(value) if value.ndim == 0 else value

    def replace(self, **angles: float | np.ndarray) -> HumanPose:
        """A copy with the named angles (rad) replaced."""
        q = np.array(self.q)
        for name, value in angles.items():
            q[..., joint_index(name)] = value
        return HumanPose(q)

    def as_dict(self) -> dict[str, float | np.ndarray]:
        """Every angle by name (rad)."""
        return {name: self[name] for name in JOINTS}


def joint_index(name: str) -> int:
    """Index of joint angle ``name`` in :data:`JOINTS` (raises ``UnknownNameError``)."""
    return JOINTS.index(check_choice("human joint", name, JOINTS))


def _rotations(angles: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """(..., 3) angles (y, x, z) -> (..., 3, 3) rotation matrices ``Ry @ Rx @ Rz`` (into ``out``
    when given)."""
    c, s = np.cos(angles), np.sin(angles)
    ca, cb, cc = c[..., 0], c[..., 1], c[..., 2]
    sa, sb, sc = s[..., 0], s[..., 1], s[..., 2]
    sasb, casb = sa * sb, ca * sb
    R = np.empty((*angles.shape[:-1], 3, 3)) if out is None else out
    R[..., 0, 0], R[..., 0, 1], R[..., 0, 2] = ca * cc + sasb * sc, sasb * cc - ca * sc, sa * cb
    R[..., 1, 0], R[..., 1, 1], R[..., 1, 2] = cb * sc, cb * cc, -sb
    R[..., 2, 0], R[..., 2, 1], R[..., 2, 2] = casb * sc - sa * cc, sa * sc + casb * cc, ca * cb
    return R


def _euler_yxz(R: np.ndarray) -> np.ndarray:
    """Inverse of :func:`_rotations`: (..., 3, 3) -> (..., 3) angles (y, x, z); at the singularity
    (x angle +-90 deg) the z angle is set to 0."""
    b = np.arcsin(np.clip(-R[..., 1, 2], -1.0, 1.0))
    regular = np.abs(np.cos(b)) > 1e-9
    a = np.where(regular, np.arctan2(R[..., 0, 2], R[..., 2, 2]),
                 np.arctan2(-R[..., 2, 0], R[..., 0, 0]))
    c = np.where(regular, np.arctan2(R[..., 1, 0], R[..., 1, 1]), 0.0)
    return np.stack([a, b, c], axis=-1)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _pose_array(pose: HumanPose | np.ndarray) -> np.ndarray:
    return pose.q if isinstance(pose, HumanPose) else HumanPose(pose).q


class Skeleton:
    """Forward and inverse kinematics of a human of the given dimensions."""

    def __init__(self, dims: HumanDimensions | None = None) -> None:
        self.dims = dims if dims is not None else HumanDimensions()
        coupling = np.zeros((len(SEGMENTS), 3, N_JOINTS))
        for j, terms in enumerate(_JOINT_TABLE.values()):
            for segment, axis, coefficient in terms:
                coupling[SEGMENTS.index(segment), axis, j] = coefficient
        self._coupling = coupling.reshape(-1, N_JOINTS).T.copy()  # q @ coupling -> angles
        self._offsets = np.array(self.dims.joint_offsets)
        axes = self.dims.capsule_axes
        self._axes_h = np.concatenate([np.swapaxes(axes, 1, 2), np.ones((len(axes), 1, 2))],
                                      axis=1)  # (23, 4, 2) homogeneous capsule end points
        # Forward kinematics composes 4x4 transforms by pointer jumping: nodes 0..22 are the
        # segments, 23 the root (floor point, yaw), 24 the world (identity). Each pass composes a
        # node's transform with its current ancestor's and jumps the ancestor, so ceil(log2(depth))
        # passes reach the world.
        n = len(SEGMENTS)
        ancestor = np.append(np.where(self.dims.parents < 0, n, self.dims.parents), [n + 1, n + 1])
        self._jumps = []
        while np.any(ancestor[:n] != n + 1):
            self._jumps.append(ancestor)
            ancestor = ancestor[ancestor]

    # ------------------------------------------------------------------ forward kinematics
    def segment_angles(self, pose: HumanPose | np.ndarray) -> np.ndarray:
        """(..., 23, 3) angles (y, x, z) of each segment's rotation ``Ry @ Rx @ Rz`` relative to
        its parent."""
        q = _pose_array(pose)
        return (q @ self._coupling).reshape((*q.shape[:-1], len(SEGMENTS), 3))

    def local_rotations(self, pose: HumanPose | np.ndarray) -> np.ndarray:
        """(..., 23, 3, 3) rotation of each segment relative to its parent."""
        return _rotations(self.segment_angles(pose))

    def frames(self, pose: HumanPose | np.ndarray, root_position: ArrayLike = (0.0, 0.0, 0.0),
               root_yaw: float | np.ndarray = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """World frames of the segments: rotations (..., 23, 3, 3) and origins (..., 23, 3) (m),
        the origin of a segment being its proximal joint."""
        T = self._transforms(pose, root_position, root_yaw)
        return T[..., :3, :3], T[..., :3, 3]

    def segment_endpoints(self, pose: HumanPose | np.ndarray,
                          root_position: ArrayLike = (0.0, 0.0, 0.0),
                          root_yaw: float | np.ndarray = 0.0) -> np.ndarray:
        """World positions (..., 23, 2, 3) of each capsule's axis end points (proximal, distal),
        C-contiguous (the compiled kernels that read them take C-ordered arrays fastest)."""
        T = self._transforms(pose, root_position, root_yaw)
        return np.ascontiguousarray(np.swapaxes(T[..., :3, :] @ self._axes_h, -1, -2))

    def _transforms(self, pose: HumanPose | np.ndarray, root_position: np.ndarray,
                    root_yaw: float | np.ndarray) -> np.ndarray:
        """(..., 23, 4, 4) homogeneous world transforms of the segment frames."""
        angles = self.segment_angles(pose)
        root_position = np.asarray(root_position, dtype=float)
        yaw = np.asarray(root_yaw, dtype=float)
        batch = np.broadcast_shapes(angles.shape[:-2], root_position.shape[:-1], yaw.shape)
        n = len(SEGMENTS)
        T = np.zeros((*batch, n + 2, 4, 4))
        _rotations(angles, out=T[..., :n, :3, :3])
        T[..., :n, :3, 3] = self._offsets
        T[..., :, 3, 3] = 1.0
        cy, sy = np.cos(yaw), np.sin(yaw)
        T[..., n, 0, 0], T[..., n, 0, 1], T[..., n, 1, 0], T[..., n, 1, 1] = cy, -sy, sy, cy
        T[..., n, 2, 2] = 1.0
        T[..., n, :3, 3] = root_position
        T[..., n + 1, :3, :3] = np.eye(3)
        for ancestor in self._jumps:
            T = T[..., ancestor, :, :] @ T
        return T[..., :n, :, :]

    def palm_position(self, endpoints: np.ndarray, side: str) -> np.ndarray:
        """Palm centre (..., 3) (m) of hand ``side`` ("right" | "left") from segment end points:
        on the hand's capsule axis, :attr:`HumanDimensions.palm_offset` from the wrist."""
        hand = SEGMENTS.index(check_choice("arm side", side, SIDES).capitalize() + "Hand")
        wrist, tip = endpoints[..., hand, 0, :], endpoints[..., hand, 1, :]
        return wrist + self.dims.palm_offset * _unit(tip - wrist)

    # ------------------------------------------------------------------ inverse kinematics
    def reach(self, side: str, hand_target: np.ndarray, pose: HumanPose,
              root_position: ArrayLike = (0.0, 0.0, 0.0), root_yaw: float = 0.0,
              elbow_hint: np.ndarray | None = None) -> HumanPose:
        """Pose that puts the palm centre of arm ``side`` at ``hand_target`` (world, m).

        Analytic: the elbow flexion follows from the shoulder-palm distance (wrist and forearm
        angles kept from ``pose``), the swivel of the elbow about the shoulder-palm line is the one
        closest to ``elbow_hint`` (a direction in the frame of the trunk's shoulder segment, or one
        per target of a batch; default down and 19 deg outward), and the shoulder angles
        follow. Only the four shoulder and elbow angles of that arm change. ``hand_target``
        may be a batch (..., 3); the result is then a batch of poses.

        Raises:
            UnknownNameError: ``side`` is not "right" or "left".
            ParameterError: a target is out of reach (too far, or too close for the elbow).
        """
        side = check_choice("arm side", side, SIDES)
        S = side.capitalize()
        sh, ua, fa, hd = (SEGMENTS.index(S + n) for n in ("Shoulder", "UpperArm", "ForeArm",
                                                            "Hand"))
        q = _pose_array(pose)
        target = np.asarray(hand_target, dtype=float)
        R, p = self.frames(q, root_position, root_yaw)
        Rp = R[..., sh, :, :]
        t = (np.swapaxes(Rp, -1, -2) @ (target - p[..., ua, :])[..., None])[..., 0]
        d = np.linalg.norm(t, axis=-1)
        # palm relative to the elbow, in the forearm frame with the elbow straight: u = Rz(c) w
        angles = self.segment_angles(q)
        w = self._offsets[hd] - self.dims.palm_offset * _rotations(angles[..., hd, :])[..., :, 2]
        cz, sz = np.cos(angles[..., fa, _Z]), np.sin(angles[..., fa, _Z])
        u = np.stack([cz * w[..., 0] - sz * w[..., 1], sz * w[..., 0] + cz * w[..., 1],
                      w[..., 2]], axis=-1)
        u = np.broadcast_to(u, (*d.shape, 3))
        L1 = -self._offsets[fa, 2]
        # (Ry(-phi) u)_z = ux sin(phi) + uz cos(phi) = k  =>  cos(phi - alpha) = k / rho
        k = (L1**2 + np.sum(u**2, axis=-1) - d**2) / (2.0 * L1)
        rho = np.hypot(u[..., 0], u[..., 2])
        alpha = np.arctan2(u[..., 0], u[..., 2])
        ratio = k / rho
        ok = np.abs(ratio) <= 1.0 + 1e-9
        phi = np.mod(alpha - np.arccos(np.clip(ratio, -1.0, 1.0)) + np.pi, 2 * np.pi) - np.pi
        ok &= (phi >= ELBOW_RANGE[0] - 1e-9) & (phi <= ELBOW_RANGE[1])
        if not np.all(ok):
            self._raise_unreachable(side, target, d, ok, u, L1)
        cp, sp = np.cos(phi), np.sin(phi)
        v = np.stack([cp * u[..., 0] - sp * u[..., 2], u[..., 1],
                      sp * u[..., 0] + cp * u[..., 2] - L1], axis=-1)  # palm in upper-arm frame
        # rotation of the upper arm: v -> t, and the elbow's offset from the v line -> swivel
        v_hat, t_hat = _unit(v), _unit(t)
        e0 = np.array([0.0, 0.0, -L1])
        e_perp = e0 - (v_hat @ e0)[..., None] * v_hat
        straight = np.linalg.norm(e_perp, axis=-1, keepdims=True) < 1e-9
        e_perp = np.where(straight, [-1.0, 0.0, 0.0] + v_hat[..., :1] * v_hat, e_perp)
        A = _frame(v_hat, _unit(e_perp))
        hint = np.asarray(elbow_hint if elbow_hint is not None else
                          (0.0, -0.35 if side == "right" else 0.35, -1.0), dtype=float)
        if hint.ndim == 1:  # one hint for every target (the original arithmetic, bit for bit)
            n = hint - (t_hat @ hint)[..., None] * t_hat
            degenerate = np.linalg.norm(n, axis=-1, keepdims=True) < 1e-6 * np.linalg.norm(hint)
        else:  # one hint per target of the batch
            n = hint - np.sum(t_hat * hint, axis=-1, keepdims=True) * t_hat
            degenerate = (np.linalg.norm(n, axis=-1, keepdims=True)
                          < 1e-6 * np.linalg.norm(hint, axis=-1, keepdims=True))
        n = np.where(degenerate, [-1.0, 0.0, 0.0] + t_hat[..., :1] * t_hat, n)
        B = _frame(t_hat, _unit(n))
        angles = _euler_yxz(B @ np.swapaxes(A, -1, -2))
        result = {f"{side}_shoulder_{name}": angles[..., axis] / _JOINT_TABLE[
            f"{side}_shoulder_{name}"][0][2] for name, axis in (("flexion", _Y),
                                                                ("abduction", _X),
                                                                ("rotation", _Z))}
        result[f"{side}_elbow_flexion"] = phi
        return HumanPose(np.broadcast_to(q, np.broadcast_shapes(q.shape, (*phi.shape, 1)))
                         ).replace(**result)

    def _raise_unreachable(self, side: str, target: np.ndarray, d: np.ndarray, ok: np.ndarray,
                           u: np.ndarray, L1: float) -> None:
        bad = np.argwhere(~np.atleast_1d(ok))[0]
        where = tuple(bad) if np.ndim(ok) else ()
        l2 = float(np.linalg.norm(u[where]))
        near = float(np.sqrt(L1**2 + l2**2 + 2 * L1 * l2 * np.cos(ELBOW_RANGE[1])))
        tgt = np.broadcast_to(target, (*d.shape, 3))[where]
        raise ParameterError(
            f"{side} hand target {np.round(tgt, 4).tolist()} is out of reach: it is "
            f"{float(d[where]):.3f} m from the shoulder, the palm reaches "
            f"{near:.3f}..{L1 + l2:.3f} m (lean forward with pelvis_tilt or trunk_flexion, or "
            "move the human or the target)")


def _frame(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Orthonormal frames (..., 3, 3) with columns a, b, a x b (a, b unit and orthogonal)."""
    return np.stack([a, b, np.cross(a, b)], axis=-1)


@lru_cache(maxsize=8)
def skeleton_for(dims: HumanDimensions | None = None) -> Skeleton:
    """A shared :class:`Skeleton` for ``dims`` (default: the reference man)."""
    return Skeleton(dims)


def segment_endpoints(pose: HumanPose | np.ndarray, root_position: ArrayLike = (0.0, 0.0, 0.0),
                      root_yaw: float | np.ndarray = 0.0,
                      dims: HumanDimensions | None = None) -> np.ndarray:
    """World end points (..., 23, 2, 3) of the capsule axes: see :meth:`Skeleton.segment_endpoints`.
    """
    return skeleton_for(dims).segment_endpoints(pose, root_position, root_yaw)


def reach(side: str, hand_target_world: np.ndarray, pose: HumanPose,
          root_position: ArrayLike = (0.0, 0.0, 0.0), root_yaw: float = 0.0,
          elbow_hint: np.ndarray | None = None, dims: HumanDimensions | None = None) -> HumanPose:
    """Arm inverse kinematics: see :meth:`Skeleton.reach`."""
    return skeleton_for(dims).reach(side, hand_target_world, pose, root_position, root_yaw,
                                    elbow_hint)

