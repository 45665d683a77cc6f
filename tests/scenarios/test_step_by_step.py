"""StepByStep: the FSM waits at each StepByStep transition until ``ctl.next_state()`` (the panel's
"Next state", posted like the panel does through ``ctl.post``); AddContact/RemoveContact hold
their surface meanwhile."""

from __future__ import annotations

from typing import Any

import pytest
from scenario_run import ROOT

from fsm_balance.config.loader import load_scenario

STEP = ROOT / "tests/scenarios/step_contacts.yaml"


def _tick_until(ctl: Any, done: Any, limit: float) -> None:
    end = ctl.time + limit
    while not done() and ctl.time < end:
        ctl.tick()
    assert done(), f"not reached within {limit} s (state {ctl.current_state()})"


def _waits(ctl: Any, ticks: int = 60) -> str:
    """The FSM stays in its state (completed, waiting) for ``ticks``; its name."""
    state = ctl.current_state()
    for _ in range(ticks):
        ctl.tick()
        assert ctl.current_state() == state and ctl.executor.waiting
    return state


def _next(ctl: Any) -> None:
    ctl.post("next", lambda c: c.next_state())  # applied at the start of the next tick
    ctl.tick()


def test_add_and_remove_contact_step_by_step() -> None:
    from fsm_balance.control.controller import Controller

    ctl = Controller(load_scenario(STEP))
    key = ("RightHand", "BlockTop")
    _tick_until(ctl, lambda: ctl.executor.waiting, 2.0)
    assert _waits(ctl) == "Stand"
    _next(ctl)
    assert ctl.current_state() == "Touch"
    _tick_until(ctl, lambda: ctl.executor.waiting, 5.0)
    assert key in ctl.contacts and ctl.solver.has_contact("RightHand")
    assert ctl.measured_wrench("RightHand")[0][2] > 10.0
    assert _waits(ctl) == "Touch"  # the registered contact holds the palm on the block meanwhile
    assert ctl.measured_wrench("RightHand")[0][2] > 10.0
    _next(ctl)
    assert ctl.current_state() == "Leave"
    _tick_until(ctl, lambda: ctl.executor.complete, 5.0)
    assert key not in ctl.contacts and not ctl.solver.has_contact("RightHand")
    assert abs(ctl.measured_wrench("RightHand")[0][2]) < 1.0
    assert [e["state"] for e in ctl.events if e["kind"] == "start"] == ["Stand", "Touch", "Keep", "Approach", "Leave", "Keep", "Retreat"]
    assert not ctl.sim_fell


@pytest.mark.parametrize("name", ["hand_on_table", "two_hands_table", "contact_sequence"])
def test_scenarios_have_step_by_step_transitions(name: str) -> None:
    """With --set StepByStep=true every transition of these scenarios waits (none is Auto)."""
    scenario = load_scenario(ROOT / f"configs/{name}.yaml", ["StepByStep=true"])
    assert scenario.config.step_by_step
    assert scenario.transitions and all(t.type == "StepByStep" for t in scenario.transitions)


@pytest.mark.slow
def test_hand_on_table_waits_for_next_state() -> None:
    from fsm_balance.control.controller import Controller

    ctl = Controller(load_scenario(ROOT / "configs/hand_on_table.yaml", ["StepByStep=true"]))
    _tick_until(ctl, lambda: ctl.executor.waiting, 2.0)
    assert _waits(ctl, 100) == "Stand"
    _next(ctl)
    assert ctl.current_state() == "Shift"
    _tick_until(ctl, lambda: ctl.executor.waiting, 6.0)
    assert _waits(ctl, 100) == "Shift"  # the CoM shift holds while waiting
    _next(ctl)
    assert ctl.current_state() == "Lift"
