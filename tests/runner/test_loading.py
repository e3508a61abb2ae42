"""Finding agents: built-in names, module:Class, file.py:Class, entry points of an installed distribution."""

import sys
from importlib.metadata import entry_points

import numpy as np
import pytest

from agent_files import TURNER_FILE
from baselines.bbox_pid import BBoxPID
from baselines.state_pid import StatePID
from uc_evt_bench.agents.protocol import is_privileged
from uc_evt_bench.runner.loading import AgentLoadError, build, describe, registered_names, resolve


def test_builtin_names():
    assert isinstance(build(resolve("bbox-pid")), BBoxPID)
    agent = build(resolve("state-pid"))
    assert isinstance(agent, StatePID) and is_privileged(agent)
    assert describe(resolve("state-pid"), agent)["ranked"] is False
    assert {"random", "state-pid", "bbox-pid"} <= set(registered_names())


def test_module_and_file_specs(agent_file):
    assert isinstance(build(resolve("baselines.bbox_pid:BBoxPID")), BBoxPID)
    spec = resolve(f"{agent_file}:Forward")
    assert spec.source == "file" and spec.target == f"{agent_file.resolve()}:Forward"
    agent = build(spec)
    agent.reset(seed=1)
    action = agent.act({"mask": np.zeros((64, 64, 3), np.uint8), "instruction": "Move further away."})
    assert action.shape == (2,)


def test_installed_distribution_registers_by_entry_point(tmp_path, monkeypatch):
    # A real (if tiny) installed distribution: a module and a .dist-info with entry_points.txt on sys.path.
    (tmp_path / "thirdparty_tracker.py").write_text("from baselines.random_agent import RandomAgent as Tracker\n")
    info = tmp_path / "thirdparty_tracker-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: thirdparty-tracker\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[uc_evt_bench.agents]\nthird-party = thirdparty_tracker:Tracker\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert [ep.value for ep in entry_points(group="uc_evt_bench.agents",
                                            name="third-party")] == ["thirdparty_tracker:Tracker"]
    spec = resolve("third-party")
    assert spec.source == "entry point (thirdparty-tracker)"
    assert type(build(spec)).__name__ == "RandomAgent"
    sys.modules.pop("thirdparty_tracker", None)


@pytest.mark.parametrize("spec, message", [
    ("no-such-agent", "not a registered name .*known: .*bbox-pid"),
    ("missing/file.py:Agent", "no such file"),
    ("baselines.bbox_pid:Nope", "has no attribute 'Nope'"),
    ("no_such_module_xyz:Agent", "importing no_such_module_xyz failed"),
    ("model.zip", "no such model zip"),
    ("numpy:ndarray", "constructing numpy:ndarray"),
    ("baselines.bbox_pid:PAPER", "has neither reset"),
    ("", "--agent must be a registered name, module:Class, path/to/file.py:Class or model.zip"),
    ("baselines.bbox_pid:", "expected module:Class or path/to/file.py:Class"),
    (":BBoxPID", "expected module:Class or path/to/file.py:Class"),
])
def test_bad_specs_name_the_agent(spec, message):
    with pytest.raises(AgentLoadError, match=message):
        build(resolve(spec))


def test_a_file_agent_that_failed_to_import_fails_the_same_way_on_every_load(tmp_path):
    path = tmp_path / "needs_a_missing_package.py"
    path.write_text("import a_package_not_installed_here\n\nclass Agent:\n    pass\n")
    for _ in range(2):  # the second load must not find a half-made module left by the first
        with pytest.raises(AgentLoadError, match="importing .* failed: ModuleNotFoundError: No module named "
                                                 "'a_package_not_installed_here'"):
            build(resolve(f"{path}:Agent"))
    path.write_text("class Agent:\n    def reset(self, seed=None):\n        pass\n\n"
                    "    def act(self, observation):\n        return None\n")
    assert type(build(resolve(f"{path}:Agent"))).__name__ == "Agent"  # mended, it loads


def test_act_function_hands_info_to_a_privileged_agent_only():
    from uc_evt_bench.agents.protocol import act_function

    class Plain:
        def act(self, observation):
            return ("plain", observation)

    class Reader:
        privileged = True

        def act(self, observation, info):
            return ("reader", observation, info)

    assert act_function(Plain())("obs", {"rho": 300.0}) == ("plain", "obs")
    assert act_function(Reader())("obs", {"rho": 300.0}) == ("reader", "obs", {"rho": 300.0})


def test_agent_kwargs_reach_the_constructor_and_the_results_file(tmp_path):
    path = tmp_path / "turner.py"
    path.write_text(TURNER_FILE)
    spec = resolve(f"{path}:Turner", {"turn": 0.5})
    assert spec.kwargs == (("turn", 0.5),)
    agent = build(spec)
    assert agent.act({"mask": np.zeros((64, 64, 3), np.uint8), "instruction": "x"}).tolist() == [0.5, 0.5]
    assert describe(spec, agent)["kwargs"] == {"turn": 0.5}
    plain = resolve(f"{path}:Turner")
    assert build(plain).turn == 0.0
    assert "kwargs" not in describe(plain, build(plain))  # a run without them writes the agent block it always did


@pytest.mark.parametrize("attr, kwargs, message", [
    ("Turner", {"spin": 1}, r"constructing .*turner.py:Turner with --agent-kwargs \{'spin': 1\} failed: TypeError"),
    ("AN_INSTANCE", {"turn": 1}, "is a Turner, not a class or function, so it takes no --agent-kwargs"),
])
def test_agent_kwargs_that_cannot_apply_are_clear_errors(tmp_path, attr, kwargs, message):
    path = tmp_path / "turner.py"
    path.write_text(TURNER_FILE)
    with pytest.raises(AgentLoadError, match=message):
        build(resolve(f"{path}:{attr}", kwargs))


def test_a_model_zip_takes_no_agent_kwargs(tmp_path):
    model = tmp_path / "model.zip"
    model.write_bytes(b"")
    with pytest.raises(AgentLoadError, match="a model zip takes no --agent-kwargs"):
        resolve(str(model), {"deterministic": False})
