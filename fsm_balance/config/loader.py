"""Load a scenario: YAML (+ ``--set`` overrides) → validated :class:`Scenario`, before any physics.

Order: parse with line marks, apply ``--set dotted.path=value`` overrides, merge the
``robots: {<robot>: {...}}`` section of the selected robot and the ``control_modes: {<mode>: {...}}``
section of the selected control mode (a robot section may carry its own ``control_modes``: deep-merged
into the scenario's first, so a per-robot, per-mode key wins; then the overrides again), read the robot
module and the plugin folders (``StatesPaths``, ``TasksPaths``, relative to the YAML file),
then build every section strictly against the names they may refer to (robot surfaces,
bodies, joints, environment surfaces, states, task types). Any error names file:line.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fsm_balance.config.schema import ScenarioConfig
from fsm_balance.config.strict import NameContext, build
from fsm_balance.config.yaml_io import MarkedMap, apply_override, deep_merge, load_yaml
from fsm_balance.errors import ConfigError, Mark, PluginError, TypeMismatchError, UnknownNameError
from fsm_balance.fsm.executor import StateLibrary, Transition
from fsm_balance.faults.config import check_fault_targets, check_on_fault
from fsm_balance.fsm.loader import build_library, check_init, parse_transitions
from fsm_balance.fsm.state import State
from fsm_balance.plugins import Registry, load_registry
from fsm_balance.solver.task import Task
from fsm_balance.robot.module import RobotModule, available_robots, load_robot_module
from fsm_balance.sim.config import EnvironmentConfig, environment_surfaces


@dataclass
class Scenario:
    """Everything a run needs, validated."""

    path: Path
    config: ScenarioConfig
    tree: MarkedMap
    module: RobotModule
    state_registry: Registry
    task_registry: Registry
    library: StateLibrary
    transitions: list[Transition]
    init: str
    ctx: NameContext
    overrides: list[str] = field(default_factory=list)


def _paths(tree: MarkedMap, key_name: str, base: Path) -> list[Path]:
    raw = tree.get(key_name) or []
    if isinstance(raw, str):
        raw = [raw]
    if not isinstance(raw, list) or not all(isinstance(p, str) for p in raw):
        raise TypeMismatchError("expected a list of folder paths", mark=tree.mark_of(key_name), path=key_name)
    out = []
    for p in raw:
        folder = Path(p).expanduser()
        folder = folder if folder.is_absolute() else (base / folder)
        if not folder.is_dir():
            raise ConfigError(f"folder does not exist: {folder}", mark=tree.mark_of(key_name), path=key_name)
        out.append(folder)
    return out


def _registry(tree: MarkedMap, key_name: str, kind: str, export: str, cls: type, base: Path) -> Registry:
    """The built-in plugins plus the folders of ``key_name``; a failing plugin is reported at that
    key's line (the message names the plugin file and its own line)."""
    try:
        return load_registry(kind, export, _paths(tree, key_name, base), base=cls)
    except PluginError as exc:
        raise ConfigError(str(exc), mark=tree.mark_of(key_name), path=key_name) from None


CONTROL_MODES = ("position", "torque")


def _merge_section(tree: MarkedMap, key_name: str, selected: str, known: Iterable[str], kind: str, overrides: list[str]) -> MarkedMap:
    """Deep-merge ``tree[key_name][selected]`` into the scenario (``--set`` still wins); every
    section name must be a known ``kind`` and may not select sections itself."""
    sections = tree.get(key_name)
    if sections is None:
        return tree
    if not isinstance(sections, MarkedMap):
        raise TypeMismatchError(f"expected a mapping of {kind} -> scenario keys", mark=tree.mark_of(key_name), path=key_name)
    options = sorted(set(known) | {selected})
    for name in sections:
        if name not in options:
            raise UnknownNameError(kind, str(name), options, mark=sections.mark_of(name), path=f"{key_name}.{name}")
    merged = MarkedMap(mark=tree.mark)
    for k, v in tree.items():
        if k != key_name:
            merged[k] = v
            merged.key_marks[k] = tree.mark_of(k)
    if selected in sections:
        section = sections[selected]
        if not isinstance(section, MarkedMap):
            raise TypeMismatchError("expected a mapping of scenario keys", mark=sections.mark_of(selected), path=f"{key_name}.{selected}")
        allowed = ("control_modes",) if key_name == "robots" else ()  # a robot's own per-mode sections
        for forbidden in SECTION_SELECTORS:
            if forbidden in section and forbidden not in allowed:
                raise ConfigError(f"a {key_name} section cannot set '{forbidden}'", mark=section.mark_of(forbidden), path=f"{key_name}.{selected}.{forbidden}")
        merged = deep_merge(merged, section)
        for assignment in overrides:  # command-line overrides apply last
            apply_override(merged, assignment)
    return merged


