"""The 23 segments of the Xsens MVN body model, their ISO/TS 15066 body regions and dimensions.

Every segment is a capsule. Its frame has its origin at the segment's proximal joint and, in the
rest pose (standing upright, arms hanging, palms facing the thighs), the axes of the body: x
forward, y to the body's left, z up. The skeleton (``skeleton.py``) rotates these frames; the
capsule axis is a fixed pair of points in the segment frame.

Sources (numbers at the reference stature H0 = 1.741 m and mass 73 kg, then scaled):

- Lengths and mass fractions: de Leva P. (1996) "Adjustments to Zatsiorsky-Seluyanov's segment
  inertia parameters", J. Biomech. 29(9):1223-1230, Table 4 (males).
- Ankle, shoulder and hip-joint heights, shoulder and hip widths, hand length: the body-segment
  proportions of Winter D.A. (2009) "Biomechanics and Motor Control of Human Movement", Fig. 4.1.
- Radii: equivalent circles of approximate 50th-percentile male circumferences, or half the
  depth for the trunk (rounded ANSUR-type figures, see ``assets/human/README.md``).
- Segment names and order: Xsens MVN user manual, segment list.
- Body regions: ISO/TS 15066:2016 Annex A, Table A.2.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np

from hri_safety_gym.errors import check_choice, check_range

SEGMENTS: tuple[str, ...] = (
    "Pelvis", "L5", "L3", "T12", "T8", "Neck", "Head",
    "RightShoulder", "RightUpperArm", "RightForeArm", "RightHand",
    "LeftShoulder", "LeftUpperArm", "LeftForeArm", "LeftHand",
    "RightUpperLeg", "RightLowerLeg", "RightFoot", "RightToe",
    "LeftUpperLeg", "LeftLowerLeg", "LeftFoot", "LeftToe",
)
"""Xsens MVN segment names in MVN order (index i of every (23, ...) array)."""

REGIONS: tuple[str, ...] = (
    "skull_forehead", "face", "neck", "back_shoulders", "chest", "abdomen", "pelvis",
    "upper_arm", "lower_arm", "hand_fingers", "thigh_knee", "lower_leg",
)
"""ISO/TS 15066 Annex A body regions (``face`` has no segment of its own: see ``Head``)."""

_SIDE_REGIONS = {"Shoulder": "back_shoulders", "UpperArm": "upper_arm", "ForeArm": "lower_arm",
                 "Hand": "hand_fingers", "UpperLeg": "thigh_knee", "LowerLeg": "lower_leg",
                 "Foot": "lower_leg", "Toe": "lower_leg"}

SEGMENT_REGIONS: dict[str, str] = {
    "Pelvis": "pelvis", "L5": "abdomen", "L3": "abdomen", "T12": "chest", "T8": "chest",
    "Neck": "neck", "Head": "skull_forehead",
    **{f"{side}{part}": region for side in ("Right", "Left")
       for part, region in _SIDE_REGIONS.items()},
}
"""ISO/TS 15066 body region of each segment; the Head capsule covers skull and face."""

SIDES: tuple[str, ...] = ("right", "left")

H0 = 1.741
"""de Leva's male reference stature (m)."""
M0 = 73.0
"""de Leva's male reference mass (kg)."""

# de Leva (1996) Table 4, males: segment length (m) between the landmarks named, mass (% of body).
_DE_LEVA_LENGTH = {"head": 0.2033, "upper_trunk": 0.1707, "middle_trunk": 0.2155,
                   "lower_trunk": 0.1457, "upper_arm": 0.2817, "forearm": 0.2689, "hand": 0.0862,
                   "thigh": 0.4222, "shank": 0.4340, "foot": 0.2581}
_DE_LEVA_MASS = {"head": 6.94, "upper_trunk": 15.96, "middle_trunk": 16.33, "lower_trunk": 11.17,
                 "upper_arm": 2.71, "forearm": 1.62, "hand": 0.61, "thigh": 14.16, "shank": 4.33,
                 "foot": 1.37}
