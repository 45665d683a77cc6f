"""The balance's online estimation on synthetic observations (no MuJoCo): two feet on known spring-dampers."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fsm_balance.balance import BalanceObservation, CompliantLaw, CompliantLawConfig, ContactObservation
from fsm_balance.balance.compliant_config import ModelConfig
from fsm_balance.balance.estimation import BalanceEstimation, SurfaceSample, held_reference
from fsm_balance.balance.estimation_config import EstimationConfig
from fsm_balance.compliance import equilibrium_wrenches
from fsm_balance.compliance.estimator_axis import ParameterEstimate
from fsm_balance.compliance.so3 import exp_so3
from fsm_balance.mechanics import GRAVITY

MASS = 60.0  # [kg]
DT = 0.005  # [s]
FEET = {"LeftFoot": np.array([0.0, 0.1, -0.8]), "RightFoot": np.array([0.0, -0.1, -0.8])}  # [m] CoM -> sole, base axes
HALF = (0.1, 0.06)  # [m] sole half extents
TRUE_K = np.array([2.0e4, 2.0e4, 2.0e4, 1500.0, 1500.0, 1500.0])  # [N/m x3, N.m/rad x3] SPEC §2, per axis
TRUE_D = np.array([500.0, 500.0, 500.0, 7.0, 7.0, 7.0])  # [N.s/m x3, N.m.s/rad x3]
AMPLITUDE = np.array([1e-3, 1e-3, 1e-3, 6e-3, 6e-3, 6e-3])  # [m, rad] deflection sine amplitude per axis
FREQUENCY = np.array([0.7, 1.1, 1.9, 1.3, 2.3, 0.9])  # [Hz] one per axis
TRUTH = {"Kfp": TRUE_K[:3], "Kfd": TRUE_D[:3], "Ktp": TRUE_K[3:], "Ktd": TRUE_D[3:]}


def observe(time: float) -> BalanceObservation:
    """Standing level at the reference: the feet carry the weight."""
    arms = np.array(list(FEET.values()))
    f, t = equilibrium_wrenches(MASS, arms, GRAVITY)
    contacts = tuple(ContactObservation(s, FEET[s].copy(), np.eye(3), np.zeros(3), np.zeros(3), f[i], t[i]) for i, s in enumerate(FEET))
    com = np.array([0.0, 0.0, 0.8])
    return BalanceObservation(time, com, np.zeros(3), np.eye(3), np.zeros(3), MASS, np.diag([8.0, 7.0, 2.0]), contacts, com.copy(), np.eye(3))


def sample(time: float, preload: float = 0.5 * MASS * 9.81, moment: np.ndarray | None = None) -> SurfaceSample:
    """A sole on the true spring-damper, deflected by one sine per axis (at rest at t = 0)."""
    w = 2.0 * np.pi * FREQUENCY
    x, xd = AMPLITUDE * np.sin(w * time), AMPLITUDE * w * np.cos(w * time)
    spring = -(TRUE_K * x + TRUE_D * xd)
    force = spring[:3] + [0.0, 0.0, preload]
    return SurfaceSample(exp_so3(x[3:]), np.array([0.0, 0.0, 0.0]) + x[:3], xd[:3], xd[3:], force,
                         spring[3:] if moment is None else moment, HALF)


def law(scale: float) -> CompliantLaw:
    """A law whose belief is ``scale`` times the truth's stiffness, captured at the reference."""
    model = ModelConfig(Kfp=tuple(TRUE_K[:3]), Kfd=tuple(TRUE_D[:3]), Ktp=tuple(TRUE_K[3:]), Ktd=tuple(TRUE_D[3:]), scale=scale)
    lw = CompliantLaw(dataclasses.replace(CompliantLawConfig(), model=model), dt=DT)
    obs = observe(0.0)
    lw.capture(obs, obs.surfaces)
    return lw


def no_approach(surface: str) -> ParameterEstimate | None:
    return None


def run(lw: CompliantLaw, est: BalanceEstimation, seconds: float, **sample_args: object) -> list[BalanceObservation]:
    """Tick the estimation for ``seconds``; capture whatever it asks for; the observations it asked to capture."""
    regains = []
    for i in range(round(seconds / DT)):
        t = i * DT
        regain = est.tick(lw, observe(t), {s: sample(t, **sample_args) for s in FEET}, no_approach)  # type: ignore[arg-type]
        if regain is not None:
            regains.append(regain)
            lw.capture(regain, lw.reference.surfaces)
        lw.command(observe(t))  # advances (and ends) the switch blends
    return regains


@pytest.mark.parametrize("scale", [0.3, 3.0])
def test_a_far_belief_converges_with_one_regain(scale: float) -> None:
    lw, est = law(scale), BalanceEstimation(EstimationConfig())
    gain_before, reference = lw.feedback.K.copy(), lw.reference
    regains = run(lw, est, 4.0)
    assert len(regains) == 1 and est.updates == 1 and lw.gain.count == 2
    for s in FEET:
        belief = lw.stiffness(s)
        np.testing.assert_allclose(belief["Kfp"][2], TRUE_K[2], rtol=0.05)  # followed: normal and tilts
        np.testing.assert_allclose(belief["Ktp"][:2], TRUE_K[3:5], rtol=0.05)
        np.testing.assert_allclose(belief["Ktd"][:2], TRUE_D[3:5], rtol=0.05)
        np.testing.assert_allclose(belief["Kfp"][:2], scale * TRUE_K[:2])  # not followed: tangential, yaw
        np.testing.assert_allclose(belief["Ktp"][2], scale * TRUE_K[5])
    assert not np.allclose(lw.feedback.K, gain_before)
    np.testing.assert_array_equal(lw.reference.com, reference.com)  # the gain changed around the held reference
    for s in FEET:
        np.testing.assert_array_equal(lw.reference.kinematics[s][0], reference.kinematics[s][0])