SECTION_SELECTORS = ("robot", "robots", "control_modes")


def _merge_sections(tree: MarkedMap, overrides: list[str]) -> MarkedMap:
    """mc_rtc's robot-specific sections, and per-control-mode ones: ``robots: {talos: {...}}``
    then ``control_modes: {torque: {...}}`` are deep-merged when they match the run."""
    robot_name = tree.get("robot", "jvrc1")
    if not isinstance(robot_name, str):
        raise TypeMismatchError("expected a robot module name or folder", mark=tree.mark_of("robot"), path="robot")
    tree = _merge_section(tree, "robots", Path(robot_name).name, available_robots(), "robot", overrides)
    sim = tree.get("simulation")
    mode = sim.get("control_mode", "position") if isinstance(sim, dict) else "position"
    if isinstance(tree.get("control_modes"), MarkedMap) and "simulation" in tree["control_modes"].get(str(mode), {}):
        section = tree["control_modes"][str(mode)]
        if isinstance(section.get("simulation"), dict) and "control_mode" in section["simulation"]:
            raise ConfigError("a control_modes section cannot set simulation.control_mode", mark=section.mark_of("simulation"), path=f"control_modes.{mode}.simulation")
    return _merge_section(tree, "control_modes", str(mode), CONTROL_MODES, "control mode", overrides)


def load_scenario(path: str | Path, overrides: Iterable[str] = ()) -> Scenario:
    """Parse, override, validate. Raises a :class:`~fsm_balance.errors.ConfigError` subclass."""
    yaml_path = Path(path)
    tree = load_yaml(yaml_path)
    if not isinstance(tree, MarkedMap):
        raise TypeMismatchError("a scenario file is a mapping", mark=Mark(str(yaml_path), 1))
    overrides = list(overrides)
    for assignment in overrides:
        apply_override(tree, assignment)
    base = yaml_path.parent.resolve()

    tree = _merge_sections(tree, overrides)
    robot_name = tree.get("robot", "jvrc1")
    robot_ref = robot_name if "/" not in robot_name else str((base / robot_name).resolve())
    module = load_robot_module(robot_ref, mark=tree.mark_of("robot"))

    env_raw = tree.get("environment")
    env_cfg = build(EnvironmentConfig, env_raw, mark=tree.mark_of("environment"), path="environment", ctx=module.names())
    env_surfaces = environment_surfaces(env_cfg)

    state_registry = _registry(tree, "StatesPaths", "states", "STATES", State, base)
    task_registry = _registry(tree, "TasksPaths", "tasks", "TASKS", Task, base)

    ctx = module.names().with_names(env_surface=sorted(env_surfaces))
    ctx.services["tasks"] = task_registry
    ctx.services["module"] = module
    ctx.services["env_surfaces"] = env_surfaces
    config = build(ScenarioConfig, tree, mark=tree.mark, path="", ctx=ctx)
    ctx.services["solver_backend"] = config.solver.backend
    ctx.services["control_mode"] = config.simulation.control_mode

    states_raw = tree.get("states")
    configs_raw = tree.get("configs")
    for k, v in (("states", states_raw), ("configs", configs_raw)):
        if v is not None and not isinstance(v, MarkedMap):
            raise TypeMismatchError("expected a mapping of state name -> configuration", mark=tree.mark_of(k), path=k)
    library = build_library(states_raw, configs_raw, state_registry, ctx)
    _check_balance(config, tree, library)
    transitions = parse_transitions(tree.get("transitions"), library, mark=tree.mark_of("transitions"))
    init = check_init(tree.get("init"), transitions, library, mark=tree.mark_of("init") if "init" in tree else tree.mark)
    check_fault_targets(config.faults, tree.get("faults"), sensor_surfaces={fs.surface for fs in module.config.force_sensors.values()},
                        joints=module.actuated_joints, mark=tree.mark_of("faults"))
    check_on_fault(config.on_fault, library.names(), mark=tree.mark_of("on_fault"))
    return Scenario(yaml_path, config, tree, module, state_registry, task_registry, library, transitions, init, library.ctx, overrides)


