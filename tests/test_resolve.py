"""The scenario is pure data; resolving it is one explicit step (vphri_mj.scenario.resolve): constructing or loading
a scenario loads no robot and solves no IK, resolving fills in what the robot gives, and resolving is a fixed point."""

import subprocess
import sys
import tomllib

import pytest

import vphri_mj
from vphri_mj import load_scenario, resolve
from vphri_mj.core.errors import ConfigError
from vphri_mj.scenario.toml import scenario_from_dict
from vphri_mj.scenario.write import scenario_to_toml

FAST = ["paper-B", "ur5e-pick-place-B"]  # a joint-space preset and a task preset (IK, derived durations)


def _params(names):
    return [pytest.param(n, marks=() if n in FAST else pytest.mark.slow) for n in names]


# a fresh Python process (the package imported anew, about 1-3 s of CPU): the slow tier, like other subprocess runs
@pytest.mark.slow
def test_loading_a_task_scenario_loads_no_robot_and_no_ik():
    code = ("import sys, vphri_mj; c = vphri_mj.load_scenario('ur5e-pick-place-B'); "
            "assert c.task.joints is None and c.task.durations is None and c.duration is None, c.task; "
            "assert 'mink' not in sys.modules, 'the IK was imported'; "
            "r = vphri_mj.resolve(c); assert 'mink' in sys.modules and r.config.task.joints is not None")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=300)


@pytest.mark.parametrize("name", _params(vphri_mj.preset_names()))
def test_resolving_is_a_fixed_point_and_preset_is_the_resolved_file(name):
    resolved = resolve(load_scenario(name))
    assert resolve(resolved) is resolved  # a resolved scenario is taken as it is
    assert resolve(resolved.config).config == resolved.config  # every derived value written in: nothing moves
    assert vphri_mj.preset(name) == resolved.config
    assert resolved.robot.name and resolved.robot.n == len(resolved.config.robot.joints)


@pytest.mark.parametrize("name", _params(vphri_mj.preset_names()))
def test_the_files_own_data_round_trips_unresolved(name):
    pure = load_scenario(name)
    assert scenario_from_dict(tomllib.loads(scenario_to_toml(pure))) == pure


def test_a_robot_dependent_refusal_comes_from_resolve_and_names_the_file(tmp_path):
    path = tmp_path / "five.toml"
    path.write_text('[trajectory]\nq0 = [0, 0, 0, 0, 0]\nqf = [0, 0, 0, 0, 0]\n')
    cfg = load_scenario(path)  # pure data: five numbers are a valid vector until a robot is known
    with pytest.raises(ConfigError, match=r"trajectory\.q0: the ur3 has 6 joints; expected 6 numbers, got 5"):
        resolve(cfg)
    with pytest.raises(ConfigError, match=rf"^{path}: trajectory\.q0: the ur3 has 6 joints"):
        vphri_mj.load_resolved(path)
