"""Load a trained policy with Stable-Baselines3's ``predict`` signature, and evaluate it."""

from __future__ import annotations

import json
import warnings
from contextlib import nullcontext
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from hri_safety_gym.errors import ParameterError
from hri_safety_gym.evaluation.rollout import steps
from hri_safety_gym.evaluation.workers import single_threaded_torch
from hri_safety_gym.rl.envs import make_eval_env, to_joint_velocities
from hri_safety_gym.rl.train import INFO_FILE
from hri_safety_gym.wrappers.monitor import STATS_KEY

SHIPPED_POLICY = Path(__file__).resolve().parents[1] / "data" / "policies" / "ppo_setup1" / \
    "model.zip"
"""The PPO reaching policy shipped with the package (see its ``README.md``)."""

ROBUST_POLICY = SHIPPED_POLICY.parents[1] / "ppo_m4_setup1" / "model.zip"
"""The shipped PPO policy that sees the human, fine-tuned from :data:`SHIPPED_POLICY` inside M-4
with the stochastic human (see its ``README.md``)."""

LAGRANGIAN_REACH6_POLICY = SHIPPED_POLICY.parents[1] / "ppo_lag_safereach6" / "model.zip"
"""A shipped PPO-Lagrangian model (with its cost critic) trained on ``HRISafety/SafeReach6-v0``
from :data:`SHIPPED_POLICY`: the initial policy of the SafeReach4 curriculum table (see its
``README.md``)."""


class Policy(Protocol):
    """Anything with Stable-Baselines3's ``predict`` that returns joint velocities (rad/s)."""

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """Action (rad/s) and recurrent state."""


class RLPolicy:
    """A saved SB3 model whose normalised actions are mapped back to joint velocities (rad/s).

    ``predict`` takes the env's observation (181,) or a batch (n, 181) (the entries the model was
    trained without, ``training.json``'s ``observation.hidden``, are zeroed; its
    ``observation.offset`` is subtracted at ``observation.offset_indices``) and returns joint
    velocity commands (16,) or (n, 16) in rad/s, within the joint speed limits, like
    :class:`~hri_safety_gym.baselines.TrajectoryPolicy`: it acts in the bare env or any filter
    stack of it.

    An observation with a non-finite entry the model sees (NaN or inf outside the hidden
    entries: a sensor fault) is not given to the model (its network would turn it into NaN
    actions, or torch would raise): ``predict`` returns a zero command (stand still) for it,
    and for a batch for each such row, sets :attr:`last_fault` to the reason and warns once
    per policy (``RuntimeWarning``). :attr:`last_fault` is None after a call whose
    observations were all finite.

    Attributes:
        model: the SB3 model (acts in [-1, 1]).
        info: the run record (``training.json``) of the model.
        last_fault: why the last ``predict`` returned zero commands, or None.
    """

    def __init__(self, model: Any, info: dict[str, Any]) -> None:
        self.model = model
        self.info = info
        action = info["action"]
        self.speed_fraction = float(action["speed_fraction"])
        self.joints = tuple(int(j) for j in action["joints"])
        self.high = np.asarray(action["high_rad_s"], dtype=float)
        observed = info.get("observation", {})
        self.hidden = np.asarray(observed.get("hidden_indices", []), dtype=int)
        self.offset_indices = np.asarray(observed.get("offset_indices", []), dtype=int)
        self.offset = np.asarray(observed.get("offset", []), dtype=float)
        self.last_fault: str | None = None
        self._warned = False

    def loop_state(self) -> np.ndarray:
        """None: a feed-forward model's deterministic action depends on the observation only."""
        return np.zeros(0)

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """Joint velocities (rad/s) for ``observation`` and the recurrent ``state``.

        A zero command (and :attr:`last_fault` set, a one-time warning) for an observation with
        a non-finite entry outside the hidden ones; the state is then returned unchanged.
        """
        observation = np.array(observation, dtype=float, copy=True)
        if self.hidden.size:
            observation[..., self.hidden] = 0.0
        if self.offset_indices.size:
            observation[..., self.offset_indices] -= self.offset
        batch = observation.ndim > 1
        rows = observation.reshape(-1, observation.shape[-1])
        bad = ~np.all(np.isfinite(rows), axis=1)
        self.last_fault = None
        commands = np.zeros((len(rows), len(self.high)), dtype=np.float32)
        if bad.any():
            self._fault(rows, bad)
            if bad.all():
                return (commands if batch else commands[0]), state
        good = ~bad
        if not batch or good.all():
            normalised, state = self.model.predict(observation, state, episode_start,
                                                   deterministic)
            normalised = np.asarray(normalised, dtype=float).reshape(len(rows), -1)
        else:   # a batch with some faulty rows: the model sees the good rows only
            start = None if episode_start is None else np.asarray(episode_start)[good]
            normalised = np.zeros((len(rows), len(self.joints)))
            normalised[good], state = self.model.predict(rows[good], state, start,
                                                         deterministic)
        for i in np.flatnonzero(good):
            commands[i] = to_joint_velocities(normalised[i], self.high, self.speed_fraction,
                                              self.joints)
        return (commands if batch else commands[0]), state

    def _fault(self, rows: np.ndarray, bad: np.ndarray) -> None:
        """Record (and, the first time, warn) why rows ``bad`` of ``rows`` get zero commands."""
        where = [int(j) for j in np.flatnonzero(~np.isfinite(rows[bad]).any(axis=0))]
        shown = ", ".join(map(str, where[:8])) + (", ..." if len(where) > 8 else "")
        which = (f"observation rows {np.flatnonzero(bad).tolist()} have" if len(rows) > 1
                 else "observation has")
        self.last_fault = (f"{which} non-finite entries (indices {shown}); returned a zero "
                           "command (stand still) instead of asking the model")
        if not self._warned:
            self._warned = True
            warnings.warn(f"RLPolicy: {self.last_fault} (warned once; see last_fault)",
                          RuntimeWarning, stacklevel=3)