def _check_balance(config: ScenarioConfig, tree: MarkedMap, library: StateLibrary) -> None:
    """``balance: {state: X}``: X is a state whose type drives the balance component (its class
    sets ``balance_component``), else a ConfigError at the key's line."""
    if config.balance is None or config.balance.state is None:
        return
    raw = tree.get("balance")
    mark = raw.mark_of("state") if isinstance(raw, MarkedMap) and "state" in raw else tree.mark_of("balance")
    name = config.balance.state
    if name not in library:
        raise UnknownNameError("state", name, library.names(), mark=mark, path="balance.state")
    d = library.definition(name)
    if not getattr(d.cls, "balance_component", False):
        raise ConfigError(f"balance.state '{name}' is a {d.type_name}: the balance component takes a CompliantBalance state",
                          mark=mark, path="balance.state")


def describe(scenario: Scenario) -> dict[str, Any]:
    """A short account of a loaded scenario (for ``fsm-balance check``)."""
    return {
        "file": str(scenario.path),
        "robot": scenario.module.name,
        "states": sorted(scenario.library.defs),
        "init": scenario.init,
        "transitions": [[t.source, t.output, t.target, t.type] for t in scenario.transitions],
        "state_types": scenario.state_registry.names(),
        "task_types": scenario.task_registry.names(),
        "control_mode": scenario.config.simulation.control_mode,
        "backend": scenario.config.solver.backend,
    }


@dataclass(frozen=True)
class Variants:
    """Every robot section × control-mode section of a scenario, each loaded as ``run`` would."""

    scenarios: list[Scenario]
    skipped: list[str]  # sections that could not be checked here, with why (e.g. a robot package missing)


def load_every_variant(path: str | Path, overrides: Iterable[str] = ()) -> Variants:
    """``fsm-balance check``: the scenario as selected, then once per other ``robots:`` and
    ``control_modes:`` section (``--set robot=<name>`` / ``simulation.control_mode=<mode>``), so a
    typo in a section the current run does not select is still an error with its file:line."""
    from fsm_balance.errors import RobotModuleError

    overrides = list(overrides)
    first = load_scenario(path, overrides)
    tree = load_yaml(Path(path))
    robots = [str(r) for r in tree.get("robots") or {}] if isinstance(tree, MarkedMap) else []
    modes = [str(m) for m in tree.get("control_modes") or {}] if isinstance(tree, MarkedMap) else []
    robot_choices = [first.module.name] + [r for r in robots if r != first.module.name]
    mode_choices = [first.config.simulation.control_mode] + [m for m in modes if m != first.config.simulation.control_mode]
    out, skipped = [first], []
    for i, robot in enumerate(robot_choices):
        for j, mode in enumerate(mode_choices):
            if i == 0 and j == 0:
                continue
            extra = [*overrides, f"robot={robot}", f"simulation.control_mode={mode}"]
            try:
                out.append(load_scenario(path, extra))
            except RobotModuleError as exc:
                skipped.append(f"robots.{robot} ({mode}): not checked, the robot module does not load here: {exc}")
    return Variants(out, skipped)
