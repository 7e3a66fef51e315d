"""Cost-critic PPO on Stable-Baselines3: PPO-Lagrangian and PID-Lagrangian.

:class:`ConstrainedPPO` is SB3's ``PPO`` with a cost critic and a Lagrange multiplier:

- every step, the cost ``info["cost"]`` of each env and the cost critic's value ``V_c(s)`` go
  into a :class:`CostRolloutBuffer` (any SB3 ``VecEnv``: ``DummyVecEnv``, ``SubprocVecEnv``,
  :class:`~hri_safety_gym.vector.sb3.SB3BatchedVecEnv`); a truncated episode's cost is
  bootstrapped with ``V_c`` of its last observation, as SB3 does for the reward;
- after the rollout the buffer computes cost advantages ``A_c`` and cost returns by GAE
  (:func:`gae`, the reward's ``gamma`` and ``gae_lambda``), and the multiplier is updated from
  the mean cost of the episodes that finished in the rollout (unchanged when none did):
  :class:`~hri_safety_gym.rl.lagrangian.DualAscent` (``algo="ppo-lag"``) or
  :class:`~hri_safety_gym.rl.lagrangian.PIDLagrangian` (``algo="ppo-pid"``);
- PPO's clipped surrogate is taken on ``(A_r - lambda * A_c) / (1 + lambda)`` (with
  ``normalize_advantage``, over the rollout: ``A_r`` standardised, ``A_c`` centred), the value
  function on the reward returns, and the cost critic (its own MLP and Adam optimiser, PPO's
  learning rate, epochs and minibatches) on the cost returns by mean squared error.

The training log gets ``lagrangian/lambda``, ``lagrangian/episode_cost`` (mean cost of the
rollout's finished episodes), ``lagrangian/cost_limit`` and ``train/cost_value_loss``. This module
imports torch and Stable-Baselines3 (the ``rl`` extra); :func:`hri_safety_gym.rl.train` loads it
when a constrained algorithm is asked for.
"""

from __future__ import annotations

import math
from collections.abc import Generator, Sequence
from typing import Any, NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.torch_layers import create_mlp
from torch import nn
from torch.nn import functional

from hri_safety_gym.errors import ParameterError, check_range
from hri_safety_gym.rl.lagrangian import DualAscent, PIDLagrangian

Multiplier = DualAscent | PIDLagrangian


def gae(rewards: np.ndarray, values: np.ndarray, episode_starts: np.ndarray,
        last_values: np.ndarray, dones: np.ndarray, gamma: float,
        gae_lambda: float) -> np.ndarray:
    """Generalised advantage estimates (n_steps, n_envs) of a rollout, SB3's convention.

    ``episode_starts[t]`` flags that step t began an episode, ``last_values`` (n_envs,) are
    the values of the observations after the last step and ``dones`` (n_envs,) whether that
    step ended an episode.
    """
    advantages = np.zeros_like(rewards, dtype=np.float32)
    last = np.zeros(rewards.shape[1], dtype=np.float32)
    for step in reversed(range(rewards.shape[0])):
        if step == rewards.shape[0] - 1:
            non_terminal = 1.0 - dones.astype(np.float32)
            next_values = last_values
        else:
            non_terminal = 1.0 - episode_starts[step + 1]
            next_values = values[step + 1]
        delta = rewards[step] + gamma * next_values * non_terminal - values[step]
        last = delta + gamma * gae_lambda * non_terminal * last
        advantages[step] = last
    return advantages


class CostRolloutBufferSamples(NamedTuple):
    """SB3's ``RolloutBufferSamples`` with the cost critic's targets."""

    observations: th.Tensor
    actions: th.Tensor
    old_values: th.Tensor
    old_log_prob: th.Tensor
    advantages: th.Tensor
    returns: th.Tensor
    cost_advantages: th.Tensor
    cost_returns: th.Tensor


