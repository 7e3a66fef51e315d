"""HRP-4-like humanoid robot built in code with dm_control PyMJCF.

The figures come from Kaneko et al., "Humanoid robot HRP-4 - Humanoid robotics platform with
lightweight and slim body", IROS 2011, and Kawada Industries' public HRP-4 specification pages;
every number and every assumption is listed in ``envs/assets/robot/README.md``.

Frames: the model's origin is on the floor (z = 0) between the feet; the robot faces +x, its left is
+y, z is up. At q = 0 the robot stands upright with the arms hanging straight down and every body
frame is aligned with the model frame, so the joint axes below are also world axes at q = 0.

Kinematic chain (fixed legs and pelvis, 16 commanded joints, optional neck)::

    pelvis (fixed) -> chest_pitch (y) -> chest_yaw (z) -> torso
    torso -> neck_yaw (z) -> neck_pitch (y) -> head               (joints only if neck=True)
    torso -> {r,l}_shoulder_pitch (y) -> _shoulder_roll (x) -> _shoulder_yaw (z) -> upper arm
          -> _elbow_pitch (y) -> forearm -> _wrist_yaw (z) -> _wrist_pitch (y) -> _wrist_roll (x)
          -> hand

Signs: a positive pitch turns +z towards +x (bends forward), so a negative shoulder or elbow pitch
lifts the arm or forearm forwards; a positive roll turns -z towards +y, i.e. it swings a hanging
right arm inwards and a hanging left arm outwards (hence the mirrored roll ranges); a positive yaw
turns +x towards +y.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from dm_control import mjcf

from hri_safety_gym.errors import check_range

MODEL_NAME = "hrp4"
SIDES = ("r", "l")
ARM_JOINT_TYPES = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow_pitch", "wrist_yaw",
                   "wrist_pitch", "wrist_roll")
CHEST_JOINTS = ("chest_pitch", "chest_yaw")
ARM_JOINTS = {side: tuple(f"{side}_{jt}" for jt in ARM_JOINT_TYPES) for side in SIDES}
COMMANDED_JOINTS = CHEST_JOINTS + ARM_JOINTS["r"] + ARM_JOINTS["l"]
NECK_JOINTS = ("neck_yaw", "neck_pitch")
END_EFFECTORS = ("r_ee", "l_ee")
SOLE_SITES = ("r_sole", "l_sole")
REPRESENTATIVE_POINTS = tuple(f"p_{j}" for j in COMMANDED_JOINTS) + END_EFFECTORS


def _deg(low: float, high: float) -> tuple[float, float]:
    return (math.radians(low), math.radians(high))


def _kind(joint: str) -> str:
    """Joint type without the side prefix: "r_elbow_pitch" -> "elbow_pitch"."""
    return joint[2:] if joint[:2] in ("r_", "l_") else joint


# Joint ranges (rad), sources in envs/assets/robot/README.md; the left arm mirrors the right
# arm's roll and yaw.
_ARM_RANGES_DEG = {"shoulder_pitch": (-147.0, 60.0), "shoulder_roll": (-89.0, 10.0),
                   "shoulder_yaw": (-92.0, 92.0), "elbow_pitch": (-123.0, 2.0),
                   "wrist_yaw": (-92.0, 92.0), "wrist_pitch": (-41.0, 41.0),
                   "wrist_roll": (-92.0, 92.0)}
_MIRRORED = ("shoulder_roll", "shoulder_yaw", "wrist_yaw", "wrist_roll")
JOINT_RANGES: dict[str, tuple[float, float]] = {
    "chest_pitch": _deg(-12.0, 30.0), "chest_yaw": _deg(-35.0, 35.0),
    "neck_yaw": _deg(-70.0, 70.0), "neck_pitch": _deg(-30.0, 25.0),
    **{f"r_{k}": _deg(lo, hi) for k, (lo, hi) in _ARM_RANGES_DEG.items()},
    **{f"l_{k}": _deg(-hi, -lo) if k in _MIRRORED else _deg(lo, hi)
       for k, (lo, hi) in _ARM_RANGES_DEG.items()},
}

# Joint speed limits (rad/s): arm figures as in envs/assets/robot/README.md; chest and
# neck are assumptions.
_SPEEDS = {"chest_pitch": 2.0, "chest_yaw": 2.0, "neck_yaw": 3.0, "neck_pitch": 3.0,
           "shoulder_pitch": 2.96, "shoulder_roll": 2.05, "shoulder_yaw": 2.94,
           "elbow_pitch": 2.65, "wrist_yaw": 4.12, "wrist_pitch": 4.12, "wrist_roll": 4.12}
JOINT_SPEED_LIMITS: dict[str, float] = {j: _SPEEDS[_kind(j)] for j in JOINT_RANGES}

# Joint axes in the parent body frame (= model frame at q = 0).
_AXES = {"pitch": (0.0, 1.0, 0.0), "roll": (1.0, 0.0, 0.0), "yaw": (0.0, 0.0, 1.0)}

# Servo model per joint type: (armature kg m^2, kp N m/rad, kv N m s/rad), kp = I w^2 and
# kv = 2 zeta w I (2 significant digits) with I the joint-space inertia in the home pose
# (armature included), w = 220 rad/s and zeta = 0.8: a ramp target lags by kv/kp = 7.3 ms.
# The armatures (reflected rotor inertia of the harmonic drives) are assumptions (README).
_SERVO = {"chest_pitch": (0.3, 100000.0, 730.0), "chest_yaw": (0.3, 44000.0, 320.0),
          "neck_yaw": (0.02, 1100.0, 8.3), "neck_pitch": (0.02, 1900.0, 14.0),
          "shoulder_pitch": (0.1, 18000.0, 130.0), "shoulder_roll": (0.1, 15000.0, 110.0),
          "shoulder_yaw": (0.05, 5500.0, 40.0), "elbow_pitch": (0.05, 5800.0, 42.0),
          "wrist_yaw": (0.02, 990.0, 7.2), "wrist_pitch": (0.02, 1100.0, 8.1),
          "wrist_roll": (0.02, 1100.0, 8.1)}

# Actuator torque limits (N m). HRP-4's are not public; these are assumptions of the size of its
# lightweight arm drives (README), so that a blocked arm pushes with a bounded force instead of
# whatever the servo gains would demand against a kinematic human.
TORQUE_LIMITS: dict[str, float] = {"chest_pitch": 150.0, "chest_yaw": 100.0, "neck_yaw": 5.0,
                                   "neck_pitch": 5.0}
for _side in SIDES:
    TORQUE_LIMITS.update({f"{_side}_shoulder_pitch": 60.0, f"{_side}_shoulder_roll": 60.0,
                          f"{_side}_shoulder_yaw": 30.0, f"{_side}_elbow_pitch": 40.0,
                          f"{_side}_wrist_yaw": 10.0, f"{_side}_wrist_pitch": 10.0,
                          f"{_side}_wrist_roll": 10.0})

# Body masses (kg), total 39 kg (Kaneko et al. 2011); the split is an assumption (README).
_ARM_MASSES = {"shoulder_pitch_link": 0.4, "shoulder_roll_link": 0.3, "upper_arm": 1.0,
                "forearm": 0.7, "wrist_yaw_link": 0.1, "wrist_pitch_link": 0.1, "hand": 0.5}
LINK_MASSES: dict[str, float] = {
    "pelvis": 16.4, "waist": 1.0, "torso": 13.9, "neck": 0.3, "head": 1.2,
    **{f"{side}_{link}": m for side in SIDES for link, m in _ARM_MASSES.items()},
}
# Shares of the fixed base's mass (pelvis and both legs).
_BASE_SHARES = {"pelvis": 4.0, "thigh": 3.0, "shank": 2.0, "foot": 1.2}

# Capsule radii (m), assumptions sized to HRP-4's slim body (README).
_R = {"pelvis": 0.085, "thigh": 0.06, "shank": 0.05, "foot": 0.035, "waist": 0.09, "torso": 0.105,
      "shoulder_bar": 0.07, "neck": 0.04, "head": 0.08, "shoulder": 0.055, "upper_arm": 0.045,
      "forearm": 0.04, "wrist": 0.04, "hand": 0.035}

# Radius of the robot's geometry around each representative point (m).
_POINT_PART = {"chest_pitch": "waist", "chest_yaw": "waist", "shoulder_pitch": "shoulder",
               "shoulder_roll": "shoulder", "shoulder_yaw": "shoulder", "elbow_pitch": "upper_arm",
               "wrist_yaw": "wrist", "wrist_pitch": "wrist", "wrist_roll": "wrist"}
POINT_RADII: dict[str, float] = {
    **{f"p_{j}": _R[_POINT_PART[_kind(j)]] for j in COMMANDED_JOINTS},
    **{ee: _R["hand"] for ee in END_EFFECTORS},
}

_HEAD_NECK_GAP = 0.02  # m between the neck joints and the bottom of the head
_GREY = (0.55, 0.57, 0.6, 1.0)
_WHITE = (0.92, 0.92, 0.94, 1.0)


@dataclass(frozen=True)
class RobotDimensions:
    """Link lengths and offsets of the robot (m); defaults are HRP-4's (README).

    Attributes:
        ankle_height: sole to ankle axis.
        shank: ankle to knee.
        thigh: knee to hip.
        hip_width: distance between the two hip (and foot) centres.
        hip_to_chest: hip axis up to the chest pitch/yaw joints.
        chest_to_shoulder: chest joints up to the shoulder joints.
        shoulder_width: distance between the two shoulder joint centres.
        upper_arm: shoulder to elbow.
        forearm: elbow to wrist.
        hand: wrist to finger base (the end-effector point).
        shoulder_to_neck: shoulder joints up to the neck joints.
        neck_to_head_top: neck joints up to the top of the head.
        foot_length: length of the sole.
    """

    ankle_height: float = 0.093
    shank: float = 0.341
    thigh: float = 0.358
    hip_width: float = 0.175
    hip_to_chest: float = 0.095
    chest_to_shoulder: float = 0.338
    shoulder_width: float = 0.34
    upper_arm: float = 0.283
    forearm: float = 0.234
    hand: float = 0.111
    shoulder_to_neck: float = 0.075
    neck_to_head_top: float = 0.21
    foot_length: float = 0.23

    def __post_init__(self) -> None:
        for f in fields(self):
            check_range(f"RobotDimensions.{f.name}", getattr(self, f.name), 0.01, 1.0)
        # the head sits above the neck joints; the hanging arms clear the torso capsule
        check_range("RobotDimensions.neck_to_head_top", self.neck_to_head_top,
                    2 * _R["head"] + _HEAD_NECK_GAP, 1.0)
        check_range("RobotDimensions.shoulder_width", self.shoulder_width,
                    2 * (_R["upper_arm"] + _R["torso"]), 1.0)

    @property
    def hip_height(self) -> float:
        """Height of the hip axis above the floor (m)."""
        return self.ankle_height + self.shank + self.thigh

    @property
    def shoulder_height(self) -> float:
        """Height of the shoulder joints at q = 0 (m)."""
        return self.hip_height + self.hip_to_chest + self.chest_to_shoulder

    @property
    def height(self) -> float:
        """Standing height, floor to the top of the head (m)."""
        return self.shoulder_height + self.shoulder_to_neck + self.neck_to_head_top


def _capsules(body: mjcf.Element, mass: float, parts: dict[str, tuple]) -> None:
    """Add capsules (or spheres when both ends coincide) sharing ``mass`` (kg) by volume.

    ``parts`` maps a geom name to ``(radius, start, end)`` in the body frame (m).
    """
    def volume(r: float, a: tuple, b: tuple) -> float:
        return math.pi * r * r * (math.dist(a, b) + 4.0 * r / 3.0)

    total = sum(volume(*p) for p in parts.values())
    for name, (r, a, b) in parts.items():
        m = mass * volume(r, a, b) / total
        if a == b:
            body.add("geom", name=name, type="sphere", size=[r], pos=a, mass=m)
        else:
            body.add("geom", name=name, type="capsule", size=[r], fromto=[*a, *b], mass=m)


def _housing(body: mjcf.Element, mass: float, radius: float) -> None:
    """Give a geometry-less joint link the inertia of a solid sphere (kg, m) at its origin."""
    i = 0.4 * mass * radius * radius
    body.add("inertial", pos=[0, 0, 0], mass=mass, diaginertia=[i, i, i])


def _joint(body: mjcf.Element, name: str) -> None:
    """Add hinge ``name`` with its range and servo, and its representative-point site."""
    armature, kp, kv = _SERVO[_kind(name)]
    body.add("joint", name=name, type="hinge", axis=_AXES[name.rsplit("_", 1)[1]],
             range=JOINT_RANGES[name], armature=armature)
    root = body.root
    # Integrated-velocity servo (MuJoCo's intvelocity written as <general> so that it can act
    # early): the command is a joint velocity (rad/s, bounded by the speed limit); every physics
    # step integrates it into the activation, the position target, clamped to the joint range and
    # tracked within the same step by a PD servo (stiffness kp, velocity damping kv). The damping
    # is the actuator's, not the joint's, so the torque limit bounds the whole servo force and a
    # joint moving at its speed limit needs no torque to overcome it.
    speed = JOINT_SPEED_LIMITS[name]
    root.actuator.add("general", name=name, joint=name, dyntype="integrator", gainprm=[kp],
                      biastype="affine", biasprm=[0.0, -kp, -kv], ctrlrange=(-speed, speed),
                      actlimited=True, actrange=JOINT_RANGES[name], actearly=True,
                      forcelimited=True, forcerange=(-TORQUE_LIMITS[name], TORQUE_LIMITS[name]))
    if f"p_{name}" in POINT_RADII:
        body.add("site", name=f"p_{name}", pos=[0, 0, 0], size=[POINT_RADII[f"p_{name}"]])


def _add_base(root: mjcf.RootElement, d: RobotDimensions) -> mjcf.Element:
    """Fixed pelvis and legs; returns the pelvis body (frame on the hip axis)."""
    pelvis = root.worldbody.add("body", name="pelvis", pos=[0, 0, d.hip_height])
    hy = d.hip_width / 2
    parts = {"pelvis": (_R["pelvis"], (0.0, -hy + 0.02, 0.03), (0.0, hy - 0.02, 0.03))}
    shares = {"pelvis": _BASE_SHARES["pelvis"]}
    for side, y in (("r", -hy), ("l", hy)):
        knee, ankle = -d.thigh, -d.thigh - d.shank
        sole = -d.hip_height
        parts[f"{side}_thigh"] = (_R["thigh"], (0.0, y, 0.0), (0.0, y, knee))
        parts[f"{side}_shank"] = (_R["shank"], (0.0, y, knee), (0.0, y, ankle))
        foot_z = sole + _R["foot"]
        parts[f"{side}_foot"] = (_R["foot"], (-0.3 * d.foot_length + _R["foot"], y, foot_z),
                                 (0.7 * d.foot_length - _R["foot"], y, foot_z))
        shares.update({f"{side}_thigh": _BASE_SHARES["thigh"],
                       f"{side}_shank": _BASE_SHARES["shank"],
                       f"{side}_foot": _BASE_SHARES["foot"]})
        pelvis.add("site", name=f"{side}_sole", pos=[0, y, sole], size=[0.01])
    total = sum(shares.values())
    for name, part in parts.items():
        _capsules(pelvis, LINK_MASSES["pelvis"] * shares[name] / total, {name: part})
    return pelvis


def _add_arm(torso: mjcf.Element, side: str, d: RobotDimensions, shoulder_z: float) -> None:
    """One 7-DOF arm attached to the torso (frame at the chest joints)."""
    y = d.shoulder_width / 2 * (-1.0 if side == "r" else 1.0)
    m = LINK_MASSES
    b = torso.add("body", name=f"{side}_shoulder_pitch_link", pos=[0, y, shoulder_z])
    _joint(b, f"{side}_shoulder_pitch")
    _capsules(b, m[b.name], {f"{side}_shoulder": (_R["shoulder"], (0.0, 0.0, 0.0),
                                                  (0.0, 0.0, 0.0))})
    b = b.add("body", name=f"{side}_shoulder_roll_link")
    _joint(b, f"{side}_shoulder_roll")
    _housing(b, m[b.name], _R["shoulder"])
    b = b.add("body", name=f"{side}_upper_arm")
    _joint(b, f"{side}_shoulder_yaw")
    _capsules(b, m[b.name], {f"{side}_upper_arm": (_R["upper_arm"], (0.0, 0.0, -0.04),
                                                   (0.0, 0.0, -d.upper_arm))})
    b = b.add("body", name=f"{side}_forearm", pos=[0, 0, -d.upper_arm])
    _joint(b, f"{side}_elbow_pitch")
    _capsules(b, m[b.name], {f"{side}_forearm": (_R["forearm"], (0.0, 0.0, 0.0),
                                                 (0.0, 0.0, -d.forearm))})
    b = b.add("body", name=f"{side}_wrist_yaw_link", pos=[0, 0, -d.forearm])
    _joint(b, f"{side}_wrist_yaw")
    _housing(b, m[b.name], _R["wrist"])
    b = b.add("body", name=f"{side}_wrist_pitch_link")
    _joint(b, f"{side}_wrist_pitch")
    _housing(b, m[b.name], _R["wrist"])
    b = b.add("body", name=f"{side}_hand")
    _joint(b, f"{side}_wrist_roll")
    _capsules(b, m[b.name], {f"{side}_hand": (_R["hand"], (0.0, 0.0, -0.01),
                                              (0.0, 0.0, -d.hand))})
    b.add("site", name=f"{side}_ee", pos=[0, 0, -d.hand], size=[POINT_RADII[f"{side}_ee"]])


def build_robot(neck: bool = False, dims: RobotDimensions | None = None) -> mjcf.RootElement:
    """Build the HRP-4-like robot as a PyMJCF model named ``"hrp4"``.

    Args:
        neck: add the neck yaw/pitch joints and actuators (the head is rigid on the torso
            otherwise; its mass and geometry are the same either way).
        dims: link lengths (m); HRP-4's by default.

    Returns:
        The model; attach it to a scene with ``scene.attach(robot)`` (names then carry the prefix
        ``"hrp4/"``). It sets ``compiler angle="radian"`` and, for the servo gains, the physics
        timestep 0.002 s and the ``implicitfast`` integrator; ``attach`` copies both into the
        scene's ``<option>`` (overriding the scene's values) and rejects a scene in degrees.
    """
    d = dims or RobotDimensions()
    root = mjcf.RootElement(model=MODEL_NAME)
    root.compiler.angle = "radian"
    root.option.timestep = 0.002
    root.option.integrator = "implicitfast"
    root.default.geom.set_attributes(contype=1, conaffinity=2, condim=3, rgba=_WHITE)
    root.default.site.set_attributes(type="sphere", group=3, rgba=(0.9, 0.2, 0.2, 0.4))

    pelvis = _add_base(root, d)
    waist = pelvis.add("body", name="waist", pos=[0, 0, d.hip_to_chest])
    _joint(waist, "chest_pitch")
    _capsules(waist, LINK_MASSES["waist"],
              {"waist": (_R["waist"], (0.0, -0.02, 0.0), (0.0, 0.02, 0.0))})
    torso = waist.add("body", name="torso")
    _joint(torso, "chest_yaw")
    shoulder_z = d.chest_to_shoulder
    bar_y = d.shoulder_width / 2 - _R["shoulder"]
    _capsules(torso, LINK_MASSES["torso"], {
        "torso": (_R["torso"], (0.0, 0.0, 0.09), (0.0, 0.0, shoulder_z - 0.1)),
        "shoulder_bar": (_R["shoulder_bar"], (-0.005, -bar_y, shoulder_z - 0.01),
                         (-0.005, bar_y, shoulder_z - 0.01)),
    })
    neck_body = torso.add("body", name="neck", pos=[0, 0, shoulder_z + d.shoulder_to_neck])
    head = neck_body.add("body", name="head")
    if neck:
        _joint(neck_body, "neck_yaw")
        _joint(head, "neck_pitch")
    _capsules(neck_body, LINK_MASSES["neck"],
              {"neck": (_R["neck"], (0.0, 0.0, -0.06), (0.0, 0.0, 0.03))})
    top = d.neck_to_head_top - _R["head"]
    _capsules(head, LINK_MASSES["head"],
              {"head": (_R["head"], (0.01, 0.0, _R["head"] + _HEAD_NECK_GAP), (0.01, 0.0, top))})
    for side in SIDES:
        _add_arm(torso, side, d, shoulder_z)
    for body in root.find_all("body"):
        if body.name != "pelvis":
            body.gravcomp = 1
    for geom in root.find_all("geom"):
        if geom.name.endswith(("thigh", "shank", "upper_arm", "forearm", "neck", "waist")):
            geom.rgba = _GREY
    return root


def home_configuration(neck: bool = False) -> dict[str, float]:
    """Standing pose with the forearms about horizontal above a 0.70 m table (rad).

    Every angle is strictly inside its joint range; the hands are about 0.45 m in front of the
    chest axis, about 0.95 m above the floor.
    """
    q = {"chest_pitch": 0.05, "chest_yaw": 0.0}
    for side, sign in (("r", -1.0), ("l", 1.0)):
        q.update({f"{side}_shoulder_pitch": -0.35, f"{side}_shoulder_roll": 0.12 * sign,
                  f"{side}_shoulder_yaw": 0.0, f"{side}_elbow_pitch": -1.25,
                  f"{side}_wrist_yaw": 0.0, f"{side}_wrist_pitch": 0.0, f"{side}_wrist_roll": 0.0})
    if neck:
        q.update({"neck_yaw": 0.0, "neck_pitch": 0.0})
    return q
