"""Headless recordings of one episode as a GIF or MP4 (``hri-safety-gym record``, and the worst
case of ``hri-safety-gym falsify``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym

from hri_safety_gym.errors import ParameterError
from hri_safety_gym.evaluation.rollout import steps

ANIMATION_SUFFIXES = (".gif", ".mp4")


def check_animation_path(out: str | Path) -> Path:
    """``out`` as a Path if it ends in .gif or .mp4.

    Raises:
        ParameterError: another suffix.
    """
    out = Path(out)
    if out.suffix.lower() not in ANIMATION_SUFFIXES:
        raise ParameterError(f"--out must end in .gif or .mp4, got {out.name}")
    return out


def record_episode(env: gym.Env, out: str | Path, seed: int = 0, fps: float = 15.0,
                   controller: Any = None) -> int:
    """Run one episode of ``env`` (made with ``render_mode="rgb_array"``) with ``controller``
    (the scripted robot when None), render every ``round(render_fps / fps)``-th step and write
    the frames to ``out`` (.gif with Pillow, .mp4 with imageio); returns the number of frames.

    ``fps`` (frames per second) is rounded to a whole number of control steps per frame, and the
    animation plays in real time: at the env's ``metadata["render_fps"]`` (its control steps per
    second) divided by the steps per frame.

    Raises:
        ParameterError: a bad suffix, or .mp4 without imageio.
    """
    from PIL import Image

    out = check_animation_path(out)
    render_fps = env.metadata["render_fps"]
    every = max(1, round(render_fps / fps))
    fps = render_fps / every
    frames = [env.render() for i, _ in enumerate(steps(env, controller, seed=seed))
              if i % every == 0]
    env.close()
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.suffix.lower() == ".gif":
        images = [Image.fromarray(f) for f in frames]
        images[0].save(out, save_all=True, append_images=images[1:], loop=0,
                       duration=round(1000 / fps))
    else:
        try:
            import imageio.v3 as iio
        except ImportError:
            raise ParameterError("writing .mp4 needs imageio with ffmpeg "
                                 "(pip install imageio imageio-ffmpeg); or use --out x.gif") \
                from None
        iio.imwrite(out, frames, fps=fps)
    return len(frames)
