"""The whole scenario file's JSON Schema: top level, states by ``base``, per-robot and per-mode
sections, plugins from ``StatesPaths`` / ``TasksPaths`` (see :mod:`fsm_balance.config.json_schema`)."""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable
from pathlib import Path

from fsm_balance.config.json_schema import DRAFT, JsonSchema, SchemaWriter
from fsm_balance.config.loader import CONTROL_MODES, SECTION_SELECTORS
from fsm_balance.config.schema import ScenarioConfig
from fsm_balance.config.strict import NameContext
from fsm_balance.fsm.loader import TRANSITION_TYPES
from fsm_balance.fsm.state import State
from fsm_balance.plugins import Registry, load_registry
from fsm_balance.robot.module import available_robots, load_robot_module
from fsm_balance.solver.task import Task

SCHEMA_FILE = "scenario.schema.json"  # written beside the shipped configs (configs/)


def scenario_schema(*, robot: str | None = None, states_paths: Iterable[Path] = (), tasks_paths: Iterable[Path] = ()) -> JsonSchema:
    """The schema of a scenario file. With ``robot``, its surfaces, bodies and joints are enumerated."""
    states = load_registry("states", "STATES", list(states_paths), base=State)
    tasks = load_registry("tasks", "TASKS", list(tasks_paths), base=Task)
    ctx = load_robot_module(robot).names() if robot else NameContext()
    writer = SchemaWriter(ctx, tasks)
    top = _top(writer, states)
    partial = SchemaWriter(ctx, tasks, partial=True, defs=writer.defs)
    section = _top(partial, states)
    section["properties"] = {k: v for k, v in section["properties"].items() if k not in SECTION_SELECTORS}
    props = top["properties"]
    robots = sorted(available_robots())
    writer.defs["ModeSection"] = section
    modes = {"type": "object", "propertyNames": {"enum": list(CONTROL_MODES)}, "additionalProperties": {"$ref": "#/$defs/ModeSection"},
             "description": "per-control-mode sections, deep-merged when simulation.control_mode matches"}
    writer.defs["RobotSection"] = {**section, "properties": {**section["properties"], "control_modes": {
        **modes, "description": "this robot's per-control-mode sections (they win over the scenario's own)"}}}
    props["robots"] = {"type": "object", "propertyNames": {"enum": robots}, "additionalProperties": {"$ref": "#/$defs/RobotSection"},
                       "description": "per-robot sections, deep-merged when the run's robot matches"}
    props["control_modes"] = modes
    return {"$schema": DRAFT, "title": "fsm_balance scenario", **top, "$defs": writer.defs}


def _top(writer: SchemaWriter, states: Registry) -> JsonSchema:
    top = writer.object_of(ScenarioConfig, required=False)
    props = top["properties"]
    robots = sorted(available_robots())
    props["robot"] = {"anyOf": [{"enum": robots}, {"type": "string", "pattern": "/"}],
                      "description": "a robot module by name, or a robot module folder (a path with '/')"}
    props["states"] = {"type": "object", "description": "state name -> {base: a state type or another state, ...its keys}",
                       "additionalProperties": _state(writer, states)}
    props["configs"] = {"type": "object", "description": "per-state overrides, deep-merged over the state's definition",
                        "additionalProperties": _any_state_keys(writer, states, base=False)}
    props["transitions"] = {"type": "array", "description": "[from, output, to, type]; type defaults to StepByStep",
                            "items": {"type": "array", "minItems": 3, "maxItems": 4,
                                      "prefixItems": [{"type": "string"}, {"type": "string"}, {"type": "string"},
                                                      {"enum": list(TRANSITION_TYPES)}]}}
    props["init"] = {"type": "string", "description": "the initial state (default: the first transition's origin)"}
    return top


def _state(writer: SchemaWriter, states: Registry) -> JsonSchema:
    """Dispatch on ``base``; in a partial section a state may omit it (it completes a state defined above)."""
    names = sorted(states.names())
    branches = [{"if": {"properties": {"base": {"const": n}}, "required": ["base"]},
                 "then": _def(writer, f"State_{n}", lambda n=n: writer.object_of(states.get(n).Config, extra={"base": {"const": n}}))}
                for n in names]
    branches.append({"if": {"properties": {"base": {"not": {"enum": names}}}, "required": ["base"]},
                     "then": _any_state_keys(writer, states, base=True)})
    if writer.partial:
        branches.append({"if": {"not": {"required": ["base"]}}, "then": _any_state_keys(writer, states, base=False)})
    return {"type": "object", "required": [] if writer.partial else ["base"], "allOf": branches,
            "properties": {"base": {"type": "string", "description": "a state type or another state of this file",
                                    "examples": names}}}


def _any_state_keys(writer: SchemaWriter, states: Registry, *, base: bool) -> JsonSchema:
    """The keys of some state type (a state inheriting from another YAML state, a configs entry)."""
    extra = {"base": {"type": "string"}} if base else {}
    tag = "Inherited" if base else "Override"
    return {"anyOf": [_def(writer, f"{tag}_{n}", lambda n=n: writer.object_of(states.get(n).Config, extra=extra, required=False))
                      for n in sorted(states.names())]}


def _def(writer: SchemaWriter, name: str, make: Callable[[], JsonSchema]) -> JsonSchema:
    """``make()`` stored once under ``$defs`` (per writer: partial sections get their own), as a $ref."""
    full = ("Partial" if writer.partial else "") + name
    if full not in writer.defs:
        writer.defs[full] = make()
    return {"$ref": f"#/$defs/{full}"}


def schema_text(schema: JsonSchema) -> str:
    return json.dumps(schema, indent=1, sort_keys=False) + "\n"
