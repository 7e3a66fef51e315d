"""PPO-Lagrangian on top of Stable-Baselines3: a penalised reward and projected dual ascent.

The constrained problem is ``max E[return]`` subject to ``E[episode cost] <= budget``, with the
cost ``info["cost"]`` (1 on a step of robot-caused contact, v1/v2 envs). Its Lagrangian
relaxation trains PPO on the penalised reward ``r - lambda * c`` (:class:`LagrangianPenalty`,
a ``VecEnvWrapper``) and, after every rollout, updates the multiplier by projected gradient
ascent on the constraint (:meth:`LagrangianPenalty.update_lambda`)::

    lambda <- max(0, lambda + lambda_lr * (mean cost of the episodes finished - budget))

A separate cost critic (PPO-Lag as in Safety-Gymnasium's OmniSafe) is not used: the value
function learns the penalised return, which is exact for a fixed lambda and lags it by at most a
rollout here. torch and Stable-Baselines3 are imported inside the functions.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hri_safety_gym.errors import ParameterError

LAMBDA_LR = 0.05
"""Default step of the multiplier per rollout and per contact step of excess cost."""


def penalised_reward(reward: np.ndarray, cost: np.ndarray, lam: float) -> np.ndarray:
    """``reward - lam * cost`` (elementwise; what PPO-Lagrangian maximises)."""
    return np.asarray(reward, dtype=float) - lam * np.asarray(cost, dtype=float)


def dual_step(lam: float, mean_cost: float, budget: float, lambda_lr: float) -> float:
    """One projected ascent step: ``max(0, lam + lambda_lr * (mean_cost - budget))``."""
    return max(0.0, lam + lambda_lr * (mean_cost - budget))


def lagrangian_vec_env(venv: Any, budget: float, lambda_lr: float = LAMBDA_LR,
                       lambda_init: float = 0.0) -> Any:
    """``venv`` (an SB3 ``VecEnv``) behind a :class:`LagrangianPenalty` (defined on first use,
    so that importing this module does not import Stable-Baselines3).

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
