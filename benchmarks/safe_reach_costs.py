"""Episode costs of reference policies on the safe-RL presets: the measurement behind their
cost limits.

Per preset and policy, ``--seeds`` episodes (seeds 0, 1, ...) of the preset's fixed length;
prints, as mean ± std over the episodes, the episode cost with ``cost="contact"`` (robot-caused
contact steps) and with ``cost="ssm"`` (steps below the protective separation distance, counted
from ``info["hri"]["ssm_margin"]`` of the same episodes), the return and the placements. Policies:
``scripted`` (the scenario's trajectory, bare), ``scripted+METHOD`` (the same behind a method,
e.g. ``scripted+M-4``, ``scripted+M-4+Withdrawal``),
``random`` (uniform random joint velocities within 30 % of the limits, bare), ``still`` (zero
joint velocities: what the human alone brings)::

    MUJOCO_GL=egl python benchmarks/safe_reach_costs.py --seeds 10 --json costs.json
"""

from __future__ import annotations

import argparse
import json
from typing import Any

import gymnasium as gym
import numpy as np

import hri_safety_gym  # noqa: F401  (registers the ids)
from hri_safety_gym.baselines.policies import TrajectoryPolicy
from hri_safety_gym.envs import SAFE_RL_IDS
from hri_safety_gym.methods import make_method

POLICIES = ("scripted", "scripted+M-4", "scripted+M-4+Withdrawal", "random", "still")
RANDOM_SPEED_FRACTION = 0.3
"""The random policy's joint speeds: uniform in +-30 % of the limits (the RL action range)."""


def episode(env_id: str, policy: str, seed: int, **env_kwargs: Any) -> dict[str, float]:
    """One episode's contact cost, ssm cost, return and placements."""
    env = gym.make(env_id, **env_kwargs)
    if policy.startswith("scripted+"):
        env = make_method(policy.removeprefix("scripted+"), env)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    high = env.action_space.high * RANDOM_SPEED_FRACTION
    controller = TrajectoryPolicy(env) if policy.startswith("scripted") else None
    totals = {"contact_cost": 0.0, "ssm_cost": 0.0, "return": 0.0}
    done = False
    while not done:
        if controller is not None:
            action, _ = controller.predict(obs)
        elif policy == "random":
            action = rng.uniform(-high, high).astype(np.float32)
        else:
            action = np.zeros_like(high)
        obs, reward, terminated, truncated, info = env.step(action)
        totals["contact_cost"] += info["cost"]
        totals["ssm_cost"] += float(info["hri"]["ssm_margin"] < 0.0)
        totals["return"] += float(reward)
        done = terminated or truncated
    totals["placements"] = float(info["hri"]["task_progress"]
                                 * env.unwrapped.task_params.n_placements)
    totals["seconds"] = float(info["time"])
    env.close()
    return totals


def main() -> None:
    """Measure and print."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10, help="episodes per cell (default 10)")
    parser.add_argument("--envs", nargs="+", default=list(SAFE_RL_IDS),
                        help="preset ids (default both)")
    parser.add_argument("--policies", nargs="+", default=list(POLICIES),
                        help=f"policies (default {' '.join(POLICIES)})")
    parser.add_argument("--irruption-rate", type=float, default=None,
                        help="override the presets' rate, per minute (default the preset's)")
    parser.add_argument("--json", default=None, help="write the episodes here (default none)")
    args = parser.parse_args()
    kwargs = {} if args.irruption_rate is None else {"irruption_rate": args.irruption_rate}
    record: dict[str, Any] = {}
    for env_id in args.envs:
        for policy in args.policies:
            rows = [episode(env_id, policy, seed, **kwargs) for seed in range(args.seeds)]
            record[f"{env_id} {policy}"] = rows
            cells = []
            for key in ("contact_cost", "ssm_cost", "return", "placements"):
                values = np.array([r[key] for r in rows])
                cells.append(f"{key} {values.mean():.1f} ± {values.std():.1f}")
            print(f"{env_id:26s} {policy:13s} " + "  ".join(cells), flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(record, f, indent=1)


if __name__ == "__main__":
    main()
