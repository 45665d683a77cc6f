"""What states, tasks and components may use of their controller: the ``ctl`` they are handed.

A structural type (:class:`typing.Protocol`): the real
:class:`~fsm_balance.control.controller.Controller` satisfies it, and so does a test's light host
for the parts a test uses. Nothing here is imported at run time by the rooms below the
controller (the names are for type checkers and readers), so imports still point down
(DESIGN.md). A state that needs something not listed here is reaching past the contract.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:
    import numpy as np

    from fsm_balance.balance.component import BalanceComponent
    from fsm_balance.control.observer import Observation
    from fsm_balance.fsm.executor import Executor
    from fsm_balance.fsm.state import ContactSpec
    from fsm_balance.fsm.taskspec import TaskSpec
    from fsm_balance.robot.model import RobotModel
    from fsm_balance.robot.module import RobotModule
    from fsm_balance.solver.qp import QPSolver
    from fsm_balance.solver.task import Task
    from fsm_balance.telemetry import Gui, Logger


class Ctl(Protocol):
    """The controller as states, tasks and balance components see it (DESIGN.md "Controller")."""

    # the models, the solver, the run's clock
    robot: RobotModel  # the QP's control robot (integrated from q̈ in position mode)
    real: RobotModel  # the observed robot
    module: RobotModule
    solver: QPSolver
    posture_task: Task
    dt: float  # [s] control period
    time: float  # [s] simulated
    control_mode: str  # "position" | "torque"
    observation: Observation
    contacts: dict[tuple[str, str], ContactSpec]
    com_reference: np.ndarray | None  # [m] set by whoever owns the CoM target (the summary's CoM error)
    balance: BalanceComponent | None  # the persistent balance of the scenario's ``balance:`` key (None when off)
    summary_sections: dict[str, Any]  # states add their own summary entries
    datastore: dict[str, Any]  # mc_rtc's datastore: values states share (e.g. AddContact's stiffness estimate)
    logger: Logger  # log entries by source (mc_rtc addToLogger)
    gui: Gui  # panel elements by source (mc_rtc addToGUI)

    def task_of(self, type_name: str, name: str, **fields: Any) -> Task: ...

    def new_task(self, type_name: str, name: str, raw: dict[str, Any]) -> Task: ...

    def make_task(self, name: str, spec: TaskSpec) -> Task: ...

    def add_contact(self, contact: ContactSpec) -> None: ...

    def remove_contact(self, contact: ContactSpec) -> None: ...

    def measured_wrench(self, surface: str) -> tuple[np.ndarray, np.ndarray] | None: ...

    def fsm_event(self, kind: str, data: dict[str, Any]) -> None: ...

    def message(self, level: str, text: str) -> None: ...

    def reset_postures(self) -> None: ...

    def register_executor(self, executor: Executor) -> None: ...

    def unregister_executor(self, executor: Executor) -> None: ...


def placement_robot(ctl: Ctl) -> RobotModel:
    """The robot whose surfaces say where the contacts stand (a CoM target "above" the feet): the
    observed robot while the persistent balance runs, since the control robot's contact limbs then
    carry the law's commanded deflections (centimetres after a push); else the control robot,
    whose contacts are the QP's."""
    return ctl.real if running_balance(ctl) is not None else ctl.robot


def running_balance(ctl: Ctl) -> BalanceComponent | None:
    """The persistent balance while it runs (motion states hand it their CoM targets, AddContact its
    touch), else None."""
    balance = ctl.balance
    return balance if balance is not None and balance.running else None