class CostRolloutBuffer(RolloutBuffer):
    """SB3's ``RolloutBuffer`` that also holds each step's cost and cost value.

    :meth:`add_cost` stores the step's costs and ``V_c`` at the position the next ``add``
    fills; :meth:`compute_cost_returns_and_advantage` fills ``cost_advantages`` and
    ``cost_returns`` (n_steps, n_envs).
    """

    costs: np.ndarray
    cost_values: np.ndarray
    cost_advantages: np.ndarray
    cost_returns: np.ndarray

    _COST_ARRAYS = ("costs", "cost_values", "cost_advantages", "cost_returns")

    def reset(self) -> None:
        for name in self._COST_ARRAYS:
            setattr(self, name, np.zeros((self.buffer_size, self.n_envs), dtype=np.float32))
        super().reset()

    def add_cost(self, cost: np.ndarray, cost_value: np.ndarray) -> None:
        """The costs (n_envs,) and cost values (n_envs,) of the step ``add`` stores next."""
        self.costs[self.pos] = np.asarray(cost, dtype=np.float32)
        self.cost_values[self.pos] = np.asarray(cost_value, dtype=np.float32).reshape(-1)

    def compute_cost_returns_and_advantage(self, last_cost_values: np.ndarray,
                                           dones: np.ndarray) -> None:
        """Cost advantages by :func:`gae` and cost returns ``A_c + V_c`` (after the rollout)."""
        self.cost_advantages = gae(self.costs, self.cost_values, self.episode_starts,
                                   np.asarray(last_cost_values, dtype=np.float32).reshape(-1),
                                   np.asarray(dones), self.gamma, self.gae_lambda)
        self.cost_returns = self.cost_advantages + self.cost_values

    def get(self, batch_size: int | None = None  # type: ignore[override]
            ) -> Generator[CostRolloutBufferSamples, None, None]:
        if not self.generator_ready:
            for name in self._COST_ARRAYS:
                setattr(self, name, self.swap_and_flatten(getattr(self, name)))
        yield from super().get(batch_size)  # type: ignore[misc]

    def _get_samples(self, batch_inds: np.ndarray,  # type: ignore[override]
                     env: Any = None) -> CostRolloutBufferSamples:
        base = super()._get_samples(batch_inds, env)
        extra = (self.to_torch(self.cost_advantages[batch_inds].flatten()),
                 self.to_torch(self.cost_returns[batch_inds].flatten()))
        return CostRolloutBufferSamples(*base, *extra)


def combined_advantage(reward_adv: np.ndarray, cost_adv: np.ndarray, lam: float,
                       normalize: bool) -> np.ndarray:
    """``(A_r - lam * A_c) / (1 + lam)``; with ``normalize``, ``A_r`` standardised and ``A_c``
    centred over the rollout first."""
    a_r = np.asarray(reward_adv, dtype=np.float64)
    a_c = np.asarray(cost_adv, dtype=np.float64)
    if normalize:
        a_r = (a_r - a_r.mean()) / (a_r.std() + 1e-8)
        a_c = a_c - a_c.mean()
    return ((a_r - lam * a_c) / (1.0 + lam)).astype(np.float32)


