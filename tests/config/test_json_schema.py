"""The generated JSON Schema: valid draft 2020-12, accepts every shipped config, rejects what the
loader rejects where a schema can say it, and follows plugins and robots."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import jsonschema
import pytest

from fsm_balance.config.scenario_schema import scenario_schema
from fsm_balance.config.yaml_io import load_yaml, to_plain

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = sorted((ROOT / "configs").glob("*.yaml")) + sorted((ROOT / "tests").rglob("*.yaml"))


@pytest.fixture(scope="module")
def validator() -> jsonschema.Draft202012Validator:
    schema = scenario_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def _plain(path: Path) -> Any:
    return to_plain(load_yaml(path))


def _errors(v: jsonschema.Draft202012Validator, data: Any) -> list[tuple[list[Any], str]]:
    return [(list(e.absolute_path), e.message) for e in v.iter_errors(data)]


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_shipped_config_validates(validator: jsonschema.Draft202012Validator, path: Path) -> None:
    assert _errors(validator, _plain(path)) == []


@pytest.mark.parametrize(("where", "edit", "needle"), [
    (["states", "Compliant"], {"Wx": 1}, "'Wx' was unexpected"),  # a misspelt key in a state of a built-in type
    (["states", "Compliant"], {"P": "a"}, "not valid under any"),  # wrong type
    (["states", "Compliant", "model"], {"Kfp": -1.0}, "not valid under any"),  # a negative stiffness
    ([], {"timestep": 0.0}, "less than or equal to the minimum"),
    (["simulation"], {"control_mode": "velocity"}, "is not one of"),
    (["solver"], {"backend": "nlopt"}, "is not one of"),
    ([], {"StepByStepp": True}, "'StepByStepp' was unexpected"),
])
def test_schema_rejects_what_the_loader_rejects(validator: jsonschema.Draft202012Validator, where: list[str],
                                                edit: dict[str, Any], needle: str) -> None:
    data = copy.deepcopy(_plain(ROOT / "configs" / "compliant_standing.yaml"))
    node = data
    for k in where:
        node = node.setdefault(k, {})
    node.update(edit)
    assert any(needle in m for _p, m in _errors(validator, data)), _errors(validator, data)


def test_a_task_key_is_checked_by_its_type(validator: jsonschema.Draft202012Validator) -> None:
    data = _plain(ROOT / "configs" / "hand_on_table.yaml")
    task = next(iter(data["states"]["Shift"]["tasks"].values()))
    task["wieght"] = 1.0
    assert any("'wieght' was unexpected" in m for _p, m in _errors(validator, data))


def test_descriptions_carry_units_and_robot_names(tmp_path: Path) -> None:
    schema = scenario_schema(robot="jvrc1")
    props = schema["properties"]
    assert "[s]" in props["timestep"]["description"]
    assert "jvrc1" in props["robot"]["anyOf"][0]["enum"]
    contact = schema["$defs"]["ContactSpec"]["properties"]["robot_surface"]
    assert "LeftFoot" in contact["enum"]


def test_plugin_state_types_are_in_the_schema(tmp_path: Path) -> None:
    (tmp_path / "my_state.py").write_text(
        "from dataclasses import dataclass, field\n"
        "from fsm_balance.fsm.state import State, StateConfig\n"
        "@dataclass(frozen=True, kw_only=True)\n"
        "class WaveConfig(StateConfig):\n"
        "    amplitude: float = 0.1  # [m] hand travel\n"
        "class Wave(State):\n"
        "    Config = WaveConfig\n"
        "STATES = {'Wave': Wave}\n")
    schema = scenario_schema(states_paths=[tmp_path])
    wave = schema["$defs"]["State_Wave"]
    assert wave["properties"]["amplitude"]["description"] == "[m] hand travel"
    v = jsonschema.Draft202012Validator(schema)
    assert _errors(v, {"states": {"W": {"base": "Wave", "amplitude": 0.2}}}) == []
    assert _errors(v, {"states": {"W": {"base": "Wave", "amplitud": 0.2}}})


def test_the_committed_schema_is_the_generated_one() -> None:
    from fsm_balance.config.scenario_schema import schema_text

    committed = (ROOT / "configs" / "scenario.schema.json").read_text()
    assert committed == schema_text(scenario_schema()), "regenerate: fsm-balance schema --out configs/scenario.schema.json"


@pytest.mark.parametrize("path", sorted((ROOT / "configs").glob("*.yaml")), ids=lambda p: p.name)
def test_shipped_configs_name_the_schema(path: Path) -> None:
    first = path.read_text().splitlines()[0]
    assert first == "# yaml-language-server: $schema=./scenario.schema.json"
    assert (path.parent / "scenario.schema.json").is_file()


MINIMAL = {"robot": "jvrc1", "contacts": [{"robot_surface": "LeftFoot", "env_surface": "floor"}],
           "states": {"Stand": {"base": "HalfSitting", "stiffness": 5.0}, "Bal": {"base": "CompliantBalance"}},
           "transitions": [["Stand", "OK", "Bal", "Auto"]]}


@pytest.mark.parametrize(("path", "value"), [
    (["states", "Stand", "stifness"], 5.0),  # tests/cli/test_config_errors.py: misspelt key
    (["states", "Stand", "stiffness"], "stiff"),  # ... wrong type
    (["contacts", 0, "robot_surface"], "LeftFot"),  # ... unknown surface (with the robot's names)
    (["robot"], "jvrc2"),  # ... unknown robot
    (["contacts", 0, "friction"], -0.5),  # tests/config/test_bad_inputs.py: non-positive friction
    (["states", "Bal", "P"], -1.0),  # ... negative input weight
    (["timestep"], 0.0),
])
def test_bad_input_cases_the_schema_can_express(path: list[Any], value: Any) -> None:
    v = jsonschema.Draft202012Validator(scenario_schema(robot="jvrc1"))
    assert _errors(v, MINIMAL) == []
    data = copy.deepcopy(MINIMAL)
    node = data
    for k in path[:-1]:
        node = node[k]
    if path[-1] == "stifness":
        del node["stiffness"]
    node[path[-1]] = value
    assert _errors(v, data), f"the schema accepts {path}={value!r}"
