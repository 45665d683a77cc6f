"""The FSM state base class: mc_rtc's lifecycle in Python.

``configure(config)`` → ``start(ctl)`` → ``run(ctl)`` every tick until it returns True →
``teardown(ctl)``; ``output(value)`` names the outcome that selects the transition.
A state owns what it adds: :meth:`State.add_task` and :meth:`State.add_contact` record it, and
the executor's teardown removes anything the subclass left behind (a state removes every task
it added, as in mc_rtc).

Every state accepts mc_rtc's contact keys (``AddContacts``/``RemoveContacts`` applied at start,
``AddContactsAfter``/``RemoveContactsAfter`` at teardown) through :class:`StateConfig`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

from fsm_balance.config.strict import check, key, positive, ref
from fsm_balance.fsm.api import Ctl

if TYPE_CHECKING:
    from fsm_balance.fsm.executor import StateLibrary


@dataclass(frozen=True, kw_only=True)
class ContactSpec:
    """A contact between a robot surface and an environment surface (mc_rtc's Contact)."""

    robot_surface: str = field(metadata=ref("surface"))
    env_surface: str = field(default="floor", metadata=ref("env_surface"))
    dof: tuple[float, float, float, float, float, float] = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    friction: float = field(default=0.7, metadata=check(positive))  # Coulomb coefficient μ, used by friction-cone constraints

    @property
    def key(self) -> tuple[str, str]:
        return (self.robot_surface, self.env_surface)


@dataclass(frozen=True, kw_only=True)
class StateConfig:
    """Keys every state understands."""

    add_contacts: tuple[ContactSpec, ...] = field(default=(), metadata=key("AddContacts"))
    remove_contacts: tuple[ContactSpec, ...] = field(default=(), metadata=key("RemoveContacts"))
    add_contacts_after: tuple[ContactSpec, ...] = field(default=(), metadata=key("AddContactsAfter"))
    remove_contacts_after: tuple[ContactSpec, ...] = field(default=(), metadata=key("RemoveContactsAfter"))


class State:
    """Base class of FSM states. Subclasses set ``Config`` and override the lifecycle hooks."""

    Config: ClassVar[type] = StateConfig
    outputs: ClassVar[tuple[str, ...]] = ("OK",)  # documented outputs, for the panel and docs

    def __init__(self, name: str) -> None:
        self.name = name
        self.config: Any = None
        self._output = ""
        self._owned_tasks: list[Any] = []
        self._owned_contacts: list[ContactSpec] = []
        self.library: StateLibrary | None = None
        self.raw: Any = None  # the merged YAML mapping (with marks) the config was built from

    # -- lifecycle ------------------------------------------------------------------------
    def configure(self, config: Any) -> None:
        """Receive the validated, merged configuration (a frozen dataclass of type Config)."""
        self.config = config

    def start(self, ctl: Ctl) -> None:
        """Called once when the state becomes active."""

    def run(self, ctl: Ctl) -> bool:
        """Called every control tick; return True once the state is complete."""
        self.output("OK")
        return True

    def teardown(self, ctl: Ctl) -> None:
        """Called once when the state is left; undo what start() did."""

    def stop(self, ctl: Ctl) -> None:
        """Called on interruption, before teardown."""

    def output(self, value: str | None = None) -> str:
        """Set (with an argument) or read the state's output."""
        if value is not None:
            self._output = value
        return self._output

    # -- ownership helpers ----------------------------------------------------------------
    def add_task(self, ctl: Ctl, task: Any) -> Any:
        """Add ``task`` to the controller's solver; it is removed when this state ends."""
        ctl.solver.add_task(task)
        self._owned_tasks.append(task)
        return task

    def remove_task(self, ctl: Ctl, task: Any) -> None:
        ctl.solver.remove_task(task)
        if task in self._owned_tasks:
            self._owned_tasks.remove(task)

    def add_contact(self, ctl: Ctl, contact: ContactSpec) -> None:
        ctl.add_contact(contact)

    # -- called by the executor -----------------------------------------------------------
    def _start(self, ctl: Ctl) -> None:
        for c in self.config.remove_contacts:
            ctl.remove_contact(c)
        for c in self.config.add_contacts:
            ctl.add_contact(c)
        self.start(ctl)

    def _teardown(self, ctl: Ctl) -> None:
        self.teardown(ctl)
        for task in list(self._owned_tasks):
            ctl.solver.remove_task(task)
        self._owned_tasks.clear()
        ctl.logger.remove(self)  # the log entries and panel elements it registered (mc_rtc's removeFromLogger/GUI)
        ctl.gui.remove(self)
        for c in self.config.remove_contacts_after:
            ctl.remove_contact(c)
        for c in self.config.add_contacts_after:
            ctl.add_contact(c)
