"""Train a Stable-Baselines3 PPO or SAC policy on an ``HRISafety/*`` env, a safety filter inside.

torch and Stable-Baselines3 (the optional extra ``rl``) are imported inside the functions.
"""

from __future__ import annotations

import json
import os
import platform
import sys
import time
from collections.abc import Sequence
from functools import partial
from pathlib import Path
from typing import Any

from hri_safety_gym.envs import latest_id
from hri_safety_gym.envs.presets import preset_of
from hri_safety_gym.errors import ParameterError, check_choice
from hri_safety_gym.methods import resolve_method
from hri_safety_gym.rl.envs import (
    HUMAN_OBSERVATIONS,
    TASK_ARM_JOINTS,
    check_env_kwargs,
    make_training_env,
    standing_offset,
)
from hri_safety_gym.rl.lagrangian import (
    LAMBDA_LR,
    PID_GAINS,
    DualAscent,
    PIDLagrangian,
    lagrangian_vec_env,
    lambda_callback,
)
from hri_safety_gym.wrappers.monitor import STATS_KEY

ALGOS: tuple[str, ...] = ("ppo", "sac", "ppo-lag", "ppo-pid")
"""``algo=`` choices: SB3's PPO and SAC, and the cost-critic PPO of
:mod:`~hri_safety_gym.rl.constrained` with dual ascent (PPO-Lagrangian) or a PID controller
(PID-Lagrangian) on lambda."""

CONSTRAINED_ALGOS: tuple[str, ...] = ("ppo-lag", "ppo-pid")
"""The algorithms of :data:`ALGOS` with a cost critic and a cost limit."""

PPO_FAMILY: tuple[str, ...] = ("ppo", "ppo-lag", "ppo-pid")
"""The algorithms of :data:`ALGOS` that share SB3's PPO policy network: a run of one may start
from another's model (``init``)."""

TRAINING_ENV_DEFAULTS: dict[str, Any] = {"n_placements": 5, "max_episode_seconds": 8.0}
"""Env keyword arguments of ``train`` on the scenario and test-case ids unless given: 5
placements in at most 8 s (400 control steps) instead of the dissertation's 30 in 400 s, so
episodes end often enough to learn from. The safe-RL presets keep their own episodes."""

DEFAULT_SPEED_FRACTION = 0.3
"""An action of 1 commands 30 % of the joint speed limits (0.6..1.24 rad/s): enough for the
hand to cross the target plane (about 0.3 m) in under a second, slow enough to stop within the
0.02 m placement tolerance."""

_PPO_DEFAULTS: dict[str, Any] = {
    "n_steps": 1024, "batch_size": 256, "n_epochs": 10, "learning_rate": 3e-4, "gamma": 0.99,
    "gae_lambda": 0.95, "clip_range": 0.2, "ent_coef": 0.0,
    "policy_kwargs": {"net_arch": [128, 128], "log_std_init": -1.0}}

ALGO_DEFAULTS: dict[str, dict[str, Any]] = {
    "ppo": _PPO_DEFAULTS, "ppo-lag": _PPO_DEFAULTS, "ppo-pid": _PPO_DEFAULTS,
    "sac": {"learning_rate": 3e-4, "buffer_size": 200_000, "batch_size": 256,
            "learning_starts": 1000, "gamma": 0.99, "train_freq": 1, "gradient_steps": 1,
            "policy_kwargs": {"net_arch": [128, 128]}},
}
"""Stable-Baselines3 constructor arguments per algorithm (``algo_kwargs`` overrides them); the
constrained PPOs take PPO's."""

VECTOR_KINDS: tuple[str, ...] = ("batched", "subproc")
"""``vector=`` choices of :func:`train` with ``n_envs > 1``: "batched"
(:class:`~hri_safety_gym.vector.sb3.SB3BatchedVecEnv`, the envs spread over at most one worker
process per CPU, several per worker) or "subproc" (SB3's ``SubprocVecEnv``, one process per
env)."""

INFO_FILE = "training.json"
"""The run record next to ``model.zip``: command, seed, versions, timings, action mapping."""


