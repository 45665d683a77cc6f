"""CompliantBalance follows a contact-set change without a jump in its commands.

tests/scenarios/hand_switch.yaml: the balance runs on the feet, AddContact puts the right hand on
a padded block, the balance re-captures on three contacts. Per tick we record the QP's joint
accelerations and the feet's contact-task targets (world accelerations, eq. 5.5–5.6); their change
at the switch tick is compared with their typical tick-to-tick change before it (95th percentile
over 0.5 s). With the old/new command blend (``switch_blend``, default 0.3 s) the switch is within
3x that; with ``switch_blend: 0`` (a plain re-capture) the same switch jumps by > 20x.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from scenario_run import ROOT, running_state

from fsm_balance.config.loader import load_scenario

CONFIG = ROOT / "tests/scenarios/hand_switch.yaml"
DURATION = 5.5  # [s] the hand contact is added at ~4.6 s
SIGNALS = ("qdd", "LeftFoot", "RightFoot")


def _record(overrides: list[str]) -> dict[str, Any]:
    from fsm_balance.control.controller import Controller
    from fsm_balance.control.loop import Ending, run_controller

    ctl = Controller(load_scenario(CONFIG, overrides))
    rows: list[dict[str, np.ndarray]] = []

    def sample(ctl: Controller) -> None:
        tasks = {t.name: t for t in ctl.solver.tasks}
        row = {"qdd": ctl.qdd[6:].copy()}
        for s in ("LeftFoot", "RightFoot"):
            row[s] = tasks[f"Balance_{s}"].target_acceleration.copy() if f"Balance_{s}" in tasks else np.zeros(6)
        rows.append(row)

    run_controller(ctl, Ending(DURATION), sample)
    assert not ctl.sim_fell
    switch = [e for e in ctl.events if e["kind"] == "balance_reference" and "RightHand" in e["contacts"]]
    assert len(switch) == 1
    k = int(round(switch[0]["time"] / ctl.dt))  # rows[k] is the tick that re-captured
    out: dict[str, Any] = {"ctl": ctl, "k": k}
    for name in SIGNALS:
        x = np.array([r[name] for r in rows])
        d = np.linalg.norm(np.diff(x, axis=0), axis=1)  # d[i]: change from tick i to i + 1
        typical = float(np.percentile(d[k - 101:k - 1], 95))
        out[name] = {"jump": float(d[k - 1]), "typical": typical, "ramp": float(d[k:k + 60].max())}
    return out


@pytest.fixture(scope="module")
def blended() -> dict[str, Any]:
    return _record([])


def test_commands_are_continuous_across_the_switch(blended: dict[str, Any]) -> None:
    for name in SIGNALS:
        m = blended[name]
        print(f"{name}: switch {m['jump']:.4f}, typical tick change {m['typical']:.4f}, max over the blend {m['ramp']:.4f}")
        assert m["jump"] <= 3.0 * m["typical"]
        assert m["ramp"] <= 10.0 * m["typical"]  # the blend itself is a ramp, not a hidden step


def test_switch_captures_the_hand_with_its_sensor_and_releases_it(blended: dict[str, Any]) -> None:
    ctl = blended["ctl"]
    bal = running_state(ctl, "BalanceComponent")
    assert bal.law.reference.surfaces == ("LeftFoot", "RightFoot", "RightHand")
    assert ctl.solver.contact("RightHand").n_constrained == 0
    assert bal.law.gain.count == 2  # feet, then feet + hand: recomputed without a restart
    fz = float(ctl.measured_wrench("RightHand")[0][2])
    assert fz > 10.0  # RightHandForceSensor sees the block


@pytest.mark.slow
def test_a_plain_recapture_jumps() -> None:
    """The same switch without the blend: the test above would catch it."""
    plain = _record(["states.Balance.switch_blend=0.0"])
    for name in SIGNALS:
        m = plain[name]
        print(f"no blend, {name}: switch {m['jump']:.4f} = {m['jump'] / m['typical']:.0f}x the typical tick change")
        assert m["jump"] >= 20.0 * m["typical"]
