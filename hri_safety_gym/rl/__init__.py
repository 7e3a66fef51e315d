"""Reinforcement learning with Stable-Baselines3 (the optional extra ``rl``).

Importing this package imports neither torch nor Stable-Baselines3; the functions that need them
import them when called.

- :func:`make_training_env`: one training env (safety filter inside, actions in [-1, 1]).
- :func:`train`: PPO, SAC or a constrained PPO with vec envs, SB3's logger, checkpoints,
  ``model.zip`` and ``training.json``.
- :mod:`~hri_safety_gym.rl.constrained`: PPO with a cost critic under an episode-cost limit,
  PPO-Lagrangian and PID-Lagrangian (``train("ppo-lag" | "ppo-pid", ...)``; imports torch,
  loaded when used).
- :mod:`~hri_safety_gym.rl.lagrangian`: the Lagrange multipliers (dual ascent, PID) and the
  Lagrangian reward penalty without a cost critic (``train(cost_budget=...)``).
- :mod:`~hri_safety_gym.rl.table`: the reward-versus-cost table on the safe-RL presets
  (``hri-safety-gym train-table``); :mod:`~hri_safety_gym.rl.curves`: learning curves.
- :mod:`~hri_safety_gym.rl.stall`: the longest time without a placement, through the runner.
- :func:`load_policy`: a saved model with SB3's ``predict`` that returns joint velocities (rad/s).
- :func:`evaluate_policy`: per-episode ``info["hri_episode"]`` rows of a policy under a method.
- :func:`add_train_arguments`, :func:`run_train`: the ``hri-safety-gym train`` command.
"""

from hri_safety_gym.rl.cli import add_train_arguments, run_train
from hri_safety_gym.rl.envs import (
    HUMAN_OBSERVATIONS,
    NO_HUMAN,
    TASK_ARM_JOINTS,
    HideObservation,
    NormalizedVelocityAction,
    WithoutHuman,
    make_eval_env,
    make_training_env,
)
from hri_safety_gym.rl.policy import (
    LAGRANGIAN_REACH6_POLICY,
    ROBUST_POLICY,
    SHIPPED_POLICY,
    RLPolicy,
    evaluate_policy,
    load_policy,
)
from hri_safety_gym.rl.train import ALGOS, TRAINING_ENV_DEFAULTS, train

__all__ = ["ALGOS", "HUMAN_OBSERVATIONS", "LAGRANGIAN_REACH6_POLICY", "NO_HUMAN",
           "ROBUST_POLICY", "SHIPPED_POLICY", "TASK_ARM_JOINTS", "TRAINING_ENV_DEFAULTS",
           "HideObservation",
           "NormalizedVelocityAction", "RLPolicy", "WithoutHuman", "add_train_arguments",
           "evaluate_policy", "load_policy", "make_eval_env", "make_training_env", "run_train",
           "train"]
