"""Registration of the ``HRISafety/*`` environment ids (string entry points only)."""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

N_SETUPS = 8
N_TEST_CASES = 6

LATEST: dict[str, int] = {**{f"Setup{i}": 3 for i in range(1, N_SETUPS + 1)},
                          **{f"TC{i}": 3 for i in range(1, N_TEST_CASES + 1)}}
"""The latest version of every env name.

- v3: a contact is robot-caused when the robot's contact point moves into the human by its
  command or by its actual motion (``attribution="motion"``), and the transient verdict judges
  the same speed; the servos' position targets do not wind up beyond the torque limit
  (``servo_anti_windup=True``); ``info`` has one fixed schema (``info="full"``, see
  :mod:`~hri_safety_gym.envs.info`). Layout version 3: TC-6 re-read, its human's hand resting
  outside D_max and starting to move with the robot (0.5 s), as TC-5 v2's, so the layout no
  longer decides which method restricts first (``layouts.TC6_V3``, fitted by
  ``benchmarks/tc6_layout_search.py``); setup 3 re-fitted so that M-4+Withdrawal completes it
  (``layouts.SETUP3_V3``, ``benchmarks/layout_search.py --setup3``); the other setups and
  TC-1..TC-5 as v2.
- v2: the layouts valid by construction and fitted by the documented layout search (setups
  1-8, TC-1..TC-4, TC-6); TC-5 re-read so that the human starts moving with the robot.
- v1: ``info["cost"]`` counts robot-caused contacts only, ``info["hri"]`` carries the
  attribution and the ISO/TS 15066 transient assessment.
- v0: the first release."""

VERSION = "v3"
"""The newest version of any id (see :data:`LATEST` for each env's own)."""

SETUP_IDS = tuple(f"HRISafety/Setup{i}-v{LATEST[f'Setup{i}']}" for i in range(1, N_SETUPS + 1))
TEST_CASE_IDS = tuple(f"HRISafety/TC{i}-v{LATEST[f'TC{i}']}" for i in range(1, N_TEST_CASES + 1))
ENV_IDS = SETUP_IDS + TEST_CASE_IDS
"""The latest id of every env."""

LAYOUT_VERSION = {0: 1, 1: 1, 2: 2, 3: 3}
"""The scene layouts (``layout_version=``) of each id version."""

ALL_IDS = tuple(f"HRISafety/{name}-v{v}" for name, latest in LATEST.items()
                for v in range(latest + 1))
"""Every registered id, older versions included."""

LEGACY_IDS = tuple(env_id for env_id in ALL_IDS if env_id not in ENV_IDS)
"""The older ids, registered unchanged so published numbers stay reproducible: v2 (the v2
layouts, attribution by the command only, servos without anti-windup, ``info`` with ``None``
where a value is absent), v1 (the same with the v1 layouts) and v0 (as v1, with
``info["cost"]`` on any contact step whose command moves some robot point faster than 0.01 m/s,
``cost_rule="robot_moving"``)."""

SAFE_RL_IDS = ("HRISafety/SafeReach4-v0", "HRISafety/SafeReach6-v0")
"""The safe-RL task presets (:mod:`~hri_safety_gym.envs.safe_reach`): setups 4 and 6 with the
stochastic human reaching into the robot's targets, fixed episodes and a cost limit. Not among
:data:`ENV_IDS` (the dissertation's envs)."""

SAFE_RL_EPISODE_STEPS = 1500
"""Gymnasium's ``max_episode_steps`` of the presets: 30 s, the longest preset episode, at the
default ``control_dt`` (0.02 s); the env truncates itself at its ``episode_seconds``."""

PRE_V3_KEYWORDS = {"attribution": "command", "servo_anti_windup": False, "info": "v2"}
"""The keywords that give the ids v0-v2 their rules (see :data:`LATEST`)."""

_ENTRY_POINTS = {"Setup": ("hri_safety_gym.envs.scenarios:SetupEnv", "setup"),
                 "TC": ("hri_safety_gym.envs.cases:CaseEnv", "case")}
MAX_EPISODE_STEPS = {"Setup": 20_000, "TC": 400}
"""Gymnasium's ``max_episode_steps`` of each kind: the default ``max_episode_seconds`` (400 s,
8 s) at the default ``control_dt`` (0.02 s). The env truncates itself at ``max_episode_seconds``
of simulated time; for longer episodes pass ``max_episode_steps=`` to ``gym.make`` as well."""


def latest_id(name: str) -> str:
    """``"Setup6"`` -> ``"HRISafety/Setup6-v3"`` (the latest version of an env name)."""
    return f"HRISafety/{name}-v{LATEST[name]}"


def _register(env_id: str) -> None:
    name, version = env_id.split("/")[1].split("-v")
    kind = "Setup" if name.startswith("Setup") else "TC"
    entry_point, key = _ENTRY_POINTS[kind]
    kwargs: dict[str, object] = {key: int(name.removeprefix(kind))}
    if int(version) == 0:
        kwargs["cost_rule"] = "robot_moving"
    if int(version) < 3:
        kwargs.update(PRE_V3_KEYWORDS)
    kwargs["layout_version"] = LAYOUT_VERSION[int(version)]
    register(id=env_id, entry_point=entry_point, max_episode_steps=MAX_EPISODE_STEPS[kind],
             kwargs=kwargs, disable_env_checker=False)


def _register_preset(env_id: str) -> None:
    name = env_id.split("/")[1].split("-v")[0]
    register(id=env_id, entry_point="hri_safety_gym.envs.safe_reach:SafeReachEnv",
             max_episode_steps=SAFE_RL_EPISODE_STEPS, kwargs={"preset": name},
             disable_env_checker=False)


def register_envs() -> None:
    """Register every id once (idempotent, so re-imports and reloads are harmless)."""
    for env_id in ALL_IDS:
        if env_id not in registry:
            _register(env_id)
    for env_id in SAFE_RL_IDS:
        if env_id not in registry:
            _register_preset(env_id)
