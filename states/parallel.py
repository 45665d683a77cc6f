"""``Parallel``: run several states together, optionally delayed; completes when all are done.

``states: [A, B]``, ``delays: {B: 1.0}`` [s], ``configs: {A: {...}}`` overrides,
``outputStates: [A]`` builds the output ``A(OK)`` (default: the last state's output).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from fsm_balance.config.strict import check, key, ref, ref_keys
from fsm_balance.fsm.api import Ctl
from fsm_balance.fsm.state import State, StateConfig


@dataclass(frozen=True, kw_only=True)
class ParallelConfig(StateConfig):
    states: tuple[str, ...] = field(metadata=ref("state"))
    delays: dict[str, float] = field(default_factory=dict, metadata=ref_keys("state", **check(lambda d: None if all(v >= 0 for v in d.values()) else "delays must be >= 0")))
    configs: dict[str, Any] = field(default_factory=dict, metadata=ref_keys("state"))
    output_states: tuple[str, ...] = field(default=(), metadata=key("outputStates", **ref("state")))

    def __check__(self) -> list[tuple[str, str]]:
        if not self.states:
            return [("states", "Parallel needs at least one state")]
        for group, names in (("delays", self.delays), ("configs", self.configs), ("output_states", self.output_states)):
            for n in names:
                if n not in self.states:
                    return [(group, f"'{n}' is not one of this Parallel's states ({', '.join(self.states)})")]
        return []


class _Delayed:
    def __init__(self, name: str, delay: float) -> None:
        self.name = name
        self.delay = delay  # [s]
        self.state: State | None = None
        self.done = False


class Parallel(State):
    """mc_rtc's Parallel state."""

    Config = ParallelConfig

    @classmethod
    def validate_definition(cls, definition: Any, library: Any) -> None:
        for inner, override in (definition.raw.get("configs") or {}).items():
            library.configured(inner, override)

    def start(self, ctl: Ctl) -> None:
        self.time = 0.0  # [s]
        self.children = [_Delayed(n, self.config.delays.get(n, 0.0)) for n in self.config.states]
        self._finished_first = False
        for child in self.children:
            if child.delay == 0.0:
                self._create(ctl, child)

    def _create(self, ctl: Ctl, child: _Delayed) -> None:
        override = (self.raw.get("configs") or {}).get(child.name)
        child.state = self.library.create(child.name, override)
        ctl.fsm_event("start", {"state": child.name, "fsm": self.name})
        child.state._start(ctl)

    def run(self, ctl: Ctl) -> bool:
        all_done = True
        for child in self.children:
            if child.state is None:
                if self.time >= child.delay - 1e-9:
                    self._create(ctl, child)
                else:
                    all_done = False
                    continue
            child.done = child.state.run(ctl) or child.done
            all_done = all_done and child.done
        self.time += ctl.dt
        if all_done and not self._finished_first:
            self._finished_first = True
            if self.config.output_states:
                out = " | ".join(f"{c.name}({c.state.output()})" for c in self.children if c.name in self.config.output_states and c.state)
            else:
                out = self.children[-1].state.output() if self.children[-1].state else ""
            self.output(out or "OK")
        return all_done

    def stop(self, ctl: Ctl) -> None:
        for child in self.children:
            if child.state is not None:
                child.state.stop(ctl)

    def teardown(self, ctl: Ctl) -> None:
        for child in self.children:
            if child.state is not None:
                child.state._teardown(ctl)
                ctl.fsm_event("teardown", {"state": child.name, "fsm": self.name})
                child.state = None


STATES = {"Parallel": Parallel}
