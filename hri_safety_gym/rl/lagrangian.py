"""Lagrange multipliers of constrained RL and the Lagrangian reward penalty.

The constrained problem is ``max E[return]`` subject to ``E[episode cost] <= limit``, with the
cost ``info["cost"]`` of every step. Its multiplier ``lambda >= 0`` is updated once per rollout
from the mean cost of the episodes that finished in it:

- :class:`DualAscent` (PPO-Lagrangian): projected gradient ascent,
  ``lambda <- max(0, lambda + lr * (mean episode cost - limit))``.
- :class:`PIDLagrangian` (Stooke, Achiam, Abbeel 2020, "Responsive safety in reinforcement
  learning by PID Lagrangian methods", Algorithm 2): ``lambda`` from a PID controller on the
  episode-cost error.

Both are used by the cost-critic PPO of :mod:`hri_safety_gym.rl.constrained` (``train --algo
ppo-lag | ppo-pid``). :func:`lagrangian_vec_env` is the simpler *Lagrangian reward penalty*
(``train --cost-budget``): PPO on ``r - lambda * c`` with :func:`dual_step`, no cost critic
(the value function learns the penalised return). Nothing here imports torch; the penalty
imports Stable-Baselines3 when called.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hri_safety_gym.errors import ParameterError, check_range

LAMBDA_LR = 0.05
"""Default step of the multiplier per rollout and per unit of excess episode cost."""

PID_GAINS: tuple[float, float, float] = (0.1, 0.01, 0.01)
"""Default (kp, ki, kd) of :class:`PIDLagrangian`: OmniSafe's defaults for PID-Lagrangian."""


def penalised_reward(reward: np.ndarray, cost: np.ndarray, lam: float) -> np.ndarray:
    """``reward - lam * cost`` (elementwise; what PPO-Lagrangian maximises)."""
    return np.asarray(reward, dtype=float) - lam * np.asarray(cost, dtype=float)


def dual_step(lam: float, mean_cost: float, budget: float, lambda_lr: float) -> float:
    """One projected ascent step: ``max(0, lam + lambda_lr * (mean_cost - budget))``."""
    return max(0.0, lam + lambda_lr * (mean_cost - budget))


@dataclass
class DualAscent:
    """The multiplier of PPO-Lagrangian: projected gradient ascent on the constraint.

    Attributes:
        lr: step size per rollout and per unit of excess episode cost (> 0).
        value: the multiplier lambda (>= 0; its initial value).
    """

    lr: float = LAMBDA_LR
    value: float = 0.0

    def __post_init__(self) -> None:
        check_range("lr", self.lr, 0.0, math.inf, low_open=True)
        check_range("value", self.value, 0.0, math.inf)

    def update(self, episode_cost: float, limit: float) -> float:
        """One ascent step on ``episode_cost - limit``; returns the new lambda."""
        self.value = dual_step(self.value, episode_cost, limit, self.lr)
        return self.value


@dataclass
class PIDLagrangian:
    """The multiplier of PID-Lagrangian (Stooke, Achiam, Abbeel 2020, Algorithm 2).

    Per update, with the error ``delta = episode_cost - limit``::

        I      <- max(0, I + delta)
        dJ     <- max(0, J_d - J_d,prev)        (J_d the smoothed episode cost)
        lambda <- max(0, kp * delta_p + ki * I + kd * dJ)

    ``delta_p`` and ``J_d`` are exponential moving averages of the error and of the episode cost
    with weights ``ema_p`` and ``ema_d`` on the past (0: the raw values, the paper's Algorithm
    2); the first update has no derivative term. ``kp = kd = 0`` is dual ascent with step ``ki``.

    Attributes:
        kp: proportional gain (>= 0, per unit of episode cost).
        ki: integral gain (>= 0).
        kd: derivative gain (>= 0).
        ema_p: smoothing of the proportional error, in [0, 1).
        ema_d: smoothing of the cost in the derivative, in [0, 1).
        value: the multiplier lambda (>= 0).
        integral: the integral term I (>= 0).
    """

    kp: float = PID_GAINS[0]
    ki: float = PID_GAINS[1]
    kd: float = PID_GAINS[2]
    ema_p: float = 0.0
    ema_d: float = 0.0
    value: float = 0.0
    integral: float = 0.0
    _delta_p: float | None = field(default=None, repr=False)
    _cost_d: float | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "kd", "value", "integral"):
            check_range(name, getattr(self, name), 0.0, math.inf)
        for name in ("ema_p", "ema_d"):
            check_range(name, getattr(self, name), 0.0, 1.0, high_open=True)

    def update(self, episode_cost: float, limit: float) -> float:
        """One PID step on ``episode_cost - limit``; returns the new lambda."""
        delta = float(episode_cost) - float(limit)
        self.integral = max(0.0, self.integral + delta)
        self._delta_p = delta if self._delta_p is None else \
            self.ema_p * self._delta_p + (1.0 - self.ema_p) * delta
        previous = self._cost_d
        self._cost_d = float(episode_cost) if previous is None else \
            self.ema_d * previous + (1.0 - self.ema_d) * float(episode_cost)
        derivative = 0.0 if previous is None else max(0.0, self._cost_d - previous)
        self.value = max(0.0, self.kp * self._delta_p + self.ki * self.integral
                         + self.kd * derivative)
        return self.value


