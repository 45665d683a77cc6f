"""The contact compliance estimator on synthetic spring-dampers with a known answer (200 Hz samples)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from scipy.linalg import expm

from fsm_balance.compliance.estimator import ContactEstimator, ContactSignals, contact_signals
from fsm_balance.compliance.estimator_approach import first_estimate_from_approach
from fsm_balance.compliance.estimator_axis import AxesEstimator
from fsm_balance.compliance.estimator_config import AxisConfig, EstimatorConfig
from fsm_balance.compliance.so3 import exp_so3

DT = 0.005  # [s] 200 Hz
TRUE_K = np.array([1.5e4, 2.5e4, 2.0e4, 1200.0, 1500.0, 800.0])  # Kfp [N/m] x3, Ktp [N.m/rad] x3
TRUE_D = np.array([400.0, 600.0, 500.0, 6.0, 7.0, 5.0])  # Kfd [N.s/m] x3, Ktd [N.m.s/rad] x3
BELIEF_K, BELIEF_D = 0.5 * TRUE_K, 2.0 * TRUE_D  # the controller's belief the estimator starts from
REST_OFFSET = np.array([3e-3, -2e-3, -15e-3, 4e-3, -3e-3, 2e-3])  # [m, rad] rest pose against the reference
PRELOAD = np.array([2.0, -1.0, 300.0, 0.5, -1.0, 0.1])  # [N, N.m] wrench on the robot at rest
FORCE_NOISE, TORQUE_NOISE = 2.0, 0.1  # [N], [N.m] (2 N at a 5 cm lever)
SINE_AMPLITUDE = np.array([2e-3] * 3 + [10e-3] * 3)  # [m, rad] sum of the sines' amplitudes
SINE_FREQUENCIES = (0.7, 1.9, 4.3)  # [Hz]
MASS = np.array([30.0] * 3 + [5.0] * 3)  # [kg, kg.m²] the body each axis carries in the push tests
PUSH = np.array([25.0] * 3 + [8.0] * 3)  # [N, N.m] 0.1 s pulse on that body
PUSH_PERIOD = 1.0  # [s] one push ends every second


def wrench_on_robot(x: np.ndarray, xd: np.ndarray, k: np.ndarray, d: np.ndarray, noise: bool, rng: np.random.Generator) -> np.ndarray:
    """SPEC §2 per axis, x measured against the reference (the rest pose is REST_OFFSET away)."""
    w = -(k * (x - REST_OFFSET) + d * xd) + PRELOAD
    if noise:
        w = w + rng.normal(0.0, np.r_[[FORCE_NOISE] * 3, [TORQUE_NOISE] * 3], size=w.shape)
    return w


def sines(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """(n, 6) deflections and rates: a sum of three sines per axis, random phases."""
    t = np.arange(n)[:, None] * DT
    x, xd = np.zeros((n, 6)), np.zeros((n, 6))
    for f in SINE_FREQUENCIES:
        w, phase = 2 * np.pi * f, rng.uniform(0.0, 2 * np.pi, 6)
        a = SINE_AMPLITUDE / len(SINE_FREQUENCIES)
        x += a * np.sin(w * t + phase)
        xd += a * w * np.cos(w * t + phase)
    return x + REST_OFFSET, xd


def push(n: int, k: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(n, 6) response of MASS on each axis' spring-damper to 0.1 s PUSHes every PUSH_PERIOD (exact ZOH)."""
    x, xd = np.zeros((n, 6)), np.zeros((n, 6))
    for i in range(6):
        A = np.array([[0.0, 1.0], [-k[i] / MASS[i], -d[i] / MASS[i]]])
        Phi = expm(A * DT)
        Gamma = np.linalg.solve(A, (Phi - np.eye(2)) @ np.array([0.0, 1.0 / MASS[i]]))
        s = np.zeros(2)
        for j in range(n):
            x[j, i], xd[j, i] = s
            s = Phi @ s + Gamma * (PUSH[i] if (j * DT) % PUSH_PERIOD >= PUSH_PERIOD - 0.1 else 0.0)
    return x + REST_OFFSET, xd


def feed(est: ContactEstimator, x: np.ndarray, xd: np.ndarray, w: np.ndarray) -> None:
    for i in range(len(x)):
        est.update(ContactSignals(x[i], xd[i], w[i]))


