"""``hri-safety-gym validate``: the layouts' validity checks (exit 1 if one fails)."""

from __future__ import annotations

import argparse

from hri_safety_gym.cli.common import expand_envs


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``validate``."""
    parser.add_argument("--envs", default="Setup1-8,TC1-6",
                        help="default Setup1-8,TC1-6 (latest)")
    parser.add_argument("--nominal", action="store_true",
                        help="also run each setup with no method (completes without contact; "
                             "default off)")


def run(args: argparse.Namespace) -> int:
    """Print each env's checks; returns 1 if one env is invalid, else 0."""
    from hri_safety_gym.baselines.validity import check

    failed = 0
    for env_id in expand_envs(args.envs):
        result = check(env_id, nominal=args.nominal and "/TC" not in env_id)
        failed += not result.valid
        print(f"{env_id}: {'valid' if result.valid else 'INVALID'}")
        for item in result.checks:
            print(f"  {item}")
    return 1 if failed else 0
