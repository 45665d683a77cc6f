"""The FSM executor with mc_rtc's semantics, and the library that creates configured states.

Transitions are ``[from, output, to, type]``: ``Auto`` follows at once, ``Strict`` waits for a
user trigger (:meth:`Executor.next`), ``StepByStep`` (the default) waits only when the FSM's
``StepByStep`` flag is set. Output ``DEFAULT`` matches any output; no matching transition
ends the FSM. A completed state that waits for a trigger keeps running (``keep_state``) so a
balance controller or a reaching task holds the robot while the user decides.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

from fsm_balance.config.strict import NameContext, build
from fsm_balance.config.yaml_io import MarkedMap, deep_merge
from fsm_balance.errors import FsmBalanceError, Mark, UnknownNameError
from fsm_balance.fsm.api import Ctl
from fsm_balance.fsm.state import State
from fsm_balance.plugins import Registry

log = logging.getLogger("fsm_balance.fsm")

TransitionType = Literal["Auto", "Strict", "StepByStep"]


@dataclass(frozen=True)
class Transition:
    source: str
    output: str
    target: str
    type: TransitionType = "StepByStep"


@dataclass
class StateDef:
    """A state as the YAML defines it: its root type, merged raw config and validated config."""

    name: str
    cls: type[State]
    type_name: str
    raw: MarkedMap
    config: Any
    chain: list[str] = field(default_factory=list)
    mark: Mark = field(default_factory=lambda: Mark("<builtin>", 0))


class StateLibrary:
    """Every state the FSM may enter: registered types and YAML-defined states."""

    def __init__(self, registry: Registry, defs: dict[str, StateDef], ctx: NameContext) -> None:
        self.registry = registry
        self.defs = defs
        self.ctx = ctx

    def names(self) -> list[str]:
        return sorted(set(self.defs) | set(self.registry.names()))

    def __contains__(self, name: object) -> bool:
        return name in self.defs or name in self.registry

    def definition(self, name: str) -> StateDef:
        if name in self.defs:
            return self.defs[name]
        if name in self.registry:
            cls = self.registry.get(name)
            raw = MarkedMap(mark=Mark("<builtin>", 0))
            cfg = build(cls.Config, raw, mark=raw.mark, path=name, ctx=self.ctx)
            self.defs[name] = StateDef(name, cls, name, raw, cfg, [name])
            return self.defs[name]
        raise UnknownNameError("state", name, self.names())

    def configured(self, name: str, override: MarkedMap | None = None) -> tuple[type[State], Any, MarkedMap]:
        """The class, validated config and merged raw config of ``name`` (+ an optional override)."""
        d = self.definition(name)
        if not override:
            return d.cls, d.config, d.raw
        raw = deep_merge(d.raw, override)
        return d.cls, build(d.cls.Config, raw, mark=raw.mark, path=name, ctx=self.ctx), raw

    def create(self, name: str, override: MarkedMap | None = None) -> State:
        cls, cfg, raw = self.configured(name, override)
        state = cls(name)
        state.library = self
        state.raw = raw
        state.configure(cfg)
        return state


class Executor:
    """Runs one FSM level (the main FSM, or the inside of a Meta state)."""

    def __init__(
        self,
        library: StateLibrary,
        transitions: list[Transition],
        init: str,
        *,
        step_by_step: bool = False,
        configs: dict[str, MarkedMap] | None = None,
        name: str = "Main",
        on_event: Callable[[str, dict[str, Any]], None] | None = None,
    ) -> None:
        self.library = library
        self.transitions = {(t.source, t.output): t for t in transitions}
        self.init = init
        self.step_by_step = step_by_step
        self.configs = configs or {}
        self.name = name
        self.on_event = on_event or (lambda _kind, _data: None)
        self.state: State | None = None
        self.curr_state = ""
        self.next_state = init
        self.state_output = ""
        self.ready = True
        self.complete = False
        self.transition_triggered = True
        self.interrupt_triggered = False
        self.visited: list[str] = []

    # -- user commands (the panel) -------------------------------------------------------
    def next(self) -> bool:
        """Trigger a waiting transition; False if nothing is waiting."""
        if self.ready and not self.complete and self.next_state:
            self.transition_triggered = True
            return True
        return False

    def force_transition(self, name: str) -> None:
        """Interrupt the current state and start ``name`` (mc_rtc's resume)."""
        if name not in self.library:
            raise UnknownNameError("state", name, self.library.names())
        self.complete = False
        self.interrupt_triggered = True
        self.transition_triggered = True
        self.next_state = name

    def interrupt(self) -> None:
        """Stop the current state; the FSM then idles until a forced transition."""
        self.interrupt_triggered = True
        self.transition_triggered = False
        self.next_state = ""

    @property
    def waiting(self) -> bool:
        """A completed state waits for the user's trigger."""
        return self.ready and not self.complete and bool(self.next_state) and self.state is not None

    # -- the tick ------------------------------------------------------------------------
    def run(self, ctl: Ctl, keep_state: bool = True) -> bool:
        """One tick; returns True once the current state is done (ready or finished)."""
        if self.interrupt_triggered:
            self.interrupt_triggered = False
            if self.state is not None:
                self.state.stop(ctl)
                self._emit("interrupted", {"state": self.curr_state})
                self._teardown(ctl)
            self.ready = True
        if self.state is not None:
            finished = self.state.run(ctl)
            if not (finished or self.ready):
                return False
            if not self.ready:
                self.ready = True
                self.state_output = self.state.output()
                self._emit("completed", {"state": self.curr_state, "output": self.state_output})
            trans = self._lookup(self.curr_state, self.state_output)
            if trans is None:
                if not self.complete:
                    self.complete = True
                    self._emit("finished", {"state": self.curr_state, "output": self.state_output})
                if not keep_state:
                    self._teardown(ctl)
                return True
            self.next_state = trans.target
            auto = trans.type == "Auto" or (trans.type == "StepByStep" and not self.step_by_step)
            if auto or self.transition_triggered:
                self._start_next(ctl)
                return True
            if not keep_state:
                self._teardown(ctl)
            return True
        if self.transition_triggered:
            self._start_next(ctl)
        return self.ready

    def _emit(self, kind: str, data: dict[str, Any]) -> None:
        self.on_event(kind, {**data, "fsm": self.name})

    def _lookup(self, state: str, output: str) -> Transition | None:
        return self.transitions.get((state, output)) or self.transitions.get((state, "DEFAULT"))

    def _teardown(self, ctl: Ctl) -> None:
        if self.state is not None:
            self.state._teardown(ctl)
            self._emit("teardown", {"state": self.curr_state})
            self.state = None

    def _start_next(self, ctl: Ctl) -> None:
        if not self.ready or not self.next_state:
            self.transition_triggered = False
            return
        target = self.next_state
        self.ready = False
        self.complete = False
        self.transition_triggered = False
        if self.state is not None:
            self._teardown(ctl)
        reset = getattr(ctl, "reset_postures", None)
        if reset is not None and self.visited:
            reset()
        try:
            self.state = self.library.create(target, self.configs.get(target))
        except FsmBalanceError:
            self.ready = True
            raise
        self.curr_state = target
        self.next_state = ""
        self.visited.append(target)
        self._emit("start", {"state": target})
        self.state._start(ctl)

    def teardown(self, ctl: Ctl) -> None:
        """Tear the active state down (end of run, or the enclosing Meta state ending)."""
        self._teardown(ctl)

