"""``hri-safety-gym smoke``: a short safety regression check for CI (exit 1 on failure)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hri_safety_gym.cli.common import (
    add_robot_arguments,
    expand_envs,
    expand_methods,
    number,
    robot,
    seed_list,
)
from hri_safety_gym.errors import ParameterError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``smoke``."""
    add_robot_arguments(parser)
    parser.add_argument("--method", default=None,
                        help="the safety method (default M-4; with --motions: the method each "
                             "motion was found with, and its keywords)")
    parser.add_argument("--motions", default=None,
                        help="replay the motions saved by 'falsify' in this folder (or its "
                             "motions/) instead of the smoke episodes (default: the smoke "
                             "episodes)")
    parser.add_argument("--allow-superhuman", action="store_true",
                        help="with --motions: replay motions beyond the human limits (marked "
                             "'superhuman motion') instead of failing them (default off)")
    parser.add_argument("--envs", default=None, help="default: TC1-6, Setup1, Setup2 (short)")
    parser.add_argument("--seeds", type=seed_list, default=[0], help="comma list (default 0)")
    parser.add_argument("--baseline", default=None,
                        help="baseline file of --write-baseline (default: none, no slowdown "
                             "check)")
    parser.add_argument("--max-contacts", type=number(int, 0, strict=False), default=0,
                        help="robot-caused contact steps allowed per episode (default 0)")
    parser.add_argument("--max-slowdown", type=number(float, 0.0, strict=False), default=0.10,
                        help="allowed completion-time increase over the baseline (default "
                             "0.10)")
    parser.add_argument("--json", default=None,
                        help="write the results as JSON to this file (default: none)")
    parser.add_argument("--write-baseline", default=None,
                        help="record this run as a baseline in this file (default: none)")


def run(args: argparse.Namespace) -> int:
    """Run the smoke episodes (or replay ``--motions``) and print the table; returns 1 if a
    check failed, else 0."""
    import json

    from hri_safety_gym.evaluation.smoke import SMOKE_ENVS, run_smoke, write_baseline

    controller, policy = robot(args)
    if args.allow_superhuman and not args.motions:
        raise ParameterError("--allow-superhuman needs --motions (replayed motion files)")
    method = expand_methods(args.method)[0] if args.method else None
    if args.motions:
        from hri_safety_gym.evaluation.smoke import run_motions

        result = run_motions(args.motions, method=method, max_contacts=args.max_contacts,
                             policy=policy, controller_spec=controller,
                             allow_superhuman=args.allow_superhuman)
    else:
        envs = expand_envs(args.envs) if args.envs else list(SMOKE_ENVS)
        result = run_smoke(method=method or "M-4", envs=envs, seeds=args.seeds,
                           baseline=args.baseline, max_contacts=args.max_contacts,
                           max_slowdown=args.max_slowdown, policy=policy,
                           controller_spec=controller)
    print(result.table())
    if args.json:
        Path(args.json).write_text(json.dumps(result.to_json(), indent=2, default=str) + "\n")
    if args.write_baseline:
        print(f"wrote baseline {write_baseline(result, args.write_baseline)}")
    for failure in result.failures:
        print(f"FAIL {failure}", file=sys.stderr)
    print("smoke: passed" if result.passed else f"smoke: {len(result.failures)} failed")
    return 0 if result.passed else 1
