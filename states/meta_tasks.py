"""``MetaTasks``: add named tasks, complete when every task with a ``completion`` criterion is done.

mc_rtc semantics: tasks without ``completion`` do not block; with none at all the state
completes at once. ``outputCriteriaTasks`` builds the output from those tasks' criteria
(``Reach=eval, Hold=timeout``); otherwise the output is OK. ``RemovePostureTask`` takes the
controller's posture task out while the state runs. A CoM task's target becomes the run's
CoM reference (``ctl.com_reference``, the summary's CoM error) while the state runs. With the
persistent balance running (``ctl.balance``), a CoM task is handed to it instead of joining the
QP: its target (and target rate) becomes the balance's moving CoM reference, so the motion and
the balance do not compete (mc_rtc: a motion gives the stabilizer its CoM target).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fsm_balance.config.strict import key
from fsm_balance.errors import ConfigError
from fsm_balance.fsm.criteria import CompletionCriteria
from fsm_balance.fsm.state import State, StateConfig
from fsm_balance.fsm.taskspec import TaskSpec
from fsm_balance.fsm.api import Ctl, running_balance


@dataclass(frozen=True, kw_only=True)
class MetaTasksConfig(StateConfig):
    tasks: dict[str, TaskSpec] = field(default_factory=dict)
    output_criteria_tasks: tuple[str, ...] = field(default=(), metadata=key("outputCriteriaTasks"))
    remove_posture_task: bool = field(default=False, metadata=key("RemovePostureTask"))

    def __check__(self) -> list[tuple[str, str]]:
        for name in self.output_criteria_tasks:
            if name not in self.tasks:
                return [("output_criteria_tasks", f"'{name}' is not one of this state's tasks ({', '.join(self.tasks) or 'none'})")]
            if self.tasks[name].completion is None:
                return [("output_criteria_tasks", f"task '{name}' has no completion criterion")]
        return []


class MetaTasks(State):
    """Tasks declared in YAML, each optionally with a completion criterion."""

    Config = MetaTasksConfig

    def start(self, ctl: Ctl) -> None:
        self.tasks: dict[str, Any] = {}
        self.criteria: dict[str, CompletionCriteria] = {}
        self.handed: list[Any] = []  # CoM tasks handed to the persistent balance
        balance = running_balance(ctl)
        for tname, spec in self.config.tasks.items():
            task = ctl.make_task(tname, spec)
            if balance is not None and getattr(type(task), "placo_kind", None) == "com":
                balance.follow_com(task)
                self.handed.append(task)
            else:
                self.add_task(ctl, task)
            self.tasks[tname] = task
            if spec.completion is not None:
                self.criteria[tname] = CompletionCriteria(spec.completion, ctl.dt)
        if self.config.remove_posture_task:
            ctl.solver.remove_task(ctl.posture_task)
        for task in self.tasks.values():  # a CoM task's target is the run's CoM reference meanwhile
            if getattr(type(task), "placo_kind", None) == "com":
                ctl.com_reference = np.array(task.target, dtype=float)

    def run(self, ctl: Ctl) -> bool:
        finished = True
        for tname, crit in self.criteria.items():
            crit.tick()
            finished = crit.completed(self.tasks[tname]) and finished
        if not finished:
            return False
        if self.config.output_criteria_tasks:
            self.output(", ".join(f"{t}={self.criteria[t].output}" for t in self.config.output_criteria_tasks))
        else:
            self.output("OK")
        return True

    def teardown(self, ctl: Ctl) -> None:
        for task in self.handed:
            ctl.balance.release_com(task)
        if self.config.remove_posture_task:
            ctl.solver.add_task(ctl.posture_task)

    def task(self, name: str) -> Any:
        if name not in self.tasks:
            raise ConfigError(f"state '{self.name}' has no task '{name}'")
        return self.tasks[name]


STATES = {"MetaTasks": MetaTasks}
