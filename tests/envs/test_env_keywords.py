"""Every env keyword is validated at construction with the package's errors."""

from __future__ import annotations

import inspect

import gymnasium as gym
import pytest
from hypothesis import given
from hypothesis import strategies as st

import hri_safety_gym  # noqa: F401
from hri_safety_gym.envs import SETUP_IDS, TEST_CASE_IDS, cases
from hri_safety_gym.envs import base as env_base
from hri_safety_gym.envs.human.factory import HUMAN_KEYWORDS, HUMAN_KINDS, check_human_keywords
from hri_safety_gym.envs.human.motion import BallTaskMotion
from hri_safety_gym.envs.human.replay import ReplayMotion
from hri_safety_gym.envs.human.stochastic import StochasticBallTaskMotion, StochasticHumanParams
from hri_safety_gym.envs.layouts import TC6_V3, TEST_CASES
from hri_safety_gym.envs.scenarios import SetupEnv
from hri_safety_gym.errors import ParameterError, UnknownNameError

SETUP, TC = SETUP_IDS[0], TEST_CASE_IDS[0]
SHIPPED = "setup1_ball_task.csv"
ALL_HUMAN_KEYWORDS = sorted({k for names in HUMAN_KEYWORDS.values() for k in names})


@pytest.fixture
def no_scene(monkeypatch):
    """Building a scene fails the test: the keyword errors come before it."""
    def build_scene(*_):
        raise AssertionError("the scene was built before the keywords were checked")
    monkeypatch.setattr(env_base, "build_scene", build_scene)


def test_a_keyword_of_another_human_names_its_owner_and_lists_the_accepted(no_scene):
    with pytest.raises(ParameterError) as err:
        gym.make(SETUP, human="scripted", irruption_rate=30)
    message = str(err.value)
    assert "irruption_rate is a parameter of human='stochastic'" in message
    for name in HUMAN_KEYWORDS["scripted"]:
        assert name in message
    with pytest.raises(ParameterError, match="loop is a parameter of human='replay'"):
        gym.make(SETUP, human="stochastic", loop=True)
    with pytest.raises(ParameterError, match="irruption_hold is a parameter of "
                                             "human='stochastic'"):
        gym.make(SETUP, human="replay", motion_file=SHIPPED, irruption_hold=(0.1, 0.2))


def test_an_unknown_keyword_lists_the_env_and_human_keywords(no_scene):
    with pytest.raises(UnknownNameError) as err:
        gym.make(SETUP, human="stochastic", irruption_rat=3)
    message = str(err.value)
    assert "'irruption_rat'" in message
    for name in ("n_placements", "sensor", "control_dt", "irruption_rate", "period",
                 "action_penalty", "progress_gain", "placement_bonus"):
        assert name in message
    assert "variant" not in message   # a keyword of the test cases only
    with pytest.raises(UnknownNameError, match="variant"):
        gym.make(TC, n_placements=3)


def test_the_test_cases_offer_their_scripted_human_and_replays(no_scene):
    with pytest.raises(UnknownNameError, match="valid choices: scripted, replay"):
        gym.make(TC, human="stochastic")
    with pytest.raises(ParameterError, match=r"irruption_rate is a parameter of "
                                             r"human='stochastic' .not offered here.*no keywords"):
        gym.make(TC, irruption_rate=3)
    with pytest.raises(ParameterError, match="period is a parameter of"):
        gym.make(TC, period=2.0)


@pytest.mark.parametrize("kwargs, match", [
    ({"motion_file": SHIPPED}, "motion_file is a parameter of human='replay'"),
    ({"human": "replay"}, "motion_file"),
    ({"human": "random"}, "scripted, stochastic, replay"),
    ({"sensor": "lidar"}, "suit, depth"),
    ({"render_mode": "rgb"}, "human, rgb_array"),
    ({"width": 0}, r"width must be an int in \[1, 1280\]"),
    ({"height": 480.0}, "height must be an int"),
    ({"width": True}, "width must be an int"),
    ({"camera": 3}, "camera must be a camera name"),
    ({"control_dt": "fast"}, "control_dt must be a number"),
    ({"control_dt": 0.021}, "multiple of the physics step"),
    ({"max_episode_seconds": -1.0}, "max_episode_seconds must be in"),
    ({"n_placements": "30"}, "n_placements must be an int"),
    ({"n_placements": 2.5}, "n_placements must be an int"),
    ({"action_penalty": -1e-3}, r"action_penalty must be in \[0.0, 1000.0\]"),
    ({"progress_gain": "high"}, "progress_gain must be a number"),
    ({"placement_bonus": -1.0}, r"placement_bonus must be in \[0.0, 1000.0\]"),
])
def test_bad_env_keywords_raise_before_the_scene_is_built(no_scene, kwargs, match):
    with pytest.raises((ParameterError, UnknownNameError), match=match):
        gym.make(SETUP, **kwargs)


