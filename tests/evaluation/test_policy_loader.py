"""The runner loads saved policies (``--policy``) through the evaluation layer's loader hook,
by default Stable-Baselines3's loader of :mod:`hri_safety_gym.rl`, without importing ``rl``."""


import pytest

from hri_safety_gym.errors import ParameterError
from hri_safety_gym.evaluation import controllers, runner
from tests.imports import imported_after


@pytest.fixture
def restore_loader():
    previous = controllers.set_policy_loader(None)
    yield
    controllers.set_policy_loader(previous)


def test_importing_the_runner_does_not_import_rl():
    assert imported_after("import hri_safety_gym.evaluation.runner", ("hri_safety_gym.rl",)) == []


def test_an_installed_loader_loads_the_policy(restore_loader):
    loaded = []

    def loader(path):
        loaded.append(path)
        return lambda obs: obs

    assert controllers.set_policy_loader(loader) is None
    controller = runner.load_controller(None, "somewhere/model.zip")
    assert loaded == ["somewhere/model.zip"] and callable(controller)
    assert controllers.set_policy_loader(None) is loader


def test_the_default_loader_is_sb3s(restore_loader):
    pytest.importorskip("stable_baselines3")
    from hri_safety_gym.rl import SHIPPED_POLICY, RLPolicy

    assert isinstance(runner.load_controller(None, str(SHIPPED_POLICY)), RLPolicy)


def test_the_default_loader_reports_a_missing_model(restore_loader, tmp_path):
    pytest.importorskip("stable_baselines3")
    with pytest.raises(ParameterError, match=r"no model\.zip with training\.json beside it"):
        runner.load_controller(None, str(tmp_path / "model.zip"))


def test_a_controller_and_a_policy_are_refused():
    with pytest.raises(ParameterError, match="not both"):
        runner.load_controller("pkg.mod:policy", "DIR/model.zip")


def test_single_threaded_torch_restores_the_threads():
    torch = pytest.importorskip("torch")
    from hri_safety_gym.evaluation.workers import single_threaded_torch
    from hri_safety_gym.rl.policy import single_threaded_torch as from_rl

    assert from_rl is single_threaded_torch
    threads = torch.get_num_threads()
    with single_threaded_torch():
        assert torch.get_num_threads() == 1
    assert torch.get_num_threads() == threads
