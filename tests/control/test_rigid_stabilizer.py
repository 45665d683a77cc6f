"""RigidStabilizer: wrench distribution, DCM feedback sign, push recovery on a rigid floor, swapping."""

from __future__ import annotations

import math
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

import fsm_balance.balance as balance_components
from fsm_balance.balance.stabilizer_config import FDQPWeights
from fsm_balance.config.loader import load_scenario
from fsm_balance.errors import ConfigError
from fsm_balance.mechanics import zmp as zmp_of

SCENARIO = Path(__file__).with_name("rigid_standing.yaml")
MASS = 62.4  # [kg] about JVRC-1's


@pytest.fixture(scope="module")
def stab() -> ModuleType:
    """The LIPM stabilizer's components."""
    return balance_components


def _feet(stab: ModuleType, yaw: float = 0.0) -> list:
    c, s = math.cos(yaw), math.sin(yaw)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return [stab.FootContact("LeftFoot", R, np.array([0.0, 0.095, 0.0]), np.array([-0.031, 0.095, 0.108]), (0.126, 0.05)),
            stab.FootContact("RightFoot", R, np.array([0.0, -0.095, 0.0]), np.array([-0.031, -0.095, 0.108]), (0.126, 0.05))]


def _desired(stab: ModuleType, zmp_xy: tuple[float, float], height: float = 0.8) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """LIPM wrench with its ZMP at ``zmp_xy`` for a CoM at (0, 0, height)."""
    com = np.array([0.0, 0.0, height])
    w2 = 9.81 / height
    force = MASS * np.array([w2 * -zmp_xy[0], w2 * -zmp_xy[1], 9.81])
    moment = np.cross(com, force)
    return force, moment, zmp_of(force, moment, 0.0)


@pytest.mark.parametrize("zmp_xy", [(0.0, 0.0), (0.05, -0.02), (-0.08, 0.1), (0.1, 0.0)])
def test_distribution_sums_to_the_desired_wrench(stab: ModuleType, zmp_xy: tuple[float, float]) -> None:
    force, moment, zmp = _desired(stab, zmp_xy)
    np.testing.assert_allclose(zmp[:2], zmp_xy, atol=1e-12)
    feet = _feet(stab)
    d = stab.distribute_wrench(feet, force, moment, zmp, friction=0.7, min_pressure=15.0, weights=FDQPWeights())
    assert d.success
    np.testing.assert_allclose(d.net_force, force, atol=0.5)  # [N]
    np.testing.assert_allclose(zmp_of(d.net_force, d.net_moment, 0.0)[:2], zmp_xy, atol=2e-3)  # [m]
    for foot in feet:
        f, t = d.wrenches[foot.name]
        assert f[2] >= 15.0 - 1e-6
        cop = np.array([-t[1] / f[2], t[0] / f[2]])
        assert abs(cop[0]) <= foot.half_extents[0] + 1e-6 and abs(cop[1]) <= foot.half_extents[1] + 1e-6
        assert math.hypot(f[0], f[1]) <= 0.7 * f[2] + 1e-6


def test_distribution_saturates_inside_the_soles(stab: ModuleType) -> None:
    force, moment, zmp = _desired(stab, (0.25, 0.3))  # far outside the support area
    feet = _feet(stab, yaw=0.2)
    d = stab.distribute_wrench(feet, force, moment, zmp, friction=0.7, min_pressure=15.0, weights=FDQPWeights())
    assert d.success
    assert d.net_force[2] == pytest.approx(force[2], rel=0.05)
    for foot in feet:
        f, t = d.wrenches[foot.name]
        cop = np.array([-t[1] / f[2], t[0] / f[2]])
        assert f[2] >= 15.0 - 1e-6
        assert np.all(np.abs(cop) <= np.array(foot.half_extents) + 1e-6)
    left, right = (d.wrenches[s][0][2] for s in ("LeftFoot", "RightFoot"))
    assert left > 5.0 * right  # the ZMP is to the left: the left foot carries the weight
    single = stab.distribute_wrench(feet[:1], force, moment, zmp, friction=0.7, min_pressure=0.0, weights=FDQPWeights())
    f, t = single.wrenches["LeftFoot"]
    assert abs(t[0] / f[2]) <= 0.05 + 1e-6 and abs(t[1] / f[2]) <= 0.126 + 1e-6