def lagrangian_vec_env(venv: Any, budget: float, lambda_lr: float = LAMBDA_LR,
                       lambda_init: float = 0.0) -> Any:
    """``venv`` (an SB3 ``VecEnv``) behind a :class:`LagrangianPenalty`, the Lagrangian reward
    penalty without a cost critic (defined on first use, so that importing this module does not
    import Stable-Baselines3).

    Args:
        venv: the vectorised training envs (``info["cost"]`` on every step).
        budget: allowed mean cost per episode (contact steps), >= 0.
        lambda_lr: step size of the multiplier update, > 0.
        lambda_init: the initial multiplier, >= 0.
    """
    from stable_baselines3.common.vec_env import VecEnvWrapper

    if budget < 0 or lambda_lr <= 0 or lambda_init < 0:
        raise ParameterError(f"need budget >= 0, lambda_lr > 0, lambda_init >= 0, got "
                             f"{budget}, {lambda_lr}, {lambda_init}")

    class LagrangianPenalty(VecEnvWrapper):
        """Rewards ``r - lam * info["cost"]``; keeps the cost of every finished episode.

        Attributes:
            lam: the current multiplier (>= 0).
            finished: costs of the episodes finished since the last :meth:`update_lambda`.
        """

        def __init__(self) -> None:
            super().__init__(venv)
            self.budget, self.lambda_lr, self.lam = float(budget), float(lambda_lr), \
                float(lambda_init)
            self.running = np.zeros(venv.num_envs)
            self.finished: list[float] = []

        def reset(self) -> np.ndarray:
            """Reset the envs and the running episode costs."""
            self.running[:] = 0.0
            return self.venv.reset()

        def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
            """The wrapped step with the penalised reward."""
            obs, rewards, dones, infos = self.venv.step_wait()
            costs = np.array([float(info.get("cost", 0.0)) for info in infos])
            self.running += costs
            for i in np.flatnonzero(dones):
                self.finished.append(float(self.running[i]))
                self.running[i] = 0.0
            return obs, penalised_reward(rewards, costs, self.lam), dones, infos

        def update_lambda(self) -> float | None:
            """Ascent step from the episodes finished since the last call; their mean cost (None
            when none finished: lambda is then unchanged)."""
            if not self.finished:
                return None
            mean_cost = float(np.mean(self.finished))
            self.lam = dual_step(self.lam, mean_cost, self.budget, self.lambda_lr)
            self.finished.clear()
            return mean_cost

    return LagrangianPenalty()


def lambda_callback(penalty: Any) -> Any:
    """An SB3 callback that calls ``penalty.update_lambda()`` at the end of every rollout and
    logs ``lagrangian/lambda`` and ``lagrangian/episode_cost``."""
    from stable_baselines3.common.callbacks import BaseCallback

    class LambdaUpdate(BaseCallback):
        """Dual ascent on lambda once per rollout."""

        def _on_step(self) -> bool:
            return True

        def _on_rollout_end(self) -> None:
            mean_cost = penalty.update_lambda()
            self.logger.record("lagrangian/lambda", penalty.lam)
            if mean_cost is not None:
                self.logger.record("lagrangian/episode_cost", mean_cost)

    return LambdaUpdate()
