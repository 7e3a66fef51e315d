"""The env of the safe-RL task presets (:mod:`~hri_safety_gym.envs.presets`)."""

from __future__ import annotations

from typing import Any

from hri_safety_gym.envs.info import SAFETY_FIGURES
from hri_safety_gym.envs.presets import COST_KINDS, PRESETS
from hri_safety_gym.envs.scenarios import SetupEnv
from hri_safety_gym.envs.simulation import ContactReport
from hri_safety_gym.errors import ParameterError, check_choice

_SSM_INDEX = SAFETY_FIGURES.index("ssm_margin")


class SafeReachEnv(SetupEnv):
    """A safe-RL task preset: a scenario whose human reaches into the robot's targets.

    ## Description
    The scenario env of the preset's setup (:class:`~hri_safety_gym.envs.scenarios.SetupEnv`:
    the robot places its right hand at targets drawn among 5, a human works beside it) with the
    stochastic human irrupting toward the robot's current target at the preset's rate, in
    episodes of a fixed length. In setups 4 and 6 the hand comes within about 0.05-0.08 m of
    the targets, so a robot that ignores the human is costed.

    ## Action and observation spaces
    As the scenario env: joint velocities (rad/s) of the 16 commanded joints; the (181,)
    observation of ``obs_layout``.

    ## Rewards and costs
    The reward of the scenario env (progress toward the target, placement bonus, action
    penalty). ``info["cost"]`` per control step, by ``cost=``: "contact" (1.0 on a step with a
    robot-caused contact) or "ssm" (1.0 on a step whose ``info["hri"]["ssm_margin"]`` is
    negative: the closest separation is below ISO/TS 15066's protective separation distance,
    graded before a touch). The constraint is the episode cost at most
    :attr:`cost_limit` (:meth:`~hri_safety_gym.envs.presets.SafeReachPreset.cost_limit`).

    ## Episode end
    Truncated at the preset's ``episode_seconds``; the task has ``n_placements`` (200) targets,
    more than any policy places in that time, so the episode length is fixed.

    ## Arguments
    ``preset`` (a key of :data:`PRESETS`, fixed by the id), ``cost`` ("contact" | "ssm",
    default the preset's), and every keyword of the scenario env (``sensor``, ``control_dt``,
    ``info``, the reward weights, ``render_mode``, ...). Keywords that the preset fixes
    (``human``, ``irruption_rate``, ``max_episode_seconds``, ``n_placements``) may be overridden
    (another ``human`` drops the irruption rate; episodes beyond 30 s need ``max_episode_steps=``
    of ``gym.make`` too); the result is no longer the preset, and its cost limit was measured
    for the preset's values.

    ## Version history
    v0: first release (on the v3 scenario envs).
    """

    def __init__(self, preset: str, *, cost: str | None = None, **kwargs: Any) -> None:
        self.preset = PRESETS[check_choice("preset", preset, tuple(PRESETS))]
        self.preset_name = preset
        self.cost_kind = check_choice("cost", self.preset.cost if cost is None else cost,
                                      COST_KINDS)
        if self.cost_kind == "ssm" and kwargs.get("info") == "v2":
            raise ParameterError("cost='ssm' needs info='full' or 'light' (info='v2' has no "
                                 "ssm_margin)")
        self.cost_limit = self.preset.cost_limit(self.cost_kind)
        """The allowed episode cost of this cost kind."""
        settings = {**self.preset.env_kwargs(), **kwargs}
        if settings["human"] != "stochastic" and "irruption_rate" not in kwargs:
            del settings["irruption_rate"]      # another human: the rate is not its keyword
        super().__init__(self.preset.setup, **settings)

    def _info(self, contact: ContactReport, ee_speed: float, moving: bool) -> dict[str, Any]:
        info = super()._info(contact, ee_speed, moving)
        if self.cost_kind == "ssm":
            margin = info["safety"][_SSM_INDEX] if "safety" in info else \
                info["hri"]["ssm_margin"]
            info["cost"] = 1.0 if margin < 0.0 else 0.0
        return info
