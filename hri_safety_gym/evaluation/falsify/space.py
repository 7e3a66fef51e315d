"""The search space of falsification: vectors of numbers as perturbed human motions.

A search perturbs the env's own (scripted) human motion within human limits, with
:class:`~hri_safety_gym.envs.human.perturbed.PerturbedMotion`: the clock of the base motion
(stop-and-go, hurrying) and the working hand's path (via-points at searched times: reaches toward
any robot point, changes of mind), the arm following by the skeleton's inverse kinematics, with
palm speed <= 2 m/s (ISO 13855), palm acceleration <= 16.4 m/s^2, no end point of an arm faster
than 3 m/s (no teleporting), shoulder ranges and the arm above the table tops
(:class:`~hri_safety_gym.envs.human.limits.HumanLimits`, which a replay checks too). A vector of
:meth:`~hri_safety_gym.envs.human.perturbed.Perturbation.size` numbers is one motion
(:class:`SearchSpace`, :class:`MotionFactory`), and its perturbed arm is by default the one the
env's task moves (:func:`working_arm`).

Every evaluation is a replay of a motion file: a candidate is written as a joint-angle CSV
(:func:`~hri_safety_gym.envs.human.replay.write_motion`, :data:`MOTION_RATE` frames per second,
:meth:`MotionFactory.write`), so the saved worst motions reproduce their robustness exactly (the
same bytes, the same episode).
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

DEFAULT_SECONDS = 4.0
"""Simulated seconds per episode (s): one cycle of the scripted ball task, and the test cases'
whole robot motion (0.5 s hold + 1.6 to 2.0 s)."""
N_KNOTS = 4
"""Via-points of the palm offset."""
N_RATES = 4
"""Knots of the base motion's clock rate."""
MAX_OFFSET = 0.5
"""Largest palm offset per axis (m)."""
MOTION_RATE = 50.0
"""Frames per second of the motion files (the control rate)."""
MOTION_TAIL = 0.1
"""The motion files run this much (s) beyond the episode, so its last step never reaches the
recording's end."""


@dataclass(frozen=True)
class SearchSpace:
    """How vectors become motions for one env (see the module docstring).

    Attributes:
        env_id: the env whose scripted human is the base motion.
        seconds: episode length (s); the motion files cover ``seconds + MOTION_TAIL``.
        arm: the perturbed arm (None: :func:`working_arm`).
        n_knots, n_rates, max_offset: the perturbation's size
            (:class:`~hri_safety_gym.envs.human.perturbed.Perturbation`).
        rate: frames per second of the motion files.
    """

    env_id: str
    seconds: float = DEFAULT_SECONDS
    arm: str | None = None
    n_knots: int = N_KNOTS
    n_rates: int = N_RATES
    max_offset: float = MAX_OFFSET
    rate: float = MOTION_RATE

    @property
    def size(self) -> int:
        """Length of a vector."""
        from hri_safety_gym.envs.human.perturbed import Perturbation

        return Perturbation.size(self.n_knots, self.n_rates)

    @property
    def span(self) -> float:
        """Length of the motion files (s)."""
        return self.seconds + MOTION_TAIL


class MotionFactory:
    """Builds the perturbed motions of a :class:`SearchSpace` (the base env is built once)."""

    def __init__(self, space: SearchSpace, seed: int = 0) -> None:
        from hri_safety_gym.envs.human.limits import HumanLimits

        self.space = space
        env = gym.make(space.env_id, max_episode_seconds=space.seconds)
        env.reset(seed=seed)
        unwrapped = env.unwrapped
        self.base = unwrapped.motion
        self.tables = tuple(getattr(unwrapped.spec_scene, "tables", ()))
        self.arm = space.arm or working_arm(unwrapped)
        self.limits = HumanLimits()
        env.close()

    def motion(self, x: np.ndarray):
        """The :class:`~hri_safety_gym.envs.human.perturbed.PerturbedMotion` of vector ``x``."""
        from hri_safety_gym.envs.human.perturbed import Perturbation, PerturbedMotion

        s = self.space
        p = Perturbation.from_vector(x, s.span, s.n_knots, s.n_rates, s.max_offset)
        return PerturbedMotion(self.base, p, s.span, self.arm, self.tables, self.limits)

    def violation(self, motion) -> tuple[float, dict[str, float]]:
        """Total and per-limit violations of ``motion`` as written (0: valid)."""
        parts = motion.violations(self.space.rate, self.space.span)
        return float(sum(parts.values())), parts

    def write(self, motion, path: Path) -> Path:
        """Write ``motion`` as the joint-angle CSV that the search replays."""
        from hri_safety_gym.envs.human.replay import write_motion

        return write_motion(path, motion, self.space.span, self.space.rate, kind="angles")

    def text(self, motion) -> str:
        """The CSV text of :meth:`write`."""
        with tempfile.TemporaryDirectory(prefix="hri-falsify-") as tmp:
            return self.write(motion, Path(tmp) / "motion.csv").read_text()


def working_arm(env) -> str:
    """The human arm a search perturbs by default: the layout's moving arm (the setups' ball
    task), else the arm of the test case's palm target (``human_reach``), else
    :func:`nearest_arm`."""
    layout = getattr(env, "layout", None)
    moving = getattr(layout, "moving_arms", ())
    if moving:
        return moving[0]
    reach = getattr(layout, "human_reach", ())
    if reach:
        return reach[0][0]
    return nearest_arm(env)


def nearest_arm(env) -> str:
    """The human arm whose palm is nearest to a robot point in the env's current state."""
    from hri_safety_gym.envs.human.skeleton import skeleton_for

    state = env.safety_state()
    endpoints = env.motion.endpoints(0.0)
    sk = getattr(env.motion, "skeleton", None) or skeleton_for()
    best = {side: float(np.min(np.linalg.norm(state.robot_points - sk.palm_position(
        endpoints, side), axis=1))) for side in ("right", "left")}
    return min(best, key=best.get)
