"""The contact-mechanics module: the zero-force rule, frame changes, and the wrench cone's rows
against the admissible set they describe (sampled wrenches inside / outside)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fsm_balance.mechanics import GRAVITY, GRAVITY_ACCELERATION, ZERO_FORCE, Wrench, cop_margin, wrench_cone, zmp


def test_cop_and_friction_of_a_loaded_wrench() -> None:
    w = Wrench([3.0, -4.0, 100.0], [2.0, -5.0, 0.3])
    assert np.allclose(w.cop(), [0.05, 0.02])
    assert w.friction_ratio() == pytest.approx(0.05)
    assert w.has_cop()


@pytest.mark.parametrize("fz", [0.0, ZERO_FORCE, -10.0])
def test_zero_force_rule(fz: float) -> None:
    w = Wrench([1.0, 0.0, fz], [0.0, 1.0, 0.0])
    assert not w.has_cop()
    assert np.all(np.isnan(w.cop()))
    assert w.friction_ratio() == math.inf
    assert np.allclose(w.cop_or(np.zeros(2)), 0.0)
    assert cop_margin(w.cop(), (0.1, 0.05)) == -0.1


def test_to_world_matches_moment_about_origin() -> None:
    rng = np.random.default_rng(1)
    R = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    R *= np.sign(np.linalg.det(R))
    p = rng.normal(size=3)
    w = Wrench(rng.normal(size=3), rng.normal(size=3))
    world = w.to_world(R, p)
    # the same result composed of its two steps
    step = w.rotated(R).about(p)
    assert np.allclose(world.vector(), step.vector())
    assert np.allclose(world.torque, R @ w.torque + np.cross(p, R @ w.force))


def test_zmp_has_no_horizontal_moment() -> None:
    f, m, h = np.array([5.0, -3.0, 600.0]), np.array([12.0, -7.0, 1.0]), 0.02
    z = zmp(f, m, h)
    about = m - np.cross(z, f)
    assert abs(about[0]) < 1e-12 and abs(about[1]) < 1e-12


def test_gravity_is_one_number() -> None:
    assert GRAVITY[2] == -GRAVITY_ACCELERATION


def _inside(fz: float, mu: float, X: float, Y: float, w: np.ndarray) -> bool:
    f, t = w[:3], w[3:]
    return bool(f[2] >= fz and abs(f[0]) <= mu / math.sqrt(2) * f[2] and abs(f[1]) <= mu / math.sqrt(2) * f[2]
                and abs(t[0]) <= Y * f[2] and abs(t[1]) <= X * f[2])


def test_cone_rows_describe_pyramid_and_cop() -> None:
    G, h = wrench_cone(friction=0.6, half_extents=(0.12, 0.05), min_force=10.0)
    assert G.shape == (9, 6)
    rng = np.random.default_rng(0)
    for _ in range(2000):
        w = rng.normal(size=6) * [40, 40, 200, 10, 20, 5] + [0, 0, 150, 0, 0, 0]
        assert bool(np.all(G @ w <= h)) == _inside(10.0, 0.6, 0.12, 0.05, w)


def test_cone_blocks_and_yaw_rows() -> None:
    assert wrench_cone()[0].shape == (1, 6)
    assert wrench_cone(friction=0.5)[0].shape == (5, 6)
    G, _ = wrench_cone(friction=0.5, half_extents=(0.1, 0.05), yaw=True)
    assert G.shape == (17, 6)
    # a pure normal force at the centre is strictly inside every row
    assert np.all(G @ np.array([0, 0, 100.0, 0, 0, 0]) < 0)
    # a large yaw torque is outside
    assert np.any(G @ np.array([0, 0, 100.0, 0, 0, 50.0]) > 0)
    with pytest.raises(ValueError, match="friction and half_extents"):
        wrench_cone(friction=0.5, yaw=True)