def load_policy(path: str | Path = SHIPPED_POLICY) -> RLPolicy:
    """The policy saved at ``path`` (``DIR/model.zip`` or ``DIR``), on CPU.

    Reads ``training.json`` next to the model for the algorithm and the action mapping.

    Raises:
        ParameterError: no model or no ``training.json`` there.
    """
    from stable_baselines3 import PPO, SAC

    from hri_safety_gym.rl.constrained import ConstrainedPPO

    path = Path(path)
    model_path = path / "model.zip" if path.is_dir() else path
    info_path = model_path.parent / INFO_FILE
    if not model_path.is_file() or not info_path.is_file():
        raise ParameterError(f"no model.zip with {INFO_FILE} beside it at {path}")
    info = json.loads(info_path.read_text())
    cls = {"ppo": PPO, "sac": SAC, "ppo-lag": ConstrainedPPO,
           "ppo-pid": ConstrainedPPO}[info["algo"]]
    return RLPolicy(cls.load(model_path, device="cpu"), info)


def episode_record(env: Any, policy: Policy, seed: int, deterministic: bool = True
                   ) -> dict[str, Any]:
    """One episode of ``policy`` in ``env`` (a :func:`~hri_safety_gym.rl.envs.make_eval_env`
    stack) reset with ``seed``: its ``info["hri_episode"]`` with ``episode_return`` (the sum of
    the rewards) and ``episode_cost`` (the sum of ``info["cost"]``)."""
    totals = {"episode_return": 0.0, "episode_cost": 0.0}
    for step in steps(env, policy, seed=seed, deterministic=deterministic):
        totals["episode_return"] += step.reward
        totals["episode_cost"] += float(step.info["cost"])
    return {**step.info[STATS_KEY], **totals}


def evaluate_policy(policy: Policy | str | Path, env_id: str, method: str = "none",
                    episodes: int = 1, seed: int = 0, *, deterministic: bool = True,
                    **env_kwargs: Any) -> list[dict[str, Any]]:
    """Run ``episodes`` episodes of ``policy`` under ``method``; one ``info["hri_episode"]`` each,
    with the episode's return and cost.

    The env is ``SafetyMonitor(make_method(method, gym.make(env_id, **env_kwargs)))`` (see
    :func:`~hri_safety_gym.rl.envs.make_eval_env`; ``human="none"`` removes the human). Episode
    ``i`` is reset with ``seed + i``.

    Args:
        policy: a policy acting in rad/s (an :class:`RLPolicy`, a scripted one), or the path of
            a saved model (loaded with :func:`load_policy`).
        env_id: a registered ``HRISafety/*`` id.
        method: a name of :data:`hri_safety_gym.methods.METHOD_NAMES`.
        episodes: number of episodes.
        seed: seed of the first episode.
        deterministic: passed to ``predict``.
        env_kwargs: the env's keyword arguments.

    Returns:
        :func:`episode_record` of every episode (the SafetyMonitor's ``info["hri_episode"]``
        with ``episode_return`` and ``episode_cost``).
    """
    if episodes < 1:
        raise ParameterError(f"episodes must be >= 1, got {episodes}")
    if isinstance(policy, str | Path):
        policy = load_policy(policy)
    env = make_eval_env(env_id, method, **env_kwargs)
    try:
        with single_threaded_torch() if isinstance(policy, RLPolicy) else nullcontext():
            rows = [episode_record(env, policy, seed + episode, deterministic)
                    for episode in range(episodes)]
    finally:
        env.close()
    return rows
