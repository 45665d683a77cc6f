"""The framework's own log entries are registered by their owners and go with them."""

from __future__ import annotations

from loghelpers import ROOT

from fsm_balance.config.loader import load_scenario
from fsm_balance.control.controller import Controller
from fsm_balance.solver.task import TASK_LABELS


def test_tasks_and_contacts_own_their_entries() -> None:
    ctl = Controller(load_scenario(ROOT / "configs/half_sitting.yaml", []))
    names = {e.name for e in ctl.logger.entries()}
    assert {"joints/q", "base/measured", "com/error/norm_xy", "qp/failures", "perf/qp_ms", "pushes/force"} <= names
    assert "tasks/FSM_posture" in names and ctl.logger.get("tasks/FSM_posture").labels == TASK_LABELS
    for foot in ("LeftFoot", "RightFoot"):
        assert {f"contacts/{foot}/{leaf}" for leaf in ("force", "moment", "cop", "cop_margin", "friction_ratio", "qp/force")} <= names
    assert ctl.logger.get("base/measured").labels == ("x", "y", "z", "roll", "pitch", "yaw")

    ctl.solver.remove_task(ctl.posture_task)  # a task's entries go when it leaves the solver
    assert not ctl.logger.has("tasks/FSM_posture")
    ctl.solver.add_task(ctl.posture_task)
    assert ctl.logger.has("tasks/FSM_posture")
    assert ctl.logger.get("tasks/FSM_posture").getter()[TASK_LABELS.index("weight")] == ctl.posture_task.weight

    left = next(c for c in ctl.contacts.values() if c.robot_surface == "LeftFoot")
    ctl.remove_contact(left)  # a contact's metrics go with it; the sensor's wrench stays
    assert not ctl.logger.has("contacts/LeftFoot/cop") and not ctl.logger.has("contacts/LeftFoot/qp/force")
    assert ctl.logger.has("contacts/LeftFoot/force") and ctl.logger.has("contacts/RightFoot/cop")
    ctl.add_contact(left)
    assert ctl.logger.has("contacts/LeftFoot/cop_margin")
