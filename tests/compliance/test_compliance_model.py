"""Reduced model: rest pose from the reference wrench, gain resolution, input checks, SO(3) chart."""

from __future__ import annotations

import numpy as np
import pytest
from compliance_helpers import central_jacobian, random_model

from fsm_balance.compliance import ContactModel, ReducedModel, equilibrium_wrenches
from fsm_balance.compliance.so3 import exp_so3, rotation_from_theta, skew, theta, theta_jacobian
from fsm_balance.errors import ModelError


def test_rest_pose_reproduces_reference_wrench(model: ReducedModel) -> None:
    forces, moments = model.wrenches(np.zeros(model.nx))
    f_ref, t_ref = model.reference_wrenches()
    np.testing.assert_allclose(forces, f_ref, rtol=0, atol=1e-9 * np.abs(f_ref).max())
    np.testing.assert_allclose(moments, t_ref, rtol=0, atol=1e-9 * max(1.0, np.abs(t_ref).max()))


def test_dynamics_follows_spec_newton_euler_at_a_random_state() -> None:
    """An independent world-frame evaluation of SPEC §2 at a state far from the reference."""
    model = random_model(3, 3)
    rng = np.random.default_rng(5)
    x = rng.normal(size=model.nx) * 0.05
    u = rng.normal(size=model.nu)
    s = model.state(x)
    f_sum, tau = np.zeros(3), np.zeros(3)
    for i, c in enumerate(model.contacts):
        arm = s.R @ s.p[i]
        p_c, pdot_c = s.com + arm, s.comdot + np.cross(s.omega, arm) + s.R @ s.pdot[i]
        f = -c.Kfp @ (p_c - c.rest_position) - c.Kfd @ pdot_c
        t = -c.Ktp @ theta(s.R @ s.R_cb[i] @ c.rest_orientation.T) - c.Ktd @ (s.omega + s.R @ s.w_cb[i])
        f_sum += f
        tau += np.cross(arm, f) + t
    J = s.R @ model.inertia @ s.R.T
    xdot = model.dynamics(x, u)
    np.testing.assert_allclose(xdot[6:9], f_sum / model.mass + model.gravity, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(J @ xdot[9:12] + np.cross(s.omega, J @ s.omega), tau, rtol=1e-10, atol=1e-8)
    np.testing.assert_allclose(xdot[0:3], x[6:9])
    # Θ-chart rate of the base: d/dt Θ(R R*ᵀ) along Ṙ = S(ω) R
    h = 1e-7
    R_next = exp_so3(h * s.omega) @ s.R
    rate = (theta(R_next @ model.base_orientation.T) - x[3:6]) / h
    np.testing.assert_allclose(xdot[3:6], rate, atol=1e-6)
    np.testing.assert_array_equal(xdot[12 + 6 : 12 + 12], u[0:6])


def test_vector_gain_is_diagonal_in_the_contact_frame() -> None:
    R_cb = exp_so3([0.3, -0.4, 0.5])
    base = exp_so3([0.1, 0.2, -0.3])
    c = ContactModel(position=[0.0, 0.0, -0.8], orientation=R_cb, Kfp=[1e3, 2e3, 5e3], force=[0.0, 0.0, 100.0])
    model = ReducedModel(10.0, np.eye(3), [c], base_orientation=base)
    Rc = base @ R_cb
    for axis, k in enumerate([1e3, 2e3, 5e3]):
        direction = Rc[:, axis]  # contact-frame axis, world coordinates
        x = np.zeros(model.nx)
        x[0:3] = 1e-3 * direction  # move the CoM, contacts follow in the world
        df = model.wrenches(x)[0][0] - c.force
        np.testing.assert_allclose(df, -k * 1e-3 * direction, atol=1e-9)


def test_equilibrium_wrenches_balance_gravity() -> None:
    levers = np.array([[0.0, -0.1, -0.9], [0.0, 0.1, -0.7], [0.2, 0.0, -0.4]])
    f, t = equilibrium_wrenches(101.0, levers)
    np.testing.assert_allclose(f.sum(axis=0), [0.0, 0.0, 101.0 * 9.81], atol=1e-9)
    np.testing.assert_allclose(np.cross(levers, f).sum(axis=0) + t.sum(axis=0), 0.0, atol=1e-9)
    contacts = [ContactModel(position=p, orientation=np.eye(3), Kfp=3e4, Ktp=700.0, force=fi, moment=ti)
                for p, fi, ti in zip(levers, f, t)]  # fmt: skip
    model = ReducedModel(101.0, np.diag([270.0, 212.0, 70.0]), contacts)
    np.testing.assert_allclose(model.dynamics(np.zeros(model.nx), np.zeros(model.nu)), 0.0, atol=1e-9)


def _contact(**kw: object) -> ContactModel:
    base = dict(position=[0.0, 0.0, -0.8], orientation=np.eye(3), Kfp=1e4, Kfd=100.0, Ktp=500.0, Ktd=5.0,
                force=[0.0, 0.0, 100.0], moment=[0.0, 0.0, 0.0], name="foot")  # fmt: skip
    base.update(kw)
    return ContactModel(**base)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(Ktp=0.0, moment=[1.0, 0.0, 0.0]), "cannot exert"),
        (dict(Ktp=[500.0, 500.0, 0.0], moment=[0.0, 0.0, 2.0]), "cannot exert"),
        (dict(Ktp=10.0, moment=[20.0, 0.0, 0.0]), "beyond 90 degrees"),
        (dict(Kfp=[1e4, 0.0, 1e4]), "positive definite"),
        (dict(Kfp=np.array([[1e4, 10.0, 0.0], [0.0, 1e4, 0.0], [0.0, 0.0, 1e4]])), "symmetric"),
        (dict(Kfd=-5.0), "semidefinite"),
        (dict(Ktd=[1.0, 2.0]), "3-vector or a 3x3"),
    ],
)
def test_ill_posed_contacts_raise_model_error(kw: dict, match: str) -> None:
    with pytest.raises(ModelError, match=match):
        ReducedModel(10.0, np.eye(3), [_contact(**kw)])


