"""configs/hand_on_table.yaml (thesis §5.4.1 scenario 3): reach, AddContact, 3-contact balance, push."""

from __future__ import annotations

import numpy as np
import pytest
from scenario_run import ROOT, Run, run, running_state

CONFIG = ROOT / "configs/hand_on_table.yaml"
DURATION = 21.0  # [s] push at 17 s, 4 s of recovery
ORDER = ["Stand", "Shift", "Lift", "Reach", "Touch", "Hold", "Approach", "Balance"]

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def hot() -> Run:
    result = run(CONFIG, DURATION)
    s = result.summary
    print("\nhand_on_table summary:", {k: s[k] for k in ("fell", "com_error_max", "contacts", "push_recovery")})
    return result


def _push(r: Run) -> float:
    pushes = r.ctl.pushes
    assert len(pushes) == 1
    return float(pushes[0].time)


def test_fsm_visits_every_state_in_order(hot: Run) -> None:
    assert hot.ctl.states_visited() == ORDER
    done = hot.events("add_contact_done")
    assert len(done) == 1 and done[0]["surface"] == "RightHand" and done[0]["reason"] == "force"
    captures = hot.events("balance_reference")
    assert captures[-1]["contacts"] == ["LeftFoot", "RightFoot", "RightHand"]
    assert captures[-1]["time"] < _push(hot) - 0.5  # the push comes after the contact and the capture


def test_hand_contact_is_balanced_and_released(hot: Run) -> None:
    bal = running_state(hot.ctl, "BalanceComponent")
    assert bal is not None and "RightHand" in bal.law.reference.surfaces
    assert hot.ctl.solver.contact("RightHand").n_constrained == 0  # kinematic rows released like the feet
    assert hot.ctl.measured_wrench("RightHand") is not None  # RightHandForceSensor


def test_hand_force_within_20_percent_of_reference(hot: Run) -> None:
    t_push = _push(hot)
    t_cap = hot.events("balance_reference")[-1]["time"]
    f, ref = hot.contacts["RightHand"]["normal_force"], hot.force_ref["RightHand"]
    for w in (hot.window(t_cap + 0.2, t_push), hot.window(t_push + 1.5)):  # settled: before the push, and after it
        err = np.abs(f[w] - ref[w]) / ref[w]
        print(f"hand force {f[w].min():.1f}..{f[w].max():.1f} N, reference {ref[w].mean():.1f} N, max error {err.max() * 100:.1f} %")
        assert err.max() <= 0.20
    during = hot.window(t_push, t_push + 1.5)
    print(f"during the push: min {f[during].min():.1f} N ({(f[during].min() / ref[during].mean() - 1) * 100:.0f} % of the reference)")


def test_push_recovery(hot: Run) -> None:
    assert hot.summary["fell"] is False
    after = hot.window(_push(hot))
    com_max = float(np.nanmax(hot.com_error[after]))
    print(f"CoM error after the push: max {com_max * 1e3:.1f} mm; push_recovery {hot.summary['push_recovery']}")
    assert com_max <= 0.02
    for s in ("LeftFoot", "RightFoot", "RightHand"):
        fz = hot.contacts[s]["normal_force"][after]
        assert np.all(fz >= hot.ctl.metrics.min_normal_force), f"{s} lifted after the push (min {fz.min():.1f} N)"
    for s in ("LeftFoot", "RightFoot"):
        margin = hot.contacts[s]["cop_margin"][after]
        print(f"{s} CoP margin after the push: min {margin.min() * 1e3:.2f} mm")
        assert margin.min() > 0.0


@pytest.mark.xfail(strict=True, reason="the palm is dragged back by the torso during the push and tips onto its edge "
                                      "(CoP margin ~ -0.1 mm, friction ratio ~0.84): a known miss, see the report")
def test_hand_cop_stays_inside_after_push(hot: Run) -> None:
    margin = hot.contacts["RightHand"]["cop_margin"][hot.window(_push(hot))]
    print(f"RightHand CoP margin after the push: min {margin.min() * 1e3:.2f} mm")
    assert margin.min() > 0.0


def _talos_available() -> bool:
    from fsm_balance.errors import RobotModuleError
    from fsm_balance.robot.module import load_robot_module

    try:
        load_robot_module("talos")
    except RobotModuleError:
        return False
    return True


