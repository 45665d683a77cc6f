"""configs/hand_on_table.yaml with the persistent balance (``--set balance.state=Compliant``): it
runs under Stand and Shift (one component, one reference capture, then only re-linearisations),
the Shift's com task moves its reference instead of joining the QP, and the robot stands."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from fsm_balance.config.loader import load_scenario

ROOT = Path(__file__).resolve().parents[2]
DURATION = 3.0  # [s] Stand (1 s), then most of Shift (it completes at 3.7 s)

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def shifted() -> dict[str, Any]:
    from fsm_balance.control.controller import Controller
    from fsm_balance.control.loop import Ending, run_controller

    ctl = Controller(load_scenario(ROOT / "configs/hand_on_table.yaml", ["balance.state=Compliant"]))
    first = ctl.balance
    seen: dict[str, Any] = {"same": True, "states": set(), "in_qp": False}

    def sample(c: Controller) -> None:
        seen["same"] = seen["same"] and c.balance is first
        seen["states"].add(c.executor.curr_state)
        seen["in_qp"] = seen["in_qp"] or any(t.name == "com" for t in c.solver.tasks)

    summary = run_controller(ctl, Ending(DURATION), sample)
    return {"ctl": ctl, "first": first, "summary": summary, **seen}


def test_one_component_runs_under_every_state(shifted: dict[str, Any]) -> None:
    ctl = shifted["ctl"]
    assert shifted["first"] is not None and shifted["same"]
    assert {"Stand", "Shift"} <= shifted["states"]
    assert not ctl.sim_fell, ctl.sim_status


def test_one_capture_then_only_relinearisations(shifted: dict[str, Any]) -> None:
    bal = shifted["first"]
    captures = [e for e in shifted["ctl"].events if e["kind"] == "balance_reference"]
    assert captures and all(e["contacts"] == ["LeftFoot", "RightFoot"] for e in captures)
    assert bal.law.gain.count == len(captures) == 1 + bal.relinearizations
    assert bal.relinearizations >= 1  # the Shift moves the reference


def test_the_shift_com_task_moves_the_balance_reference(shifted: dict[str, Any]) -> None:
    ctl, bal = shifted["ctl"], shifted["first"]
    assert not shifted["in_qp"]  # handed to the balance, not a QP task
    assert ctl.executor.curr_state == "Shift" and len(bal.reference.sources) == 1
    wanted = bal.reference.sources[0].target - bal.reference.origin  # [m] the task's target from where the balance started
    assert wanted[0] > 0.04  # the Shift's 5 cm forward (move_com)
    offset = bal.reference.offset
    assert 0.5 * wanted[0] < offset[0] <= 1.05 * wanted[0]  # most of the way, not past it
    assert abs(offset[1] - wanted[1]) < 0.5 * abs(wanted[1]) + 1e-3
    np.testing.assert_allclose(bal.com_task.target, bal.law.targets.com + offset)
