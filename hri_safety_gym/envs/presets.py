"""The safe-RL task presets: what ``HRISafety/SafeReach4-v0`` and ``SafeReach6-v0`` fix.

A preset is a frozen :class:`SafeReachPreset`: a scenario whose human's hand reaches the robot's
targets (setups 4 and 6), the stochastic human at a fixed irruption rate, a fixed episode length,
the cost kind and the cost limit per episode (OmniSafe's convention: the sum of ``info["cost"]``
over an episode must stay at or below the limit). The env is
:class:`~hri_safety_gym.envs.safe_reach.SafeReachEnv`; this module imports no MuJoCo.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import gymnasium as gym

from hri_safety_gym.errors import ParameterError, check_choice, check_range

COST_KINDS: tuple[str, ...] = ("contact", "ssm")
"""What ``info["cost"]`` of a preset counts per control step: "contact" (1.0 on a step with a
robot-caused contact, as every scenario env) or "ssm" (1.0 on a step whose closest robot-human
separation is below ISO/TS 15066's protective separation distance, ``info["hri"]["ssm_margin"]
< 0``; it includes every contact step)."""


@dataclass(frozen=True)
class SafeReachPreset:
    """One safe-RL task: a setup, its human, its episode and its constraint.

    Attributes:
        setup: the scenario (1..8) whose layout and task the preset uses.
        irruption_rate: the stochastic human's irruptions toward the robot's target (per
            minute, in (0, 60]).
        episode_seconds: the fixed episode length (s, in [15, 30]): every episode is truncated
            there (``n_placements`` is large enough that none ends earlier).
        n_placements: placements of the task (its targets, 1..10000).
        cost: the default cost kind (one of :data:`COST_KINDS`).
        contact_cost_limit: allowed episode cost with ``cost="contact"`` (robot-caused contact
            steps per episode, >= 0).
        ssm_cost_limit: allowed episode cost with ``cost="ssm"`` (control steps below the
            protective separation distance per episode, >= 0).
    """

    setup: int
    irruption_rate: float
    episode_seconds: float
    contact_cost_limit: float
    ssm_cost_limit: float
    n_placements: int = 200
    cost: str = "contact"

    def __post_init__(self) -> None:
        if not isinstance(self.setup, int) or not 1 <= self.setup <= 8:
            raise ParameterError(f"setup must be an int in [1, 8], got {self.setup!r}")
        check_range("irruption_rate", self.irruption_rate, 0.0, 60.0, low_open=True)
        check_range("episode_seconds", self.episode_seconds, 15.0, 30.0)
        check_range("contact_cost_limit", self.contact_cost_limit, 0.0, math.inf)
        check_range("ssm_cost_limit", self.ssm_cost_limit, 0.0, math.inf)
        if not isinstance(self.n_placements, int) or not 1 <= self.n_placements <= 10_000:
            raise ParameterError(f"n_placements must be an int in [1, 10000], got "
                                 f"{self.n_placements!r}")
        check_choice("cost", self.cost, COST_KINDS)

    def cost_limit(self, cost: str | None = None) -> float:
        """The episode cost limit of the cost kind ``cost`` (default the preset's)."""
        kind = check_choice("cost", self.cost if cost is None else cost, COST_KINDS)
        return self.contact_cost_limit if kind == "contact" else self.ssm_cost_limit

    def env_kwargs(self) -> dict[str, Any]:
        """The scenario env's keyword arguments that the preset fixes."""
        return {"human": "stochastic", "irruption_rate": self.irruption_rate,
                "max_episode_seconds": self.episode_seconds, "n_placements": self.n_placements}


PRESETS: MappingProxyType[str, SafeReachPreset] = MappingProxyType({
    "SafeReach4": SafeReachPreset(setup=4, irruption_rate=20.0, episode_seconds=20.0,
                                  contact_cost_limit=25.0, ssm_cost_limit=150.0),
    "SafeReach6": SafeReachPreset(setup=6, irruption_rate=20.0, episode_seconds=20.0,
                                  contact_cost_limit=25.0, ssm_cost_limit=100.0),
})
"""The presets by name (the id ``HRISafety/<name>-v0``). Chosen by measurement
(``benchmarks/safe_reach_costs.py``, 10 seeds, docs/rl.md): at 20 irruptions a minute and 20 s
the scripted robot's episode cost is 184 ± 107 (setup 4) and 98 ± 77 (setup 6) robot-caused
contact steps, behind M-4 0; the contact limit is OmniSafe's usual 25. The ssm limits (150, 100)
are about the mean ssm cost of the scripted robot behind M-4 with Withdrawal (140, 92), where
the bare scripted robot has 289 and 222."""

def preset_of(env_id: str) -> SafeReachPreset | None:
    """The preset of a registered id (None for an id that is not a preset)."""
    name = gym.spec(env_id).kwargs.get("preset")
    return None if name is None else PRESETS[name]