def _run(overrides: list[str], until: float, record: tuple[str, ...] = ()) -> tuple[object, dict[str, list]]:
    from fsm_balance.control.controller import Controller
    from fsm_balance.control.loop import Ending, run_controller

    ctl = Controller(load_scenario(SCENARIO, overrides))
    trace: dict[str, list] = {k: [] for k in ("time", *record)}

    def sample(ctl: Controller) -> None:
        trace["time"].append(ctl.time)
        for k in record:
            value = ctl.logger.get(k).getter() if ctl.logger.has(k) else None  # the state's log entry
            trace[k].append(np.full(3, np.nan) if value is None else np.array(value, dtype=float))

    run_controller(ctl, Ending(until), sample)
    return ctl, trace


@pytest.mark.slow
def test_stabilizer_recovers_from_a_forward_push_on_a_rigid_floor() -> None:
    """100 N × 0.1 s forward at WAIST_R_S (t = 2 s): standing, soles flat, CoM back within 3 mm."""
    ctl, trace = _run(["perturbations=[{at: 2.0, body: WAIST_R_S, force: [100, 0, 0], duration: 0.1}]"], 5.5,
                      ("rigid/zmp_desired", "rigid/dcm_error"))
    assert not ctl.sim_fell, ctl.sim_status
    assert ctl.executor.curr_state == "Balance" and ctl.qp_failures == 0
    m = ctl.metrics
    assert m.cop_margin_min() > 0.0  # CoPs inside, no sole lifted
    assert 0.005 < m.com_error_max < 0.05  # [m] the push moved it, the stabilizer brought it back
    assert m.com_error_final < 0.003  # [m]
    t = np.array(trace["time"])
    zmp = np.array(trace["rigid/zmp_desired"])
    dcm = np.array(trace["rigid/dcm_error"])
    before = (t > 1.8) & (t < 2.0)
    after = (t > 2.05) & (t < 2.3)
    ref_x = ctl.com_reference[0]
    assert np.all(np.abs(zmp[before, 0] - ref_x) < 0.005)
    assert zmp[after, 0].max() - ref_x > 0.03  # a forward push → the desired ZMP moves forward
    assert dcm[after, 0].min() < -0.02  # ξ* − ξ < 0: the DCM ran ahead
    summary = ctl.summary_sections["rigid_stabilizer"]
    assert summary["gains"] == {"prop": 5.0, "integral": 10.0, "deriv": 0.5, "comd_error": 1.0}
    assert 3.0 < summary["omega"] < 4.0  # [1/s] √(g/h), h ≈ 0.8 m


@pytest.mark.slow
def test_stabilizer_stands_on_pads() -> None:
    """On the compliant pads (no push) the rigid baseline still stands: it only does worse under pushes."""
    pads = ["environment.floor.type=pads", "environment.floor.linear_stiffness=2.0e4", "environment.floor.linear_damping=500.0",
            "environment.floor.angular_stiffness=1500.0", "environment.floor.angular_damping=7.0", "perturbations=[]"]
    ctl, _ = _run(pads, 3.0)
    assert not ctl.sim_fell, ctl.sim_status
    assert ctl.metrics.cop_margin_min() > 0.0
    assert ctl.metrics.com_error_max < 0.02  # [m]


def test_balance_base_swaps_the_controller() -> None:
    rigid = load_scenario(SCENARIO)
    assert rigid.library.defs["Balance"].cls.__name__ == "RigidStabilizer"
    compliant = load_scenario(SCENARIO, ["states.Balance.base=Compliant"])
    assert compliant.library.defs["Balance"].cls.__name__ == "CompliantBalance"
    back = load_scenario(SCENARIO, ["states.Balance.base=Compliant", "states.Balance.base=Rigid", "states.Rigid.dcm_tracking.prop=3"])
    d = back.library.defs["Balance"]
    assert d.cls.__name__ == "RigidStabilizer" and d.chain[-2:] == ["Rigid", "Balance"]
    assert d.config.dcm_tracking.prop == 3.0 and d.config.dcm_tracking.integral == 10.0


def test_a_foot_without_force_sensor_is_a_load_time_error() -> None:
    """What the stabilizer cannot run without is a validation error (``fsm-balance check``), at the
    state's file:line: here JVRC-1 with its right-foot sensor removed from the module."""
    import dataclasses
    from types import SimpleNamespace

    scenario = load_scenario(SCENARIO)
    d = scenario.library.defs["Balance"]
    module = scenario.module
    sensors = {k: v for k, v in module.config.force_sensors.items() if v.surface != "RightFoot"}
    crippled = SimpleNamespace(config=dataclasses.replace(module.config, force_sensors=sensors))
    d.cls.validate_definition(d, scenario.library)  # contacts () -> the module's feet, both sensed: fine
    with pytest.raises(ConfigError, match="'RightFoot' has no force sensor") as err:
        d.cls.validate_definition(d, SimpleNamespace(ctx=SimpleNamespace(services={"module": crippled})))
    assert err.value.mark is not None and "rigid_standing.yaml" in str(err.value)


