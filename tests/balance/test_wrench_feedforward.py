"""balance/wrench_feedforward.py: the reference wrenches along the moving reference and with the
known external wrenches keep the reduced model's equilibrium, least norm, and leave a stationary
reference untouched."""

from __future__ import annotations

import numpy as np
import pytest

from fsm_balance.balance.observation import BalanceObservation, ContactObservation
from fsm_balance.balance.wrench_feedforward import (
    WrenchFeedforward,
    equilibrium_matrix,
    equilibrium_rhs,
    touch_wrench,
    wrench_shift,
)
from fsm_balance.mechanics import GRAVITY

LEVERS = np.array([[0.02, 0.1, -0.8], [0.02, -0.1, -0.8]])  # [m] CoM -> each sole, world
MASS = 62.0  # [kg]


def _balanced_feet() -> np.ndarray:
    """(2, 6) the feet's wrenches of the stationary equilibrium, least norm."""
    A = equilibrium_matrix(LEVERS)
    return (A.T @ np.linalg.solve(A @ A.T, equilibrium_rhs(MASS, np.zeros(3)))).reshape(2, 6)


def test_the_matrix_is_the_net_force_and_moment_about_the_com() -> None:
    rng = np.random.default_rng(3)
    w = rng.normal(size=(2, 6))
    net = equilibrium_matrix(LEVERS) @ w.ravel()
    np.testing.assert_allclose(net[:3], w[:, :3].sum(axis=0))
    np.testing.assert_allclose(net[3:], sum(np.cross(LEVERS[i], w[i, :3]) + w[i, 3:] for i in range(2)))


def test_an_accelerating_reference_shifts_the_wrenches_to_its_equilibrium() -> None:
    b0 = equilibrium_rhs(MASS, np.zeros(3))
    acc = np.array([0.4, 0.0, 0.0])  # [m/s^2] forward
    shifted = _balanced_feet() + wrench_shift(LEVERS, equilibrium_rhs(MASS, acc), b0)
    np.testing.assert_allclose(shifted[:, :3].sum(axis=0), MASS * (acc - GRAVITY), atol=1e-9)
    moment = sum(np.cross(LEVERS[i], shifted[i, :3]) + shifted[i, 3:] for i in range(2))
    np.testing.assert_allclose(moment, 0.0, atol=1e-9)
    assert shifted[:, 0].sum() > 0.9 * MASS * 0.4  # the floor pushes the robot forward
    assert np.all(shifted[:, 4] > 0.0)  # and the forward acceleration moves the CoP back: +y moments on the feet


def test_an_external_wrench_unloads_the_feet() -> None:
    """A hand 0.35 m ahead of the CoM pushed up by a table with 100 N: the feet carry 100 N less,
    and the moment it adds about the CoM is taken out of theirs."""
    b0 = equilibrium_rhs(MASS, np.zeros(3))
    hand = (np.array([0.35, -0.2, 0.1]), np.array([0.0, 0.0, 100.0]), np.zeros(3))
    feet = _balanced_feet() + wrench_shift(LEVERS, equilibrium_rhs(MASS, np.zeros(3), [hand]), b0)
    np.testing.assert_allclose(feet[:, 2].sum(), MASS * -GRAVITY[2] - 100.0, atol=1e-9)
    total = sum(np.cross(LEVERS[i], feet[i, :3]) + feet[i, 3:] for i in range(2)) + np.cross(hand[0], hand[1])
    np.testing.assert_allclose(total, 0.0, atol=1e-9)


def test_the_shift_is_the_least_norm_one() -> None:
    """Any other change meeting the same equilibrium is larger (A⁺ is the least-norm solution)."""
    db = np.array([5.0, -3.0, 20.0, 1.0, 2.0, -0.5])
    shift = wrench_shift(LEVERS, db, np.zeros(6)).ravel()
    A = equilibrium_matrix(LEVERS)
    null = np.linalg.svd(A)[2][6:]  # the null space of A
    other = shift + null.T @ np.random.default_rng(0).normal(size=len(null))
    np.testing.assert_allclose(A @ other, db, atol=1e-9)
    assert np.linalg.norm(other) > np.linalg.norm(shift)


def _observation(forces: np.ndarray) -> BalanceObservation:
    contacts = tuple(ContactObservation(s, LEVERS[i], np.eye(3), np.zeros(3), np.zeros(3), forces[i, :3], forces[i, 3:])
                     for i, s in enumerate(("LeftFoot", "RightFoot")))
    return BalanceObservation(0.0, np.zeros(3), np.zeros(3), np.eye(3), np.zeros(3), MASS, np.eye(3), contacts,
                              np.zeros(3), np.eye(3))


def test_the_owner_sees_the_wrenches_less_the_shift_and_nothing_at_rest() -> None:
    measured = _balanced_feet()
    ff = WrenchFeedforward()
    obs = _observation(measured)
    assert ff.apply(obs, LEVERS, equilibrium_rhs(MASS, np.zeros(3))) is obs  # nothing captured yet
    ff.captured(equilibrium_rhs(MASS, np.zeros(3)))
    still = ff.apply(obs, LEVERS, equilibrium_rhs(MASS, np.zeros(3)))
    np.testing.assert_allclose([c.force for c in still.contacts], measured[:, :3], atol=1e-12)
    moving = ff.apply(obs, LEVERS, equilibrium_rhs(MASS, np.array([0.3, 0.0, 0.0])))
    np.testing.assert_allclose([np.concatenate([c.force, c.moment]) for c in moving.contacts], measured - ff.shift, atol=1e-12)
    assert np.abs(ff.shift).max() > 1.0


def test_point_contacts_are_shifted_by_forces_only() -> None:
    """Four point feet (a quadruped): the shift keeps the equilibrium with no moment on any foot
    (the reduced model has Ktp = 0 there and rejects a moment reference)."""
    feet = np.array([[0.19, 0.14, -0.3], [0.19, -0.14, -0.3], [-0.19, 0.14, -0.3], [-0.19, -0.14, -0.3]])  # [m]
    b0 = equilibrium_rhs(15.0, np.zeros(3))
    b = equilibrium_rhs(15.0, np.array([0.3, -0.2, 0.0]))
    shift = wrench_shift(feet, b, b0, points=[True] * 4)
    np.testing.assert_array_equal(shift[:, 3:], 0.0)
    np.testing.assert_allclose(equilibrium_matrix(feet) @ shift.ravel(), b - b0, atol=1e-9)
    free = wrench_shift(feet, b, b0)
    assert np.abs(free[:, 3:]).max() > 1e-6  # without the flags the least-norm change uses moments


def test_a_touch_feeds_forward_its_normal_push_back_or_its_whole_wrench() -> None:
    normal = np.array([0.0, np.sin(0.2), np.cos(0.2)])  # a tilted surface's normal, world
    force, moment = np.array([-40.0, 5.0, 120.0]), np.array([0.5, -1.2, 0.1])  # [N], [N.m]
    f, m = touch_wrench(force, moment, normal, "normal")
    np.testing.assert_allclose(f, (normal @ force) * normal)
    np.testing.assert_allclose(np.cross(f, normal), 0.0, atol=1e-12)  # along the normal
    np.testing.assert_allclose(m, 0.0)
    np.testing.assert_allclose(normal @ (force - f), 0.0, atol=1e-12)  # only the tangential part is dropped
    f, m = touch_wrench(force, moment, normal, "wrench")
    np.testing.assert_allclose(f, force)
    np.testing.assert_allclose(m, moment)
    with pytest.raises(ValueError, match="valid options"):
        touch_wrench(force, moment, normal, "none")
