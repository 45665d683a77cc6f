"""From the YAML ``states``/``configs``/``transitions`` sections to a validated state library.

``base:`` inheritance: a state's ``base`` is a registered type or another YAML state; configs
deep-merge down the chain (maps merge, scalars and lists are replaced), then ``configs:
{State: {...}}`` is merged on top. Each merged config is built into the root type's frozen
``Config`` dataclass here, at load time, so a typo fails before any simulator starts.
States may validate nested pieces (Meta's transitions, Parallel's per-state configs) through a
``validate_definition(definition, library)`` classmethod.
"""

from __future__ import annotations

from typing import Any

from fsm_balance.config.strict import NameContext, build
from fsm_balance.config.yaml_io import MarkedList, MarkedMap, deep_merge
from fsm_balance.errors import ConfigError, Mark, TypeMismatchError, UnknownNameError
from fsm_balance.fsm.executor import StateDef, StateLibrary, Transition
from fsm_balance.plugins import Registry

TRANSITION_TYPES = ("Auto", "Strict", "StepByStep")


def _strip_base(raw: MarkedMap) -> MarkedMap:
    out = MarkedMap(mark=raw.mark)
    for k, v in raw.items():
        if k != "base":
            out[k] = v
            out.key_marks[k] = raw.mark_of(k)
    return out


def build_library(
    states: MarkedMap | None,
    configs: MarkedMap | None,
    registry: Registry,
    ctx: NameContext,
) -> StateLibrary:
    """Resolve every YAML state's inheritance chain and validate its merged config."""
    states = states if isinstance(states, MarkedMap) else MarkedMap()
    configs = configs if isinstance(configs, MarkedMap) else MarkedMap()
    all_names = set(states) | set(registry.names())
    ctx = ctx.with_names(state=sorted(all_names))
    for name, raw in states.items():
        if not isinstance(raw, dict):
            raise TypeMismatchError("a state definition must be a mapping with a 'base'", mark=states.mark_of(name), path=f"states.{name}")
    defs: dict[str, StateDef] = {}

    def resolve(name: str, stack: tuple[str, ...]) -> StateDef:
        if name in defs:
            return defs[name]
        if name in stack:
            raise ConfigError(f"inheritance cycle: {' -> '.join((*stack, name))}", mark=states.mark_of(stack[0]), path=f"states.{stack[0]}.base")
        if name not in states:
            cls = registry.get(name)
            raw = MarkedMap(mark=Mark("<builtin>", 0))
            return StateDef(name, cls, name, raw, None, [name])
        raw = states[name]
        if "base" not in raw:
            raise ConfigError(f"state '{name}' needs a 'base' (a state type or another state)", mark=states.mark_of(name), path=f"states.{name}")
        base = raw["base"]
        if not isinstance(base, str) or base not in all_names:
            raise UnknownNameError("state", str(base), sorted(all_names), mark=raw.mark_of("base"), path=f"states.{name}.base")
        parent = resolve(base, (*stack, name))
        merged = deep_merge(parent.raw, _strip_base(raw))
        d = StateDef(name, parent.cls, parent.type_name, merged, None, [*parent.chain, name], raw.mark)
        defs[name] = d
        return d

    for name in states:
        resolve(name, ())
    for name, override in configs.items():
        if name not in all_names:
            raise UnknownNameError("state", str(name), sorted(all_names), mark=configs.mark_of(name), path=f"configs.{name}")
        if not isinstance(override, dict):
            raise TypeMismatchError("expected a mapping", mark=configs.mark_of(name), path=f"configs.{name}")
        base_def = defs.get(name) or resolve(name, ())
        defs[name] = StateDef(name, base_def.cls, base_def.type_name, deep_merge(base_def.raw, override), None, base_def.chain, base_def.mark)
    library = StateLibrary(registry, {}, ctx)
    for name, d in defs.items():
        d.config = build(d.cls.Config, d.raw, mark=d.raw.mark, path=f"states.{name}", ctx=ctx)
        library.defs[name] = d
    for name, d in list(library.defs.items()):
        validate = getattr(d.cls, "validate_definition", None)
        if validate is not None:
            validate(d, library)
    return library


def parse_transitions(raw: Any, library: StateLibrary, *, path: str = "transitions", mark: Mark | None = None) -> list[Transition]:
    """``[[from, output, to, type?], ...]`` with every state name checked."""
    mark = mark or Mark("<config>", 0)
    if raw is None:
        return []
    if not isinstance(raw, list):
        raise TypeMismatchError("expected a list of [from, output, to, type]", mark=mark, path=path)
    out: list[Transition] = []
    seen: dict[tuple[str, str], Mark] = {}
    for i, item in enumerate(raw):
        imark = raw.mark_of(i) if isinstance(raw, MarkedList) else mark
        ipath = f"{path}[{i}]"
        if not isinstance(item, list) or len(item) not in (3, 4) or not all(isinstance(v, str) for v in item):
            raise TypeMismatchError(f"a transition is [from, output, to] or [from, output, to, type] of strings, got {item!r}", mark=imark, path=ipath)
        source, output, target = item[0], item[1], item[2]
        ttype = item[3] if len(item) == 4 else "StepByStep"
        for pos, s in ((0, source), (2, target)):
            if s not in library:
                raise UnknownNameError("state", s, library.names(), mark=imark, path=f"{ipath}[{pos}]")
            if s not in library.defs:
                try:
                    library.definition(s)
                except ConfigError as exc:
                    raise ConfigError(f"state type '{s}' cannot run without configuration ({exc.detail}); define a state with base: {s}", mark=imark, path=f"{ipath}[{pos}]") from None
        if ttype not in TRANSITION_TYPES:
            raise UnknownNameError("transition type", ttype, TRANSITION_TYPES, mark=imark, path=f"{ipath}[3]")
        if (source, output) in seen:
            raise ConfigError(f"transition ({source}, {output}) is already defined at {seen[(source, output)]}", mark=imark, path=ipath)
        seen[(source, output)] = imark
        out.append(Transition(source, output, target, ttype))  # type: ignore[arg-type]
    return out


def check_init(init: Any, transitions: list[Transition], library: StateLibrary, *, mark: Mark, path: str = "init") -> str:
    """The initial state: given, or the first transition's origin (as mc_rtc)."""
    if init is None:
        if not transitions:
            raise ConfigError("no 'init' state and no transitions to pick one from", mark=mark, path=path)
        return transitions[0].source
    if not isinstance(init, str) or init not in library:
        raise UnknownNameError("state", str(init), library.names(), mark=mark, path=path)
    if init not in library.defs:  # a bare state type: it must run on its defaults
        try:
            library.definition(init)
        except ConfigError as exc:
            raise ConfigError(f"state type '{init}' cannot run without configuration ({exc.detail}); define a state with base: {init}",
                              mark=mark, path=path) from None
    return init
