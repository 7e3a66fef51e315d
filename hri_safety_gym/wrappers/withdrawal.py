"""The Withdrawal strategy (section 3.2) as a wrapper above a safety filter.

``Withdrawal(AVM(env))``: while the task runs, the policy's commands pass to AVM. When the task
motion is blocked (AVM's scaler near zero while the human is within ``engage_distance`` of the
end-effector for ``engage_time``), TakeOut drives the end-effector by the virtual force model
(eq. 3.6-3.7) toward a parking position away from the human; once the end-effector's distance to
the human reaches ``release_distance``, PlaceBack returns the arm to the configuration where
Withdrawal engaged, and the policy resumes there. Every Withdrawal command passes through the
filter below (it is audited, as in the dissertation).

The distances are the end-effector's (section 3.2 speaks of the end-effector increasing its
distance), not the whole robot's: a human resting near the robot's shoulder must not keep the
hand parked forever.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from hri_safety_gym.errors import check_choice, check_range
from hri_safety_gym.safety import PHASES, SafetyState, WithdrawalLogic, WithdrawalParams
from hri_safety_gym.safety.perception import nearest_human_point
from hri_safety_gym.wrappers.filter import limit_command, read_safety_state, speed_limits

DEFAULT_PARKING = (0.20, -0.08, 1.10)
"""Parking position of the right end-effector (m, robot frame): in front of the robot's chest,
close to its body, the place of the workspace farthest from where a human can stand in the
setups. Not given in the text. Used unless the caller or the env's layout gives one."""


def layout_parking(env: gym.Env) -> tuple[float, float, float] | None:
    """The parking position (m) the env's layout gives (``env.unwrapped.layout``'s
    ``parking_position``), or None when it gives none."""
    parking = getattr(getattr(env.unwrapped, "layout", None), "parking_position", None)
    return None if parking is None else tuple(map(float, parking))  # type: ignore[return-value]


def damped_pseudo_inverse(jacobian: np.ndarray, velocity: np.ndarray, damping: float
                          ) -> np.ndarray:
    """Joint velocities J^T (J J^T + damping^2 I)^-1 v for a (3, k) Jacobian and (3,) velocity."""
    jjt = jacobian @ jacobian.T + damping**2 * np.eye(jacobian.shape[0])
    return jacobian.T @ np.linalg.solve(jjt, velocity)


def _flagged(value: np.ndarray | None, size: int) -> np.ndarray:
    """``[1, *value]``, or ``size + 1`` zeros for None."""
    return np.zeros(size + 1) if value is None else np.concatenate([[1.0], value])


