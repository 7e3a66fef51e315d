"""Detect a closed loop that has settled into a cycle without task progress, to end it early.

A scenario episode whose robot is blocked for good (M-1 with the human always inside D_max, say)
otherwise runs to the 400 s limit. When the human's motion repeats exactly with a period P
(``motion.repeat_period``, the scripted ball task) and everything else in the loop is
deterministic, the loop's state one period apart tells the future: if the robot's physics state,
the task's progress, the controller's and every wrapper's internal state are the same at t and at
t - P, the loop is periodic from then on and its steps repeat the last period's to the time limit
(the scripted human does not react to the robot).

The detector asks for ``cycles`` (default 2) consecutive periods, each equal to the one before
within ``atol``, so a momentary coincidence does not end an episode. The runner then completes
the episode's records by repeating the last period (``SafetyMonitor.extend_periodic``) and
reports the extrapolated time in ``fast_forward_s``. ``tests/evaluation/test_fast_forward.py``
checks that the metrics equal those of the episode run to its end.

Only loops whose every part can say what its state is take part: the controller and every
wrapper above the env must have ``loop_state()`` (an array; empty for stateless parts) or be one
of Gymnasium's bookkeeping wrappers. Anything else (a stochastic human, a custom controller or
wrapper without ``loop_state``) disables the detection: such episodes run to their end.
"""

from __future__ import annotations

from collections import deque
from typing import Any

import gymnasium as gym
import numpy as np

from hri_safety_gym.errors import check_range
from hri_safety_gym.evaluation.controllers import LoopStateful

BOOKKEEPING_WRAPPERS = (gym.wrappers.OrderEnforcing, gym.wrappers.PassiveEnvChecker,
                        gym.wrappers.TimeLimit)
"""Gymnasium wrappers whose state does not change what the loop does (the env enforces its
own time limit at the same step)."""


def _wrapper_states(env: gym.Env) -> list[Any] | None:
    """The ``loop_state`` methods of every wrapper above ``env.unwrapped`` (None if one has no
    such method and is not bookkeeping)."""
    states = []
    layer = env
    while isinstance(layer, gym.Wrapper):
        if isinstance(layer, LoopStateful):
            states.append(layer.loop_state)
        elif not isinstance(layer, BOOKKEEPING_WRAPPERS):
            return None
        layer = layer.env
    return states


class LimitCycleDetector:
    """Watches a loop step by step; :meth:`observe` is True once it repeats without progress.

    Args:
        env: the wrapped env (an ``HRISafety/*`` env under its wrappers).
        controller: the controller driving it (needs ``loop_state()``).
        cycles: how many consecutive periods must each equal the one before (>= 1).
        atol: tolerance of the comparison (rad, rad/s, s and the wrappers' units).

    Attributes:
        steps: control steps per period (0 when detection is disabled).
        reason: why detection is disabled ("" when enabled).
    """

    def __init__(self, env: gym.Env, controller: Any, cycles: int = 2,
                 atol: float = 1e-7) -> None:
        self.cycles = int(check_range("cycles", cycles, 1, 100))
        self.atol = check_range("atol", atol, 0.0, 1.0)
        base = env.unwrapped
        self._base = base
        self.steps, self.reason = 0, ""
        period = getattr(base.motion, "repeat_period", None)
        wrappers = _wrapper_states(env)
        if period is None:
            self.reason = "the human's motion does not repeat"
        elif not isinstance(controller, LoopStateful):
            self.reason = f"the controller ({type(controller).__name__}) has no loop_state()"
        elif wrappers is None:
            self.reason = "a wrapper has no loop_state()"
        else:
            steps = round(period / base.control_dt)
            if steps < 1 or abs(steps * base.control_dt - period) > 1e-9 * max(period, 1.0):
                self.reason = (f"the human's period {period} s is not a multiple of the control "
                               f"step {base.control_dt} s")
            else:
                self.steps = steps
        self._parts = [] if self.reason else [controller.loop_state, *wrappers]
        self._history: deque[np.ndarray] = deque(maxlen=self.steps + 1)
        self._matching = 0

    @property
    def enabled(self) -> bool:
        """True when this loop can be detected as periodic."""
        return self.steps > 0

    def _state(self) -> np.ndarray:
        sim = self._base.sim
        task = self._base.task
        return np.concatenate([
            sim.data.qpos, sim.data.qvel, sim.data.act,
            [float(getattr(task, "placements_done", 0)), task.progress],
            *(np.asarray(part(), dtype=float).ravel() for part in self._parts)])

    def observe(self) -> bool:
        """Record the state after a step; True when the last ``cycles`` periods each repeated
        the period before (the loop is periodic and makes no progress)."""
        if not self.enabled:
            return False
        state = self._state()
        history = self._history
        if len(history) == history.maxlen:
            before = history[0]
            same = before.shape == state.shape and bool(
                np.all(np.abs(state - before) <= self.atol))
            self._matching = self._matching + 1 if same else 0
        history.append(state)
        return self._matching >= self.cycles * self.steps