def estimated(est: ContactEstimator) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    e = est.estimate()
    return np.r_[e.Kfp, e.Ktp], np.r_[e.Kfd, e.Ktd], np.r_[e.Kfp_std, e.Ktp_std], np.r_[e.Kfd_std, e.Ktd_std]


def run(motion: Callable[[int, np.random.Generator], tuple[np.ndarray, np.ndarray]], seconds: float, noise: bool) -> ContactEstimator:
    rng = np.random.default_rng(3)
    x, xd = motion(int(seconds / DT), rng)
    est = ContactEstimator(EstimatorConfig(), BELIEF_K[:3], BELIEF_D[:3], BELIEF_K[3:], BELIEF_D[3:])
    feed(est, x, xd, wrench_on_robot(x, xd, TRUE_K, TRUE_D, noise, rng))
    return est


MOTIONS = {"sines": sines, "push": lambda n, rng: push(n, TRUE_K, TRUE_D)}


@pytest.mark.parametrize("motion", MOTIONS)
@pytest.mark.parametrize(("noise", "tolerance"), [(False, 0.02), (True, 0.10)], ids=["exact", "noisy"])
def test_converges_with_a_consistent_confidence(motion: str, noise: bool, tolerance: float) -> None:
    est = run(MOTIONS[motion], 4.0, noise)
    k, d, k_std, d_std = estimated(est)
    e = est.estimate()
    assert e.stiffness_ready.all() and e.damping_ready.all()
    np.testing.assert_array_less(np.abs(k / TRUE_K - 1.0), tolerance)
    np.testing.assert_array_less(np.abs(d / TRUE_D - 1.0), tolerance)
    if noise:  # the reported std explains the error
        np.testing.assert_array_less(np.abs(k - TRUE_K), 4.0 * k_std)
        np.testing.assert_array_less(np.abs(d - TRUE_D), 4.0 * d_std)


def test_at_rest_nothing_moves() -> None:
    cfg = EstimatorConfig()
    rng = np.random.default_rng(5)
    est = run(sines, 4.0, noise=True)
    settle, rest = 8 * cfg.excitation_window, 2000  # [samples] the window forgets the motion, then 10 s still
    x = np.tile(REST_OFFSET + 1e-3, (settle + rest, 1))
    xd = np.zeros_like(x)
    w = wrench_on_robot(x, xd, TRUE_K, TRUE_D, True, rng)
    feed(est, x[:settle], xd[:settle], w[:settle])
    before, rest_before, P_before = estimated(est), est.axes.rest_samples.copy(), est.axes.P.copy()
    feed(est, x[settle:], xd[settle:], w[settle:])
    for a, b in zip(before, estimated(est)):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(est.axes.P, P_before)
    np.testing.assert_array_equal(est.axes.rest_samples - rest_before, rest)


def test_recovers_from_a_stiffness_step() -> None:
    """After 5 memory lengths 1/(1-λ) the old stiffness' weight is e^-5 < 1 %."""
    cfg = EstimatorConfig()
    rng = np.random.default_rng(7)
    n0, n1 = 800, int(np.ceil(5.0 / (1.0 - cfg.forgetting_factor)))
    x, xd = sines(n0 + n1, rng)
    k_after = 0.5 * TRUE_K
    w = np.vstack([wrench_on_robot(x[:n0], xd[:n0], TRUE_K, TRUE_D, False, rng),
                   wrench_on_robot(x[n0:], xd[n0:], k_after, TRUE_D, False, rng)])
    est = ContactEstimator(cfg, BELIEF_K[:3], BELIEF_D[:3], BELIEF_K[3:], BELIEF_D[3:])
    feed(est, x, xd, w)
    k, d, _, _ = estimated(est)
    np.testing.assert_array_less(np.abs(k / k_after - 1.0), 0.02)
    np.testing.assert_array_less(np.abs(d / TRUE_D - 1.0), 0.02)


def test_non_finite_samples_are_skipped_and_counted() -> None:
    rng = np.random.default_rng(11)
    x, xd = sines(600, rng)
    w = wrench_on_robot(x, xd, TRUE_K, TRUE_D, True, rng)
    bad = rng.choice(600, size=40, replace=False)
    xb, wb = x.copy(), w.copy()
    xb[bad[:20], rng.integers(0, 6, 20)] = np.nan
    wb[bad[20:], rng.integers(0, 6, 20)] = np.inf
    good = np.setdiff1d(np.arange(600), bad)
    args = (EstimatorConfig(), BELIEF_K[:3], BELIEF_D[:3], BELIEF_K[3:], BELIEF_D[3:])
    with_bad, without = ContactEstimator(*args), ContactEstimator(*args)
    feed(with_bad, xb, xd, wb)
    feed(without, x[good], xd[good], w[good])
    assert with_bad.rejected == 40 and without.rejected == 0
    for a, b in zip(estimated(with_bad), estimated(without)):
        np.testing.assert_array_equal(a, b)
    assert all(np.isfinite(v).all() for v in estimated(with_bad))


