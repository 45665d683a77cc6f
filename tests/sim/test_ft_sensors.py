"""F/T compensation (fsm_balance.sim.ft_sensors): the row-wise cross product and pushes inside a sensor's subtree."""

from __future__ import annotations

import mujoco
import numpy as np
from simhelpers import rigid_env
from test_standing import contact_force_sum

from fsm_balance.sim.ft_sensors import cross_rows
from fsm_balance.sim.simulator import Simulator


def test_cross_rows_is_numpys_cross_and_broadcasts() -> None:
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=(24, 3)), rng.normal(size=(2, 24, 3))
    np.testing.assert_array_equal(cross_rows(a, b[0]), np.cross(a, b[0]))
    np.testing.assert_array_equal(cross_rows(a, b), np.cross(a[None], b))


def test_push_on_a_foot_body_is_not_read_as_contact(module, q_stance, sim_cfg) -> None:
    """A perturbation on a body below the foot sensor is compensated: the wrench stays the contact sum."""
    sim = Simulator(module, sim_cfg, rigid_env(), [], q_stance)
    sim.step(200)
    sensor = next(fs for fs in sim.info.force_sensors.values() if fs.surface == "LeftFoot")
    body = mujoco.mj_id2name(sim.model, mujoco.mjtObj.mjOBJ_BODY, int(sensor.subtree[-1]))
    sim.push(body, (25.0, -15.0, -40.0), (2.0, -1.0, 0.5), duration=0.2)
    for _ in range(20):
        sim.step(5)
        s = sim.observe()
        assert sim.data.xfrc_applied[sensor.subtree[-1]].any()
        for foot in ("LeftFoot", "RightFoot"):
            np.testing.assert_allclose(s.wrenches[foot].vector(), contact_force_sum(sim, foot), atol=1e-6 * 600)
