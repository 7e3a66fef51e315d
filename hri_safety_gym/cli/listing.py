"""``hri-safety-gym list``: the env ids, safe-RL presets, methods, humans and sensors."""

from __future__ import annotations

import argparse

from hri_safety_gym.envs import ENV_IDS, SAFE_RL_IDS
from hri_safety_gym.envs.human import HUMAN_KINDS
from hri_safety_gym.safety.perception import SENSORS


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``list`` takes no options."""


def run(_: argparse.Namespace) -> int:
    """Print one line each of env ids, safe-RL presets, methods, humans and sensors; returns
    0."""
    from hri_safety_gym.methods import method_names

    print("envs:    " + " ".join(ENV_IDS))
    print("safe-rl: " + " ".join(SAFE_RL_IDS))
    print("methods: " + " ".join(method_names()))
    print("humans:  " + " ".join(HUMAN_KINDS))
    print("sensors: " + " ".join(SENSORS))
    return 0
