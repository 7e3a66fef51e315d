"""``hri-safety-gym record``: a GIF or MP4 of one episode (headless)."""

from __future__ import annotations

import argparse
import sys

from hri_safety_gym.cli.common import (
    add_robot_arguments,
    expand_envs,
    expand_methods,
    number,
    robot,
)
from hri_safety_gym.errors import ParameterError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``record``."""
    parser.add_argument("env", help="env id or short name, e.g. TC1 (the latest version)")
    parser.add_argument("--method", default="none",
                        help="a method name or package.module:attribute spec (default none)")
    add_robot_arguments(parser)
    parser.add_argument("--out", default="episode.gif",
                        help="the animation, .gif or .mp4 (default %(default)s)")
    parser.add_argument("--seconds", type=number(float, 0.0), default=10.0,
                        help="simulated seconds (default %(default)g)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the episode (default 0)")
    parser.add_argument("--fps", type=number(float, 0.0), default=15.0,
                        help="frames per second, rounded to a whole number of control steps "
                             "per frame; plays in real time (default %(default)g)")
    parser.add_argument("--width", type=number(int, 1, strict=False), default=480,
                        help="frame width in pixels (default %(default)s)")
    parser.add_argument("--height", type=number(int, 1, strict=False), default=360,
                        help="frame height in pixels (default %(default)s)")
    parser.add_argument("--motion", default=None,
                        help="replay this motion file as the human (e.g. one of falsify's; "
                             "default: the env's scripted human)")
    parser.add_argument("--allow-superhuman", action="store_true",
                        help="replay a --motion beyond the human limits (palm 2 m/s and "
                             "16.4 m/s^2, arm points 3 m/s, shoulder ranges) instead of "
                             "refusing it (default off)")


def run(args: argparse.Namespace) -> int:
    """Render one episode into ``args.out``; returns 0."""
    import gymnasium as gym

    from hri_safety_gym.evaluation.recording import check_animation_path, record_episode
    from hri_safety_gym.evaluation.runner import load_controller
    from hri_safety_gym.methods import make_method

    env_id = expand_envs(args.env)[0]
    method = expand_methods(args.method)[0]
    controller = load_controller(*robot(args))
    out = check_animation_path(args.out)
    if args.allow_superhuman and not args.motion:
        raise ParameterError("--allow-superhuman needs --motion (a replayed motion file)")
    human = {"human": "replay", "motion_file": args.motion,
             "allow_superhuman": args.allow_superhuman} if args.motion else {}
    env = make_method(method, gym.make(env_id, render_mode="rgb_array", width=args.width,
                                       height=args.height, max_episode_seconds=args.seconds,
                                       **human))
    if getattr(env.unwrapped.motion, "superhuman", False):
        print(f"warning: superhuman motion: {env.unwrapped.motion.limit_report()}",
              file=sys.stderr)
    frames = record_episode(env, out, seed=args.seed, fps=args.fps, controller=controller)
    print(f"wrote {out} ({frames} frames)")
    return 0
