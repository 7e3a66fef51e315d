"""Validity constraints of a scene, measured on its compiled MuJoCo model before any method runs.

A benchmark's rankings must come from the methods, not from where the scene puts a mannequin's
idle arm. This module measures each condition of a valid setup or test case
on the env's own compiled model (MuJoCo's collision pass with the distance margin, the scripted
human's motion, the robot's own task configurations) and returns the numbers, so a test, the
layout search (``benchmarks/layout_search.py``) and ``hri-safety-gym validate`` judge the same
figures.

Setups (:func:`check_setup`), over one cycle of the scripted human (4 s, sampled at 50 Hz):

1. ``home``: at the robot's home pose every robot-human pair is at least ``D_MIN + HOME_MARGIN``
   (0.15 m) apart, so every method can start and nothing is blocked by the scene itself.
2. ``idle``: with the robot at home, at each of its five targets and halfway (in joint space)
   between every two of them, whenever the robot's working (right) arm is within ``D_MAX`` of the
   human, the closest human segment is not an idle limb (the idle arm's upper arm, forearm and
   hand, the legs): the idle limbs are posed away from the robot. A stricter rule reads "the
   closest segment is one of the working arm"; that also excludes the trunk, which no reading
   of setups 2, 4, 6 and 7 at the text's separations keeps beyond D_max of the robot's
   extended arm (the layout search's table, ``docs/layouts.md``): the trunk is left out and its
   distance reported.
3. ``reach``: over those configurations the human's working hand comes within ``D_MAX`` of the
   robot's working arm in the cycle (close interaction, "robot and human very close most of the
   time"); it never touches the robot at home (1.).
4. ``nominal`` (:func:`hri_safety_gym.baselines.validity.nominal_run`, the costly one, run by
   the tests): with no method the scripted task completes (30 placements) with no robot-human
   contact. It drives the env with the scripted baseline policy, a layer above the envs, so it
   lives with the baselines, as does :func:`hri_safety_gym.baselines.validity.check` (every
   check of a registered id).

Test cases (:func:`check_test_case`): at the start every pair is farther apart than ``D_MIN``,
unless the layout says its text makes it start closer (none does).

Distances are MuJoCo's signed surface distances (m) between the robot's and the human's capsules.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hri_safety_gym.envs.human.body import mocap_poses
from hri_safety_gym.envs.human.segments import SEGMENTS

D_MIN = 0.10
"""AVM's and M-2's D_min (m), section 3.3.5."""
D_MAX = 0.30
"""AVM's, M-1's and M-2's D_max (m), section 3.3.5."""
HOME_MARGIN = 0.05
"""At home every pair keeps D_MIN plus this (m)."""
SAMPLE_DT = 0.02
"""Time step (s) of the sweep over the human's cycle."""

ROBOT_WORKING_ARM = ("r_shoulder", "r_upper_arm", "r_forearm", "r_hand")
"""Geoms of the robot's working (right) arm: its end-effector places the targets."""


TRUNK = ("Pelvis", "L5", "L3", "T12", "T8", "Neck", "Head", "RightShoulder", "LeftShoulder")
"""The human's trunk, head and shoulder girdle: not limbs. Standing at the text's separations in
front of the robot (0.76, 0.78 m), the trunk is within D_max of the robot's working arm in every
reading (``docs/layouts.md``), so the idle check leaves it out and reports its distance."""


def idle_limbs(idle_side: str) -> tuple[str, ...]:
    """The idle limbs: the idle arm and both legs."""
    s = idle_side.capitalize()
    legs = tuple(f"{side}{part}" for side in ("Right", "Left")
                 for part in ("UpperLeg", "LowerLeg", "Foot", "Toe"))
    return (f"{s}UpperArm", f"{s}ForeArm", f"{s}Hand", *legs)


def human_arm(side: str) -> tuple[str, ...]:
    """The segments of the human's ``side`` arm that count as the working arm."""
    s = side.capitalize()
    return (f"{s}UpperArm", f"{s}ForeArm", f"{s}Hand")


@dataclass(frozen=True)
class Check:
    """One constraint: its name, the measured figure, the bound and whether it holds."""

    name: str
    value: float
    bound: str
    holds: bool
    detail: str = ""

    def __str__(self) -> str:
        mark = "ok" if self.holds else "FAILS"
        return f"{self.name}: {self.value:.3f} ({self.bound}) {mark}" + (
            f"; {self.detail}" if self.detail else "")


@dataclass(frozen=True)
class Validity:
    """The checks of one env; ``valid`` when all hold."""

    env: str
    checks: tuple[Check, ...] = field(default_factory=tuple)
    near_share: float = float("nan")
    """Setups: the share of the (robot configuration, cycle time) samples with the human's
    working hand within D_MAX of the robot's working arm (how much they interact)."""

    @property
    def valid(self) -> bool:
        """All checks hold."""
        return all(c.holds for c in self.checks)

    def failures(self) -> list[str]:
        """One line per failed check."""
        return [f"{self.env}: {c}" for c in self.checks if not c.holds]

    def __getitem__(self, name: str) -> Check:
        return next(c for c in self.checks if c.name == name)


