"""The batched vector env gives exactly what Gymnasium's ``SyncVectorEnv`` gives over the same
envs (the envs stepped one by one in this process), bare, behind M-4 and behind a user's filter,
in both autoreset modes; its arguments, errors, worker failures and close."""

from __future__ import annotations

import os
import signal
import sys
from functools import cache, partial
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence
from gymnasium.vector import AutoresetMode

import hri_safety_gym  # noqa: F401  (registers the ids)
from hri_safety_gym.baselines import TrajectoryPolicy
from hri_safety_gym.errors import HRISafetyError, ParameterError, WorkerError
from hri_safety_gym.vector import INFO_KEYS, BatchedVectorEnv, EnvRecipe, make_batched

ENV_ID = "HRISafety/TC4-v3"
"""The scripted robot drives into the human from step 69: robot-caused contacts."""

KWARGS = {"max_episode_seconds": 1.6}
"""80 control steps per episode: the steps below see two autoresets."""

STEPS = 170
EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "custom_method"


@cache
def scripted_actions() -> np.ndarray:
    """The scripted robot's commands of one episode (seed 0, no method)."""
    env = gym.make(ENV_ID, **KWARGS)
    env.reset(seed=0)
    policy = TrajectoryPolicy(env)
    actions = []
    for _ in range(80):
        action, _ = policy.predict(None)
        actions.append(action)
        env.step(action)
    return np.array(actions, dtype=np.float32)


def _pick(info: dict, key: str):
    """``(values, mask)`` of a dotted key of a vector info, or None when absent."""
    *parents, last = key.split(".")
    for part in parents:
        if part not in info:
            return None
        info = info[part]
    return (info[last], info[f"_{last}"]) if last in info else None


def assert_same_info(ours: dict, theirs: dict, keys=INFO_KEYS) -> None:
    for key in (*keys, "safety"):
        a, b = _pick(ours, key), _pick(theirs, key)
        assert (a is None) == (b is None), f"{key}: present in one info only"
        if a is not None:
            np.testing.assert_array_equal(a[1], b[1], err_msg=f"_{key}")
            np.testing.assert_array_equal(a[0][a[1]], b[0][b[1]], err_msg=key)
            assert a[0].dtype == b[0].dtype, key


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize("method", ["none", "M-4", "my_filters:StopWithin"])
def test_the_batched_env_steps_as_the_envs_one_by_one(method, mode, monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLE))     # the workers get this process's sys.path
    recipe = EnvRecipe(ENV_ID, KWARGS, method)
    n = 3
    batched = BatchedVectorEnv(recipe, n, 2, autoreset_mode=mode)
    alone = gym.vector.SyncVectorEnv([partial(recipe, i) for i in range(n)],
                                     autoreset_mode=mode)
    actions = scripted_actions()
    zero = np.zeros_like(actions[0])
    try:
        assert batched.metadata["autoreset_mode"] == mode
        assert batched.single_observation_space == alone.single_observation_space
        assert batched.single_action_space == alone.single_action_space
        assert batched.observation_space == alone.observation_space
        assert batched.action_space == alone.action_space
        obs, info = batched.reset(seed=5)
        ref_obs, ref_info = alone.reset(seed=5)
        np.testing.assert_array_equal(obs, ref_obs)
        assert_same_info(info, ref_info)
        costs, ends = 0.0, 0
        for k in range(STEPS):
            # env 0 the scripted commands, env 1 a stop, env 2 the commands a step late
            action = np.stack([actions[k % 80], zero, actions[(k + 79) % 80]])
            out = batched.step(action)
            ref = alone.step(action)
            for name, a, b in zip(("obs", "reward", "terminated", "truncated"), out[:4], ref[:4],
                                  strict=True):
                np.testing.assert_array_equal(a, b, err_msg=f"{name} at step {k}")
                assert a.dtype == b.dtype
            assert_same_info(out[4], ref[4])
            if mode == AutoresetMode.SAME_STEP and "final_obs" in ref[4]:
                np.testing.assert_array_equal(out[4]["_final_obs"], ref[4]["_final_obs"])
                for i in np.flatnonzero(ref[4]["_final_obs"]):
                    np.testing.assert_array_equal(out[4]["final_obs"][i],
                                                  ref[4]["final_obs"][i])
                np.testing.assert_array_equal(out[4]["_final_info"], ref[4]["_final_info"])
                assert_same_info(out[4]["final_info"], ref[4]["final_info"])
            else:
                assert "final_obs" not in out[4]
            costs += float(np.sum(out[4]["cost"]))
            ends += int(np.sum(out[2] | out[3]))
        assert ends >= 2 * n, "the window must hold autoresets"
        if method == "none":
            assert costs > 0, "the window must hold robot-caused contacts"
    finally:
        batched.close()
        alone.close()


