"""``Meta``: a nested FSM with its own ``transitions``, ``init``, ``StepByStep`` and ``configs``.

The inner executor keeps its last state alive until the Meta state itself is torn down;
the Meta state completes when the inner FSM finishes, with the inner state's output.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from fsm_balance.config.strict import key
from fsm_balance.fsm.api import Ctl
from fsm_balance.fsm.executor import Executor
from fsm_balance.fsm.loader import check_init, parse_transitions
from fsm_balance.fsm.state import State, StateConfig


@dataclass(frozen=True, kw_only=True)
class MetaConfig(StateConfig):
    transitions: Any = None  # [[from, output, to, type?], ...], validated against the state library
    init: str | None = None
    step_by_step: bool = field(default=False, metadata=key("StepByStep"))
    configs: dict[str, Any] = field(default_factory=dict)  # per-inner-state overrides


class Meta(State):
    """mc_rtc's Meta state."""

    Config = MetaConfig

    @classmethod
    def validate_definition(cls, definition: Any, library: Any) -> None:
        raw = definition.raw
        mark = raw.mark_of("transitions")
        transitions = parse_transitions(raw.get("transitions"), library, path=f"states.{definition.name}.transitions", mark=mark)
        check_init(definition.config.init, transitions, library, mark=raw.mark_of("init"), path=f"states.{definition.name}.init")
        overrides = raw.get("configs") or {}
        for inner, override in overrides.items():
            library.configured(inner, override)

    def start(self, ctl: Ctl) -> None:
        raw = self.raw
        transitions = parse_transitions(raw.get("transitions"), self.library, mark=raw.mark_of("transitions"))
        init = check_init(self.config.init, transitions, self.library, mark=raw.mark_of("init"))
        configs = raw.get("configs") or {}
        self.executor = Executor(
            self.library,
            transitions,
            init,
            step_by_step=self.config.step_by_step,
            configs=dict(configs),
            name=self.name,
            on_event=ctl.fsm_event,
        )
        ctl.register_executor(self.executor)
        self.executor.run(ctl, keep_state=True)

    def run(self, ctl: Ctl) -> bool:
        self.executor.run(ctl, keep_state=True)
        if self.executor.complete:
            self.output(self.executor.state_output)
            return True
        return False

    def stop(self, ctl: Ctl) -> None:
        if self.executor.state is not None:
            self.executor.state.stop(ctl)

    def teardown(self, ctl: Ctl) -> None:
        self.executor.teardown(ctl)
        ctl.unregister_executor(self.executor)


STATES = {"Meta": Meta}
