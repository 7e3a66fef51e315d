"""Replayed human motion: recordings (BVH, CSV, NPZ) mapped onto the 23 segments, and writers.

:meth:`ReplayMotion.from_file` reads

- BVH files (parsed with ``pybvh``), mapped onto the 23 segments by joint name: this project's
  own names (:data:`~hri_safety_gym.envs.human.segments.SEGMENTS`, as the writer here and
  recent Xsens MVN exports use), Xsens MVN's classic BVH names (:data:`MVN_BVH_NAMES`), or common
  rig names (:data:`COMMON_BVH_NAMES`); or an explicit ``mapping``;
- CSV and NPZ files of segment end points (m) or of joint angles (rad) in
  :data:`~hri_safety_gym.envs.human.skeleton.JOINTS` order, at a given rate.

The file layouts are documented in ``docs/human_motion.md``. Frames are interpolated like the
tabulated motions (:class:`~hri_safety_gym.envs.human.motion.Table`) with central-difference
velocities; past the end of a recording the last frame is held (or the recording loops). A
recording whose arms move beyond the human limits that falsification keeps to
(:mod:`~hri_safety_gym.envs.human.limits`) is refused, or with ``allow_superhuman=True``
replayed and marked (:attr:`ReplayMotion.superhuman`).
:func:`write_motion` and :func:`write_bvh` write any of these formats from the project's own
motions; :func:`write_shipped_motions` makes the small files in ``hri_safety_gym/data/motions``.
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from hri_safety_gym.envs.human.limits import Peak, exceeded, frame_peaks
from hri_safety_gym.envs.human.motion import BallTaskMotion, HumanMotion, Table, TabulatedMotion
from hri_safety_gym.envs.human.segments import SEGMENTS, HumanDimensions
from hri_safety_gym.envs.human.skeleton import (
    JOINTS,
    HumanPose,
    _euler_yxz,
    skeleton_for,
)
from hri_safety_gym.envs.layouts import SETUPS
from hri_safety_gym.errors import MotionFileError, ParameterError, check_choice, check_range

MOTIONS_DIR = Path(__file__).resolve().parents[2] / "data" / "motions"
"""Folder of the motion files shipped with the package."""

FORMATS = (".bvh", ".csv", ".npz")
ENDPOINT_COLUMNS: tuple[str, ...] = tuple(
    f"{segment}_{end}_{axis}" for segment in SEGMENTS for end in ("p", "d") for axis in "xyz")
"""CSV columns of an end-point file: ``<Segment>_<p|d>_<x|y|z>`` (proximal / distal end, m)."""

_SIDED_NAMES = {  # segment part -> (MVN classic BVH name, common rig name)
    "Shoulder": ("Collar", "Shoulder"), "UpperArm": ("Shoulder", "Arm"),
    "ForeArm": ("Elbow", "ForeArm"), "Hand": ("Wrist", "Hand"), "UpperLeg": ("Hip", "UpLeg"),
    "LowerLeg": ("Knee", "Leg"), "Foot": ("Ankle", "Foot"), "Toe": ("Toe", "ToeBase")}
MVN_BVH_NAMES: dict[str, str] = {
    "Pelvis": "Hips", "L5": "Chest", "L3": "Chest2", "T12": "Chest3", "T8": "Chest4",
    "Neck": "Neck", "Head": "Head",
    **{f"{s}{part}": f"{s}{names[0]}" for s in ("Right", "Left")
       for part, names in _SIDED_NAMES.items()}}
"""Segment -> joint name in Xsens MVN's classic BVH export (a joint is named after the segment's
proximal joint: ``RightShoulder`` is the upper arm, ``RightCollar`` the shoulder segment)."""
COMMON_BVH_NAMES: dict[str, str] = {
    "Pelvis": "Hips", "L5": "Spine", "L3": "Spine1", "T12": "Spine2", "T8": "Spine3",
    "Neck": "Neck", "Head": "Head",
    **{f"{s}{part}": f"{s}{names[1]}" for s in ("Right", "Left")
       for part, names in _SIDED_NAMES.items()}}
"""Segment -> joint name of common (Mixamo/CMU-like) rigs with four spine joints."""
BVH_MAPPINGS: dict[str, dict[str, str]] = {
    "segments": {s: s for s in SEGMENTS}, "mvn": MVN_BVH_NAMES, "common": COMMON_BVH_NAMES}
"""The built-in BVH name mappings, tried in this order."""

_MAIN_CHILD = {"Pelvis": "L5", "L5": "L3", "L3": "T12", "T12": "T8", "T8": "Neck",
               "Neck": "Head",
               **{f"{s}{a}": f"{s}{b}" for s in ("Right", "Left")
                  for a, b in (("Shoulder", "UpperArm"), ("UpperArm", "ForeArm"),
                               ("ForeArm", "Hand"), ("UpperLeg", "LowerLeg"),
                               ("LowerLeg", "Foot"), ("Foot", "Toe"))}}
# the segment's "bone": toward this child's joint (leaves: toward the BVH end site)

_BVH_AXES = {"y": np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
             "z": np.eye(3)}  # file axes -> ours (x ahead, y left, z up); Y-up: (z, x, y)
_RATE_COMMENT = re.compile(r"rate_hz\s*[=:]\s*(\S+)")
_RUL, _LUL = SEGMENTS.index("RightUpperLeg"), SEGMENTS.index("LeftUpperLeg")


def _rz(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _heading(hips_right: np.ndarray, hips_left: np.ndarray) -> float:
    """Facing yaw (rad) of a body whose hip joint centres are given (its left is +y at yaw 0)."""
    left = hips_left - hips_right
    return math.atan2(-left[0], left[1])


def place(endpoints: np.ndarray, root_position: np.ndarray, root_yaw: float) -> np.ndarray:
    """Move a recording (F, 23, 2, 3) rigidly (about z, along the floor) so that its first
    frame's root (the floor point below the midpoint of the hip joint centres, the upper legs'
    proximal ends) is at ``root_position`` (m; z offsets the floor) and its heading is
    ``root_yaw`` (rad)."""
    first = endpoints[0]
    mid = 0.5 * (first[_RUL, 0] + first[_LUL, 0])
    turn = _rz(root_yaw - _heading(first[_RUL, 0], first[_LUL, 0]))
    shift = np.asarray(root_position, dtype=float) - turn @ np.array([mid[0], mid[1], 0.0])
    return endpoints @ turn.T + shift


class ReplayMotion(TabulatedMotion):
    """A recorded motion: frames of segment end points at a fixed rate, interpolated by cubic
    Hermite with central-difference velocities (Catmull-Rom), so ``velocities(t)`` is the
    derivative of ``endpoints(t)``. Past the end the last frame is held (zero velocity), or
    with ``loop`` the recording repeats, its first frame following the last one frame later.

    The frames are checked against the human limits
    (:func:`~hri_safety_gym.envs.human.limits.frame_peaks`, both arms): palm speed and
    acceleration, the speed of every end point of the arms' segments and, when the frames' joint
    angles are known, the shoulder ranges. :attr:`exceedances` lists the limits broken."""

    def __init__(self, endpoints: np.ndarray, rate: float, loop: bool = False,
                 source: str = "<array>", allow_superhuman: bool = False,
                 angles: np.ndarray | None = None, dims: HumanDimensions | None = None) -> None:
        """
        Args:
            endpoints: (F, 23, 2, 3) world end points (m), F >= 2, at ``rate`` (Hz).
            loop: repeat the recording instead of holding its last frame.
            source: names the recording in errors.
            allow_superhuman: replay frames beyond the human limits (marked in
                :attr:`superhuman`) instead of refusing them.
            angles: (F, N_JOINTS) joint angles (rad) of the frames, when the recording has them
                (their shoulder angles are checked too).
            dims: the human's body dimensions (its palm offset).

        Raises:
            MotionFileError: frames of the wrong shape, too few or not finite, a bad rate.
            ParameterError: frames beyond the human limits without ``allow_superhuman`` (naming
                each limit broken: the frame's index and time, the point, its value, the
                limit).
        """
        e = np.asarray(endpoints, dtype=float)
        if e.ndim != 4 or e.shape[1:] != (len(SEGMENTS), 2, 3):
            raise MotionFileError(f"{source}: end points must have shape (frames, 23, 2, 3), "
                                  f"got {e.shape}")
        if len(e) < 2:
            raise MotionFileError(f"{source}: too few frames ({len(e)}); at least 2 needed")
        _check_finite(source, e.reshape(len(e), -1))
        if not (isinstance(rate, int | float | np.number) and math.isfinite(rate) and rate > 0):
            raise MotionFileError(f"{source}: rate must be a finite number > 0 (Hz), got "
                                  f"{rate!r}")
        if not isinstance(allow_superhuman, bool):
            raise ParameterError(f"allow_superhuman must be True or False, got "
                                 f"{allow_superhuman!r}")
        self.source, self.rate, self.loop, self.n_frames = source, float(rate), loop, len(e)
        self.exceedances: tuple[Peak, ...] = exceeded(frame_peaks(
            e, self.rate, skeleton_for(dims), angles=angles, periodic=loop))
        """The human limits the frames break (empty: none)."""
        if self.exceedances and not allow_superhuman:
            raise ParameterError(f"{source}: beyond the human limits: {self.limit_report()}; "
                                 "pass allow_superhuman=True to replay it anyway (marked as "
                                 "superhuman)")
        self.table = Table.central(e, 1.0 / self.rate, periodic=loop)

    @property
    def superhuman(self) -> bool:
        """The frames break a human limit (replayed by ``allow_superhuman=True``)."""
        return bool(self.exceedances)

    def limit_report(self) -> str:
        """The human limits the frames break, one ``"; "``-separated clause each (empty: none)."""
        return "; ".join(p.describe(self.rate) for p in self.exceedances)

    @property
    def duration(self) -> float:
        """Length of the recording (s), first to last frame; ``inf`` if it loops."""
        return float("inf") if self.loop else (self.n_frames - 1) / self.rate

    @classmethod
    def from_file(cls, path: str | Path, root_position: ArrayLike = (0.0, 0.0, 0.0),
                  root_yaw: float = 0.0, rate: float | None = None, loop: bool = False,
                  mapping: Mapping[str, str] | None = None, bvh_scale: float = 0.01,
                  bvh_up: str = "y", dims: HumanDimensions | None = None,
                  allow_superhuman: bool = False) -> ReplayMotion:
        """Read a BVH, CSV or NPZ recording (see ``docs/human_motion.md``).

        Args:
            path: the file; its suffix (.bvh, .csv, .npz) selects the reader. A bare name of a
                file in :data:`MOTIONS_DIR` is found there.
            root_position, root_yaw: where the human stands (m; rad about z). Joint-angle files
                put the skeleton's root there; end-point and BVH recordings are moved rigidly so
                their first frame's root and heading are there (:func:`place`).
            rate: frame rate (Hz); overrides the rate stored in the file (BVH ``Frame Time``,
                NPZ ``rate``, CSV ``# rate_hz = ...``); needed when the file has none.
            loop: repeat the recording instead of holding its last frame.
            mapping: BVH only: segment name -> BVH joint name for all 23 segments (default:
                the first of :data:`BVH_MAPPINGS` that the file matches).
            bvh_scale: BVH only: metres per file unit (0.01: Xsens and most exports are in cm).
            bvh_up: BVH only: the file's vertical axis, "y" (BVH convention) or "z".
            dims: body dimensions of the human (joint-angle files, and BVH capsule shapes).
            allow_superhuman: replay a recording beyond the human limits, marked
                (:attr:`superhuman`), instead of refusing it.

        Raises:
            MotionFileError: naming the file and what is wrong with it.
            ParameterError: the recording breaks a human limit (and ``allow_superhuman`` is
                False), naming the frame, the point, its value and the limit.
        """
        path = _resolve(path)
        name = str(path)
        if rate is not None and not (math.isfinite(float(rate)) and float(rate) > 0):
            raise MotionFileError(f"{name}: rate must be > 0 (Hz), got {rate!r}")
        suffix = path.suffix.lower()
        file_rate: float | None
        if suffix == ".bvh":
            recorded, file_rate = _read_bvh(path, mapping, bvh_scale, bvh_up, dims)
            kind = "endpoints"
        elif suffix == ".csv":
            kind, recorded, file_rate = _read_csv(path)
        else:
            kind, recorded, file_rate = _read_npz(path)
        frame_rate = rate if rate is not None else file_rate
        if frame_rate is None:
            raise MotionFileError(f"{name}: the file stores no frame rate; pass rate= (Hz)")
        angles = None
        if kind == "angles":
            _check_finite(name, recorded)
            angles = recorded
            endpoints = skeleton_for(dims).segment_endpoints(
                recorded, np.asarray(root_position, dtype=float), root_yaw)
        else:
            if recorded.ndim != 4 or recorded.shape[1:] != (len(SEGMENTS), 2, 3):
                raise MotionFileError(f"{name}: end points must have shape (frames, 23, 2, 3), "
                                      f"got {recorded.shape}")
            _check_finite(name, recorded.reshape(len(recorded), -1))
            endpoints = place(recorded, root_position, root_yaw)
        return cls(endpoints, frame_rate, loop=loop, source=name,
                   allow_superhuman=allow_superhuman, angles=angles, dims=dims)


# ---------------------------------------------------------------------- readers
def _resolve(path: str | Path) -> Path:
    p = Path(path)
    if not p.exists() and p.parent == Path(".") and (MOTIONS_DIR / p).exists():
        p = MOTIONS_DIR / p
    if p.suffix.lower() not in FORMATS:
        raise MotionFileError(f"{p}: unknown motion file format {p.suffix!r}; supported: "
                              f"{', '.join(FORMATS)}")
    if not p.is_file():
        raise MotionFileError(f"{p}: no such file")
    return p


def _check_finite(name: str, frames: np.ndarray) -> None:
    """Raise if a (F, k) table has a non-finite value, naming the first frame and column."""
    bad = np.argwhere(~np.isfinite(frames))
    if len(bad):
        raise MotionFileError(f"{name}: non-finite value {frames[tuple(bad[0])]} at frame "
                              f"{bad[0][0]}, value {bad[0][1]} ({len(bad)} in all)")


def _angle_table(name: str, columns: list[str], values: np.ndarray) -> np.ndarray:
    """(F, N_JOINTS) angles in JOINTS order from named columns."""
    unknown = [c for c in columns if c not in JOINTS]
    if unknown:
        raise MotionFileError(f"{name}: unknown joints {unknown}; valid: {', '.join(JOINTS)}")
    missing = [j for j in JOINTS if j not in columns]
    if missing:
        raise MotionFileError(f"{name}: missing joint columns {missing}")
    return values[:, [columns.index(j) for j in JOINTS]]


def _read_csv(path: Path) -> tuple[str, np.ndarray, float | None]:
    name = str(path)
    rate, header, rows = None, None, []
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as err:
        raise MotionFileError(f"{name}: cannot read the file ({err})") from None
    for number, line in enumerate(lines, start=1):
        text = line.strip()
        if not text:
            continue
        if text.startswith("#"):
            match = _RATE_COMMENT.search(text)
            if match:
                try:
                    rate = float(match.group(1))
                except ValueError:
                    raise MotionFileError(f"{name}: line {number}: bad rate "
                                          f"{match.group(1)!r}") from None
            continue
        cells = [c.strip() for c in text.split(",")]
        if header is None:
            header = cells
            continue
        if len(cells) != len(header):
            raise MotionFileError(f"{name}: line {number} has {len(cells)} values, the header "
                                  f"{len(header)} columns")
        try:
            rows.append([float(c) for c in cells])
        except ValueError:
            raise MotionFileError(f"{name}: line {number}: not a number in {cells}") from None
    if header is None:
        raise MotionFileError(f"{name}: no header line (column names)")
    if len(set(header)) != len(header):
        raise MotionFileError(f"{name}: duplicate columns "
                              f"{sorted({c for c in header if header.count(c) > 1})}")
    values = np.array(rows, dtype=float).reshape(len(rows), len(header))
    if len(values) < 2:
        raise MotionFileError(f"{name}: too few frames ({len(values)}); at least 2 needed")
    if set(header) & set(ENDPOINT_COLUMNS):
        unknown = [c for c in header if c not in ENDPOINT_COLUMNS]
        missing = [c for c in ENDPOINT_COLUMNS if c not in header]
        if unknown or missing:
            raise MotionFileError(f"{name}: end-point columns: missing {missing[:6]}"
                                  f"{' ...' if len(missing) > 6 else ''} ({len(missing)}), "
                                  f"unknown {unknown}")
        order = [header.index(c) for c in ENDPOINT_COLUMNS]
        return "endpoints", values[:, order].reshape(len(values), len(SEGMENTS), 2, 3), rate
    return "angles", _angle_table(name, header, values), rate


def _read_npz(path: Path) -> tuple[str, np.ndarray, float | None]:
    name = str(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
    except (OSError, ValueError) as err:
        raise MotionFileError(f"{name}: not a readable NPZ file ({err})") from None
    kinds = [k for k in ("endpoints", "angles") if k in arrays]
    if len(kinds) != 1:
        raise MotionFileError(f"{name}: needs exactly one of the arrays 'endpoints' and "
                              f"'angles', found {sorted(arrays)}")
    rate = None
    if "rate" in arrays:
        if arrays["rate"].size != 1:
            raise MotionFileError(f"{name}: 'rate' must be one number (Hz)")
        rate = float(arrays["rate"].reshape(()))
    values = np.asarray(arrays[kinds[0]], dtype=float)
    if len(values) < 2:
        raise MotionFileError(f"{name}: too few frames ({len(values)}); at least 2 needed")
    if kinds[0] == "endpoints":
        return "endpoints", values, rate
    joints = [str(j) for j in arrays["joints"]] if "joints" in arrays else list(JOINTS)
    if values.ndim != 2 or values.shape[1] != len(joints):
        raise MotionFileError(f"{name}: 'angles' must have shape (frames, {len(joints)}), got "
                              f"{values.shape}")
    return "angles", _angle_table(name, joints, values), rate


def _min_rotation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Smallest rotation taking unit vector ``a`` onto unit vector ``b``."""
    v, c = np.cross(a, b), float(a @ b)
    if c < -1.0 + 1e-9:  # opposite: half turn about an axis normal to a
        n = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
        n /= np.linalg.norm(n)
        return 2.0 * np.outer(n, n) - np.eye(3)
    k = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + k + k @ k / (1.0 + c)


def _select_mapping(name: str, joints: list[str], mapping: Mapping[str, str] | None
                    ) -> dict[str, str]:
    if mapping is not None:
        unmapped = [s for s in SEGMENTS if s not in mapping]
        absent = {s: j for s, j in mapping.items() if s in SEGMENTS and j not in joints}
        unknown = [s for s in mapping if s not in SEGMENTS]
        if unmapped or absent or unknown:
            raise MotionFileError(f"{name}: mapping: unmapped segments {unmapped}, joints not "
                                  f"in the file {absent}, unknown segments {unknown}")
        return dict(mapping)
    best, best_missing = "", list(SEGMENTS)
    for key, candidate in BVH_MAPPINGS.items():
        missing = [s for s in SEGMENTS if candidate[s] not in joints]
        if not missing:
            return candidate
        if len(missing) < len(best_missing):
            best, best_missing = key, missing
    expected = {s: BVH_MAPPINGS[best][s] for s in best_missing} if best else {}
    raise MotionFileError(
        f"{name}: cannot map the BVH joints onto the 23 segments; closest naming {best!r} lacks "
        f"{expected if best else 'every segment'} (segment: expected joint); the file has "
        f"joints {joints}; pass mapping={{segment: joint}} for all 23 segments")


def _read_bvh(path: Path, mapping: Mapping[str, str] | None, scale: float, up: str,
              dims: HumanDimensions | None) -> tuple[np.ndarray, float]:
    """(F, 23, 2, 3) end points (m, our axes, not yet placed) and the rate (Hz) of a BVH file.

    Each segment's capsule follows the world frame of its BVH joint. The capsule (the model's
    shape) is first turned by the smallest rotation that takes the model's rest-pose bone (the
    vector to the next joint down the chain, or to the capsule's distal end for Head, Hands,
    Toes) onto the file's rest-pose bone (to the mapped child joint, or the end site), and
    stretched along the bone to the file's bone length (not for the leaves), so a T-pose rest
    (Xsens MVN) and other limb lengths are followed.
    """
    import pybvh  # imported on first use: it loads matplotlib
    from pybvh.rotations import euler_to_rotmat

    name = str(path)
    scale = check_range("bvh_scale", scale, 0.0, 1e3, low_open=True)
    axes = _BVH_AXES[check_choice("BVH up axis", up, _BVH_AXES)]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            bvh = pybvh.read_bvh_file(path, world_up=f"+{up}")
    except (ValueError, IndexError, OSError) as err:
        raise MotionFileError(f"{name}: not a valid BVH file ({err})") from None
    nodes = [n for n in bvh.nodes if not n.is_end_site()]
    names = [n.name for n in nodes]
    chosen = _select_mapping(name, names, mapping)
    if bvh.frame_count < 2:
        raise MotionFileError(f"{name}: too few frames ({bvh.frame_count}); at least 2 needed")
    _check_finite(name, np.concatenate([bvh.root_pos, bvh.joint_angles.reshape(
        bvh.frame_count, -1)], axis=1))
    index = {n: i for i, n in enumerate(names)}
    parent = [index[n.parent.name] if n.parent is not None else -1 for n in nodes]
    offsets = np.array([n.offset for n in nodes]) * scale @ axes.T
    local = euler_to_rotmat(bvh.joint_angles, ["".join(n.rot_channels) for n in nodes])
    local = axes @ local @ axes.T
    frames = len(bvh.root_pos)
    rot, pos = np.empty((frames, len(nodes), 3, 3)), np.empty((frames, len(nodes), 3))
    rest = np.zeros((len(nodes), 3))
    for j, p in enumerate(parent):  # depth-first order: parents first
        if p < 0:
            rot[:, j], pos[:, j] = local[:, j], bvh.root_pos * scale @ axes.T
        else:
            rot[:, j] = rot[:, p] @ local[:, j]
            pos[:, j] = pos[:, p] + rot[:, p] @ offsets[j]
            rest[j] = rest[p] + offsets[j]
    ends = {n.name: np.asarray(c.offset) * scale @ axes.T for n in nodes
            for c in n.children if c.is_end_site()}
    sk = skeleton_for(dims)
    rest_origins = sk.frames(HumanPose.zeros())[1]
    axes_model = sk.dims.capsule_axes
    seg = {s: index[chosen[s]] for s in SEGMENTS}
    turn = _rz(-_heading(rest[seg["RightUpperLeg"]], rest[seg["LeftUpperLeg"]]))
    local_axes = np.empty((len(SEGMENTS), 2, 3))
    for i, s in enumerate(SEGMENTS):
        child = _MAIN_CHILD.get(s)
        if child is not None:
            ours = rest_origins[SEGMENTS.index(child)] - rest_origins[i]
            theirs = rest[seg[child]] - rest[seg[s]]
        else:
            ours, theirs = axes_model[i, 1], ends.get(chosen[s])
        shape = np.eye(3)
        if theirs is not None and np.linalg.norm(theirs) > 1e-9 and np.linalg.norm(ours) > 0:
            u, w = ours / np.linalg.norm(ours), turn @ theirs / np.linalg.norm(theirs)
            stretch = np.linalg.norm(theirs) / np.linalg.norm(ours) if child else 1.0
            shape = _min_rotation(u, w) @ (np.eye(3) + (stretch - 1.0) * np.outer(u, u))
        local_axes[i] = axes_model[i] @ (turn.T @ shape).T
    cols = [seg[s] for s in SEGMENTS]
    endpoints = pos[:, cols, None, :] + np.einsum("fsij,sej->fsei", rot[:, cols], local_axes)
    return endpoints, 1.0 / bvh.frame_time


# ---------------------------------------------------------------------- writers
def _frame_times(duration: float, rate: float) -> np.ndarray:
    rate = check_range("rate", rate, 0.0, 10000.0, low_open=True)
    n = max(round(check_range("duration", duration, 0.0, 3600.0, low_open=True) * rate), 2)
    return np.arange(n) / rate


def _angles_of(motion: HumanMotion, t: np.ndarray) -> np.ndarray:
    poses = getattr(motion, "poses", None)
    if poses is None:
        raise ParameterError(f"{type(motion).__name__} has no joint angles (poses(t)); write "
                             "its end points instead (kind='endpoints', CSV or NPZ)")
    return np.asarray(poses(t), dtype=float)


def write_motion(path: str | Path, motion: HumanMotion, duration: float, rate: float,
                 kind: str = "angles") -> Path:
    """Write ``duration`` s of ``motion`` sampled at ``rate`` (Hz), frames at ``k / rate``.

    The suffix of ``path`` selects the format: .csv or .npz with ``kind`` "angles" (joint
    angles in rad; the motion needs ``poses(t)``, as the scripted ones have) or "endpoints"
    (segment end points in m, from any motion), or .bvh (:func:`write_bvh`). The rate is stored
    in the file. Returns the path.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    check_choice("motion file format", suffix, FORMATS)
    if suffix == ".bvh":
        return write_bvh(path, motion, duration, rate)
    t = _frame_times(duration, rate)
    if check_choice("motion file kind", kind, ("angles", "endpoints")) == "angles":
        values, columns = _angles_of(motion, t), JOINTS
    else:
        values = np.stack([motion.endpoints(float(tk)) for tk in t])
        columns = ENDPOINT_COLUMNS
    if suffix == ".npz":
        arrays = {"angles": values, "joints": np.array(JOINTS)} if kind == "angles" else {
            "endpoints": values}
        with path.open("wb") as f:
            np.savez_compressed(f, rate=np.float64(rate), **arrays)
    else:
        with path.open("w") as f:
            f.write(f"# rate_hz = {rate:.9g}\n{','.join(columns)}\n")
            np.savetxt(f, values.reshape(len(t), -1), fmt="%.9g", delimiter=",")
    return path


def write_bvh(path: str | Path, motion: HumanMotion, duration: float, rate: float) -> Path:
    """Write ``duration`` s of a scripted ``motion`` (it needs ``poses(t)``, ``skeleton``,
    ``root_position`` and ``root_yaw``) at ``rate`` (Hz) as BVH (:func:`bvh_text`) with the
    model's rest pose (arms hanging) as the BVH rest pose."""
    path = Path(path)
    t = _frame_times(duration, rate)
    q = _angles_of(motion, t)
    sk = motion.skeleton
    rot, origin = sk.frames(q, motion.root_position, motion.root_yaw)
    local = sk.local_rotations(q)
    local[:, 0] = rot[:, 0]
    path.write_text(bvh_text(sk.dims.parents, sk.dims.joint_offsets, sk.dims.capsule_axes[:, 1],
                             origin[:, 0], local, 1.0 / rate))
    return path


def bvh_text(parents: np.ndarray, offsets: np.ndarray, tips: np.ndarray, root: np.ndarray,
             local: np.ndarray, frame_time: float) -> str:
    """BVH text of the 23 segments as joints named as :data:`SEGMENTS` (Y up, cm).

    Args (this project's axes, x ahead, y left, z up; m):
        parents: (23,) parent index of each segment (-1 for the root).
        offsets: (23, 3) joint of each segment in its parent's rest frame.
        tips: (23, 3) End Site of the leaf segments in their own frame (others ignored).
        root: (F, 3) world position of the root joint per frame.
        local: (F, 23, 3, 3) rotation of each segment relative to its parent (the root's:
            world), per frame.
        frame_time: s.

    Channels are ``Xrotation Zrotation Yrotation``: about our y, x, z axes, the
    ``Ry @ Rx @ Rz`` angles of ``skeleton.py`` (flexion, ab/adduction, axial rotation).
    """
    to_file = _BVH_AXES["y"].T * 100.0  # ours (m) -> file (cm, Y up)
    angles = np.degrees(_euler_yxz(local))
    children = {i: [c for c in range(len(parents)) if parents[c] == i]
                for i in range(len(parents))}
    lines, order = ["HIERARCHY"], []

    def vec(v: np.ndarray) -> str:
        return " ".join(f"{x:.6f}" for x in to_file @ v)

    def joint(i: int, depth: int) -> None:
        order.append(i)
        pad = "  " * depth
        lines.append(f"{pad}{'ROOT' if parents[i] < 0 else 'JOINT'} {SEGMENTS[i]}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}  OFFSET {vec(np.zeros(3) if parents[i] < 0 else offsets[i])}")
        position = "Xposition Yposition Zposition " if parents[i] < 0 else ""
        lines.append(f"{pad}  CHANNELS {6 if parents[i] < 0 else 3} {position}"
                     "Xrotation Zrotation Yrotation")
        for c in children[i]:
            joint(c, depth + 1)
        if not children[i]:
            lines.extend([f"{pad}  End Site", f"{pad}  {{", f"{pad}    OFFSET {vec(tips[i])}",
                          f"{pad}  }}"])
        lines.append(f"{pad}}}")

    joint(int(np.flatnonzero(np.asarray(parents) < 0)[0]), 0)
    lines += ["MOTION", f"Frames: {len(root)}", f"Frame Time: {frame_time:.9g}"]
    positions = root @ to_file.T
    for k in range(len(root)):
        values = [*positions[k], *angles[k, order].ravel()]
        lines.append(" ".join(f"{v:.6f}" for v in values))
    return "\n".join(lines) + "\n"


SHIPPED_CSV = "setup1_ball_task.csv"
SHIPPED_BVH = "setup1_ball_task.bvh"


def write_shipped_motions(directory: str | Path = MOTIONS_DIR) -> tuple[Path, Path]:
    """Make the motion files shipped in ``hri_safety_gym/data/motions``: one 4 s cycle of the
    scripted setup-1 ball task, as joint angles at 50 Hz (CSV) and as BVH at 25 Hz."""

    lay = SETUPS[0]
    motion = BallTaskMotion(lay.human_root, lay.human_yaw, lay.boxes, arms=lay.moving_arms)
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    return (write_motion(directory / SHIPPED_CSV, motion, 4.0, 50.0),
            write_bvh(directory / SHIPPED_BVH, motion, 4.0, 25.0))


if __name__ == "__main__":
    for written in write_shipped_motions():
        print(f"wrote {written} ({written.stat().st_size} bytes)")
