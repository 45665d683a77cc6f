"""Test helpers: random reduced models that stress the conventions, finite differences."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from fsm_balance.compliance import ContactModel, ReducedModel
from fsm_balance.compliance.so3 import exp_so3


def random_rotation(rng: np.random.Generator, scale: float = 1.5) -> np.ndarray:
    return exp_so3(rng.normal(size=3) * scale)


def random_spd(rng: np.random.Generator, scale: float) -> np.ndarray:
    X = rng.normal(size=(3, 3))
    return scale * (X @ X.T / 3.0 + 0.3 * np.eye(3))


def random_gain(rng: np.random.Generator, kind: str, scale: float) -> float | np.ndarray:
    """A gain spec of the given kind: scalar, contact-frame 3-vector or world 3x3."""
    if kind == "scalar":
        return float(scale * rng.uniform(0.5, 1.5))
    if kind == "vector":
        return scale * rng.uniform(0.3, 1.5, size=3)
    return random_spd(rng, scale)


def random_model(seed: int, n_contacts: int, *, point_contact: bool = True) -> ReducedModel:
    """Non-coplanar, rotated contacts; gains of every kind; a non-equilibrium reference wrench.

    With ``point_contact`` the last contact has Ktp = 0 (and so a zero reference moment).
    """
    rng = np.random.default_rng(seed)
    kinds = ("scalar", "vector", "matrix")
    contacts = []
    for i in range(n_contacts):
        point = point_contact and i == n_contacts - 1 and n_contacts > 1
        contacts.append(
            ContactModel(
                position=rng.normal(size=3) * 0.4 + np.array([0.0, 0.0, -0.6]),
                orientation=random_rotation(rng),
                Kfp=random_gain(rng, kinds[i % 3], 2e4),
                Kfd=random_gain(rng, kinds[(i + 1) % 3], 500.0),
                Ktp=0.0 if point else random_gain(rng, kinds[(i + 2) % 3], 600.0),
                Ktd=0.0 if point else random_gain(rng, kinds[i % 3], 30.0),
                force=rng.normal(size=3) * 80.0 + np.array([0.0, 0.0, 250.0]),
                moment=np.zeros(3) if point else rng.normal(size=3) * 25.0,
                name=f"c{i}",
            )
        )
    X = rng.normal(size=(3, 3))
    inertia = X @ X.T + np.diag([12.0, 9.0, 5.0])  # non-diagonal body inertia [kg m^2]
    return ReducedModel(mass=45.0, inertia=inertia, contacts=contacts, base_orientation=random_rotation(rng))


def central_jacobian(fun: Callable[[np.ndarray], np.ndarray], x0: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central finite differences of ``fun`` at x0, one column per coordinate."""
    cols = []
    for k in range(x0.size):
        e = np.zeros_like(x0)
        e[k] = h
        cols.append((fun(x0 + e) - fun(x0 - e)) / (2.0 * h))
    return np.stack(cols, axis=1)