def test_push_while_the_com_is_shifted_forward() -> None:
    """The panel's default push (+x 100 N, 0.1 s) near the end of Shift, the CoM 4 cm forward: before
    the com task read the observed feet, Lift's target inherited the control feet's deflection after
    the push (37 mm further forward) and the robot fell at 6.3 s."""
    r = run(CONFIG, 7.0, ("perturbations=[{at: 3.5, body: WAIST_R_S, force: [100.0, 0.0, 0.0], duration: 0.1}]",))
    assert not r.summary["fell"], r.summary["status"]
    assert r.ctl.states_visited()[:4] == ["Stand", "Shift", "Lift", "Reach"]


@pytest.mark.skipif(not _talos_available(), reason="example-robot-data (Talos) is not installed")
def test_talos_runs_the_same_scenario() -> None:
    """--set robot=talos: the robots.talos section supplies the body names, reach and push."""
    r = run(CONFIG, 23.0, ("robot=talos",))
    s = r.summary
    print("\ntalos hand_on_table:", {k: s[k] for k in ("fell", "com_error_max", "contacts", "push_recovery")})
    assert s["robot"] == "talos" and s["fell"] is False
    assert r.ctl.states_visited() == ORDER
    assert [e["reason"] for e in r.events("add_contact_done")] == ["force"]
    t_push = _push(r)
    assert r.ctl.pushes[0].body == "torso_2_link"
    after = r.window(t_push)
    assert float(np.nanmax(r.com_error[after])) <= 0.02
    for surface in ("LeftFoot", "RightFoot", "RightHand"):
        assert np.all(r.contacts[surface]["normal_force"][after] >= r.ctl.metrics.min_normal_force), surface


def test_the_identification_sways_bring_the_belief_to_the_plant_before_the_push() -> None:
    """Issue 13 on three contacts: from a belief 3x the pads (a run that falls in Shift without the
    estimator), Identify (the soles) and IdentifyPalm (the palm) make the belief follow the plant
    before the -90 N push at 17 s: the soles' their pads, the palm's tilts the soft palm-table contact
    in series with its pad, measured statically on MuJoCo's truth (benchmarks/contact_oracle.py)."""
    from benchmark_script import load

    pads = "{Kfp: 2.0e4, Kfd: 500.0, Ktp: 1500.0, Ktd: 7.0}"
    transitions = ("[[Stand, OK, Identify, Auto], [Identify, OK, Shift, Auto], [Shift, OK, Lift], [Lift, OK, Reach], "
                   "[Reach, OK, Touch], [Touch, OK, IdentifyPalm, Auto], [IdentifyPalm, OK, Balance, Auto]]")
    r = run(CONFIG, 16.9, (f"states.Compliant.model={pads}", "states.Compliant.model.scale=3.0",
                           "states.Compliant.model.estimate=true", f"transitions={transitions}"))
    assert r.summary["fell"] is False
    assert r.ctl.states_visited()[-2:] == ["IdentifyPalm", "Balance"]
    law = r.ctl.balance.law
    for sole in ("LeftFoot", "RightFoot"):
        belief = law.stiffness(sole)
        assert belief["Kfp"][2] == pytest.approx(2.0e4, rel=0.05), sole
        assert belief["Ktp"][0] == pytest.approx(1500.0, rel=0.1) and belief["Ktp"][1] == pytest.approx(1500.0, rel=0.05), sole
    plant = load("contact_oracle").measure(r.ctl, fraction=0.1, levels=3, hold=1.0, average=0.2, surfaces=("RightHand",))
    palm = law.stiffness("RightHand")
    for axis, k in (("normal", palm["Kfp"][2]), ("tilt_x", palm["Ktp"][0]), ("tilt_y", palm["Ktp"][1])):
        oracle = plant["RightHand"][axis]["oracle"]
        print(f"palm {axis}: belief {k:.0f}, plant {oracle:.0f}, pad {plant['RightHand'][axis]['pad']:.0f}")
        assert k == pytest.approx(oracle, rel=0.1), axis  # issue 13: within 10 % of the truth (the plant's)
    assert palm["Ktp"][0] < 0.2 * 1500.0  # the plant, not the pad: the belief left 4500 for the soft contact
