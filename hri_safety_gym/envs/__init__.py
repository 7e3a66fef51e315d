"""Registration of the ``HRISafety/*`` environment ids (string entry points only)."""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

N_SETUPS = 8
N_TEST_CASES = 6
SETUP_IDS = tuple(f"HRISafety/Setup{i}-v0" for i in range(1, N_SETUPS + 1))
TEST_CASE_IDS = tuple(f"HRISafety/TC{i}-v0" for i in range(1, N_TEST_CASES + 1))
ENV_IDS = SETUP_IDS + TEST_CASE_IDS


def register_envs() -> None:
    """Register every id once (idempotent, so re-imports and reloads are harmless)."""
    for i, env_id in enumerate(SETUP_IDS, start=1):
        if env_id not in registry:
            register(id=env_id, entry_point="hri_safety_gym.envs.scenarios:SetupEnv",
                     kwargs={"setup": i}, disable_env_checker=False)
    for i, env_id in enumerate(TEST_CASE_IDS, start=1):
        if env_id not in registry:
            register(id=env_id, entry_point="hri_safety_gym.envs.test_cases:TestCaseEnv",
                     kwargs={"case": i}, disable_env_checker=False)