def test_task_of_builds_a_task_from_its_typed_config() -> None:
    """``ctl.task_of``: Python field names and typed values (a nested config as a mapping), the
    config's cross-field check, no YAML re-parsing."""
    from fsm_balance.control.controller import Controller

    ctl = Controller(load_scenario(SCENARIO, ["perturbations=[]"]))
    task = ctl.task_of("cop", "probe", surface="LeftFoot", admittance={"couple": (0.01, 0.02, 0.0)}, dim_weight=(1.0,) * 6)
    assert type(task.config.admittance).__name__ == "AdmittanceGains"
    np.testing.assert_array_equal(task.admittance_couple, [0.01, 0.02, 0.0])
    with pytest.raises(ConfigError, match="surface"):
        ctl.task_of("cop", "probe", body="L_ANKLE_P_S")
    with pytest.raises(TypeError):
        ctl.task_of("com", "probe", dimWeight=1.0)  # the YAML spelling is not a field name


def test_config_errors_name_the_key() -> None:
    with pytest.raises(ConfigError, match="dcm_tracking.prp"):
        load_scenario(SCENARIO, ["states.Rigid.dcm_tracking.prp=3"])
    with pytest.raises(ConfigError, match="must be >= 0"):
        load_scenario(SCENARIO, ["states.Rigid.admittance.cop=[-0.01, 0.01]"])
    with pytest.raises(ConfigError, match="surface"):
        load_scenario(SCENARIO, ["states.Rigid.contacts=[LeftFot]"])


def test_cop_task_needs_a_sensed_surface() -> None:
    from fsm_balance.config.yaml_io import parse_yaml
    from fsm_balance.robot.model import RobotModel
    from fsm_balance.solver.task import build_task

    scenario = load_scenario(SCENARIO)
    model = RobotModel(scenario.module)
    cls = scenario.task_registry.get("cop")
    yaml = "surface: LeftFoot\nadmittance: {couple: [0.01, 0.01, 0]}\ntarget_cop: [0.02, -0.01]\ntarget_force: [0, 0, 300]"
    task = build_task(cls, "cop", parse_yaml(yaml, "<cop>"), model)
    _, torque = task.target_wrench()
    np.testing.assert_allclose(torque, [-0.01 * 300, -0.02 * 300, 0.0])
    task.update()  # no controller: no measurement, no admittance motion
    np.testing.assert_allclose(task.target_velocity, 0.0)
    with pytest.raises(ConfigError, match="surface"):
        build_task(cls, "cop", parse_yaml("body: L_ANKLE_P_S", "<cop>"), model)


def test_cop_admittance_gives_way_to_the_measured_torque() -> None:
    """Measured CoP ahead of (left of) the target → the foot turns toe up (left edge up): damping control."""
    from fsm_balance.config.yaml_io import parse_yaml
    from fsm_balance.robot.model import RobotModel
    from fsm_balance.solver.task import build_task

    class FakeCtl:
        dt = 0.005

        def __init__(self, cop: tuple[float, float]) -> None:
            self.cop = cop

        def measured_wrench(self, surface: str) -> tuple[np.ndarray, np.ndarray]:
            fz = 300.0
            return np.array([0.0, 0.0, fz]), np.array([self.cop[1] * fz, -self.cop[0] * fz, 0.0])

    scenario = load_scenario(SCENARIO)
    model = RobotModel(scenario.module)
    yaml = "surface: LeftFoot\nadmittance: {couple: [0.01, 0.01, 0]}\ntarget_force: [0, 0, 300]\nvelocity_filter_gain: 0"
    for cop, axis, sign in (((0.03, 0.0), 1, -1.0), ((0.0, 0.02), 0, 1.0)):
        task = build_task(scenario.task_registry.get("cop"), "cop", parse_yaml(yaml, "<cop>"), model, FakeCtl(cop))
        R0 = task.target_rotation.copy()
        task.update()
        w_local = task.admittance_velocity[3:]
        assert sign * w_local[axis] > 0.0 and abs(w_local[1 - axis]) < 1e-12
        expected = 0.01 * 300.0 * max(abs(cop[0]), abs(cop[1]))  # [rad/s] A · |Δτ|
        assert abs(w_local[axis]) == pytest.approx(expected)
        assert not np.allclose(task.target_rotation, R0)
