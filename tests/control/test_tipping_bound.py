"""benchmarks/tipping_bound.py: the rigid-body tipping impulse against a hand-derived answer and
against a simulated rigid box (MuJoCo) pushed just below and just above it."""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np
import pytest
from benchmark_script import load

G = 9.81


def _module() -> Any:
    return load("tipping_bound")


FEET = np.array([[0.2, 0.15, 0.0], [0.2, -0.15, 0.0], [-0.2, 0.15, 0.0], [-0.2, -0.15, 0.0]])


def test_a_point_mass_over_four_feet() -> None:
    """No inertia about the CoM: I_edge = M r², so J = M r √(2 g (r − z)) / h."""
    mod = _module()
    mass, com, push = 10.0, np.array([0.0, 0.0, 0.3]), np.array([0.0, 0.0, 0.4])
    r = math.hypot(0.2, 0.3)
    expected = mass * r * math.sqrt(2.0 * G * (r - 0.3)) / 0.4
    j = mod.tipping_impulse(mass, com, np.zeros((3, 3)), FEET, push, np.array([1.0, 0.0, 0.0]))
    assert j == pytest.approx(expected, rel=1e-3)  # GRAVITY_ACCELERATION vs 9.81
    j_y = mod.tipping_impulse(mass, com, np.zeros((3, 3)), FEET, push, np.array([0.0, -1.0, 0.0]))
    r_y = math.hypot(0.15, 0.3)
    assert j_y == pytest.approx(mass * r_y * math.sqrt(2.0 * G * (r_y - 0.3)) / 0.4, rel=1e-3)
    assert j_y < j  # the narrower side tips first


BOX = """<mujoco><option timestep="0.0005" gravity="0 0 -9.81"/>
<worldbody><geom type="plane" size="2 2 .1" friction="2 .005 .0001"/>
<body name="box" pos="0 0 0.3"><freejoint/>
<geom type="box" size="0.2 0.15 0.3" mass="10" friction="2 .005 .0001"/></body></worldbody></mujoco>"""


def _tips(impulse: float) -> bool:
    """A 0.4 x 0.3 x 0.6 m box standing on the floor, pushed at its centre for 0.01 s: does it fall over?"""
    model = mujoco.MjModel.from_xml_string(BOX)
    data = mujoco.MjData(model)
    body = model.body("box").id
    for _ in range(400):  # settle
        mujoco.mj_step(model, data)
    steps = round(0.01 / model.opt.timestep)
    for _ in range(steps):
        data.xfrc_applied[body, 0] = impulse / 0.01
        mujoco.mj_step(model, data)
    data.xfrc_applied[body] = 0.0
    for _ in range(int(2.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    return bool(data.xipos[body][2] < 0.25)


def test_the_bound_separates_a_rigid_box_that_stands_from_one_that_tips() -> None:
    mod = _module()
    mass = 10.0
    inertia = np.diag([mass / 12 * (0.3**2 + 0.6**2), mass / 12 * (0.4**2 + 0.6**2), mass / 12 * (0.4**2 + 0.3**2)])
    corners = np.array([[sx * 0.2, sy * 0.15, 0.0] for sx in (-1, 1) for sy in (-1, 1)])
    j = mod.tipping_impulse(mass, np.array([0.0, 0.0, 0.3]), inertia, corners, np.array([0.0, 0.0, 0.3]), np.array([1.0, 0.0, 0.0]))
    assert not _tips(0.9 * j)  # measured: the box tips between 1.02 and 1.05 J
    assert _tips(1.1 * j)
