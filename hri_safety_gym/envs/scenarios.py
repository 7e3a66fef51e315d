"""The eight simplified HRI scenarios of section 3.3.5 (``HRISafety/Setup1-v1`` .. ``Setup8``)."""

from __future__ import annotations

import numpy as np

from hri_safety_gym.envs.base import HRIEnv
from hri_safety_gym.envs.human.factory import make_motion
from hri_safety_gym.envs.human.motion import HumanMotion
from hri_safety_gym.envs.layouts import SETUP_LAYOUTS, SETUPS, SetupLayout
from hri_safety_gym.envs.scene import SceneSpec
from hri_safety_gym.envs.tasks import PlacementTask, PlacementTaskParams, reach_configurations
from hri_safety_gym.errors import ParameterError


class SetupEnv(HRIEnv):
    """HRI scenario N: the robot places its hand 30 times while a human moves balls beside it.

    ## Description
    A human-size humanoid (HRP-4-like, 1.51 m, 39 kg) and a human (1.74 m, 73 kg, 23 segments)
    work at a 0.70 m table, placed as in setup N of the dissertation's Fig. 3.16 (right-feet
    separations 0.76, 0.76, 0.78, 0.78, 0.78, 0.78, 0.49, 0.67 m; orientations in
    :mod:`hri_safety_gym.envs.layouts`). The robot places its right end-effector 30 times at
    targets chosen at random (seeded) among 5 positions on a plane 0.20 m above the table. The
    scripted human moves balls between three boxes on the table, one move per second (the
    metronome), with the arm named by the layout.

    ## Action space
    ``Box(-limits, limits, (16,), float32)``: joint velocity commands (rad/s) for chest pitch, chest
    yaw, right arm (shoulder pitch/roll/yaw, elbow pitch, wrist yaw/pitch/roll) and left arm, in
    :data:`~hri_safety_gym.envs.robot.COMMANDED_JOINTS` order, bounded by the joint speed limits.
    MuJoCo integrates them into position targets of the position servos (integrated-velocity
    actuators). A command out of the bounds or non-finite raises ``ValueError``.

    ## Observation space
    ``Box(-inf, inf, (181,), float64)``, layout in ``env.unwrapped.obs_layout``:

    | slice | name | unit |
    |---|---|---|
    | 0:16 | joint positions | rad |
    | 16:32 | joint velocities | rad/s |
    | 32:38 | right and left end-effector positions (world) | m |
    | 38:41 | current target minus task end-effector | m |
    | 41:110 | centres of the 23 human segments (world) | m |
    | 110:179 | velocities of those centres | m/s |
    | 179 | min robot-human surface distance (capped at 10) | m |
    | 180 | task progress (placements done / 30) | 1 |

    ## Rewards and costs
    A reaching reward, the sum of ``info["reward_progress"]`` (``progress_gain``, 10, per metre
    the hand came closer to its current target), ``info["reward_placement"]``
    (``placement_bonus``, 1, per placement) and ``info["reward_action"]`` (-``action_penalty``,
    0.001, x the sum of the squared joint velocities as fractions of their limits).
    ``info["cost"]`` is 1 on a step with a robot-caused contact: the command moves the robot's
    point of some contact into the human along the contact normal faster than 0.01 m/s (a
    contact the human makes with a still or retreating robot is the human's and costs nothing).
    ``info["hri"]`` holds distance, contact, attribution (``robot_caused``,
    ``robot_caused_at_closest``, ``robot_normal_speed``, ``human_normal_speed``), the ISO/TS 15066
    transient assessment at the onset of a robot-caused contact (``iso_transient``) and speed
    figures; see the info contract (docs/concepts/info.md).

    ## Episode end
    Terminated after the 30th placement; truncated at ``max_episode_seconds`` (400 s) of simulated
    time.

    ## Arguments
    ``setup`` (1..8, fixed by the id), ``human`` ("scripted" | "stochastic" | "replay" |
    "none": no human, its body parked far below the floor),
    ``motion_file`` (the recording of ``human="replay"``), ``sensor`` ("suit" | "depth"),
    ``control_dt`` (0.02 s), ``max_episode_seconds`` (400 s), ``n_placements`` (30),
    the reward weights ``progress_gain`` (10 per m), ``placement_bonus`` (1) and
    ``action_penalty`` (0.001),
    ``layout_version`` (fixed by the id: 1 for v0/v1, 2 for v2, 3 for v3, whose setups are
    v2's but setup 3; default 3, the latest),
    ``layout`` (a custom
    :class:`~hri_safety_gym.envs.layouts.SetupLayout` instead of the id's, e.g. a candidate of
    the layout search),
    ``render_mode`` (None | "rgb_array" | "human"). Other keyword arguments go to the human's
    motion (e.g. ``irruption_rate=`` of the stochastic human, ``loop=`` of a replay), see
    :data:`hri_safety_gym.envs.human.factory.HUMAN_KEYWORDS` for which kind takes which; a
    keyword of another kind (``human="scripted", irruption_rate=30``) or of none raises
    ``ParameterError`` / ``UnknownNameError`` naming it and listing what the chosen human takes.

    ## Version history
    v3: attribution by the robot's command or actual motion, servos with anti-windup, the fixed
    info schema; the layouts as v2 but setup 3's, re-fitted so that M-4+Withdrawal completes it
    (:data:`~hri_safety_gym.envs.layouts.SETUP3_V3`; see :data:`~hri_safety_gym.envs.LATEST`).
    v2: the layouts (:data:`~hri_safety_gym.envs.layouts.SETUPS_V2`), valid by
    construction (:mod:`hri_safety_gym.envs.validity`) and fitted by a documented search
    (``benchmarks/layout_search.py``, ``docs/layouts.md``) to the dissertation's qualitative
    efficiency claims; ``human="none"`` (no human, the dissertation's reference). Physics,
    spaces and ``info`` as v1.
    v1: ``info["cost"]`` on robot-caused contacts only; attribution and ISO/TS 15066 transient
    assessment in ``info["hri"]`` (scenes, physics and every other field as v0).
    v0: first release (``info["cost"]`` on any contact while the command moves some robot
    point faster than 0.01 m/s, in any direction).
    """

    def __init__(self, setup: int, *, n_placements: int = 30, layout_version: int = 3,
                 layout: SetupLayout | None = None, progress_gain: float = 10.0,
                 placement_bonus: float = 1.0, **kwargs) -> None:
        if not isinstance(setup, int | np.integer) or not 1 <= setup <= len(SETUPS):
            raise ParameterError(f"setup must be an int in [1, {len(SETUPS)}], got {setup!r}")
        if not isinstance(n_placements, int | np.integer) or isinstance(n_placements, bool):
            raise ParameterError(f"n_placements must be an int in [1, 10000], got "
                                 f"{n_placements!r}")
        if layout_version not in SETUP_LAYOUTS:
            raise ParameterError(f"layout_version must be one of {sorted(SETUP_LAYOUTS)}, got "
                                 f"{layout_version!r}")
        if layout is not None and not isinstance(layout, SetupLayout):
            raise ParameterError(f"layout must be a SetupLayout or None, got {layout!r}")
        self.layout: SetupLayout = (layout if layout is not None
                                    else SETUP_LAYOUTS[layout_version][setup - 1])
        self.task_params = PlacementTaskParams(n_placements=n_placements,
                                               progress_gain=progress_gain,
                                               placement_bonus=placement_bonus)
        super().__init__(**kwargs)

    def _scene_spec(self) -> SceneSpec:
        lay = self.layout
        return SceneSpec(tables=lay.tables, boxes=lay.boxes, targets=lay.targets)

    def _make_task(self) -> PlacementTask:
        configs, home_ee = reach_configurations(self.layout.targets, side="r")
        return PlacementTask(configs, self.layout.targets, home_ee, self.task_params)

    def _make_motion(self) -> HumanMotion:
        lay = self.layout
        return make_motion(self.human, root_position=lay.human_root, root_yaw=lay.human_yaw,
                           boxes=lay.boxes, arms=lay.moving_arms, robot_targets=lay.targets,
                           motion_file=self.motion_file, idle_pose=dict(lay.idle_pose),
                           **self.human_params)