def test_next_step_autoreset_as_gymnasium_documents():
    envs = make_batched(ENV_ID, 2, 1, max_episode_seconds=0.1)     # 5 steps
    try:
        first, _ = envs.reset(seed=0)
        zero = np.zeros((2, 16), np.float32)
        for _ in range(4):
            assert not envs.step(zero)[3].any()
        _, _, terminated, truncated, _ = envs.step(zero)
        assert truncated.all() and not terminated.any()
        obs, reward, terminated, truncated, info = envs.step(zero)   # the reset step
        np.testing.assert_array_equal(obs, first)    # a fresh episode (the scripted human)
        assert not (reward.any() or terminated.any() or truncated.any())
        assert "_reward_action" not in info          # a reset's info: no reward terms
        assert info["time"].tolist() == [0.0, 0.0]
    finally:
        envs.close()


def test_same_step_autoreset_as_gymnasium_documents():
    envs = make_batched(ENV_ID, 2, 2, max_episode_seconds=0.1,
                        vector_kwargs={"autoreset_mode": AutoresetMode.SAME_STEP})
    try:
        first, _ = envs.reset(seed=0)
        zero = np.zeros((2, 16), np.float32)
        for _ in range(4):
            assert "final_obs" not in envs.step(zero)[4]
        obs, _, _, truncated, info = envs.step(zero)
        assert truncated.all()
        np.testing.assert_array_equal(obs, first)    # the next episode's first observation
        assert info["_final_obs"].all() and info["final_info"]["_time"].all()
        assert np.allclose(info["final_info"]["time"], 0.1) and info["time"].tolist() == [0, 0]
        assert not envs.step(zero)[3].any()          # the next step is the new episode's
    finally:
        envs.close()


def test_seeds_and_attributes():
    envs = make_batched(ENV_ID, 3, 2, max_episode_seconds=0.1)
    try:
        assert envs.get_attr("control_dt") == (0.02, 0.02, 0.02)
        envs.reset(seed=[1, 2, 3])
        assert envs.call_on([2], "np_random_seed") == (3,)
        envs.reset(seed=10)
        assert envs.get_attr("np_random_seed") == (10, 11, 12)
        with pytest.raises(ParameterError, match="actions must have shape"):
            envs.step(np.zeros(16, np.float32))
        with pytest.raises(ParameterError, match="num_envs=3 seeds"):
            envs.reset(seed=[1, 2])
    finally:
        envs.close()


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"num_envs": 0}, "num_envs must be an int >= 1"),
    ({"num_envs": 2, "num_workers": 3}, r"num_workers must be an int in \[1, num_envs=2\]"),
    ({"num_envs": 2, "autoreset_mode": AutoresetMode.DISABLED}, "autoreset_mode must be"),
    ({"num_envs": 2, "start_method": "fork"}, "start method"),
    ({"num_envs": 2, "info_keys": ("cost", "cost")}, "repeated keys"),
])
def test_bad_arguments_name_the_argument_and_range(kwargs, match):
    with pytest.raises(HRISafetyError, match=match):     # ParameterError, UnknownNameError
        BatchedVectorEnv(EnvRecipe(ENV_ID), **kwargs)


def test_a_bad_method_fails_before_any_worker_starts():
    with pytest.raises(Exception, match="unknown method"):
        EnvRecipe(ENV_ID, method="M-5")


def test_an_env_that_cannot_be_built_raises_in_the_main_process():
    with pytest.raises(WorkerError, match=r"worker 0 \(env 0\) raised .*max_episode_seconds"):
        make_batched(ENV_ID, 1, 1, max_episode_seconds=-1.0)


def test_a_worker_exception_surfaces_and_closes_the_env():
    envs = make_batched(ENV_ID, 2, 2, max_episode_seconds=1.0)
    processes = list(envs._processes)
    envs.reset(seed=0)
    action = np.zeros((2, 16), np.float32)
    action[1, 0] = np.nan     # a bare env raises on a non-finite action
    with pytest.raises(WorkerError, match=r"worker 1 \(env 1\) raised ValueError: action has "
                                          r"non-finite") as err:
        envs.step(action)
    assert isinstance(err.value.__cause__, ValueError)
    assert "Traceback" in str(err.value)
    assert envs.closed and not any(p.is_alive() for p in processes)
    with pytest.raises(WorkerError, match="closed"):
        envs.step(np.zeros((2, 16), np.float32))


