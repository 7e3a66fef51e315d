"""One entry point for the env's ``human=`` keyword: :func:`make_motion`."""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping, Sequence
from dataclasses import fields
from pathlib import Path
from types import MappingProxyType

import numpy as np

from hri_safety_gym.envs.human import HUMAN_KINDS
from hri_safety_gym.envs.human.motion import BallTaskMotion, HumanMotion, absent_human
from hri_safety_gym.envs.human.replay import ReplayMotion
from hri_safety_gym.envs.human.stochastic import StochasticBallTaskMotion, StochasticHumanParams
from hri_safety_gym.envs.layouts import ROBOT_TARGETS
from hri_safety_gym.errors import ParameterError, UnknownNameError, check_choice

_SET_BY_THE_ENV = frozenset({"self", "root_position", "root_yaw", "boxes", "arms", "arm",
                             "default_target", "path", "overrides", "idle_pose"})
"""Arguments of the motion classes that the env (its layout) supplies, not the user."""


def _keywords(function: Callable[..., object]) -> tuple[str, ...]:
    return tuple(name for name, p in inspect.signature(function).parameters.items()
                 if name not in _SET_BY_THE_ENV
                 and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY))


HUMAN_KEYWORDS: Mapping[str, tuple[str, ...]] = MappingProxyType({
    "scripted": _keywords(BallTaskMotion.__init__),
    "stochastic": (*_keywords(StochasticBallTaskMotion.__init__),
                   *(f.name for f in fields(StochasticHumanParams))),
    "replay": _keywords(ReplayMotion.from_file),
    "none": (),
})
"""The keyword arguments of the env that each ``human=`` kind takes (read from the signatures of
its motion class: :class:`~hri_safety_gym.envs.human.motion.BallTaskMotion`,
:class:`~hri_safety_gym.envs.human.stochastic.StochasticBallTaskMotion` with the fields of
:class:`~hri_safety_gym.envs.human.stochastic.StochasticHumanParams`,
:meth:`~hri_safety_gym.envs.human.replay.ReplayMotion.from_file`); ``motion_file=`` is an env
keyword of "replay"."""


def check_human_keywords(kind: str, params: Mapping[str, object],
                         accepted: Mapping[str, Sequence[str]] = HUMAN_KEYWORDS,
                         env_keywords: Sequence[str] = ()) -> None:
    """Check that every name in ``params`` is a keyword of ``human=kind``.

    Args:
        kind: the chosen human (a key of ``accepted``).
        params: the keyword arguments meant for the human's motion.
        accepted: the keywords of each human kind the env offers (default
            :data:`HUMAN_KEYWORDS`; an env with fewer kinds or keywords passes its own).
        env_keywords: the env's own keywords, listed in the error of an unknown name.

    Raises:
        ParameterError: a keyword of another human kind (the message names that kind and lists
            what ``kind`` accepts).
        UnknownNameError: a keyword no human kind takes (the valid ones are listed).
    """
    own = tuple(accepted[kind])
    listed = ", ".join(own) if own else "no keywords"
    for name in params:
        if name in own:
            continue
        every = {**HUMAN_KEYWORDS, **accepted}
        owners = [k for k, names in every.items() if k != kind and name in names]
        if owners:
            of = " and ".join(f"human={k!r}" + ("" if k in accepted else " (not offered here)")
                              for k in owners)
            raise ParameterError(f"{name} is a parameter of {of}, not of human={kind!r}; "
                                 f"human={kind!r} accepts {listed}")
        raise UnknownNameError(f"keyword argument (with human={kind!r})", name,
                               (*env_keywords, *own))


def make_motion(kind: str, *, root_position: np.ndarray, root_yaw: float,
                boxes: np.ndarray | None = None, arms: Sequence[str] = ("right",),
                robot_targets: np.ndarray | None = None, motion_file: str | Path | None = None,
                idle_pose: Mapping[str, float] | None = None, **params: object) -> HumanMotion:
    """The human's motion for a setup.

    Args:
        kind: "scripted" (:class:`~hri_safety_gym.envs.human.motion.BallTaskMotion`, the
            metronome ball task), "none" (no human:
            :func:`~hri_safety_gym.envs.human.motion.absent_human`), "stochastic"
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
        idle_pose: joint angles (rad) of the idle arm over the rest pose ("scripted",
            "stochastic"; the layout's).
        params: keyword arguments of the chosen class (e.g. ``period=``, ``irruption_rate=``,
            ``loop=``, ``rate=``).

    Raises:
        UnknownNameError: ``kind`` is not one of :data:`HUMAN_KINDS` (they are listed).
        ParameterError: a missing or superfluous argument for the kind, or a bad value.
        UnknownNameError: a keyword in ``params`` that no kind takes.
        MotionFileError: the recording cannot be read.
    """
    check_choice("human behaviour", kind, HUMAN_KINDS)
    check_human_keywords(kind, params)
    if (motion_file is None) == (kind == "replay"):
        raise ParameterError("motion_file is needed for human='replay' and only for it, got "
                             f"human={kind!r}, motion_file={motion_file!r}")
    if kind == "replay":
        return ReplayMotion.from_file(motion_file, root_position, root_yaw, **params)
    if kind == "none":
        return absent_human()
    if boxes is None:
        raise ParameterError(f"human={kind!r} needs boxes (the ball task's three box tops, m)")
    if kind == "scripted":
        return BallTaskMotion(root_position, root_yaw, boxes, arms=arms, idle_pose=idle_pose,
                              **params)
    if len(arms) != 1:
        raise ParameterError(f"human='stochastic' moves one arm, got arms={tuple(arms)!r}")
    targets = ROBOT_TARGETS if robot_targets is None else robot_targets
    centroid = np.asarray(targets, dtype=float).reshape(-1, 3).mean(axis=0)
    return StochasticBallTaskMotion(root_position, root_yaw, boxes, arm=arms[0],
                                    default_target=centroid, idle_pose=idle_pose, **params)