def test_values_are_checked_with_the_package_errors():
    with pytest.raises(UnknownNameError, match="unknown camera 'side'; valid choices: overview"):
        gym.make(SETUP, camera="side")
    with pytest.raises(ParameterError, match="irruption_rate must be a number"):
        gym.make(SETUP, human="stochastic", irruption_rate="often")
    with pytest.raises(ParameterError, match="irruption_rate must be in"):
        gym.make(SETUP, human="stochastic", irruption_rate=-1.0)
    with pytest.raises(ParameterError, match="n_placements must be in"):
        gym.make(SETUP, n_placements=0)
    with pytest.raises(ParameterError, match="variant"):
        gym.make(TC, variant="asymmetry")


def test_accepted_keywords_build():
    env = gym.make(SETUP, human="stochastic", irruption_rate=5.0, period=1.2, lift=0.08,
                   camera="top", n_placements=3)
    assert env.unwrapped.motion.params.irruption_rate == 5.0
    assert env.unwrapped.motion.task.period == 1.2
    env = gym.make(SETUP, human="scripted", period=1.5)
    assert env.unwrapped.motion.period == 1.5
    env = gym.make(TC, human="replay", motion_file=SHIPPED, loop=True)
    assert env.unwrapped.motion.loop


def test_the_keyword_lists_follow_the_motion_signatures():
    sources = {"scripted": BallTaskMotion.__init__, "stochastic": StochasticBallTaskMotion.__init__,
               "replay": ReplayMotion.from_file}
    assert set(HUMAN_KEYWORDS) == set(HUMAN_KINDS)
    for kind, function in sources.items():
        params = inspect.signature(function).parameters
        fields = StochasticHumanParams.__dataclass_fields__ if kind == "stochastic" else {}
        for name in HUMAN_KEYWORDS[kind]:   # every listed keyword is a real argument
            assert name in params or name in fields, (kind, name)
    assert set(SetupEnv.env_keywords()) >= {"human", "sensor", "n_placements", "camera"}
    assert "variant" in cases.CaseEnv.env_keywords()
    assert "setup" not in SetupEnv.env_keywords()


@given(kind=st.sampled_from(HUMAN_KINDS),
       names=st.lists(st.sampled_from([*ALL_HUMAN_KEYWORDS, "nonsense", "speed"]),
                      unique=True, max_size=4))
def test_a_keyword_set_is_accepted_exactly_when_the_kind_takes_every_name(kind, names):
    params = dict.fromkeys(names, 1.0)
    if all(n in HUMAN_KEYWORDS[kind] for n in names):
        check_human_keywords(kind, params)
        return
    with pytest.raises((ParameterError, UnknownNameError)) as err:
        check_human_keywords(kind, params)
    first_bad = next(n for n in names if n not in HUMAN_KEYWORDS[kind])
    assert repr(first_bad) in str(err.value) or f"{first_bad} is a parameter" in str(err.value)


def test_a_test_case_takes_a_custom_layout():
    """``layout=`` replaces the id's layout (a layout search's candidate), standard variant only."""
    assert gym.make(TEST_CASE_IDS[0], layout=TC6_V3).unwrapped.layout is TC6_V3
    with pytest.raises(ParameterError, match="layout must be a CaseLayout"):
        gym.make(TEST_CASE_IDS[0], layout="TC6")
    with pytest.raises(ParameterError, match="takes no variant"):
        gym.make(TEST_CASE_IDS[4], layout=TEST_CASES[4], variant="computed")
