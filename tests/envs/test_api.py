"""One API suite over every registered id: check_env, seeded determinism, pickling, the info
contract, Gymnasium's MuJoCo conventions."""

from __future__ import annotations

import inspect
import os
import pickle
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hri_safety_gym  # noqa: F401  (registers the ids)
from hri_safety_gym.envs import (
    ENV_IDS,
    LAYOUT_VERSION,
    LEGACY_IDS,
    MAX_EPISODE_STEPS,
    SETUP_IDS,
    TEST_CASE_IDS,
)
from hri_safety_gym.envs.base import HRIEnv
from hri_safety_gym.envs.cases import CaseEnv
from hri_safety_gym.envs.info import schema_errors
from hri_safety_gym.envs.layouts import SETUP_LAYOUTS, TEST_CASE_LAYOUTS
from hri_safety_gym.envs.scenarios import SetupEnv
from hri_safety_gym.envs.tasks import PlacementTaskParams
from hri_safety_gym.evaluation.rollout import rollout, steps
from hri_safety_gym.wrappers import SafetyMonitor

SHORT = {"max_episode_seconds": 2.0}


def _rollout(env: gym.Env, seed: int, n: int) -> tuple[np.ndarray, list[float]]:
    run = list(steps(env, seed=seed, max_steps=n))
    return np.array([s.observation for s in run]), [s.reward for s in run]


def test_import_does_not_load_mujoco():
    code = "import sys, hri_safety_gym; assert 'mujoco' not in sys.modules, 'mujoco imported'"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_every_id_is_registered():
    assert len(ENV_IDS) == 14
    for env_id in ENV_IDS:
        assert env_id in gym.registry


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_check_env(env_id):
    env = gym.make(env_id, **SHORT)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_check_env_without_compiled_kernels():
    """numba is optional: with its compiler off every kernel runs as plain Python, and the env
    still passes check_env and gives the compiled path's observations (a fresh process, as
    NUMBA_DISABLE_JIT is read at import)."""
    code = (
        "import gymnasium as gym, numpy as np, hri_safety_gym\n"
        "from gymnasium.utils.env_checker import check_env\n"
        "from hri_safety_gym.evaluation.rollout import steps\n"
        "from hri_safety_gym import jit\n"
        "assert not jit.ENABLED\n"
        "env = gym.make('HRISafety/Setup1-v2', max_episode_seconds=2.0)\n"
        "check_env(env.unwrapped, skip_render_check=True)\n"
        "obs = np.array([s.observation for s in steps(env, seed=3, max_steps=40)])\n"
        "print(obs.tobytes().hex())\n")
    run = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True, env={**os.environ, "NUMBA_DISABLE_JIT": "1"})
    compiled = _rollout(gym.make("HRISafety/Setup1-v2", max_episode_seconds=2.0), 3, 40)[0]
    assert run.stdout.strip() == compiled.tobytes().hex()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_same_seed_same_rollout(env_id):
    a, ra = _rollout(gym.make(env_id, **SHORT), seed=3, n=60)
    b, rb = _rollout(gym.make(env_id, **SHORT), seed=3, n=60)
    np.testing.assert_array_equal(a, b)
    assert ra == rb


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_pickle_round_trip(env_id):
    env = gym.make(env_id, **SHORT)
    env.reset(seed=1)
    for _ in range(5):
        env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    clone = pickle.loads(pickle.dumps(env.unwrapped))
    action = env.action_space.sample() * 0.1
    obs_a = env.unwrapped.step(action)[0]
    obs_b = clone.step(action)[0]
    np.testing.assert_allclose(obs_a, obs_b)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_scene_steps_without_mujoco_warnings(env_id):
    env = gym.make(env_id, **SHORT)
    rollout(env, seed=0, max_steps=50)
    counts = [w.number for w in env.unwrapped.sim.data.warning]
    assert sum(counts) == 0, f"MuJoCo warnings: {counts}"


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_info_contract(env_id):
    env = gym.make(env_id, **SHORT)
    _, info = env.reset(seed=0)
    assert schema_errors(info) == []
    _, _, _, _, info = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    assert schema_errors(info) == []
    assert info["cost"] in (0.0, 1.0)
    state = env.unwrapped.safety_state()
    assert state.human_segments.shape == (23, 2, 3)
    assert state.robot_jacobians.shape[2] == env.action_space.shape[0]


def test_bad_action_is_rejected():
    env = gym.make(SETUP_IDS[0], **SHORT)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="non-finite"):
        env.step(np.full(env.action_space.shape, np.nan, dtype=np.float32))
    too_fast = np.zeros(env.action_space.shape, dtype=np.float32)
    too_fast[3] = 100.0
    with pytest.raises(ValueError, match=r"r_shoulder_roll.*speed limit \[-2.050, 2.050\]"):
        env.step(too_fast)
    shape = env.action_space.shape
    for bad in (np.full(shape, "0.1"), np.zeros(shape, dtype=complex), np.zeros(shape, bool)):
        with pytest.raises(ValueError, match=r"action must hold real numbers.*dtype"):
            env.step(bad)
    env.step(np.zeros(shape, dtype=np.int64))          # integers are joint velocities too


