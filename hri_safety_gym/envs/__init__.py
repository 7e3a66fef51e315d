"""Registration of the ``HRISafety/*`` environment ids (string entry points only)."""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

N_SETUPS = 8
N_TEST_CASES = 6
VERSION = "v1"
"""The version every env has at least. v1: ``info["cost"]`` counts robot-caused contacts only,
and ``info["hri"]`` carries the attribution and the ISO/TS 15066 transient assessment (issue
12)."""
LATEST: dict[str, int] = {**{f"Setup{i}": 1 for i in range(1, N_SETUPS + 1)},
                          **{f"TC{i}": 1 for i in range(1, N_TEST_CASES + 1)}, "TC5": 2}
"""Env name -> its latest version. TC5-v2: the human starts moving with the robot (issue 14)."""
ENV_KWARGS: dict[str, dict[str, object]] = {"TC5-v2": {"revision": 2}}
"""Constructor keywords that make a version (the others are v1's defaults)."""
SETUP_IDS = tuple(f"HRISafety/Setup{i}-v{LATEST[f'Setup{i}']}" for i in range(1, N_SETUPS + 1))
TEST_CASE_IDS = tuple(f"HRISafety/TC{i}-v{LATEST[f'TC{i}']}"
                      for i in range(1, N_TEST_CASES + 1))
ENV_IDS = SETUP_IDS + TEST_CASE_IDS
"""The latest version of every env."""
OLDER_IDS = tuple(f"HRISafety/{name}-v{v}" for name, latest in LATEST.items()
                  for v in range(1, latest))
"""Older versions >= v1 kept registered (TC5-v1)."""
LEGACY_IDS = tuple(f"HRISafety/{name}-v0" for name in LATEST)
"""The v0 ids, registered unchanged so published numbers stay reproducible: the same scenes and
physics, with ``info["cost"]`` on any contact step whose command moves some robot point faster
than 0.01 m/s (``cost_rule="robot_moving"``)."""

_ENTRY_POINTS = {"Setup": ("hri_safety_gym.envs.scenarios:SetupEnv", "setup"),
                 "TC": ("hri_safety_gym.envs.cases:CaseEnv", "case")}
MAX_EPISODE_STEPS = {"Setup": 20_000, "TC": 400}
"""Gymnasium's ``max_episode_steps`` of each kind: the default ``max_episode_seconds`` (400 s,
8 s) at the default ``control_dt`` (0.02 s). The env truncates itself at ``max_episode_seconds``
of simulated time; for longer episodes pass ``max_episode_steps=`` to ``gym.make`` as well."""


def _register(env_id: str, **kwargs: object) -> None:
    kwargs = {**ENV_KWARGS.get(env_id.split("/")[1], {}), **kwargs}
    name = env_id.split("/")[1].split("-")[0]
    kind = "Setup" if name.startswith("Setup") else "TC"
    entry_point, key = _ENTRY_POINTS[kind]
    register(id=env_id, entry_point=entry_point, max_episode_steps=MAX_EPISODE_STEPS[kind],
             kwargs={key: int(name.removeprefix(kind)), **kwargs}, disable_env_checker=False)


def register_envs() -> None:
    """Register every id once (idempotent, so re-imports and reloads are harmless)."""
    for env_id in ENV_IDS + OLDER_IDS:
        if env_id not in registry:
            _register(env_id)
    for env_id in LEGACY_IDS:
        if env_id not in registry:
            _register(env_id, cost_rule="robot_moving")
