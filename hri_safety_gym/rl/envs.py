"""Env factory and wrappers for reinforcement learning on the ``HRISafety/*`` envs.

Nothing here imports torch or Stable-Baselines3. The training stack, innermost first, is::

    gym.make(env_id)  ->  [WithoutHuman]  ->  make_method(filter)  ->  SafetyMonitor
        ->  NormalizedVelocityAction  ->  [HideObservation]

so the policy acts in [-1, 1], the safety filter audits the rad/s command the policy asked for,
and the monitor sees the filter's reports.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from hri_safety_gym.envs.human.motion import StaticPose
from hri_safety_gym.errors import ParameterError, UnknownNameError, check_choice, check_range
from hri_safety_gym.methods import make_method, resolve_method
from hri_safety_gym.wrappers import SafetyMonitor

NO_HUMAN = "none"
"""``human="none"`` (handled here, not by the envs): the human stands still far from the robot,
see :class:`WithoutHuman`."""

TASK_ARM_JOINTS: tuple[int, ...] = tuple(range(9))
"""Indices (in ``COMMANDED_JOINTS`` order) of chest pitch, chest yaw and the 7 right-arm joints:
the joints that move the right end-effector of the scenario task."""


HUMAN_OBSERVATIONS: tuple[str, ...] = ("human_centres", "human_velocities", "min_distance")
"""The ``obs_layout`` entries that describe the human; ``hide_human=True`` zeroes them."""

FAR_AWAY = np.array([0.0, 20.0, 0.0])
"""Where :class:`WithoutHuman` puts the human's root (m, world): far beyond every detection
margin, so the min distance is infinite and no contact can occur."""


class NormalizedVelocityAction(gym.ActionWrapper, gym.utils.RecordConstructorArgs):
    """The policy acts in ``[-1, 1]^n``; the env gets joint velocities in rad/s.

    ``qdot[joints[i]] = action[i] * speed_fraction * limit[joints[i]]`` (rad/s, ``limit`` the
    env's joint speed limits, its action bounds); joints not in ``joints`` get 0 rad/s. The
    mapping is linear and exact: an action outside ``[-1, 1]`` raises ``ValueError`` instead of
    being clipped. Non-finite actions pass through unchanged, so a safety filter below replaces
    them by a stop (a bare env raises).

    Args:
        env: an env whose action space is the symmetric joint velocity box of ``HRISafety/*``.
        speed_fraction: fraction of the joint speed limits that an action of 1 commands, in
            (0, 1].
        joints: indices of the commanded joints the policy drives (default all).
    """

    def __init__(self, env: gym.Env, speed_fraction: float = 1.0,
                 joints: Sequence[int] | None = None) -> None:
        space = env.action_space
        if not isinstance(space, gym.spaces.Box) or not np.allclose(space.low, -space.high):
            raise ParameterError(f"NormalizedVelocityAction needs a symmetric Box action space, "
                                 f"got {space}")
        self.speed_fraction = check_range("speed_fraction", speed_fraction, 0.0, 1.0,
                                          low_open=True)
        n = space.shape[0]
        idx = tuple(range(n)) if joints is None else tuple(int(j) for j in joints)
        if not idx or len(set(idx)) != len(idx) or not all(0 <= j < n for j in idx):
            raise ParameterError(f"joints must be distinct indices in [0, {n}), got {joints!r}")
        gym.utils.RecordConstructorArgs.__init__(self, speed_fraction=speed_fraction,
                                                 joints=idx)
        gym.ActionWrapper.__init__(self, env)
        self.joints = idx
        self.high = space.high.astype(float)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (len(idx),), dtype=np.float32)

    def action(self, action: np.ndarray) -> np.ndarray:
        """The env's joint velocity command (rad/s) for a normalised ``action``."""
        return to_joint_velocities(action, self.high, self.speed_fraction, self.joints)


def to_joint_velocities(action: Any, high: np.ndarray, speed_fraction: float,
                        joints: Sequence[int]) -> np.ndarray:
    """Normalised ``action`` (len(joints),) in [-1, 1] -> joint velocities (rad/s) (len(high),).

    Raises:
        ValueError: a finite entry outside [-1, 1] (never clipped silently).
    """
    a = np.asarray(action, dtype=float).reshape(-1)
    if a.shape != (len(joints),):
        raise ParameterError(f"action must have shape ({len(joints)},), got {a.shape}")
    finite = np.isfinite(a)
    if np.any(np.abs(a[finite]) > 1.0 + 1e-6):
        j = int(np.argmax(np.where(finite, np.abs(a), 0.0)))
        raise ParameterError(f"normalised action[{j}] = {a[j]:.4f} is outside [-1, 1]")
    qdot = np.zeros(len(high), dtype=np.float32)
    idx = list(joints)
    qdot[idx] = (np.clip(a, -1.0, 1.0) * speed_fraction * high[idx]).astype(np.float32)
    return qdot


def hidden_indices(layout: dict[str, slice], names: Sequence[str]) -> np.ndarray:
    """Observation indices of the ``obs_layout`` entries ``names``.

    Raises:
        UnknownNameError: a name that is not in the layout (the message lists them).
    """
    return np.concatenate([np.arange(layout[check_choice("observation", n, tuple(layout))].start,
                                     layout[n].stop) for n in names]).astype(int)


class HideObservation(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Zeroes the observation entries ``names`` of ``env.unwrapped.obs_layout``.

    The shape stays (181,), so a policy trained blind to them can later be given them (its
    first-layer weights on them set to zero first). The default hides the human
    (:data:`HUMAN_OBSERVATIONS`): a reaching policy that cannot tell whether a human is there,
    whose safety is the filter's job.
    """

    def __init__(self, env: gym.Env, names: Sequence[str] = HUMAN_OBSERVATIONS) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, names=tuple(names))
        gym.ObservationWrapper.__init__(self, env)
        self.names = tuple(names)
        self.hidden_indices = hidden_indices(env.unwrapped.obs_layout, self.names)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        """``observation`` with the hidden entries set to 0."""
        out = np.array(observation, dtype=float, copy=True)
        out[..., self.hidden_indices] = 0.0
        return out


class ShiftObservation(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Subtracts a fixed ``offset`` from the observation entries ``indices``.

    The human's entries are world positions (m) near 1 m that hardly change while the human
    stands; a policy that starts to use them (first-layer weights zero) would have Adam move
    all 139 weights coherently, a bias shift of about 50 times the learning rate per step that
    wrecked the reaching skill within one rollout in a trial. Centred on the standing human
    (:func:`standing_offset`), they are about 0 until the human moves. :class:`~hri_safety_gym.
    rl.policy.RLPolicy` applies the same shift from ``training.json``.
    """

    def __init__(self, env: gym.Env, indices: Sequence[int], offset: Sequence[float]) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, indices=tuple(indices),
                                                 offset=tuple(offset))
        gym.ObservationWrapper.__init__(self, env)
        self.indices = np.asarray(indices, dtype=int)
        self.offset = np.asarray(offset, dtype=float)
        if self.indices.shape != self.offset.shape:
            raise ParameterError(f"indices and offset differ in length: {self.indices.shape} "
                                 f"vs {self.offset.shape}")

    def observation(self, observation: np.ndarray) -> np.ndarray:
        """``observation`` with ``offset`` subtracted at ``indices``."""
        out = np.array(observation, dtype=float, copy=True)
        out[..., self.indices] -= self.offset
        return out


def standing_offset(env_id: str, names: Sequence[str] = HUMAN_OBSERVATIONS,
                    seeds: Sequence[int] = (0, 1, 2, 3),
                    **env_kwargs: Any) -> tuple[np.ndarray, np.ndarray]:
    """The observation indices of the ``obs_layout`` entries ``names`` and their mean right after
    ``reset(seed)`` over ``seeds`` (the standing human at the start of an episode: positions in
    m, velocities 0, the min distance in m)."""
    env = make_eval_env(env_id, "none", **env_kwargs)
    try:
        idx = hidden_indices(env.unwrapped.obs_layout, names)
        first = [env.reset(seed=int(s))[0][idx] for s in seeds]
    finally:
        env.close()
    return idx, np.mean(first, axis=0)


class WithoutHuman(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """The human stands still, in the standing pose, 20 m away (:data:`FAR_AWAY`).

    The robot's task is unchanged; no distance is detected (``min_distance`` is ``inf``) and no
    contact can occur. The envs have no ``human="none"`` yet: this replaces
    ``env.unwrapped.motion`` by a :class:`~hri_safety_gym.envs.human.motion.StaticPose` before
    the first reset, for the "no human" training and evaluation runs.
    """

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)
        env.unwrapped.motion = StaticPose(root_position=FAR_AWAY)


MAKE_KEYWORDS: tuple[str, ...] = ("max_episode_steps",)
"""Keywords ``gym.make`` itself takes for any env: ``max_episode_steps`` replaces the id's
``TimeLimit`` (needed for episodes longer than the registered length, e.g. a preset's 30
placements)."""


def env_keywords(env_id: str) -> tuple[str, ...]:
    """The keyword arguments ``gym.make(env_id, ...)`` takes: its env class's own, those of
    every ``human=`` kind it offers (read from the classes; the env is not built) and
    :data:`MAKE_KEYWORDS`."""
    module, _, name = str(gym.spec(env_id).entry_point).partition(":")
    cls = getattr(importlib.import_module(module), name)
    names = list(cls.env_keywords()) + list(MAKE_KEYWORDS)
    for kind_keywords in cls.human_keywords.values():
        names += [k for k in kind_keywords if k not in names]
    return tuple(names)


def check_env_kwargs(env_id: str, env_kwargs: Mapping[str, Any]) -> None:
    """Check that every name in ``env_kwargs`` is a keyword of ``env_id``'s env (the values are
    checked by the env).

    Raises:
        UnknownNameError: a name the env does not take (the message lists those it takes).
    """
    valid = env_keywords(env_id)
    for name in env_kwargs:
        if name not in valid:
            raise UnknownNameError(f"env keyword of {env_id}", name, valid)


def make_eval_env(env_id: str, method: str = "none", **env_kwargs: Any) -> gym.Env:
    """``SafetyMonitor(make_method(method, gym.make(env_id, **env_kwargs)))``, rad/s actions.

    ``human="none"`` gives the env's default human replaced by :class:`WithoutHuman`.
    """

    without = env_kwargs.get("human") == NO_HUMAN
    if without:
        env_kwargs = {k: v for k, v in env_kwargs.items() if k != "human"}
    env = gym.make(env_id, **env_kwargs)
    if without:
        env = WithoutHuman(env)
    return SafetyMonitor(make_method(method, env))


def make_training_env(env_id: str, filter_name: str = "none", seed: int | None = None, *,
                      speed_fraction: float = 1.0, joints: Sequence[int] | None = None,
                      hidden: Sequence[str] = (), shift: tuple[Sequence[int], Sequence[float]]
                      | None = None, **env_kwargs: Any) -> gym.Env:
    """One training env: the safety filter inside, actions in [-1, 1], monitor metrics kept.

    The stack is ``[ShiftObservation](HideObservation(NormalizedVelocityAction(SafetyMonitor(
    make_method(filter_name, gym.make(env_id, **env_kwargs))))))`` (``HideObservation`` only
    when ``hidden`` names entries, ``ShiftObservation`` only with ``shift``): the policy's
    normalised action is mapped to joint velocities (rad/s), which
    the filter audits before the env runs them; the episode metrics land in
    ``info["hri_episode"]`` (the SafetyMonitor's key, clear of SB3's ``Monitor``).

    Args:
        env_id: a registered ``HRISafety/*`` id.
        filter_name: a method spec of :func:`hri_safety_gym.methods.make_method` ("none",
            "M-4", "GVM-SI", a registered name, ``package.module:attribute``, ...).
        seed: seeds the action and observation spaces (the episodes are seeded by ``reset``).
        speed_fraction: an action of 1 commands this fraction of the joint speed limits.
        joints: commanded-joint indices the policy drives (default all 16; the others get 0).
        hidden: ``obs_layout`` entries the policy does not see (zeroed, see
            :class:`HideObservation`).
        shift: ``(indices, offset)`` subtracted from the observation (:class:`ShiftObservation`).
        env_kwargs: the env's keyword arguments (``n_placements=``, ``max_episode_seconds=``,
            ``human=`` with the extra value "none", see :class:`WithoutHuman`).
    """

    resolve_method(filter_name)
    env = make_eval_env(env_id, filter_name, **env_kwargs)
    env = NormalizedVelocityAction(env, speed_fraction, joints)
    if hidden:
        env = HideObservation(env, hidden)
    if shift is not None:
        env = ShiftObservation(env, *shift)
    if seed is not None:
        env.action_space.seed(seed)
        env.observation_space.seed(seed)
    return env
