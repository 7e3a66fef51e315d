"""PPO-Lagrangian against plain PPO on ``info["cost"]`` (robot-caused contact steps), one seed.

Both fine-tune the shipped reaching policy, now seeing the human (its first-layer weights on the
human's entries set to 0 first, so both start as exactly the shipped policy), for the same steps
with :func:`hri_safety_gym.rl.train`; the Lagrangian variant trains on ``r - lambda * c`` with
``lambda <- max(0, lambda + lambda_lr * (mean episode cost - budget))`` after every rollout
(:mod:`hri_safety_gym.rl.lagrangian`). The human is the stochastic one reaching 30 times a
minute right onto the robot's target (``irruption_margin=0``), so that contacts happen. Both are
then evaluated deterministically on the same held-out seeds. Run::

    python examples/lagrangian_ppo.py --timesteps 20000 --episodes 5

The safe-RL table (``hri-safety-gym train-table``, ``docs/rl.md``) compares the cost-critic
algorithms (``ppo-lag``, ``ppo-pid``) on the presets, where the cost binds.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from hri_safety_gym.envs import latest_id

ENV_ID = latest_id("Setup1")
HARSH: dict[str, Any] = {"human": "stochastic", "irruption_rate": 30.0, "irruption_margin": 0.0}
"""The stochastic human reaching 30 times a minute onto the robot's current target."""


def main() -> None:
    """Train both variants, evaluate them and print the comparison."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=int, default=20_000, help="steps per variant")
    parser.add_argument("--episodes", type=int, default=5, help="evaluation episodes")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--cost-budget", type=float, default=0.0,
                        help="allowed robot-caused contact steps per episode (default 0)")
    parser.add_argument("--out", default=None, help="run folder (default a temporary one)")
    args = parser.parse_args()

    from hri_safety_gym.rl import SHIPPED_POLICY, evaluate_policy, train
    from hri_safety_gym.rl.table import FINE_TUNE_LR

    out = Path(args.out or tempfile.mkdtemp(prefix="lagrangian_ppo_"))
    episode = {"n_placements": 30, "max_episode_seconds": 15.0}
    print(f"{'variant':<11} {'episode cost':>12} {'placements':>10} {'lambda':>7} {'train s':>8}")
    for variant, budget in (("ppo", None), ("lagrangian", args.cost_budget)):
        model = train("ppo", ENV_ID, "none", args.timesteps, args.seed, out / variant, n_envs=2,
                      env_kwargs={**HARSH, **episode}, init=SHIPPED_POLICY,
                      learning_rate=FINE_TUNE_LR, cost_budget=budget, verbose=0)
        info = json.loads((out / variant / "training.json").read_text())
        rows = evaluate_policy(model, ENV_ID, "none", args.episodes, 1000 + args.seed,
                               **HARSH, **episode)
        lam = (info["lagrangian"] or {}).get("lambda_final", float("nan"))
        print(f"{variant:<11} {np.mean([r['contacts_robot_caused'] for r in rows]):>12.2f} "
              f"{np.mean([r['placements_done'] for r in rows]):>10.2f} {lam:>7.3f} "
              f"{info['timings']['train_wall_s']:>8.0f}")


if __name__ == "__main__":
    main()
