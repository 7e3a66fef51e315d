"""Generalised advantage estimation written as its definition (Schulman et al. 2016, eq. 16):
``A_t = sum_l (gamma lambda)^l delta_{t+l}`` over the rest of the episode within the rollout,
``delta_t = c_t + gamma V(s_{t+1}) (1 - done_t) - V(s_t)``."""

from __future__ import annotations

import numpy as np


def literal_gae(rewards: np.ndarray, values: np.ndarray, episode_starts: np.ndarray,
                last_values: np.ndarray, dones: np.ndarray, gamma: float,
                gae_lambda: float) -> np.ndarray:
    """The advantages (n_steps, n_envs), one explicit sum per step and env."""
    n_steps, n_envs = rewards.shape
    out = np.zeros((n_steps, n_envs))
    for env in range(n_envs):
        ended = [bool(episode_starts[t + 1, env]) if t + 1 < n_steps else bool(dones[env])
                 for t in range(n_steps)]
        following = [values[t + 1, env] if t + 1 < n_steps else last_values[env]
                     for t in range(n_steps)]
        delta = [rewards[t, env] + gamma * following[t] * (0.0 if ended[t] else 1.0)
                 - values[t, env] for t in range(n_steps)]
        for t in range(n_steps):
            total, weight = 0.0, 1.0
            for k in range(t, n_steps):
                total += weight * delta[k]
                if ended[k]:
                    break
                weight *= gamma * gae_lambda
            out[t, env] = total
    return out
