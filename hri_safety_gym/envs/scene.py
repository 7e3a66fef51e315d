"""Compose robot, human, tables and props into one MuJoCo scene with dm_control PyMJCF.

The robot is attached with ``attach()`` at the world origin (its names get the prefix ``hrp4/``).
The human's 23 segments are mocap bodies, which MuJoCo accepts only as direct children of the world
body; an attachment frame is a body, so the human's bodies are added to the scene's world body by
:func:`hri_safety_gym.envs.human.body.add_human` instead, under the prefix ``human/``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from dm_control import mjcf

from hri_safety_gym.envs.human.body import add_human
from hri_safety_gym.envs.human.segments import HumanDimensions
from hri_safety_gym.envs.layouts import TABLE_HEIGHT, Table
from hri_safety_gym.envs.robot import build_robot

PHYSICS_TIMESTEP = 0.002
"""Physics step (s)."""

DISTANCE_MARGIN = 0.5
"""Robot-human pairs closer than this (m) are measured once per control step (see
:meth:`hri_safety_gym.envs.simulation.Simulation.measure`)."""

ROBOT_PREFIX = "hrp4/"
HUMAN_PREFIX = "human_"

_TABLE_RGBA = (0.62, 0.47, 0.33, 1.0)
_BOX_RGBA = (0.25, 0.45, 0.75, 1.0)
_TARGET_RGBA = (0.1, 0.8, 0.2, 0.45)


@dataclass(frozen=True)
class SceneSpec:
    """What a scene contains (m, rad; world = robot frame).

    Attributes:
        tables: table tops at ``TABLE_HEIGHT``.
        boxes: (b, 3) centres of the tops of the human's boxes.
        targets: (t, 3) the robot's targets (drawn as translucent spheres, no collision).
        human_dims: the human's body dimensions.
        neck: whether the robot's neck joints exist.
    """

    tables: Sequence[Table] = ()
    boxes: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    targets: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    human_dims: HumanDimensions = field(default_factory=HumanDimensions)
    neck: bool = False


def _visual(body: mjcf.Element, **kwargs) -> mjcf.Element:
    """A geom that never collides (tables and props do not take part in the contact model)."""
    return body.add("geom", contype=0, conaffinity=0, **kwargs)


def build_scene(spec: SceneSpec) -> mjcf.RootElement:
    """The MJCF model of a scene: floor, light, cameras, tables, props, robot and human."""
    root = mjcf.RootElement(model="hri_scene")
    root.option.timestep = PHYSICS_TIMESTEP
    root.option.integrator = "implicitfast"
    root.visual.headlight.ambient = (0.35, 0.35, 0.35)
    root.visual.headlight.diffuse = (0.5, 0.5, 0.5)
    getattr(root.visual, "global").offwidth = 1280
    getattr(root.visual, "global").offheight = 960
    root.asset.add("texture", name="grid", type="2d", builtin="checker", width=256, height=256,
                   rgb1=(0.82, 0.82, 0.8), rgb2=(0.72, 0.72, 0.7))
    root.asset.add("material", name="floor", texture="grid", texrepeat=(8, 8))
    world = root.worldbody
    _visual(world, name="floor", type="plane", size=(4, 4, 0.05), material="floor")
    world.add("light", name="key", pos=(0.5, -1.5, 3.0), dir=(-0.1, 0.4, -1.0),
              diffuse=(0.7, 0.7, 0.7), castshadow=True)
    world.add("camera", name="overview", mode="targetbody", target="overview_target",
              pos=(1.97, -1.97, 2.0))
    world.add("body", name="overview_target", pos=(0.25, -0.3, 0.9))
    world.add("camera", name="top", pos=(0.2, -0.2, 3.6), xyaxes=(1, 0, 0, 0, 1, 0))
    for i, table in enumerate(spec.tables):
        (cx, cy), (hx, hy) = table.center, table.half_size
        _visual(world, name=f"table{i}", type="box", size=(hx, hy, 0.02),
                pos=(cx, cy, TABLE_HEIGHT - 0.02), rgba=_TABLE_RGBA)
        for j, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
            _visual(world, name=f"table{i}_leg{j}", type="cylinder",
                    size=(0.02, (TABLE_HEIGHT - 0.04) / 2),
                    pos=(cx + sx * (hx - 0.04), cy + sy * (hy - 0.04), (TABLE_HEIGHT - 0.04) / 2),
                    rgba=_TABLE_RGBA)
    for i, top in enumerate(np.asarray(spec.boxes, dtype=float)):
        height = top[2] - TABLE_HEIGHT
        _visual(world, name=f"box{i}", type="box", size=(0.05, 0.05, height / 2),
                pos=(top[0], top[1], TABLE_HEIGHT + height / 2), rgba=_BOX_RGBA)
    for i, target in enumerate(np.asarray(spec.targets, dtype=float)):
        world.add("site", name=f"target{i}", type="sphere", size=(0.025,), pos=target,
                  rgba=_TARGET_RGBA)
    root.attach(build_robot(neck=spec.neck))
    add_human(root, spec.human_dims, prefix=HUMAN_PREFIX)
    return root
