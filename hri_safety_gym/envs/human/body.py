"""MJCF model of the human: one mocap body with one capsule per segment.

Each body ``<prefix><Segment>`` (MVN order, so mocap index i is ``SEGMENTS[i]`` in a human-only
model) carries one capsule geom of the same name whose axis is the body's local z axis from
``-L/2`` to ``+L/2`` (MuJoCo's capsule ``size = (radius, L/2)``). The body position is the midpoint
of the segment's capsule axis and its orientation takes local z onto the axis; rotation about the
axis is irrelevant for a capsule. The env writes ``data.mocap_pos`` / ``data.mocap_quat`` from
:func:`mocap_poses` once per control step: mocap bodies are driven kinematically and never yield to
the robot (the worst case for crushing), while MuJoCo still reports the contacts and their forces.

Human geoms have ``contype=2, conaffinity=1`` and the robot's ``contype=1, conaffinity=2``, so they
collide with the robot only (not with each other, the table or the floor).

MuJoCo requires mocap bodies to be direct children of the world body, which PyMJCF's ``attach()``
cannot give (it nests the attached model in a frame body): scenes add the human with
:func:`add_human` into their own root instead.
"""

from __future__ import annotations

import numpy as np
from dm_control import mjcf
from numpy.typing import ArrayLike

from hri_safety_gym.envs.human.kernels import capsule_poses
from hri_safety_gym.envs.human.segments import SEGMENTS, HumanDimensions
from hri_safety_gym.envs.human.skeleton import HumanPose, skeleton_for

HUMAN_CONTYPE = 2
HUMAN_CONAFFINITY = 1
SKIN_RGBA = (0.85, 0.68, 0.55, 1.0)


def mocap_poses(endpoints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mocap poses of the capsule bodies from segment end points.

    Args:
        endpoints: (..., n, 2, 3) capsule axis end points (proximal, distal) (m).

    Returns:
        pos (..., n, 3): axis midpoints (m); quat (..., n, 4): MuJoCo (w, x, y, z) unit quaternions
        of the shortest rotation taking z onto the axis direction (see
        :func:`~hri_safety_gym.envs.human.kernels.capsule_poses`).
    """
    endpoints = np.ascontiguousarray(endpoints, dtype=float)
    if endpoints.ndim == 3:   # one body (the env's every step): no reshaping
        return capsule_poses(endpoints)
    lead = endpoints.shape[:-2]
    pos, quat = capsule_poses(endpoints.reshape(-1, 2, 3))
    return pos.reshape(*lead, 3), quat.reshape(*lead, 4)


def add_human(root: mjcf.RootElement, dims: HumanDimensions | None = None, *, prefix: str = "",
              pose: HumanPose | None = None, root_position: ArrayLike = (0.0, 0.0, 0.0),
              root_yaw: float = 0.0, rgba: tuple[float, float, float, float] = SKIN_RGBA,
              ) -> list[mjcf.Element]:
    """Add the 23 mocap capsule bodies to ``root``'s world body and return them (MVN order).

    Args:
        root: the model to add to (a scene, or a fresh model in :func:`build_human`).
        dims: body dimensions (default: the 1.741 m, 73 kg reference man).
        prefix: prepended to the body and geom names (PyMJCF names cannot contain "/").
        pose, root_position, root_yaw: initial placement written into the bodies' pos/quat
            (default standing at the origin facing +x); the env overrides it through the mocap
            arrays.
        rgba: geom colour.
    """
    dims = dims if dims is not None else HumanDimensions()
    pose = pose if pose is not None else HumanPose.standing()
    endpoints = skeleton_for(dims).segment_endpoints(pose, root_position, root_yaw)
    pos, quat = mocap_poses(endpoints)
    bodies = []
    for i, name in enumerate(SEGMENTS):
        body = root.worldbody.add("body", name=prefix + name, mocap=True, pos=pos[i],
                                  quat=quat[i])
        body.add("geom", name=prefix + name, type="capsule",
                 size=[dims.radii[i], 0.5 * dims.lengths[i]], mass=dims.masses[i],
                 contype=HUMAN_CONTYPE, conaffinity=HUMAN_CONAFFINITY, condim=3, rgba=rgba)
        bodies.append(body)
    return bodies


def build_human(dims: HumanDimensions | None = None) -> mjcf.RootElement:
    """A stand-alone MJCF model ``"human"`` holding only the 23 mocap capsule bodies."""
    root = mjcf.RootElement(model="human")
    add_human(root, dims)
    return root