_HAND_COM = 0.7900  # de Leva: hand centre of mass at 79.0 % of wrist -> 3rd metacarpale head


class _Row(NamedTuple):
    parent: str | None
    joint: tuple[float, float, float]  # proximal joint in the parent frame, rest pose (m)
    axis: tuple[tuple[float, float, float], tuple[float, float, float]]  # capsule axis (m)
    radius: float  # m
    group: str  # de Leva segment whose mass this segment shares (split by capsule volume)


def _reference_rows() -> dict[str, _Row]:
    """Skeleton and capsules of the reference man (H0, M0), right side mirrored to the left."""
    L = _DE_LEVA_LENGTH
    ankle = 0.039 * H0  # Winter: ankle joint height
    hip = ankle + L["shank"] + L["thigh"]  # 0.924 m = 0.531 H0 (Winter: 0.530 H0)
    # de Leva's trunk (hip joint centres to C7) and head (C7 to vertex) lengths add up to 82 mm
    # less than the standing vertex height over the hips; they are stretched by one factor
    # (1.111) so the model's stature is the given height. Winter's C7 (0.870 H0) then agrees.
    k = (H0 - hip) / (L["lower_trunk"] + L["middle_trunk"] + L["upper_trunk"] + L["head"])
    pelvis = 2.0 / 3.0 * k * L["lower_trunk"]  # hip joint centres -> L5/S1 (assumption)
    l5 = k * L["lower_trunk"] - pelvis  # L5/S1 -> L3/L4 (navel level, de Leva's OMPH)
    lumbar = 0.5 * k * L["middle_trunk"]  # L3 and T12 halves of OMPH -> xiphoid
    t8 = k * L["upper_trunk"]  # xiphoid level (T9/T8) -> C7/T1
    neck = 0.45 * k * L["head"]  # C7/T1 -> C1/skull (ear level, 0.93 H0)
    head = k * L["head"] - neck
    t8_z = hip + pelvis + l5 + 2 * lumbar  # height of the T9/T8 joint
    shoulder_root = (0.0, -0.012 * H0, 0.825 * H0 - t8_z)  # T8/shoulder joint, in T8 frame
    gh = (0.0, -0.100 * H0, 0.800 * H0 - t8_z)  # gleno-humeral joint (below acromion 0.818 H0)
    clavicle = tuple(g - s for g, s in zip(gh, shoulder_root, strict=True))
    hand_len = 0.108 * H0  # Winter: wrist -> finger tip
    heel_to_ankle = 0.19 * L["foot"]  # assumption: ankle 19 % of the foot length ahead of the heel
    ball = 0.73 * L["foot"] - heel_to_ankle  # metatarsal heads 73 % along the foot (assumption)
    toe_tip = L["foot"] - heel_to_ankle
    r = {"pelvis": 0.120, "lumbar": 0.115, "t8": 0.120, "neck": 0.380 / (2 * np.pi),
         "head": 0.567 / (2 * np.pi), "shoulder": 0.055, "upper_arm": 0.300 / (2 * np.pi),
         "forearm": 0.230 / (2 * np.pi), "hand": 0.215 / (2 * np.pi),
         "thigh": 0.490 / (2 * np.pi), "shank": 0.300 / (2 * np.pi), "foot": 0.035, "toe": 0.025}
    o = (0.0, 0.0, 0.0)
    foot_z = r["foot"] - ankle  # foot capsule axis height, relative to the ankle
    toe_z = r["toe"] - r["foot"]
    rows = {
        # Pelvis and T8: capsules across the body (half hip breadth 0.18 m, half chest breadth
        # 0.165 m, radius half the depth), the others along the body axis.
        "Pelvis": _Row(None, (0.0, 0.0, hip), ((0.0, -0.06, 0.03), (0.0, 0.06, 0.03)),
                       r["pelvis"], "lower_trunk"),
        "L5": _Row("Pelvis", (0.0, 0.0, pelvis), (o, (0.0, 0.0, l5)), r["lumbar"],
                   "lower_trunk"),
        "L3": _Row("L5", (0.0, 0.0, l5), (o, (0.0, 0.0, lumbar)), r["lumbar"], "middle_trunk"),
        "T12": _Row("L3", (0.0, 0.0, lumbar), (o, (0.0, 0.0, lumbar)), r["lumbar"],
                    "middle_trunk"),
        "T8": _Row("T12", (0.0, 0.0, lumbar), ((0.0, -0.045, 0.025), (0.0, 0.045, 0.025)),
                   r["t8"], "upper_trunk"),
        "Neck": _Row("T8", (0.0, 0.0, t8), (o, (0.0, 0.0, neck)), r["neck"], "head"),
        # Head: from 2 cm in front of C1 up to the vertex less the radius.
        "Head": _Row("Neck", (0.0, 0.0, neck),
                     ((0.02, 0.0, 0.0), (0.02, 0.0, head - r["head"])), r["head"], "head"),
        "RightShoulder": _Row("T8", shoulder_root, (o, clavicle), r["shoulder"], "upper_trunk"),
        "RightUpperArm": _Row("RightShoulder", clavicle, (o, (0.0, 0.0, -L["upper_arm"])),
                              r["upper_arm"], "upper_arm"),
        "RightForeArm": _Row("RightUpperArm", (0.0, 0.0, -L["upper_arm"]),
                             (o, (0.0, 0.0, -L["forearm"])), r["forearm"], "forearm"),
        "RightHand": _Row("RightForeArm", (0.0, 0.0, -L["forearm"]),
                          (o, (0.0, 0.0, r["hand"] - hand_len)), r["hand"], "hand"),
        "RightUpperLeg": _Row("Pelvis", (0.0, -0.050 * H0, 0.0), (o, (0.0, 0.0, -L["thigh"])),
                              r["thigh"], "thigh"),
        "RightLowerLeg": _Row("RightUpperLeg", (0.0, 0.0, -L["thigh"]),
                              (o, (0.0, 0.0, -L["shank"])), r["shank"], "shank"),
        "RightFoot": _Row("RightLowerLeg", (0.0, 0.0, -L["shank"]),
                          ((r["foot"] - heel_to_ankle, 0.0, foot_z), (ball, 0.0, foot_z)),
                          r["foot"], "foot"),
        "RightToe": _Row("RightFoot", (ball, 0.0, foot_z),
                         ((0.0, 0.0, toe_z), (toe_tip - ball - r["toe"], 0.0, toe_z)), r["toe"],
                         "foot"),
    }
    for name in list(rows):
        if name.startswith("Right"):
            row = rows[name]
            parent = row.parent.replace("Right", "Left") if row.parent else None
            rows[name.replace("Right", "Left")] = row._replace(
                parent=parent, joint=_mirror(row.joint),
                axis=(_mirror(row.axis[0]), _mirror(row.axis[1])))
    return {name: rows[name] for name in SEGMENTS}


