"""``Excite`` (states/excite.py): the identification sway's target is smooth and exactly
differentiated, and on compliant_standing it makes the followed estimates ready before the
first push, from a belief 0.3x the pads' truth."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fsm_balance.plugins import builtin_folder, import_plugin_file

ROOT = Path(__file__).resolve().parents[2]
excite = import_plugin_file(builtin_folder("states") / "excite.py", "states")

PADS = "{Kfp: 2.0e4, Kfd: 500.0, Ktp: 1500.0, Ktd: 7.0}"  # configs/compliant_standing.yaml's floor
RAMP = 0.4  # [s]


def _fd(f, t: float, h: float = 1e-6) -> np.ndarray:
    return (np.asarray(f(t + h)) - np.asarray(f(t - h))) / (2.0 * h)


@pytest.mark.parametrize("fall", [math.inf, 1.3, RAMP])
def test_sway_velocity_and_acceleration_are_its_derivatives(fall: float) -> None:
    env = excite.Envelope(RAMP, fall=fall)
    amplitude, omega = np.array([0.025, 0.015, 0.0]), 2.0 * math.pi / 0.9

    def offset(t: float) -> np.ndarray:
        return excite.sway(amplitude, omega, env, t)[0]

    def velocity(t: float) -> np.ndarray:
        return excite.sway(amplitude, omega, env, t)[1]

    for t in np.linspace(0.01, 2.2, 37):
        _, v, a = excite.sway(amplitude, omega, env, t)
        np.testing.assert_allclose(v, _fd(offset, t), atol=1e-6)
        np.testing.assert_allclose(a, _fd(velocity, t), atol=1e-5)


def test_the_envelope_starts_and_ends_at_rest() -> None:
    env = excite.Envelope(RAMP, fall=1.0)
    assert env.at(0.0) == (0.0, 0.0, 0.0)  # at rest, no acceleration step
    e, de, _ = env.at(RAMP)
    assert (e, de) == (pytest.approx(1.0), pytest.approx(0.0, abs=1e-12))
    np.testing.assert_allclose(env.at(1.0 + RAMP), 0.0, atol=1e-12)
    assert env.done(1.0 + RAMP) and not env.done(1.0 + 0.9 * RAMP)
    for joint in (RAMP, 1.0, 1.0 + RAMP):  # e, ė and ë continuous at each joint
        np.testing.assert_allclose(env.at(joint - 1e-9), env.at(joint + 1e-9), atol=1e-5)


@pytest.mark.slow
def test_identify_makes_the_followed_estimates_ready_before_the_first_push() -> None:
    from fsm_balance.config.loader import load_scenario
    from fsm_balance.control.controller import Controller
    from fsm_balance.control.loop import Ending, run_controller

    overrides = [f"states.Compliant.model={PADS}", "states.Compliant.model.scale=0.3", "states.Compliant.model.estimate=true",
                 "transitions=[[Stand, OK, Identify, Auto], [Identify, OK, Balance, Auto]]"]
    ctl = Controller(load_scenario(ROOT / "configs/compliant_standing.yaml", overrides))
    visited: list[tuple[float, str]] = []

    def on_tick(c: Controller) -> None:
        if not visited or visited[-1][1] != c.executor.curr_state:
            visited.append((c.time, c.executor.curr_state))

    run_controller(ctl, Ending(2.9), on_tick)  # the first push is at 3 s
    assert not ctl.sim_fell
    states = [s for _t, s in visited]
    assert states[-2:] == ["Identify", "Balance"]
    estimation = ctl.balance.estimation
    assert estimation.ready()
    for surface, contact in estimation.contacts.items():
        e = contact.estimate
        # every followed axis (normal, tilt x, tilt y) moved from the 0.3x belief to within 15 % of the pads
        assert abs(e.Kfp[2] / 2.0e4 - 1.0) < 0.15, surface
        assert abs(e.Ktp[0] / 1500.0 - 1.0) < 0.15 and abs(e.Ktp[1] / 1500.0 - 1.0) < 0.15, surface
        assert ctl.balance.law.stiffness(surface)["Ktp"][0] == pytest.approx(e.Ktp[0], rel=0.1)  # and the belief followed
