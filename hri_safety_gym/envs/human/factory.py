"""One entry point for the env's ``human=`` keyword: :func:`make_motion`."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hri_safety_gym.envs.human.motion import BallTaskMotion, HumanMotion
from hri_safety_gym.envs.human.replay import ReplayMotion
from hri_safety_gym.envs.human.stochastic import StochasticBallTaskMotion
from hri_safety_gym.envs.layouts import ROBOT_TARGETS
from hri_safety_gym.errors import ParameterError, check_choice

HUMAN_KINDS: tuple[str, ...] = ("scripted", "stochastic", "replay")
"""Valid values of the ``human=`` keyword."""


def make_motion(kind: str, *, root_position: np.ndarray, root_yaw: float,
                boxes: np.ndarray | None = None, arms: Sequence[str] = ("right",),
                robot_targets: np.ndarray | None = None, motion_file: str | Path | None = None,
                **params: object) -> HumanMotion:
    """The human's motion for a setup.

    Args:
        kind: "scripted" (:class:`~hri_safety_gym.envs.human.motion.BallTaskMotion`, the
            metronome ball task), "stochastic"
            (:class:`~hri_safety_gym.envs.human.stochastic.StochasticBallTaskMotion`, one
            moving arm) or "replay"
            (:meth:`~hri_safety_gym.envs.human.replay.ReplayMotion.from_file`).
        root_position: floor point below the hips (m); root_yaw: heading about z (rad).
        boxes: (3, 3) box tops (m), for "scripted" and "stochastic".
        arms: the moving arm(s) (one for "stochastic").
        robot_targets: (k, 3) robot targets (m); "stochastic" irruptions head for their
            centroid until the env reports the current target (default
            :data:`~hri_safety_gym.envs.layouts.ROBOT_TARGETS`).
        motion_file: the recording for "replay" (a path, or the name of a shipped file).
        params: keyword arguments of the chosen class (e.g. ``period=``, ``irruption_rate=``,
            ``loop=``, ``rate=``).

    Raises:
        UnknownNameError: ``kind`` is not one of :data:`HUMAN_KINDS` (they are listed).
        ParameterError: a missing or superfluous argument for the kind, or a bad value.
        MotionFileError: the recording cannot be read.
    """
    check_choice("human behaviour", kind, HUMAN_KINDS)
    if (motion_file is None) == (kind == "replay"):
        raise ParameterError("motion_file is needed for human='replay' and only for it, got "
                             f"human={kind!r}, motion_file={motion_file!r}")
    if kind == "replay":
        return ReplayMotion.from_file(motion_file, root_position, root_yaw, **params)
    if boxes is None:
        raise ParameterError(f"human={kind!r} needs boxes (the ball task's three box tops, m)")
    if kind == "scripted":
        return BallTaskMotion(root_position, root_yaw, boxes, arms=arms, **params)
    if len(arms) != 1:
        raise ParameterError(f"human='stochastic' moves one arm, got arms={tuple(arms)!r}")
    targets = ROBOT_TARGETS if robot_targets is None else robot_targets
    centroid = np.asarray(targets, dtype=float).reshape(-1, 3).mean(axis=0)
    return StochasticBallTaskMotion(root_position, root_yaw, boxes, arm=arms[0],
                                    default_target=centroid, **params)
