"""CompliantLaw on synthetic observations (no MuJoCo, no pinocchio robot): SPEC §3, eq. 2.26–2.28."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fsm_balance.balance import BalanceObservation, CompliantLaw, CompliantLawConfig, ContactObservation, overlay, smoothstep
from fsm_balance.balance.compliant_config import STIFFNESS_DEFAULTS, ModelConfig, StiffnessConfig, WConfig, WGains
from fsm_balance.compliance import equilibrium_wrenches
from fsm_balance.mechanics import GRAVITY

MASS = 60.0  # [kg]
DT = 0.005  # [s]
FEET = {"LeftFoot": np.array([0.0, 0.1, -0.8]), "RightFoot": np.array([0.0, -0.1, -0.8])}  # [m] CoM -> sole, base axes
HAND = np.array([0.4, -0.3, 0.2])  # [m]


def observe(time: float = 0.0, *, com_offset: np.ndarray | None = None, surfaces: tuple[str, ...] = ("LeftFoot", "RightFoot"),
            force_offset: float = 0.0) -> BalanceObservation:
    """A robot standing level at its reference: the feet carry the weight (equilibrium wrenches);
    ``com_offset`` [m] moves the CoM (the contacts stay where they are in the world)."""
    lever = {**FEET, "RightHand": HAND}
    com = np.array([0.0, 0.0, 0.8]) + (np.zeros(3) if com_offset is None else com_offset)
    arms = np.array([lever[s] for s in surfaces])
    f, t = equilibrium_wrenches(MASS, arms, GRAVITY)
    shift = np.zeros(3) if com_offset is None else com_offset
    contacts = tuple(ContactObservation(s, lever[s] - shift, np.eye(3), np.zeros(3), np.zeros(3), f[i] + [0.0, 0.0, force_offset], t[i])
                     for i, s in enumerate(surfaces))
    return BalanceObservation(time, com, np.zeros(3), np.eye(3), np.zeros(3), MASS, np.diag([8.0, 7.0, 2.0]), contacts,
                              com.copy(), np.eye(3))


def law(**changes: object) -> CompliantLaw:
    return CompliantLaw(dataclasses.replace(CompliantLawConfig(), **changes), dt=DT)


def captured(obs: BalanceObservation | None = None, **changes: object) -> CompliantLaw:
    lw = law(**changes)
    obs = obs or observe()
    lw.capture(obs, obs.surfaces)
    return lw


def test_at_its_reference_the_law_commands_nothing() -> None:
    lw = captured(W=WConfig(force=0.5, moment=0.5))
    cmd = lw.command(observe(0.1))
    np.testing.assert_allclose(cmd.output.x, 0.0, atol=1e-12)
    np.testing.assert_allclose(cmd.output.z, 0.0, atol=1e-12)
    np.testing.assert_allclose(cmd.output.u, 0.0, atol=1e-9)
    assert cmd.blend is None and set(cmd.accelerations) == {"LeftFoot", "RightFoot"}


def test_u_is_minus_K_y_and_linear_in_x() -> None:
    lw = captured()
    small, twice = (lw.command(observe(com_offset=np.array([k * 0.004, -k * 0.002, 0.0]))) for k in (1.0, 2.0))
    assert np.linalg.norm(small.output.u) > 1e-3  # a CoM error is acted on
    np.testing.assert_allclose(small.output.u, -lw.feedback.K @ small.output.y, atol=1e-12)
    np.testing.assert_allclose(twice.output.u, 2.0 * small.output.u, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(small.output.x[:3], [0.004, -0.002, 0.0], atol=1e-15)


def test_without_trade_off_y_is_x() -> None:
    lw = captured()  # W defaults to 0
    cmd = lw.command(observe(com_offset=np.array([0.01, 0.0, -0.003]), force_offset=25.0))
    assert np.linalg.norm(cmd.output.z) > 0.0  # the forces moved, yet y ignores them
    np.testing.assert_array_equal(cmd.output.y, cmd.output.x)


def test_with_trade_off_the_forces_enter_y() -> None:
    lw = captured(W=WConfig(force=0.5, moment=0.0))
    cmd = lw.command(observe(force_offset=25.0))
    np.testing.assert_allclose(cmd.output.x, 0.0, atol=1e-12)
    np.testing.assert_allclose(cmd.output.y[12:15], 0.5 * cmd.output.z[12:15])
    assert cmd.output.z[14] < 0.0  # more push on the robot than the reference: z = Rᵀ K⁻¹ (f* − f) < 0


def test_max_acceleration_clamps_u() -> None:
    lw = captured(max_acceleration=0.01)
    u = lw.command(observe(com_offset=np.array([0.05, 0.0, 0.0]))).output.u
    assert np.max(np.abs(u)) == pytest.approx(0.01)


def test_smoothstep_is_continuous_with_zero_rate_at_both_ends() -> None:
    h = 1e-6
    assert smoothstep(0.0) == 0.0 and smoothstep(1.0) == 1.0
    assert smoothstep(-1.0) == 0.0 and smoothstep(2.0) == 1.0
    assert smoothstep(h) / h < 1e-5 and (1.0 - smoothstep(1.0 - h)) / h < 1e-5


def test_the_switch_blend_starts_at_the_previous_commands_and_ends_at_the_new_ones() -> None:
    blend_time = 0.3  # [s]
    lw = captured(switch_blend=blend_time)
    offset = np.array([0.01, 0.005, 0.0])
    before = lw.command(observe(1.0, com_offset=offset))
    targets_before = lw.targets
    three = ("LeftFoot", "RightFoot", "RightHand")
    lw.capture(observe(1.0, com_offset=offset, surfaces=three), three)  # the hand joins: new reference, new gain
    assert lw.targets == targets_before  # the PD targets hold at the switch tick
    at_switch = lw.command(observe(1.0, com_offset=offset, surfaces=three))
    a = at_switch.blend
    assert a == pytest.approx(smoothstep(DT / blend_time))
    for s in ("LeftFoot", "RightFoot"):  # the old law's command, up to the first blend step
        new = at_switch.output.per_contact(three)[s]
        np.testing.assert_allclose(at_switch.accelerations[s], (1.0 - a) * before.accelerations[s] + a * new, atol=1e-12)
    assert at_switch.scale == {"LeftFoot": 1.0, "RightFoot": 1.0, "RightHand": a}  # a new contact starts from zero
    t = 1.0
    while lw.blend is not None:
        t += DT
        last = lw.command(observe(t, com_offset=offset, surfaces=three))
    assert 1.0 + blend_time - DT - 1e-9 <= t <= 1.0 + blend_time + 1e-9  # the last blend tick (time is summed: ± one tick)
    assert last.blend == 1.0 and last.scale["RightHand"] == 1.0
    after = lw.command(observe(t + DT, com_offset=offset, surfaces=three))
    assert after.blend is None
    for s in three:
        np.testing.assert_allclose(after.accelerations[s], after.output.per_contact(three)[s])
    np.testing.assert_allclose(lw.targets.com, observe().plan_com + offset)


def test_a_contact_leaving_is_observed_until_the_blend_ends() -> None:
    three, two = ("LeftFoot", "RightFoot", "RightHand"), ("LeftFoot", "RightFoot")
    lw = captured(observe(surfaces=three))
    assert lw.observed_surfaces(two) == three  # the current law still needs the hand at the re-capture
    lw.capture(observe(0.5, surfaces=lw.observed_surfaces(two)), two)
    t = 0.5
    while lw.blend is not None:
        assert lw.observed_surfaces(two) == three
        cmd = lw.command(observe(t, surfaces=lw.observed_surfaces(two)))
        assert set(cmd.accelerations) == set(two)
        t += DT
    assert lw.observed_surfaces(two) == two


def test_overlay_lays_per_contact_fields_over_the_defaults() -> None:
    model = ModelConfig(Kfd=200.0, per_contact={"RightHand": StiffnessConfig(Kfp=1.0e4)})
    hand = overlay(STIFFNESS_DEFAULTS, model, model.per_contact.get("RightHand"))
    foot = overlay(STIFFNESS_DEFAULTS, model, model.per_contact.get("LeftFoot"))
    assert (hand.Kfp, hand.Kfd, hand.Ktp) == (1.0e4, 200.0, STIFFNESS_DEFAULTS.Ktp)
    assert (foot.Kfp, foot.Kfd) == (STIFFNESS_DEFAULTS.Kfp, 200.0)
    lw = law(W=WConfig(force=0.3, per_contact={"RightHand": WGains(moment=0.6)}))
    f, m = lw.effective_w("RightHand")
    np.testing.assert_array_equal(f, [0.3] * 3)
    np.testing.assert_array_equal(m, [0.6] * 3)


def test_the_reference_waits_for_rest_then_times_out() -> None:
    lw = law()
    still = observe()
    moving = dataclasses.replace(still, com_velocity=np.array([0.05, 0.0, 0.0]))
    settle = lw.config.reference.settle_time
    assert not any(lw.waiting(moving) for _ in range(10))
    ticks = [lw.waiting(still) for _ in range(int(round(settle / DT)) + 1)]
    assert not ticks[0] and ticks[-1]
    unloaded = dataclasses.replace(still, contacts=tuple(dataclasses.replace(c, force=0.5 * c.force) for c in still.contacts))
    slow = law()
    due = [slow.waiting(unloaded) for _ in range(int(round(slow.config.reference.timeout / DT)) + 1)]
    assert not any(due[:-2]) and due[-1]  # half the weight is not "at rest": only the timeout captures