def versions() -> dict[str, str]:
    """Versions of Python and of the packages a run depends on."""
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for name in ("hri-safety-gym", "stable-baselines3", "torch", "gymnasium", "mujoco", "numpy"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    return out


def _logger(out_dir: Path):
    from stable_baselines3.common.logger import configure

    formats = ["stdout", "csv"]
    try:
        import tensorboard  # noqa: F401
        formats.append("tensorboard")
    except ImportError:
        pass
    return configure(str(out_dir / "logs"), formats)


def _safety_callback():
    """A callback that logs the SafetyMonitor's episode metrics and every finished episode's
    return and cost (means over logging periods)."""
    import numpy as np
    from stable_baselines3.common.callbacks import BaseCallback

    class SafetyMetricsCallback(BaseCallback):
        """Logs ``hri/placements_done``, ``hri/contacts_robot_caused``, ``hri/min_distance_m``
        and ``hri/completion_time_s`` of every finished episode, its return
        (``hri/episode_return``, the monitor's: the reward before any penalty) and its cost
        (``hri/episode_cost``, the sum of ``info["cost"]``)."""

        keys = ("placements_done", "contacts_robot_caused", "min_distance_m",
                "completion_time_s")

        def _on_training_start(self) -> None:
            self.running_cost = np.zeros(self.training_env.num_envs)

        def _on_step(self) -> bool:
            infos = self.locals.get("infos", ())
            self.running_cost += [float(info.get("cost", 0.0)) for info in infos]
            for i, info in enumerate(infos):
                if "episode" in info:
                    self.logger.record_mean("hri/episode_return", float(info["episode"]["r"]))
                    self.logger.record_mean("hri/episode_cost", float(self.running_cost[i]))
                    self.running_cost[i] = 0.0
                episode = info.get(STATS_KEY)
                if episode is None:
                    continue
                for key in self.keys:
                    value = episode.get(key)
                    if value is not None and value != float("inf"):
                        self.logger.record_mean(f"hri/{key}", float(value))
            return True

    return SafetyMetricsCallback()


def reveal_inputs(model: Any, indices: Sequence[int]) -> None:
    """Zero the first-layer weights of the actor's and the critic's MLP on the inputs
    ``indices`` (a policy trained with them zeroed then acts exactly as before, whatever their
    values, and can learn to use them)."""
    import torch

    idx = torch.as_tensor(list(indices), dtype=torch.long)
    with torch.no_grad():
        for net in (model.policy.mlp_extractor.policy_net, model.policy.mlp_extractor.value_net):
            net[0].weight[:, idx] = 0.0


def human_shift(env_id: str, previous: dict[str, Any] | None,
                env_kwargs: dict[str, Any]) -> tuple[list[int], list[float]]:
    """``(indices, offset)`` that centre the human's observation entries: the ``init`` model's
    when it has them (a continued run keeps its inputs), else :func:`standing_offset`."""
    obs = (previous or {}).get("observation", {})
    if obs.get("offset_indices"):
        return list(obs["offset_indices"]), list(obs["offset"])
    idx, offset = standing_offset(env_id, HUMAN_OBSERVATIONS, **env_kwargs)
    return [int(i) for i in idx], [float(v) for v in offset]


def training_env_kwargs(env_id: str, env_kwargs: dict[str, Any] | None = None
                        ) -> dict[str, Any]:
    """The env keyword arguments of a training run: ``env_kwargs`` over
    :data:`TRAINING_ENV_DEFAULTS`, or ``env_kwargs`` alone for a safe-RL preset."""
    defaults = {} if preset_of(env_id) is not None else TRAINING_ENV_DEFAULTS
    return {**defaults, **(env_kwargs or {})}


def resolve_cost_limit(env_id: str, env_kwargs: dict[str, Any], cost_limit: float | None
                       ) -> float:
    """``cost_limit``, or the preset's limit of its cost kind (``env_kwargs["cost"]`` or the
    preset's) when None.

    Raises:
        ParameterError: None on an id that is not a preset.
    """
    if cost_limit is not None:
        return float(cost_limit)
    preset = preset_of(env_id)
    if preset is None:
        raise ParameterError(f"cost_limit is needed with a constrained algorithm on {env_id} "
                             f"(only the safe-RL presets have their own)")
    return preset.cost_limit(env_kwargs.get("cost"))


def make_multiplier(algo: str, lambda_lr: float = LAMBDA_LR,
                    pid_gains: Sequence[float] = PID_GAINS) -> DualAscent | PIDLagrangian:
    """The Lagrange multiplier of a constrained algorithm: dual ascent with step ``lambda_lr``
    ("ppo-lag") or the PID controller with gains ``pid_gains`` (kp, ki, kd) ("ppo-pid")."""
    algo = check_choice("constrained algorithm", algo, CONSTRAINED_ALGOS)
    if algo == "ppo-lag":
        return DualAscent(lr=lambda_lr)
    if len(pid_gains) != 3:
        raise ParameterError(f"pid_gains must be (kp, ki, kd), got {tuple(pid_gains)!r}")
    kp, ki, kd = (float(g) for g in pid_gains)
    return PIDLagrangian(kp=kp, ki=ki, kd=kd)


def _training_env(index: int, **kwargs: Any) -> Any:
    """:func:`make_training_env` for the batched env's workers (module level: pickled)."""
    return make_training_env(**kwargs)


def train(algo: str = "ppo", env_id: str = latest_id("Setup1"), filter_name: str = "none",
          timesteps: int = 100_000, seed: int = 0, out_dir: str | Path = "runs/ppo",
          n_envs: int = 2, *, env_kwargs: dict[str, Any] | None = None,
          speed_fraction: float = DEFAULT_SPEED_FRACTION,
          joints: Sequence[int] | None = TASK_ARM_JOINTS, hide_human: bool = False,
          algo_kwargs: dict[str, Any] | None = None, init: str | Path | None = None,
          checkpoint_freq: int = 50_000, learning_rate: float | None = None,
          cost_budget: float | None = None, lambda_lr: float = LAMBDA_LR,
          cost_limit: float | None = None, pid_gains: Sequence[float] = PID_GAINS,
          command: Sequence[str] | None = None, torch_threads: int = 1,
          vector: str = "batched", verbose: int = 1) -> Path:
    """Train a policy and save ``out_dir/model.zip`` and ``out_dir/training.json``.

    The env of every worker is :func:`~hri_safety_gym.rl.envs.make_training_env` (the filter
    inside, actions in [-1, 1] mapped to ``speed_fraction`` of the joint speed limits on
    ``joints``). With ``n_envs > 1`` the envs run in worker processes (``vector``). Logs go
    to ``out_dir/logs`` (stdout, CSV, TensorBoard when installed), checkpoints every
    ``checkpoint_freq`` steps to ``out_dir/checkpoints``.

    Args:
        algo: one of :data:`ALGOS`: "ppo", "sac", "ppo-lag" (PPO-Lagrangian with a cost
            critic) or "ppo-pid" (PID-Lagrangian with a cost critic), see
            :mod:`~hri_safety_gym.rl.constrained`.
        env_id: a registered ``HRISafety/*`` id (default: setup 1's latest), a safe-RL preset
            included.
        filter_name: the safety method inside the training env, a method spec of
            :func:`~hri_safety_gym.methods.make_method` ("none", "M-4", "GVM-SI", a
            registered name, ``package.module:attribute``).
        timesteps: environment steps of this run (all workers together; with ``init``, on top
            of the saved model's).
        seed: seeds the model, the workers' episodes (seed + worker index) and the spaces.
        out_dir: run folder (created).
        n_envs: parallel envs.
        env_kwargs: env keyword arguments, over :data:`TRAINING_ENV_DEFAULTS` (not for a
            preset, see :func:`training_env_kwargs`).
        speed_fraction: see :class:`~hri_safety_gym.rl.envs.NormalizedVelocityAction`.
        joints: commanded-joint indices the policy drives (None: all 16).
        hide_human: zero the human's observation entries (:data:`HUMAN_OBSERVATIONS`): a
            reaching policy blind to the human, as the shipped one. Otherwise they are centred
            on the standing human (:func:`human_shift`, recorded in ``training.json``).
        algo_kwargs: SB3 constructor arguments over :data:`ALGO_DEFAULTS` (ignored with
            ``init``: the saved model keeps its own).
        init: continue training this saved ``model.zip`` (same algorithm, action mapping and
            hidden entries) instead of starting from random weights; its step count carries on
            and its ``training.json`` is kept under ``"init"``. Entries it was trained without
            and this run shows get first-layer weights 0 (:func:`reveal_inputs`): the run starts
            from exactly the saved policy. A model of the same algorithm continues with its own
            optimizer state and, if constrained, its cost critic and multiplier (its lambda)
            under this run's cost limit. A run of another algorithm of :data:`PPO_FAMILY` takes
            the model's policy network (and its cost critic when both are constrained) with a
            new optimizer and a new multiplier (lambda from 0).
        checkpoint_freq: steps (all workers) between checkpoints.
        learning_rate: overrides the algorithm's learning rate (also that of ``init``).
        cost_budget: with "ppo" or "sac", the Lagrangian reward penalty
            (:func:`~hri_safety_gym.rl.lagrangian.lagrangian_vec_env`, no cost critic) with this
            mean episode cost allowed; None: the reward only.
        lambda_lr: step size of the multiplier with ``cost_budget`` and with "ppo-lag".
        cost_limit: the allowed mean episode cost of "ppo-lag" and "ppo-pid" (default: the
            preset's, :func:`resolve_cost_limit`).
        pid_gains: (kp, ki, kd) of "ppo-pid"'s multiplier.
        command: the command line recorded in ``training.json`` (default ``sys.argv``).
        torch_threads: torch's intra-op threads (``torch.set_num_threads``). The default 1
            leaves the other cores to the env workers; on a busy 2-core machine two threads
            made the PPO update tens of times slower.
        vector: with ``n_envs > 1``, "batched" (the envs over at most one worker per CPU,
            :class:`~hri_safety_gym.vector.sb3.SB3BatchedVecEnv`) or "subproc" (one
            ``SubprocVecEnv`` process per env); see :data:`VECTOR_KINDS`.
        verbose: SB3 verbosity.

    Returns:
        The path of the saved ``model.zip``.
    """
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor

    from hri_safety_gym.rl.constrained import ConstrainedPPO
    from hri_safety_gym.vector.sb3 import SB3BatchedVecEnv

    algo = check_choice("algo", algo, ALGOS)
    vector = check_choice("vector", vector, VECTOR_KINDS)
    resolve_method(filter_name)
    if timesteps < 1 or n_envs < 1 or checkpoint_freq < 1:
        raise ParameterError(f"timesteps, n_envs and checkpoint_freq must be >= 1, got "
                             f"{timesteps}, {n_envs}, {checkpoint_freq}")
    constrained = algo in CONSTRAINED_ALGOS
    if constrained and cost_budget is not None:
        raise ParameterError(f"cost_budget (the reward penalty) is for ppo and sac; {algo} "
                             f"takes cost_limit")
    torch.set_num_threads(torch_threads)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    check_env_kwargs(env_id, env_kwargs or {})
    kwargs = training_env_kwargs(env_id, env_kwargs)
    limit = resolve_cost_limit(env_id, kwargs, cost_limit) if constrained else None
    # the multiplier of a new constrained model (a continued one keeps its own)
    multiplier = make_multiplier(algo, lambda_lr, pid_gains) if constrained else None
    joint_list = None if joints is None else [int(j) for j in joints]
    hidden = HUMAN_OBSERVATIONS if hide_human else ()

    previous = None
    if init is not None:
        init = Path(init)
        previous = json.loads((init.parent / INFO_FILE).read_text())
        previous["path"] = str(init)
    shift = None if hide_human else human_shift(env_id, previous, kwargs)

    def env_fn():
        return make_training_env(env_id, filter_name, seed, speed_fraction=speed_fraction,
                                 joints=joint_list, hidden=hidden, shift=shift, **kwargs)

    vec_env: Any
    if n_envs > 1 and vector == "batched":
        make = partial(_training_env, env_id=env_id, filter_name=filter_name, seed=seed,
                       speed_fraction=speed_fraction, joints=joint_list, hidden=hidden,
                       shift=shift, **kwargs)
        vec_env = VecMonitor(SB3BatchedVecEnv(make, n_envs, min(n_envs, os.cpu_count() or 1),
                                              episode_keys=(STATS_KEY,)))
        vec_env.seed(seed)      # env i's first episode seeded with seed + i, as make_vec_env
    else:
        vec_env = make_vec_env(env_fn, n_envs=n_envs, seed=seed,
                               vec_env_cls=SubprocVecEnv if n_envs > 1 else DummyVecEnv)
    high = [float(h) for h in vec_env.get_attr("high")[0]]
    hidden_idx = [int(i) for i in vec_env.get_attr("hidden_indices")[0]] if hidden else []
    penalty = None
    if cost_budget is not None:
        vec_env = penalty = lagrangian_vec_env(vec_env, cost_budget, lambda_lr)
    settings = {**ALGO_DEFAULTS[algo], **(algo_kwargs or {})}
    if learning_rate is not None:
        settings["learning_rate"] = learning_rate
    cls: Any = ConstrainedPPO if constrained else {"ppo": PPO, "sac": SAC}[algo]
    constraint = {"cost_limit": limit, "multiplier": multiplier} if constrained else {}
    revealed: list[int] = []
    if previous is None:
        model = cls("MlpPolicy", vec_env, seed=seed, verbose=verbose, device="cpu",
                    **constraint, **settings)
    else:
        custom = {} if learning_rate is None else {"learning_rate": learning_rate}
        if previous["algo"] == algo:
            model = cls.load(init, env=vec_env, device="cpu", seed=seed, verbose=verbose,
                             custom_objects=custom,
                             **({"cost_limit": limit} if constrained else {}))
            settings = {**previous["algo_kwargs"], **custom}
        elif {algo, previous["algo"]} <= set(PPO_FAMILY):
            # another PPO algorithm's model: its policy (and cost critic), the rest new
            settings = {**previous["algo_kwargs"], **custom}
            model = cls("MlpPolicy", vec_env, seed=seed, verbose=verbose, device="cpu",
                        **constraint, **settings)
            was_constrained = previous["algo"] in CONSTRAINED_ALGOS
            source = (ConstrainedPPO if was_constrained else PPO).load(init, device="cpu")
            model.policy.load_state_dict(source.policy.state_dict())
            if constrained and was_constrained:
                model.cost_critic.load_state_dict(source.cost_critic.state_dict())
            model.num_timesteps = int(previous["timesteps"])
        else:
            raise ParameterError(f"init {init} was trained with {previous['algo']}; {algo} "
                                 f"continues a model of its own algorithm or, among "
                                 f"{', '.join(PPO_FAMILY)}, another's")
        was_hidden = previous.get("observation", {}).get("hidden_indices", [])
        revealed = sorted(set(was_hidden) - set(hidden_idx))
        if revealed:
            reveal_inputs(model, revealed)
        model.ep_info_buffer = None   # logged returns: this run's episodes, not the saved ones
    steps_before = model.num_timesteps
    model.set_logger(_logger(out))
    checkpoints = CheckpointCallback(save_freq=max(checkpoint_freq // n_envs, 1),
                                     save_path=str(out / "checkpoints"), name_prefix="model")
    start = time.perf_counter()
    callbacks = [checkpoints, _safety_callback()]
    if penalty is not None:
        callbacks.append(lambda_callback(penalty))
    model.learn(total_timesteps=timesteps, reset_num_timesteps=init is None,
                callback=CallbackList(callbacks))
    wall = time.perf_counter() - start
    vec_env.close()
    path = out / "model.zip"
    model.save(path)
    info = {
        "command": list(sys.argv if command is None else command),
        "algo": algo, "env_id": env_id, "filter": filter_name, "seed": seed,
        "timesteps": int(model.num_timesteps),
        "run_timesteps": int(model.num_timesteps - steps_before), "n_envs": n_envs,
        "vector": vector if n_envs > 1 else "none",
        "torch_threads": torch_threads, "env_kwargs": kwargs,
        "action": {"speed_fraction": speed_fraction,
                   "joints": joint_list if joint_list is not None else list(range(len(high))),
                   "high_rad_s": high},
        "observation": {"hidden": list(hidden), "hidden_indices": hidden_idx,
                        "revealed_indices": revealed,
                        "offset_indices": shift[0] if shift else [],
                        "offset": shift[1] if shift else []},
        "lagrangian": None if penalty is None else {
            "cost_budget": cost_budget, "lambda_lr": lambda_lr, "lambda_final": penalty.lam},
        "constrained": None if not constrained else {
            "cost_limit": limit, "multiplier": type(model.multiplier).__name__,
            "settings": {k: v for k, v in vars(model.multiplier).items()
                         if not k.startswith("_")},
            "lambda_final": model.multiplier.value},
        "algo_kwargs": settings, "init": previous,
        "versions": versions(),
        "machine": {"platform": platform.platform(), "cpus": os.cpu_count()},
        "timings": {"train_wall_s": round(wall, 1),
                    "steps_per_s": round((model.num_timesteps - steps_before) / wall, 1)},
    }
    (out / INFO_FILE).write_text(json.dumps(info, indent=2) + "\n")
    return path
