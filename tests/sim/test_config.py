"""Strict building of the simulation, environment and perturbation sections, and environment surfaces."""

from __future__ import annotations

import numpy as np
import pytest
from fsm_balance.config.strict import NameContext, build
from fsm_balance.config.yaml_io import parse_yaml
from fsm_balance.errors import ConfigError, Mark, UnknownKeyError, UnknownNameError
from fsm_balance.sim.config import EnvironmentConfig, PerturbationConfig, SimulationConfig, environment_surfaces

MARK = Mark("test.yaml", 1)


def load(tp, text: str, ctx: NameContext | None = None):
    return build(tp, parse_yaml(text, "test.yaml"), mark=MARK, path="", ctx=ctx)


def test_simulation_defaults_and_values() -> None:
    cfg = load(SimulationConfig, "{timestep: 0.002, control_mode: torque, integrator: RK4, fall: {max_tilt: 0.5}}")
    assert cfg.timestep == 0.002 and cfg.control_mode == "torque" and cfg.integrator == "RK4"
    assert cfg.fall.max_tilt == 0.5 and cfg.fall.max_base_drop == 0.3
    assert cfg.solref_timeconst == pytest.approx(0.004)
    with pytest.raises(UnknownNameError, match="implicitfast"):
        load(SimulationConfig, "{integrator: implicitfst}")
    with pytest.raises(ConfigError, match="must be > 0"):
        load(SimulationConfig, "{timestep: -1.0}")
    with pytest.raises(ConfigError, match="2 \\* timestep"):
        load(SimulationConfig, "{timestep: 0.001, contact_timeconst: 0.001}")


def test_floor_pads_need_gains_and_rigid_refuses_them() -> None:
    env = load(EnvironmentConfig, "{floor: {type: pads, linear_stiffness: 2e4, linear_damping: 500, "
                                  "angular_stiffness: [1500, 1500, 800], angular_damping: 7}}")
    pad = env.floor.pad()
    k_lin, d_lin, k_ang, d_ang = pad.stiffness_damping()
    assert k_lin.tolist() == [2e4] * 3 and k_ang.tolist() == [1500, 1500, 800] and d_ang.tolist() == [7] * 3
    with pytest.raises(ConfigError, match="needs 'angular_damping'"):
        load(EnvironmentConfig, "{floor: {type: pads, linear_stiffness: 2e4, linear_damping: 500, angular_stiffness: 1}}")
    with pytest.raises(ConfigError, match="only valid with floor type 'pads'"):
        load(EnvironmentConfig, "{floor: {type: rigid, linear_stiffness: 2e4}}")
    with pytest.raises(UnknownKeyError, match="did you mean 'linear_stiffness'"):
        load(EnvironmentConfig, "{floor: {type: pads, linear_stifness: 2e4}}")


def test_object_surfaces_are_pure_functions_of_the_config() -> None:
    env = load(EnvironmentConfig, "{objects: {Table: {size: [0.6, 1.0, 0.8], position: [0.7, 0, 0.4], rpy: [0, 0, 1.5707963267948966],"
                                  " surfaces: {TableTop: top, TableFront: front}}}}")
    surf = environment_surfaces(env)
    assert set(surf) == {"floor", "TableTop", "TableFront"}
    R, p, size = surf["TableTop"]
    np.testing.assert_allclose(p, [0.7, 0.0, 0.8], atol=1e-12)
    np.testing.assert_allclose(R[:, 2], [0, 0, 1], atol=1e-12)
    assert size == pytest.approx((0.6, 1.0))
    R, p, size = surf["TableFront"]  # +x face of the box, which is yawed by 90 deg: normal = world +y
    np.testing.assert_allclose(R[:, 2], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(p, [0.7, 0.3, 0.4], atol=1e-12)
    assert size == pytest.approx((0.8, 1.0))
    assert np.allclose(R.T @ R, np.eye(3)) and np.linalg.det(R) == pytest.approx(1.0)
    default = environment_surfaces(load(EnvironmentConfig, "{objects: {Box: {size: [1, 1, 1]}}}"))
    assert "BoxTop" in default
    with pytest.raises(ConfigError, match="also defined"):
        load(EnvironmentConfig, "{objects: {A: {size: [1, 1, 1], surfaces: {S: top}}, B: {size: [1, 1, 1], surfaces: {S: top}}}}")
    with pytest.raises(ConfigError, match="pad thickness"):
        load(EnvironmentConfig, "{objects: {A: {size: [1, 1, 0.01], pad: {linear_stiffness: 1, linear_damping: 1,"
                                " angular_stiffness: 1, angular_damping: 1}}}}")


def test_perturbation_body_names_are_checked(module) -> None:
    pert = load(list[PerturbationConfig], "[{at: 1.0, body: WAIST_R_S, force: [-100, 0, 0]}]", module.names())
    assert pert[0].duration == 0.1 and pert[0].force == (-100.0, 0.0, 0.0)
    with pytest.raises(UnknownNameError, match="WAIST_R_S"):
        load(list[PerturbationConfig], "[{at: 1.0, body: WAIST_RS, force: [-100, 0, 0]}]", module.names())