def _mirror(p: tuple[float, float, float]) -> tuple[float, float, float]:
    return (p[0], -p[1], p[2])


_REFERENCE = _reference_rows()


class SegmentDimensions(NamedTuple):
    """One segment's capsule: axis length (m), radius (m), mass (kg), ISO/TS 15066 region."""

    length: float
    radius: float
    mass: float
    region: str


@dataclass(frozen=True)
class HumanDimensions:
    """Body dimensions of a 50th-percentile adult male, scaled to ``height`` and ``mass``.

    Lengths scale with ``height / 1.741``; radii with ``sqrt((mass / 73) / (height / 1.741))``
    (geometric scaling at constant density); masses are de Leva's fractions of ``mass``.

    Attributes:
        height: standing height, floor to vertex (m), in [1.2, 2.2].
        mass: body mass (kg), in [30, 200].
    """

    height: float = H0
    mass: float = M0

    def __post_init__(self) -> None:
        object.__setattr__(self, "height", check_range("height", self.height, 1.2, 2.2))
        object.__setattr__(self, "mass", check_range("mass", self.mass, 30.0, 200.0))

    @property
    def length_scale(self) -> float:
        """Factor on every length relative to the reference man."""
        return self.height / H0

    @property
    def radius_scale(self) -> float:
        """Factor on every radius relative to the reference man."""
        return float(np.sqrt(self.mass / M0 / self.length_scale))

    @cached_property
    def parents(self) -> np.ndarray:
        """(23,) index of each segment's parent segment, -1 for the Pelvis (root)."""
        return _frozen([SEGMENTS.index(r.parent) if r.parent else -1
                        for r in _REFERENCE.values()], dtype=int)

    @cached_property
    def joint_offsets(self) -> np.ndarray:
        """(23, 3) proximal joint of each segment in its parent's frame (m); the Pelvis row is the
        hip-joint-centre point above the root on the floor."""
        return _frozen(np.array([r.joint for r in _REFERENCE.values()]) * self.length_scale)

    @cached_property
    def capsule_axes(self) -> np.ndarray:
        """(23, 2, 3) capsule axis end points (proximal, distal) in each segment's frame (m)."""
        return _frozen(np.array([r.axis for r in _REFERENCE.values()]) * self.length_scale)

    @cached_property
    def lengths(self) -> np.ndarray:
        """(23,) capsule axis lengths (m)."""
        return _frozen(np.linalg.norm(np.diff(self.capsule_axes, axis=1)[:, 0], axis=-1))

    @cached_property
    def radii(self) -> np.ndarray:
        """(23,) capsule radii (m)."""
        return _frozen(np.array([r.radius for r in _REFERENCE.values()]) * self.radius_scale)

    @cached_property
    def masses(self) -> np.ndarray:
        """(23,) segment masses (kg): de Leva's fractions, shared by capsule volume where one de
        Leva segment covers several MVN segments (trunk, head and neck, foot and toe)."""
        volume = np.pi * self.radii**2 * (self.lengths + 4.0 / 3.0 * self.radii)
        groups = [r.group for r in _REFERENCE.values()]
        m = np.empty(len(SEGMENTS))
        for group, percent in _DE_LEVA_MASS.items():
            members = [i for i, g in enumerate(groups) if g == group]
            # de Leva's limb fractions are per side: a group of left and right segments gets two
            sides = 2 if all(SEGMENTS[i].startswith(("Right", "Left")) for i in members) else 1
            share = sides * volume[members] / volume[members].sum()
            m[members] = share * percent / 100.0 * self.mass
        return _frozen(m)

    @property
    def palm_offset(self) -> float:
        """Distance of the palm centre (de Leva's hand centre of mass) from the wrist along the
        hand's capsule axis (m)."""
        return _HAND_COM * _DE_LEVA_LENGTH["hand"] * self.length_scale

    @property
    def hip_height(self) -> float:
        """Height of the hip joint centres (pelvis origin) above the floor when standing (m)."""
        return float(self.joint_offsets[0, 2])

    def segment(self, name: str) -> SegmentDimensions:
        """Length, radius, mass and region of the segment ``name`` (one of :data:`SEGMENTS`)."""
        i = segment_index(name)
        return SegmentDimensions(float(self.lengths[i]), float(self.radii[i]),
                                 float(self.masses[i]), SEGMENT_REGIONS[name])


def segment_index(name: str) -> int:
    """Index of segment ``name`` in :data:`SEGMENTS`.

    Raises:
        UnknownNameError: listing the valid names.
    """
    return SEGMENTS.index(check_choice("human segment", name, SEGMENTS))


def _frozen(values: object, dtype: type = float) -> np.ndarray:
    arr: np.ndarray = np.array(values, dtype=dtype)
    arr.setflags(write=False)
    return arr