class ConstrainedPPO(PPO):
    """PPO with a cost critic and a Lagrange multiplier (see the module docstring).

    Args:
        policy, env: as SB3's ``PPO``.
        cost_limit: allowed mean episode cost (the sum of ``info["cost"]`` over an episode,
            >= 0).
        multiplier: a :class:`~hri_safety_gym.rl.lagrangian.DualAscent` (PPO-Lagrangian,
            the default) or :class:`~hri_safety_gym.rl.lagrangian.PIDLagrangian`.
        cost_net_arch: hidden layer sizes of the cost critic's MLP (tanh, as SB3's critic).
        kwargs: SB3 ``PPO`` arguments (``normalize_advantage`` applies to the combined
            advantage as above).
    """

    rollout_buffer: CostRolloutBuffer

    def __init__(self, policy: Any, env: Any, *, cost_limit: float = 0.0,
                 multiplier: Multiplier | None = None,
                 cost_net_arch: Sequence[int] = (128, 128), **kwargs: Any) -> None:
        self.cost_limit = check_range("cost_limit", cost_limit, 0.0, math.inf)
        self.multiplier: Multiplier = DualAscent() if multiplier is None else multiplier
        if not isinstance(self.multiplier, DualAscent | PIDLagrangian):
            raise ParameterError(f"multiplier must be a DualAscent or PIDLagrangian, got "
                                 f"{self.multiplier!r}")
        self.cost_net_arch = [int(n) for n in cost_net_arch]
        self.standardize_advantages = bool(kwargs.pop("normalize_advantage", True))
        self._running_costs = np.zeros(0)
        self._finished_costs: list[float] = []
        kwargs.setdefault("rollout_buffer_class", CostRolloutBuffer)
        if not issubclass(kwargs["rollout_buffer_class"], CostRolloutBuffer):
            raise ParameterError("rollout_buffer_class must be a CostRolloutBuffer subclass")
        super().__init__(policy, env, normalize_advantage=False, **kwargs)

    def _setup_model(self) -> None:
        super()._setup_model()
        if not isinstance(self.observation_space, spaces.Box):
            raise ParameterError(f"ConstrainedPPO needs a Box observation space, got "
                                 f"{self.observation_space}")
        n_in = int(np.prod(self.observation_space.shape))
        self.cost_critic = nn.Sequential(*create_mlp(n_in, 1, self.cost_net_arch, nn.Tanh)
                                         ).to(self.device)
        self.cost_optimizer = th.optim.Adam(self.cost_critic.parameters(),
                                            lr=self.lr_schedule(1.0))
        self._running_costs = np.zeros(self.n_envs)

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts, variables = super()._get_torch_save_params()
        return [*state_dicts, "cost_critic", "cost_optimizer"], variables

    def cost_value(self, observations: Any) -> np.ndarray:
        """The cost critic's ``V_c`` (n,) of a batch of observations."""
        with th.no_grad():
            obs = th.as_tensor(np.asarray(observations), dtype=th.float32, device=self.device)
            return self.cost_critic(obs.reshape(obs.shape[0], -1)).cpu().numpy().reshape(-1)

    def _update_info_buffer(self, infos: list[dict[str, Any]],
                            dones: np.ndarray | None = None) -> None:
        # called by collect_rollouts once per step, before the buffer's add: the step's costs
        # and V_c of the observation the step was taken from (self._last_obs)
        costs = np.array([float(info.get("cost", 0.0)) for info in infos])
        done = np.zeros(len(infos), dtype=bool) if dones is None else np.asarray(dones, bool)
        self._running_costs += costs
        for i in np.flatnonzero(done):
            self._finished_costs.append(float(self._running_costs[i]))
            self._running_costs[i] = 0.0
        targets = costs.copy()
        for i in np.flatnonzero(done):
            last = infos[i].get("terminal_observation")
            if last is not None and infos[i].get("TimeLimit.truncated", False):
                targets[i] += self.gamma * self.cost_value(np.asarray(last)[None])[0]
        self.rollout_buffer.add_cost(targets, self.cost_value(self._last_obs))
        super()._update_info_buffer(infos, dones)

    def collect_rollouts(self, env: Any, callback: Any, rollout_buffer: Any,
                         n_rollout_steps: int) -> bool:
        if not super().collect_rollouts(env, callback, rollout_buffer, n_rollout_steps):
            return False
        rollout_buffer.compute_cost_returns_and_advantage(self.cost_value(self._last_obs),
                                                          self._last_episode_starts)
        if self._finished_costs:
            episode_cost = float(np.mean(self._finished_costs))
            self.multiplier.update(episode_cost, self.cost_limit)
            self.logger.record("lagrangian/episode_cost", episode_cost)
            self._finished_costs.clear()
        self.logger.record("lagrangian/lambda", self.multiplier.value)
        self.logger.record("lagrangian/cost_limit", self.cost_limit)
        return True

    def train(self) -> None:
        buffer = self.rollout_buffer
        buffer.advantages = combined_advantage(buffer.advantages, buffer.cost_advantages,
                                               self.multiplier.value,
                                               self.standardize_advantages)
        super().train()
        self._train_cost_critic()

    def _train_cost_critic(self) -> None:
        """Fit ``V_c`` to the cost returns: PPO's epochs and minibatches, PPO's learning rate."""
        for group in self.cost_optimizer.param_groups:
            group["lr"] = self.lr_schedule(self._current_progress_remaining)
        losses = []
        for _ in range(self.n_epochs):
            for batch in self.rollout_buffer.get(self.batch_size):
                obs = batch.observations.float()
                predicted = self.cost_critic(obs.reshape(obs.shape[0], -1)).flatten()
                loss = functional.mse_loss(predicted, batch.cost_returns)
                self.cost_optimizer.zero_grad()
                loss.backward()
                th.nn.utils.clip_grad_norm_(self.cost_critic.parameters(), self.max_grad_norm)
                self.cost_optimizer.step()
                losses.append(loss.item())
        self.logger.record("train/cost_value_loss", float(np.mean(losses)))
