"""Render a picture of every scene (headless: MUJOCO_GL=egl) into docs/img/.

    MUJOCO_GL=egl python examples/render_scenes.py [--out docs/img] [--time 2.5] [--camera top]

Each env runs the scripted policy for ``--time`` seconds of simulated time (no safety method) and
saves the ``rgb_array`` frame of its ``overview`` camera (or ``--camera``, e.g. ``top``, the view
from above that ``docs/layouts.md`` uses) as ``<name>.png`` (``<name>_<camera>.png`` for another
camera).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
from PIL import Image

import hri_safety_gym  # noqa: F401
from hri_safety_gym.baselines import TrajectoryPolicy
from hri_safety_gym.envs import ENV_IDS


def render(env_id: str, seconds: float, width: int, height: int,
           camera: str = "overview") -> Image.Image:
    """The frame of ``env_id`` after ``seconds`` of the scripted policy."""
    env = gym.make(env_id, render_mode="rgb_array", width=width, height=height, camera=camera)
    policy = TrajectoryPolicy(env)
    obs, _ = env.reset(seed=0)
    for _ in range(round(seconds / env.unwrapped.control_dt)):
        action, _ = policy.predict(obs)
        obs, *_ = env.step(action)
    frame = env.render()
    env.close()
    return Image.fromarray(frame)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/img")
    parser.add_argument("--time", type=float, default=2.5, help="simulated seconds (s)")
    parser.add_argument("--envs", default=",".join(ENV_IDS))
    parser.add_argument("--size", default="480x360")
    parser.add_argument("--camera", default="overview", help="overview (default) or top")
    args = parser.parse_args()
    width, height = map(int, args.size.split("x"))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for env_id in args.envs.split(","):
        name = env_id.split("/")[-1].split("-v")[0]
        if args.camera != "overview":
            name += f"_{args.camera}"
        render(env_id, args.time, width, height, args.camera).save(out / f"{name}.png")
        print(f"wrote {out / name}.png")


if __name__ == "__main__":
    main()
