"""``hri-safety-gym check``: Gymnasium's API checks, seeded determinism and pickling of one
env."""

from __future__ import annotations

import argparse
import re
import sys
import warnings

from hri_safety_gym.cli.common import expand_envs
from hri_safety_gym.errors import HRISafetyError

_ANSI = re.compile(r"\x1b\[[0-9;]*m")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``check``."""
    parser.add_argument("env", help="env id or short name, e.g. TC3 (the latest version)")


def run(args: argparse.Namespace) -> int:
    """Run the checks, printing Gymnasium's warnings plain; returns 0 (a failed check
    raises)."""
    import pickle

    import gymnasium as gym
    import numpy as np
    from gymnasium.utils.env_checker import check_env

    from hri_safety_gym.evaluation.rollout import steps

    env_id = expand_envs(args.env)[0]
    with warnings.catch_warnings(record=True) as caught:   # Gymnasium's, printed plain below
        warnings.simplefilter("always")
        check_env(gym.make(env_id, max_episode_seconds=2.0).unwrapped, skip_render_check=True)
        runs = []
        for _ in range(2):
            env = gym.make(env_id, max_episode_seconds=2.0)
            runs.append(np.array([step.observation
                                  for step in steps(env, seed=0, max_steps=50)]))
    for message in dict.fromkeys(_plain(str(w.message)) for w in caught):
        print(f"warning: {message}", file=sys.stderr)
    if not np.array_equal(runs[0], runs[1]):
        raise HRISafetyError(f"{env_id}: two rollouts with the same seed differ")
    pickle.loads(pickle.dumps(env.unwrapped))
    print(f"{env_id}: check_env, seeded determinism and pickling OK")
    return 0


def _plain(message: str) -> str:
    """A Gymnasium warning without its colour codes and its ``WARN:`` prefix."""
    return _ANSI.sub("", message).removeprefix("WARN: ").strip()