@pytest.mark.parametrize(("k_scale", "d_scale"), [(100.0, -1.0), (-1.0, -1.0), (1e-6, 1.0)])
def test_estimates_stay_physical(k_scale: float, d_scale: float) -> None:
    """Data from non-physical (negative, huge, vanishing) springs: the estimate stays in the box."""
    cfg = EstimatorConfig(linear=AxisConfig(1e3, 1e6, 1e4, 2e-4, 2e-3, 2.0, 1e3),
                          angular=AxisConfig(10.0, 1e5, 1e3, 2e-3, 2e-2, 0.2, 1e2))
    rng = np.random.default_rng(13)
    x, xd = sines(800, rng)
    est = ContactEstimator(cfg, BELIEF_K[:3], BELIEF_D[:3], BELIEF_K[3:], BELIEF_D[3:])
    lo = np.r_[[cfg.linear.stiffness_min] * 3, [cfg.angular.stiffness_min] * 3]
    hi = np.r_[[cfg.linear.stiffness_max] * 3, [cfg.angular.stiffness_max] * 3]
    d_hi = np.r_[[cfg.linear.damping_max] * 3, [cfg.angular.damping_max] * 3]
    w = wrench_on_robot(x, xd, k_scale * TRUE_K, d_scale * TRUE_D, True, rng)
    for i in range(len(x)):
        est.update(ContactSignals(x[i], xd[i], w[i]))
        k, d, k_std, d_std = estimated(est)
        assert np.all((lo <= k) & (k <= hi)) and np.all((d >= 0.0) & (d <= d_hi))
        assert np.all(k_std >= 0.0) and np.all(d_std >= 0.0)


def test_prior_is_handed_out_until_min_samples() -> None:
    cfg = EstimatorConfig()
    ax = AxesEstimator([cfg.linear], cfg.forgetting_factor, cfg.excitation_window, cfg.min_samples,
                       stiffness=1e4, damping=100.0, stiffness_std=1e4, damping_std=100.0)
    t = np.arange(400) * DT
    x, xd = 1e-3 * np.sin(2 * np.pi * 2.0 * t), 1e-3 * 2 * np.pi * 2.0 * np.cos(2 * np.pi * 2.0 * t)
    for i in range(len(t)):
        ax.update([x[i]], [xd[i]], [2e4 * x[i] + 500.0 * xd[i]])
        k = ax.stiffness(0)
        assert (k.value == 1e4 and k.std == 1e4) != k.ready
        assert k.ready == (k.updates >= cfg.min_samples)
    assert ax.stiffness(0).ready and abs(ax.stiffness(0).value / 2e4 - 1.0) < 0.02


@pytest.mark.parametrize("noise", [0.0, FORCE_NOISE])
def test_approach_slope(noise: float) -> None:
    """A guarded approach at 10 mm/s: free travel, then penetration into a 2e4 N/m, 500 N.s/m surface."""
    rng = np.random.default_rng(17)
    speed, touch = 0.01, 0.002  # [m/s], [m] where the surface is met, from the start of the approach
    travel = speed * DT * np.arange(120)  # [m] 0.6 s
    depth = np.clip(travel - touch, 0.0, None)
    force = np.where(depth > 0.0, 2e4 * depth + 500.0 * speed, 0.0) + rng.normal(0.0, noise, travel.size)
    est = first_estimate_from_approach(travel, force)
    assert est is not None and est.ready
    assert abs(est.value / 2e4 - 1.0) < (0.02 if noise else 1e-9)
    if noise:
        assert abs(est.value - 2e4) < 4.0 * est.std
    assert first_estimate_from_approach(travel[:3], force[:3]) is None  # not in contact yet
    seeded = ContactEstimator(EstimatorConfig(), BELIEF_K[:3], BELIEF_D[:3], BELIEF_K[3:], BELIEF_D[3:])
    seeded.set_normal_stiffness(est)
    e = seeded.estimate()
    assert (e.Kfp[2], e.Kfp_std[2]) == (est.value, est.std) and not e.stiffness_ready[2]  # the new prior, handed out
    np.testing.assert_array_equal(e.Kfp[:2], BELIEF_K[:2])