@pytest.mark.parametrize("kwargs, match", [({"human": "alien"}, "human behaviour"),
                                            ({"sensor": "lidar"}, "sensor"),
                                            ({"control_dt": 0.003}, "control_dt"),
                                            ({"max_episode_seconds": -1}, "max_episode_seconds")])
def test_bad_kwargs_are_rejected(kwargs, match):
    with pytest.raises((ValueError, KeyError), match=match):
        gym.make(SETUP_IDS[0], **kwargs)


@pytest.mark.parametrize("env_id", [SETUP_IDS[0], "HRISafety/TC1-v1"])
def test_reward_is_the_sum_of_its_terms(env_id):
    env = gym.make(env_id)
    total = 0.0
    for step in steps(env, seed=0, max_steps=150):
        terms = {k: v for k, v in step.info.items() if k.startswith("reward_")}
        assert set(terms) >= {"reward_progress", "reward_action"}
        assert step.reward == sum(terms.values())
        total += step.info["reward_progress"]
    assert total > 0.0  # the scripted robot makes progress


@pytest.mark.parametrize("env_id", ENV_IDS + LEGACY_IDS)
def test_gymnasium_mujoco_conventions(env_id):
    """``dt``, ``model``, ``data``, ``frame_skip``, ``metadata["render_fps"]`` as Gymnasium's
    MuJoCo envs, and the registered ``max_episode_steps`` (the default episode length at the
    default step)."""
    env = gym.make(env_id)
    base = env.unwrapped
    assert base.dt == base.control_dt == pytest.approx(base.frame_skip * base.model.opt.timestep)
    assert env.metadata["render_fps"] == round(1 / base.dt)
    assert base.model is base.sim.model and base.data is base.sim.data
    kind = "Setup" if "Setup" in env_id else "TC"
    assert env.spec.max_episode_steps == MAX_EPISODE_STEPS[kind]
    assert env.spec.max_episode_steps == round(base.max_episode_seconds / base.dt)


@pytest.mark.parametrize("env_id", [SETUP_IDS[0], ENV_IDS[-1]])
def test_record_episode_statistics_over_the_safety_monitor(env_id):
    env = gym.wrappers.RecordEpisodeStatistics(SafetyMonitor(gym.make(env_id, **SHORT)))
    infos = rollout(env, seed=0)
    last = infos[-1]
    assert last["episode"]["l"] == len(infos)                   # Gymnasium's own statistics
    assert last["hri_episode"]["steps"] == len(infos)           # the monitor's, beside them


def test_the_monitor_refuses_gymnasiums_key():
    with pytest.raises(ValueError, match="stats_key"):
        SafetyMonitor(gym.make(SETUP_IDS[0], **SHORT), stats_key="episode")


def test_render_fps_follows_the_control_step():
    env = gym.make(TEST_CASE_IDS[0], control_dt=0.04)
    assert env.metadata["render_fps"] == 25 and env.unwrapped.dt == 0.04
    assert "render_fps" not in HRIEnv.metadata   # each instance's own, from its dt


def test_the_reward_weights_are_keywords_with_the_defaults_in_the_signature():
    def defaults(function):
        return {p.name: p.default for p in inspect.signature(function).parameters.values()}
    assert defaults(HRIEnv.__init__)["action_penalty"] == 1e-3
    setup = defaults(SetupEnv.__init__)
    task = PlacementTaskParams()
    assert (setup["progress_gain"], setup["placement_bonus"]) == (10.0, 1.0) \
        == (task.progress_gain, task.placement_bonus)
    action = np.full(16, 0.5, dtype=np.float32)
    weighted = gym.make(SETUP_IDS[0], progress_gain=0.0, placement_bonus=0.0,
                        action_penalty=2e-3)
    default = gym.make(SETUP_IDS[0])
    for env in (weighted, default):
        env.reset(seed=0)
    _, reward, *_, info = weighted.step(action)
    *_, default_info = default.step(action)
    assert info["reward_progress"] == info["reward_placement"] == 0.0
    assert reward == info["reward_action"] == pytest.approx(2 * default_info["reward_action"])
    assert default_info["reward_action"] < 0.0


def test_the_default_layouts_are_the_latest_and_every_id_passes_its_own():
    latest = LAYOUT_VERSION[max(LAYOUT_VERSION)]
    for klass in (SetupEnv, CaseEnv):
        default = inspect.signature(klass.__init__).parameters["layout_version"].default
        assert default == latest == max(SETUP_LAYOUTS) == max(TEST_CASE_LAYOUTS)
    for env_id in ENV_IDS + LEGACY_IDS:
        version = int(env_id.rsplit("-v", 1)[1])
        assert gym.spec(env_id).kwargs["layout_version"] == LAYOUT_VERSION[version]