class _Probe:
    """Pair distances of an env's compiled model at given robot and human states."""

    def __init__(self, env) -> None:
        self.env = env.unwrapped
        self.sim = self.env.sim
        sim = self.sim
        self.robot_geoms = np.flatnonzero(sim.is_robot_geom)
        self.robot_names = tuple(sim.geom_name(g) for g in self.robot_geoms)
        self._row = np.full(sim.model.ngeom, -1)
        self._row[self.robot_geoms] = np.arange(len(self.robot_geoms))

    def distances(self, q: np.ndarray, t: float) -> np.ndarray:
        """(robot geoms, 23) signed surface distances (m; ``inf`` beyond the margin) with the
        robot's commanded joints at ``q`` (rad) and the human at its pose of time ``t`` (s)."""
        sim = self.sim
        sim.data.qpos[sim.qpos_index] = q
        sim.set_human(*mocap_poses(self.env.motion.endpoints(t)))
        sim.measure(all_pairs=True)
        out = np.full((len(self.robot_geoms), len(SEGMENTS)), np.inf)
        n = sim.data.ncon
        if n:
            geoms = sim.data.contact.geom[:n]
            dist = sim.data.contact.dist[:n]
            robot_first = sim.is_robot_geom[geoms[:, 0]]
            robot = np.where(robot_first, geoms[:, 0], geoms[:, 1])
            human = np.where(robot_first, geoms[:, 1], geoms[:, 0])
            np.minimum.at(out, (self._row[robot], sim.segment_of_geom[human]), dist)
        return out


def _cycle_times(env) -> np.ndarray:
    period = getattr(env.unwrapped.motion, "repeat_period", None) or 4.0
    return np.arange(0.0, period, SAMPLE_DT)


def task_configurations(env) -> np.ndarray:
    """The robot's home, its target configurations and the joint-space midpoints of every two
    targets (rad), the configurations the idle-limb and reach checks look at."""
    base = env.unwrapped
    targets = np.asarray(base.task.configurations)
    mids = [(targets[i] + targets[j]) / 2 for i in range(len(targets))
            for j in range(i + 1, len(targets))]
    return np.vstack([base.home[None], targets, *(m[None] for m in mids)])


def check_setup(env, name: str | None = None, reset: bool = True,
                stop_early: bool = False) -> Validity:
    """The static checks 1-3 of a setup env (see the module doc), with their numbers.

    Args:
        env: a ``HRISafety/Setup*`` env (scripted human).
        name: the env's name in the report (default: its spec id).
        reset: reset the env (seed 0) first; False when the caller has replaced its layout and
            motion (the layout search).
        stop_early: return after the home check when it fails (the search's shortcut).
    """
    if reset:
        env.reset(seed=0)
    base = env.unwrapped
    probe = _Probe(env)
    times = _cycle_times(env)
    configs = task_configurations(env)
    hands = [SEGMENTS.index(f"{side.capitalize()}Hand") for side in base.layout.moving_arms]
    idle_side = next(side for side in ("right", "left") if side not in base.layout.moving_arms)
    idle = [SEGMENTS.index(s) for s in idle_limbs(idle_side)]
    trunk = [i for i, s in enumerate(SEGMENTS) if s in TRUNK]
    arm_rows = [probe.robot_names.index(g) for g in ROBOT_WORKING_ARM]
    home = np.array([probe.distances(configs[0], t) for t in times])
    flat = np.unravel_index(np.argmin(home), home.shape)
    home_min = float(home[flat])
    checks = [Check("home", home_min, f">= {D_MIN + HOME_MARGIN:.2f} m",
                    home_min >= D_MIN + HOME_MARGIN,
                    f"{probe.robot_names[flat[1]]} - {SEGMENTS[flat[2]]} at t = "
                    f"{times[flat[0]]:.2f} s")]
    if stop_early and not checks[0].holds:
        return Validity(name or (env.spec.id if env.spec else "setup"), tuple(checks))
    # (configs, times, robot geoms, segments)
    d = np.array([home, *([probe.distances(q, t) for t in times] for q in configs[1:])])
    arm = d[:, :, arm_rows].min(axis=2)                     # (configs, times, segments)
    closest = arm.argmin(axis=2)
    near = arm.min(axis=2) < D_MAX
    bad = near & np.isin(closest, idle)
    idle_min = float(arm[..., idle].min())
    trunk_min = float(arm[..., trunk].min())
    trunk_closest = float((near & np.isin(closest, trunk)).mean())
    detail = (f"trunk {trunk_min:.3f} m from the working arm, the closest in "
              f"{trunk_closest:.1%} of the samples")
    if bad.any():
        c, k = np.argwhere(bad)[0]
        detail = (f"{SEGMENTS[closest[c, k]]} closest at {arm[c, k].min():.3f} m (config {c}, "
                  f"t = {times[k]:.2f} s), {bad.mean():.1%} of the samples; " + detail)
    checks.append(Check("idle", idle_min, "closest to the working arm within D_max is never an "
                        "idle limb", not bad.any(), detail))
    hand = arm[..., hands].min(axis=-1)                     # (configs, times)
    reach = float(hand.min())
    share = float((hand < D_MAX).mean())
    checks.append(Check("reach", reach, f"< {D_MAX:.2f} m", reach < D_MAX,
                        f"the working hand within D_max in {share:.0%} of the samples"))
    return Validity(name or (env.spec.id if env.spec else "setup"), tuple(checks), share)


def check_test_case(env, name: str | None = None) -> Validity:
    """The start check of a test case: every pair farther apart than D_MIN at t = 0."""
    _, info = env.reset(seed=0)
    start = float(info["hri"]["min_distance"])
    allowed = getattr(env.unwrapped.layout, "starts_inside_d_min", "")
    holds = start > D_MIN or bool(allowed)
    return Validity(name or (env.spec.id if env.spec else "case"),
                    (Check("start", start, f"> {D_MIN:.2f} m", holds, allowed),))