def test_held_reference_changes_only_the_gain() -> None:
    lw = law(0.5)
    K, ref, wrenches = lw.feedback.K.copy(), lw.reference, lw.feedback.reference_wrenches()
    lw.set_belief("LeftFoot", TRUTH)
    obs = held_reference(lw, observe(1.0))
    lw.capture(obs, ref.surfaces)
    assert lw.blend is not None  # blended like a contact switch
    np.testing.assert_array_equal(lw.reference.com, ref.com)
    for s in FEET:
        for a, b in zip(lw.feedback.reference_wrenches()[s], wrenches[s]):
            np.testing.assert_allclose(a, b, atol=1e-9)
    assert not np.allclose(lw.feedback.K, K)
    np.testing.assert_allclose(lw.command(observe(1.0)).output.u, 0.0, atol=1e-9)  # at the reference: still nothing to do


@pytest.mark.parametrize("bad", [{"preload": -40.0}, {"moment": np.array([0.0, 0.1 * 0.5 * MASS * 9.81, 0.0])}],
                         ids=["unloaded", "cop_at_the_edge"])
def test_invalid_samples_are_ignored(bad: dict[str, object]) -> None:
    lw, est = law(0.3), BalanceEstimation(EstimationConfig())
    assert run(lw, est, 2.0, **bad) == []
    for c in est.contacts.values():
        assert c.estimator.invalid == round(2.0 / DT) and not c.valid
        assert not c.estimate.stiffness_ready.any() and not c.estimate.damping_ready.any()
    np.testing.assert_allclose(lw.stiffness("LeftFoot")["Kfp"], 0.3 * TRUE_K[:3])
    assert est.updates == 0 and lw.gain.count == 1


def test_the_approach_estimate_is_the_new_contacts_normal_belief() -> None:
    lw, est = law(0.3), BalanceEstimation(EstimationConfig())
    touched = ParameterEstimate(1.9e4, 500.0, 60, True)
    est.sync(lw, ("LeftFoot", "RightFoot"), lambda s: touched if s == "RightFoot" else None)
    assert lw.stiffness("RightFoot")["Kfp"][2] == touched.value
    assert lw.stiffness("LeftFoot")["Kfp"][2] == pytest.approx(0.3 * TRUE_K[2])
    assert est.contacts["RightFoot"].estimate.Kfp[2] == touched.value  # the estimator starts from it too
    est.sync(lw, ("LeftFoot",), no_approach)
    assert set(est.contacts) == {"LeftFoot"}
    vague = ParameterEstimate(1.9e4, 0.5e4, 10, False)  # too wide to be the belief: the estimator's prior only
    est.sync(lw, ("LeftFoot", "RightFoot"), lambda s: vague)
    assert est.contacts["RightFoot"].estimate.Kfp[2] == vague.value
    assert lw.stiffness("RightFoot")["Kfp"][2] == touched.value  # the belief set before is kept


def test_rate_limit() -> None:
    lw, est = law(0.3), BalanceEstimation(EstimationConfig(min_interval=2.0))
    est.last_update = 0.0
    for s in FEET:
        lw.set_belief(s, {**TRUTH, "Kfp": 0.3 * TRUE_K[:3]})
    assert est.propose(lw, 1.0) is None  # within min_interval of the last update
    est.contacts = {}
    est.sync(lw, FEET, no_approach)
    assert est.propose(lw, 2.5) is None  # no ready estimate: nothing to follow


@pytest.mark.parametrize(("restart_margin", "cop_x", "valid", "moved"), [
    (None, 0.095, False, True),    # within cop_margin (1 cm) of the 10 cm edge: skipped, and by default restarts
    (0.0, 0.095, False, False),    # restart_margin 0: near the edge only, the preload is kept
    (0.0, 0.1005, False, True),    # past the edge: rolling, the surface may land elsewhere
    (0.0, 0.05, True, False),      # well inside: fed
])
def test_whole_says_when_a_skipped_sample_restarts_the_preload(restart_margin: float | None, cop_x: float,
                                                               valid: bool, moved: bool) -> None:
    from fsm_balance.balance.estimation import whole

    fz = 300.0  # [N] on the robot; the CoP x of the surface-frame wrench is -t_y / f_z
    s = SurfaceSample(np.eye(3), np.zeros(3), np.zeros(3), np.zeros(3), np.array([0.0, 0.0, fz]),
                      np.array([0.0, -cop_x * fz, 0.0]), HALF)
    assert whole(s, EstimationConfig(restart_margin=restart_margin)) == (valid, moved)
    lifted = dataclasses.replace(s, force=np.array([0.0, 0.0, 5.0]), moment=np.zeros(3))
    assert whole(lifted, EstimationConfig(restart_margin=restart_margin)) == (False, True)