def test_a_killed_worker_gives_a_clear_error():
    envs = make_batched(ENV_ID, 2, 2, max_episode_seconds=1.0)
    envs.reset(seed=0)
    victim = envs._processes[1]
    os.kill(victim.pid, signal.SIGKILL)
    victim.join(timeout=10)
    with pytest.raises(WorkerError, match=r"worker 1 \(pid \d+, env 1\) ended unexpectedly "
                                          r"\(exit code -9\)"):
        envs.step(np.zeros((2, 16), np.float32))
    assert envs.closed and not any(p.is_alive() for p in envs._processes)


def test_close_ends_the_workers_and_frees_the_memory():
    envs = make_batched(ENV_ID, 3, 2, max_episode_seconds=1.0)
    processes, name = list(envs._processes), envs._shared.name
    envs.reset(seed=0)
    envs.close()
    assert all(p.exitcode == 0 for p in processes)
    assert not Path("/dev/shm", name.lstrip("/")).exists() or sys.platform != "linux"
    envs.close()    # a second close does nothing


def test_episode_keys_come_on_the_last_step_only():
    envs = BatchedVectorEnv(partial(_monitored, ENV_ID), 2, 1, episode_keys=("hri_episode",))
    try:
        envs.reset(seed=0)
        zero = np.zeros((2, 16), np.float32)
        for _ in range(4):
            assert "hri_episode" not in envs.step(zero)[4]
        info = envs.step(zero)[4]
        assert info["_hri_episode"].all()
        assert info["hri_episode"][0]["steps"] == 5 and info["hri_episode"][1]["truncated"]
    finally:
        envs.close()


def _monitored(env_id: str, index: int) -> gym.Env:
    from hri_safety_gym.wrappers import SafetyMonitor

    return SafetyMonitor(gym.make(env_id, max_episode_seconds=0.1))


def test_the_checks_of_check_env_for_a_vector_env():
    """Gymnasium has no ``check_env`` for vector envs: its single-env checks, applied to the
    vector API (spaces contain what is returned, seeded determinism, returned data not reused),
    and Gymnasium's vector wrappers on top."""
    envs = gym.wrappers.vector.RecordEpisodeStatistics(
        make_batched(ENV_ID, 2, 2, method="M-4", max_episode_seconds=0.2))
    try:
        assert isinstance(envs.unwrapped, gym.vector.VectorEnv)
        obs, info = envs.reset(seed=3)
        again, info_again = envs.reset(seed=3)
        assert data_equivalence(obs, again, exact=True) and data_equivalence(info, info_again)
        assert obs in envs.observation_space
        actions = envs.action_space.sample()
        first = envs.step(actions)
        kept = [np.copy(x) for x in first[:4]]
        episodes = 0
        for _ in range(12):
            obs, reward, terminated, truncated, info = envs.step(envs.action_space.sample())
            assert obs in envs.observation_space
            assert reward.dtype == np.float64 and reward.shape == (2,)
            assert terminated.dtype == truncated.dtype == np.bool_
            episodes += int(info.get("_episode", np.zeros(2, bool)).sum())
        for a, b in zip(first[:4], kept, strict=True):
            np.testing.assert_array_equal(a, b)      # not overwritten by later steps
        assert episodes == 2                         # the wrapper saw both episodes end
        envs.reset(seed=3)
        replay = envs.step(actions)
        assert data_equivalence(first, replay, exact=True)
    finally:
        envs.close()


def test_spawned_workers_give_the_same_steps():
    kwargs = {"max_episode_seconds": 0.2}
    spawned = make_batched(ENV_ID, 2, 2, vector_kwargs={"start_method": "spawn"}, **kwargs)
    served = make_batched(ENV_ID, 2, 1, **kwargs)
    try:
        np.testing.assert_array_equal(spawned.reset(seed=1)[0], served.reset(seed=1)[0])
        action = np.stack([scripted_actions()[60]] * 2)
        for a, b in zip(spawned.step(action)[:4], served.step(action)[:4], strict=True):
            np.testing.assert_array_equal(a, b)
    finally:
        spawned.close()
        served.close()