def test_semidefinite_ktp_accepts_moments_in_its_range() -> None:
    model = ReducedModel(10.0, np.eye(3), [_contact(Ktp=[500.0, 500.0, 0.0], moment=[3.0, -2.0, 0.0])])
    np.testing.assert_allclose(model.wrenches(np.zeros(model.nx))[1][0], [3.0, -2.0, 0.0], atol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(mass=-1.0), "mass"),
        (dict(inertia=np.diag([1.0, 1.0, -1.0])), "inertia"),
        (dict(base_orientation=np.diag([1.0, 1.0, -1.0])), "rotation"),
        (dict(contacts=[]), "at least one contact"),
    ],
)
def test_ill_posed_models_raise_model_error(kwargs: dict, match: str) -> None:
    args = dict(mass=10.0, inertia=np.eye(3), contacts=[_contact()])
    args.update(kwargs)
    with pytest.raises(ModelError, match=match):
        ReducedModel(**args)  # type: ignore[arg-type]


def test_contact_orientation_must_be_a_rotation() -> None:
    with pytest.raises(ModelError, match="rotation"):
        _contact(orientation=np.eye(3) * 2.0)


def test_theta_chart_and_its_jacobian() -> None:
    rng = np.random.default_rng(2)
    for _ in range(5):
        th = rng.normal(size=3)
        th *= rng.uniform(0.0, 0.99) / np.linalg.norm(th)
        np.testing.assert_allclose(theta(rotation_from_theta(th)), th, atol=1e-14)
        E = exp_so3(rng.normal(size=3))
        numeric = central_jacobian(lambda eta: theta(exp_so3(eta) @ E), np.zeros(3))
        np.testing.assert_allclose(theta_jacobian(E), numeric, atol=1e-9)
    with pytest.raises(ModelError, match="90 degrees"):
        rotation_from_theta([0.8, 0.8, 0.0])
    np.testing.assert_allclose(skew([1.0, 2.0, 3.0]) @ [4.0, 5.0, 6.0], np.cross([1, 2, 3], [4, 5, 6]))
