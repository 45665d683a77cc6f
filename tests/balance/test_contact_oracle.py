"""benchmarks/contact_oracle.py: the plant's static contact stiffness, the estimator's oracle.

With MuJoCo's stiff default contact the series pad + contact is the pad (within a few per cent);
a softened contact is a spring of its own, and the oracle sees it."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from benchmark_script import load

from fsm_balance.config.loader import load_scenario
from fsm_balance.control.controller import Controller
from fsm_balance.control.loop import Ending, run_controller

CONFIG = Path(__file__).resolve().parents[2] / "configs" / "compliant_standing.yaml"


def _module() -> Any:
    return load("contact_oracle")


def test_the_slope_of_a_known_spring() -> None:
    mod = _module()
    k, c = 1234.0, 7.0
    probes = []
    for x in (-2e-3, -1e-3, 0.0, 1.5e-3):
        deflection = np.zeros(6)
        deflection[3] = x
        wrench = np.zeros(6)
        wrench[3] = -(k * x + c)  # the wrench on the robot: the spring's restoring sign
        probes.append(mod.Probe(0.0, deflection, wrench))
    assert mod.static_stiffness(probes, 3) == pytest.approx(k, rel=1e-12)


def _oracle(overrides: list[str]) -> dict[str, dict[str, dict[str, float]]]:
    ctl = Controller(load_scenario(CONFIG, ["perturbations=[]", *overrides]))
    run_controller(ctl, Ending(0.6))
    return _module().measure(ctl, fraction=0.1, levels=3, hold=1.0, average=0.2)


def test_stiff_contact_is_the_pad_and_a_soft_one_is_a_spring_in_series() -> None:
    stiff = _oracle([])
    assert set(stiff) == {"LeftFoot", "RightFoot"}
    for axes in stiff.values():
        for r in axes.values():
            assert r["oracle"] == pytest.approx(r["pad"], rel=0.2)  # tilt x: ~-14 % (the sole's narrow side)
        assert axes["normal"]["oracle"] == pytest.approx(axes["normal"]["pad"], rel=0.02)
    soft = _oracle(["simulation.contact_timeconst=0.01"])
    for s, axes in soft.items():
        for axis, r in axes.items():
            assert r["oracle"] < stiff[s][axis]["oracle"]  # a softer spring in series: the series is softer
        assert axes["tilt_x"]["oracle"] < 0.7 * stiff[s]["tilt_x"]["oracle"]
