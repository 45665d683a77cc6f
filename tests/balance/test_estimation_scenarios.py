"""``model: {estimate: true}`` end to end (real MuJoCo): compliant_standing and AddContact's first estimate."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from fsm_balance.balance.estimation import approach_key
from fsm_balance.config.loader import load_scenario
from fsm_balance.control.runner import RunOptions, run_scenario

ROOT = Path(__file__).resolve().parents[2]
GAINS = ("Kfp", "Kfd", "Ktp", "Ktd")


def balance_config_confidence() -> float:
    from fsm_balance.balance.estimation_config import EstimationConfig

    return EstimationConfig().confidence


@pytest.mark.slow
def test_compliant_standing_with_the_estimator_stands_and_reports_estimates(tmp_path: Path) -> None:
    summary = tmp_path / "summary.json"
    rc = run_scenario(RunOptions(config=ROOT / "configs/compliant_standing.yaml", overrides=["states.Compliant.model.estimate=true"],
                                 headless=True, duration=4.0, summary=summary, write_log=False))
    s = json.loads(summary.read_text())
    assert rc == 0 and s["fell"] is False and s["pushes"] == 1
    estimates = s["extra"]["balance"]["estimates"]
    assert set(estimates) == {"LeftFoot", "RightFoot"}
    for e in estimates.values():
        assert set(e) == set(GAINS)
        assert all(len(e[k]) == 3 and all(isinstance(v, float) and math.isfinite(v) and v >= 0.0 for v in e[k]) for k in GAINS)


@pytest.mark.slow
def test_the_approach_estimate_reaches_the_balance() -> None:
    """tests/scenarios/hand_switch.yaml: AddContact puts the hand on a padded block at ~4.6 s; the
    balance takes the hand's normal stiffness from the approach."""
    from fsm_balance.control.controller import Controller
    from fsm_balance.control.loop import Ending, run_controller

    ctl = Controller(load_scenario(ROOT / "tests/scenarios/hand_switch.yaml", ["states.Balance.model.estimate=true"]))
    run_controller(ctl, Ending(5.0), lambda ctl: None)
    assert not ctl.sim_fell
    first = ctl.datastore[approach_key("RightHand")]
    done = [e for e in ctl.events if e["kind"] == "add_contact_done"]
    assert len(done) == 1 and done[0]["normal_stiffness"] == first.value
    assert 0.0 < first.std < balance_config_confidence() * first.value  # confident: the balance takes it as its belief
    balance = next(p.source for p in ctl.gui.elements() if type(p.source).__name__ == "BalanceComponent")
    assert balance.estimation.contacts["RightHand"].approach is first
    hand = balance.law.feedback.model.contacts[balance.law.reference.surfaces.index("RightHand")]
    assert balance.law.stiffness("RightHand")["Kfp"][2] == first.value
    assert np.isclose(np.linalg.eigvalsh(hand.Kfp), first.value).any()  # the captured model's normal stiffness (world 3x3)
