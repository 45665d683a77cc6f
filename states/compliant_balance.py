"""``CompliantBalance``: the thesis' balance–force controller on a whole-body QP (thesis fig. 3.7 / 5.2).

A thin state over :class:`fsm_balance.balance.component.BalanceComponent` (mc_rtc's
``StabilizerStandingState`` over its ``StabilizerTask``):

- with the scenario's persistent balance running (``balance: {state: <a CompliantBalance
  definition>}``), the state hands its config to it (a re-capture when it differs) and only counts
  its ``duration``;
- otherwise it owns a component for as long as it runs: the component follows the controller's
  contact set (one ``contact_acceleration`` task per balanced contact, highest weight; their
  kinematic contact rows released), builds the law's observation (CoM, base and rates observed,
  each contact's CoM-frame kinematics, eq. 5.1–5.4, from the QP's robot with ``contact_feedback:
  control`` or the observed one, the F/T wrenches in world axes) and applies the law's commands
  (eq. 5.5–5.8). The reference is captured once the robot has settled, and again whenever the
  balanced contact set changes. Telemetry: category "Compliant balance", removed at teardown.

Keys: the law's (:class:`~fsm_balance.balance.CompliantLawConfig`) and the driver's
(:class:`~fsm_balance.balance.component_config.CompliantBalanceConfig`).
"""

from __future__ import annotations

from typing import Any, ClassVar

from fsm_balance.balance.component import BalanceComponent
from fsm_balance.balance.component_config import CompliantBalanceConfig, PDTaskConfig
from fsm_balance.balance.driving import check_force_sensors
from fsm_balance.errors import ConfigError
from fsm_balance.fsm.state import State
from fsm_balance.fsm.api import Ctl, running_balance

__all__ = ["CompliantBalance", "CompliantBalanceConfig", "PDTaskConfig"]


class CompliantBalance(State):
    """The compliant balance controller (thesis ch. 2, 3 and 5)."""

    Config = CompliantBalanceConfig
    balance_component: ClassVar[bool] = True  # its definitions may configure ``balance:``

    @classmethod
    def validate_definition(cls, definition: Any, library: Any) -> None:
        c = definition.config.constraints
        backend = library.ctx.services.get("solver_backend")
        if c.any and backend not in (None, "native"):
            raw = definition.raw.get("constraints")
            raise ConfigError("constraints (friction/cop) need solver.backend: native (PlaCo takes no extra rows)",
                              mark=getattr(raw, "mark", definition.mark), path=f"states.{definition.name}.constraints")
        check_force_sensors(definition, library, definition.config.contacts, "the balance needs one per contact")

    def start(self, ctl: Ctl) -> None:
        self.elapsed = 0.0  # [s]
        persistent = running_balance(ctl)
        self.owns = persistent is None
        if self.owns:
            self.component = BalanceComponent(self.name, self.config, ctl)
            self.component.start(ctl)
        else:
            self.component = persistent
            persistent.configure(ctl, self.config)

    def run(self, ctl: Ctl) -> bool:
        self.elapsed += ctl.dt
        if self.owns:
            self.component.run(ctl)
        if self.config.duration is not None and self.elapsed >= self.config.duration:
            self.output("OK")
            return True
        return False

    def teardown(self, ctl: Ctl) -> None:
        if self.owns:
            self.component.stop(ctl)

    # the component's state, for the panel and the tests
    @property
    def law(self) -> Any:
        return self.component.law

    def recompute(self, ctl: Ctl) -> float:
        return self.component.recompute(ctl)


STATES = {"CompliantBalance": CompliantBalance}