class Withdrawal(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """TakeOut/PlaceBack above a safety filter (``info["filter"]["phase"]`` tells the phase).

    In the task phase a policy command outside the joint speed limits is scaled as a whole into
    them before anything sees it (:func:`~hri_safety_gym.wrappers.filter.limit_command`);
    ``info["filter"]["limited"]`` and ``["limit_scale"]`` report it as the filter wrappers do,
    and ``last_scale`` (the fraction of the policy's command executed) includes the factor.
    The TakeOut / PlaceBack commands are built within the limits.

    Args:
        env: an env whose wrapper stack has a safety filter (e.g. ``AVM(env)``) that audits the
            commands.
        parking_position: (3,) parking position of the end-effector (m, robot frame); None:
            the one the env's layout gives (:func:`layout_parking`), else
            :data:`DEFAULT_PARKING`.
        engage_time: how long the motion must be blocked before TakeOut engages (s), [0, 5].
        end_effector: "r_ee" or "l_ee", the arm that withdraws (its 7 joints move).
        dls_damping: damping of the Jacobian pseudo-inverse (m), [0, 1].
        **withdrawal_params: fields of :class:`~hri_safety_gym.safety.WithdrawalParams`.
    """

    def __init__(self, env: gym.Env, parking_position: tuple[float, float, float] | None = None,
                 engage_time: float = 0.2, end_effector: str = "r_ee",
                 dls_damping: float = 0.05, **withdrawal_params: float) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self, parking_position=parking_position, engage_time=engage_time,
            end_effector=end_effector, dls_damping=dls_damping, **withdrawal_params)
        gym.Wrapper.__init__(self, env)
        try:
            self.audit = env.get_wrapper_attr("safety_filter")
        except AttributeError:
            raise TypeError("Withdrawal needs a safety filter below it to audit its commands, "
                            "e.g. Withdrawal(AVM(env))") from None
        self.params = WithdrawalParams(**withdrawal_params)
        if parking_position is None:
            parking_position = layout_parking(env) or DEFAULT_PARKING
        self.logic = WithdrawalLogic(np.asarray(parking_position, dtype=float), self.params)
        self.engage_time = check_range("engage_time", engage_time, 0.0, 5.0)
        base = env.unwrapped
        self.end_effector = check_choice("end_effector", end_effector, base.end_effector_names)
        self.dls_damping = check_range("dls_damping", dls_damping, 0.0, 1.0)
        side = f"{end_effector[0]}_"      # the arm's joints: r_* or l_* among the commanded ones
        self._arm = np.array([i for i, joint in enumerate(base.joint_names)
                              if joint.startswith(side)])
        self._limits = speed_limits(env.action_space, "Withdrawal")
        self.last_scale = 1.0
        self._start()

    def _start(self) -> None:
        self.logic.reset()
        self._blocked_for = 0.0
        self._engaged_q: np.ndarray | None = None
        self._command: np.ndarray | None = None

    def reset(self, **kwargs: Any):
        self._start()
        self.last_scale = 1.0
        return self.env.reset(**kwargs)

    def loop_state(self) -> np.ndarray:
        """The phase (index), the blocked time (s), the virtual-force velocity (m/s), and, each
        after a 0/1 flag of whether it is set, the engage position (m), the engage configuration
        (rad) and the prepared command (rad/s)."""
        k = len(self._limits)
        return np.concatenate([[PHASES.index(self.logic.phase), self._blocked_for],
                               self.logic.velocity, _flagged(self.logic.engaged_position, 3),
                               _flagged(self._engaged_q, k), _flagged(self._command, k)])

    def step(self, action):
        phase = self.logic.phase
        limit_scale = 1.0
        if phase == "task":
            command, limit_scale = limit_command(np.asarray(action, dtype=float), self._limits)
        else:
            command = self._command  # type: ignore[assignment]  # set outside 'task'
        obs, reward, terminated, truncated, info = self.env.step(
            command.astype(self.action_space.dtype))
        audit = info["filter"]
        # the policy's internal time advances only when its own command was executed
        self.last_scale = audit["scale"] * limit_scale if phase == "task" else 0.0
        below = audit.get("limit_scale", 1.0)  # 1 unless the filter below had to limit as well
        info["filter"] = {**audit, "method": f"{audit['method']}+Withdrawal", "phase": phase,
                          "limited": limit_scale * below < 1.0,
                          "limit_scale": limit_scale * below}
        self._plan(read_safety_state(self.env), audit)
        return obs, reward, terminated, truncated, info

    def _plan(self, state: SafetyState, audit: dict[str, Any]) -> None:
        """Advance the phase machine and prepare the next Withdrawal command."""
        base = self.env.unwrapped
        dt = base.control_dt
        p = self.params
        point = state.robot_point_names.index(self.end_effector)
        ee = state.robot_points[point]
        distance, human_point = nearest_human_point(state, point)
        blocked = audit["scale"] <= p.engage_scale and distance <= p.engage_distance
        self._blocked_for = self._blocked_for + dt if blocked else 0.0
        scale = audit["scale"] if self._blocked_for >= self.engage_time - 1e-9 else 1.0
        before = self.logic.phase
        order = self.logic.step(scale, distance, ee - human_point, ee, dt)
        q = base.joint_positions()
        if before == "task" and order.phase == "takeout":
            self._engaged_q = q.copy()
        jacobian = state.robot_jacobians[point][:, self._arm]
        qdot = np.zeros_like(q)
        if order.phase == "takeout" and order.ee_velocity is not None:
            qdot[self._arm] = damped_pseudo_inverse(jacobian, order.ee_velocity, self.dls_damping)
        elif order.phase == "placeback":
            qdot = p.placeback_gain * (self._engaged_q - q)
            ee_speed = np.linalg.norm(jacobian @ qdot[self._arm])
            if ee_speed > p.max_speed:
                qdot *= p.max_speed / ee_speed
        over = np.max(np.abs(qdot) / self._limits)
        self._command = qdot / over if over > 1.0 else qdot
