"""A light controller: the FSM host with a list-of-tasks solver and decaying fake tasks."""

from __future__ import annotations

import math
import textwrap
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

from fsm_balance.config.strict import NameContext, build
from fsm_balance.config.yaml_io import parse_yaml
from fsm_balance.fsm.executor import Executor
from fsm_balance.fsm.host import FsmHost
from fsm_balance.fsm.loader import build_library, check_init, parse_transitions
from fsm_balance.plugins import load_registry

FAKE_TASKS = '''
from dataclasses import dataclass
import math

@dataclass(frozen=True, kw_only=True)
class FakeConfig:
    weight: float = 1.0
    tau: float = 0.1          # [s] time constant of the error decay
    initial_error: float = 1.0

class FakeTask:
    """Error decays as e0 exp(-t / tau) with the controller's time."""
    Config = FakeConfig
    def __init__(self, name, config, ctl):
        self.name, self.config, self.ctl, self.t0 = name, config, ctl, ctl.time
    def eval(self):
        return self.config.initial_error * math.exp(-(self.ctl.time - self.t0) / self.config.tau)
    def speed(self):
        return self.eval() / self.config.tau

TASKS = {"fake": FakeTask}
'''


class FakeSolver:
    def __init__(self) -> None:
        self.tasks: list[Any] = []

    def add_task(self, task: Any) -> None:
        if task not in self.tasks:
            self.tasks.append(task)

    def remove_task(self, task: Any) -> None:
        if task in self.tasks:
            self.tasks.remove(task)


@dataclass
class FakePosture:
    name: str = "posture"
    stiffness: float = 1.0
    target: dict = field(default_factory=dict)

    def set_stiffness(self, k: float) -> None:
        self.stiffness = k

    def set_target(self, t: dict) -> None:
        self.target.update(t)

    def eval(self) -> float:
        return 0.0

    def speed(self) -> float:
        return 0.0


class LightController(FsmHost):
    def __init__(self, dt: float, task_registry: Any) -> None:
        super().__init__(dt)
        self.solver = FakeSolver()
        self.posture_task = FakePosture()
        self.solver.add_task(self.posture_task)
        self.task_registry = task_registry
        self.contacts: set = set()
        self.resets = 0

    def make_task(self, name: str, spec: Any) -> Any:
        return self.task_registry.get(spec.type)(name, spec.config, self)

    def add_contact(self, c: Any) -> None:
        self.contacts.add(c.key)

    def remove_contact(self, c: Any) -> None:
        self.contacts.discard(c.key)

    def reset_postures(self) -> None:
        self.resets += 1


class Fsm:
    """Load an FSM from YAML text and tick it on a light controller."""

    def __init__(self, text: str, task_folder: Path, dt: float = 0.01) -> None:
        tree = parse_yaml(textwrap.dedent(text), "fsm.yaml")
        states = load_registry("states", "STATES", [])
        tasks = load_registry("tasks", "TASKS", [task_folder], include_builtin=False)
        ctx = NameContext({"surface": ["LeftFoot", "RightFoot", "RightHand"], "env_surface": ["floor", "TableTop"], "joint": ["WAIST_P", "WAIST_Y"]}, {"tasks": tasks})
        self.library = build_library(tree.get("states"), tree.get("configs"), states, ctx)
        transitions = parse_transitions(tree.get("transitions"), self.library, mark=tree.mark_of("transitions"))
        init = check_init(tree.get("init"), transitions, self.library, mark=tree.mark_of("init"))
        self.ctl = LightController(dt, tasks)
        self.executor = Executor(self.library, transitions, init, step_by_step=bool(tree.get("StepByStep", False)),
                                 on_event=self.ctl.fsm_event)
        self.ctl.register_executor(self.executor)

    def tick(self, n: int = 1) -> None:
        for _ in range(n):
            self.executor.run(self.ctl, keep_state=True)
            self.ctl.time += self.ctl.dt

    def run_until(self, predicate: Any, max_ticks: int = 10000) -> int:
        for i in range(max_ticks):
            if predicate():
                return i
            self.tick()
        raise AssertionError("condition never reached")

    @property
    def visited(self) -> list[str]:
        return self.ctl.states_visited()


@pytest.fixture
def fsm(tmp_path: Path) -> Any:
    (tmp_path / "fake_tasks.py").write_text(FAKE_TASKS)

    def make(text: str, dt: float = 0.01) -> Fsm:
        return Fsm(text, tmp_path, dt)

    return make


__all__ = ["Fsm", "LightController", "build", "math"]