def test_contact_signals_are_in_the_reference_axes() -> None:
    R0, p0 = exp_so3([0.1, -0.2, 0.3]), np.array([0.1, 0.2, 0.0])
    local = np.array([1e-3, -2e-3, -5e-3])
    tilt = np.array([0.01, -0.02, 0.005])
    Rc = R0 @ exp_so3(tilt)
    s = contact_signals(Rc, p0 + R0 @ local, R0 @ [1.0, 2.0, 3.0], R0 @ [4.0, 5.0, 6.0],
                        Rc.T @ R0 @ [7.0, 8.0, 9.0], Rc.T @ R0 @ [0.1, 0.2, 0.3], R0, p0)
    np.testing.assert_allclose(s.deflection[:3], local, atol=1e-15)
    np.testing.assert_allclose(s.deflection[3:], tilt, rtol=1e-3)  # Θ = sin(φ) a ≈ φ a
    np.testing.assert_allclose(s.rate, [1, 2, 3, 4, 5, 6], atol=1e-12)
    np.testing.assert_allclose(s.wrench, [7, 8, 9, 0.1, 0.2, 0.3], atol=1e-12)


@pytest.mark.parametrize("bad", [{"forgetting_factor": 0.0}, {"forgetting_factor": 1.5}, {"excitation_window": 1}, {"min_samples": 0}])
def test_config_is_validated(bad: dict[str, float]) -> None:
    with pytest.raises(ValueError):
        EstimatorConfig(**bad)  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        AxisConfig(1e3, 1e2, 1.0, 1.0, 1.0, 1.0, 1.0)


def test_relearns_the_preload_after_an_invalid_stretch() -> None:
    """The surface lands back 2 mm / 5 mrad away after 0.5 s flagged invalid (rolling, slipping):
    1 s of whole contact later the estimate is back within 2 % of the truth."""
    rng = np.random.default_rng(19)
    n0, gap, n1 = 400, 100, 200
    x, xd = sines(n0 + gap + n1, rng)
    shift = np.r_[[2e-3] * 3, [5e-3] * 3]
    w = wrench_on_robot(x, xd, TRUE_K, TRUE_D, False, rng)
    w[n0 + gap:] = wrench_on_robot(x[n0 + gap:] - shift, xd[n0 + gap:], TRUE_K, TRUE_D, False, rng)
    est = ContactEstimator(EstimatorConfig(), BELIEF_K[:3], BELIEF_D[:3], BELIEF_K[3:], BELIEF_D[3:])
    for i in range(len(x)):
        est.update(ContactSignals(x[i], xd[i], w[i]), valid=not n0 <= i < n0 + gap)
    k, d, _, _ = estimated(est)
    assert est.invalid == gap
    np.testing.assert_array_less(np.abs(k / TRUE_K - 1.0), 0.02)
    np.testing.assert_array_less(np.abs(d / TRUE_D - 1.0), 0.02)


@pytest.mark.parametrize(("moved", "restarts"), [(None, 3), (True, 3), (False, 0)])
def test_only_a_stretch_that_may_have_moved_restarts_the_preload(moved: bool | None, restarts: int) -> None:
    """Three short skipped stretches: by default (and when the caller says the surface may have moved)
    the next valid sample re-learns the preload; a stretch skipped only as a precaution keeps it."""
    rng = np.random.default_rng(5)
    x, xd = sines(600, rng)
    w = wrench_on_robot(x, xd, TRUE_K, TRUE_D, False, rng)
    est = ContactEstimator(EstimatorConfig(), BELIEF_K[:3], BELIEF_D[:3], BELIEF_K[3:], BELIEF_D[3:])
    calls = []
    restart = est.axes.restart_contact
    est.axes.restart_contact = lambda: (calls.append(1), restart())[1]  # type: ignore[method-assign]
    for i in range(len(x)):
        skipped = i % 150 >= 140 and i < 450
        est.update(ContactSignals(x[i], xd[i], w[i]), valid=not skipped, moved=moved if skipped else None)
    assert len(calls) == restarts and est.invalid == 30
    k, _, _, _ = estimated(est)
    np.testing.assert_array_less(np.abs(k / TRUE_K - 1.0), 0.02)
