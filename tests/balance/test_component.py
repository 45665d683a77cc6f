"""The balance component's moving reference and the ``balance:`` key's load-time checks."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from fsm_balance.balance.component_reference import (
    MovingReference,
    around,
    relative_observation,
    relative_reference,
    true_geometry,
    with_base_rotation,
)
from fsm_balance.balance.feedback import BalanceReference
from fsm_balance.balance.observation import BalanceObservation, ContactObservation
from fsm_balance.config.loader import load_scenario
from fsm_balance.errors import ConfigError, UnknownNameError

ROOT = Path(__file__).resolve().parents[2]
HAND_ON_TABLE = ROOT / "configs/hand_on_table.yaml"


@dataclass
class Target:
    """A com task's target as the reference reads it."""

    target: np.ndarray
    stiffness: float = 4.0  # [1/s^2]
    damping: float = 4.0  # [1/s] critical: 2 sqrt(stiffness)
    target_velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    target_acceleration: np.ndarray = field(default_factory=lambda: np.zeros(3))


def _rz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _obs() -> BalanceObservation:
    R = _rz(0.3)
    contacts = tuple(ContactObservation(s, np.array(p), np.eye(3), np.array([0.01, 0.0, 0.0]), np.zeros(3), np.array([0.0, 0.0, 300.0]), np.zeros(3))
                     for s, p in (("LeftFoot", [0.0, 0.1, -0.8]), ("RightFoot", [0.0, -0.1, -0.8])))
    return BalanceObservation(1.0, np.array([0.02, 0.0, 0.8]), np.array([0.05, 0.0, 0.0]), R, np.zeros(3), 60.0, np.eye(3),
                              contacts, np.array([0.03, 0.0, 0.8]), R)


def test_reference_follows_the_task_with_its_pd_and_stops_when_released() -> None:
    ref = MovingReference(np.array([0.0, 0.0, 0.8]))
    task = Target(np.array([0.05, 0.0, 0.8]))
    ref.follow(task)
    dt = 0.005
    ref.step(dt)
    assert abs(ref.acceleration[0]) < 0.05 * 4.0 * 0.05  # the smoothed target: c̈* starts near 0, not at k·Δ
    for _ in range(199):  # 1 s at the task's critically damped 2 rad/s, its target through a 1/ω filter
        ref.step(dt)
    # a triple pole at −ω: x(t) = x_f (1 − (1 + ω t + (ω t)²/2) e^{−ω t})
    expected = 0.05 * (1.0 - (1.0 + 2.0 + 2.0) * np.exp(-2.0))
    assert ref.offset[0] == pytest.approx(expected, abs=1e-3)
    assert ref.velocity[0] > 0.0 and ref.moving
    ref.release(task)
    at_release = ref.position.copy()
    ref.step(dt)
    np.testing.assert_array_equal(ref.position, at_release)
    assert not ref.moving


def test_the_relative_observation_moves_the_com_and_the_contact_references_together() -> None:
    obs, offset, velocity = _obs(), np.array([0.04, -0.01, 0.0]), np.array([0.02, 0.0, 0.0])
    rel = relative_observation(obs, offset, velocity)
    Rt = obs.base_rotation.T
    np.testing.assert_allclose(rel.com, obs.com - offset)
    np.testing.assert_allclose(rel.com_velocity, obs.com_velocity - velocity)
    for c, r in zip(obs.contacts, rel.contacts):
        # the world position of a contact, from either CoM, is the same point
        np.testing.assert_allclose(rel.com + obs.base_rotation @ r.position, obs.com + obs.base_rotation @ c.position)
        np.testing.assert_allclose(r.velocity, c.velocity + Rt @ velocity)
    back = true_geometry(rel, offset)
    np.testing.assert_allclose(back.com, obs.com)
    for c, b in zip(obs.contacts, back.contacts):
        np.testing.assert_allclose(b.position, c.position)


def test_around_measures_the_contacts_from_the_given_com() -> None:
    obs, com = _obs(), np.array([0.0, 0.01, 0.79])
    moved = around(obs, com)
    for c, m in zip(obs.contacts, moved.contacts):
        np.testing.assert_allclose(com + obs.base_rotation @ m.position, obs.com + obs.base_rotation @ c.position)


def test_with_base_rotation_keeps_the_world_geometry_and_takes_the_given_base() -> None:
    obs = _obs()
    obs = BalanceObservation(obs.time, obs.com, obs.com_velocity, obs.base_rotation, obs.base_angular_velocity, obs.mass,
                             np.diag([3.0, 2.0, 1.0]), tuple(dataclasses.replace(c, rotation=_rz(0.1 * (i + 1)))
                                                              for i, c in enumerate(obs.contacts)), obs.plan_com, obs.plan_base_rotation)
    R_ref = _rz(0.25)
    moved = with_base_rotation(obs, R_ref)
    np.testing.assert_allclose(moved.base_rotation, R_ref)
    for c, m in zip(obs.contacts, moved.contacts):  # world position, orientation, twist of every contact unchanged
        np.testing.assert_allclose(R_ref @ m.position, obs.base_rotation @ c.position, atol=1e-12)
        np.testing.assert_allclose(R_ref @ m.rotation, obs.base_rotation @ c.rotation, atol=1e-12)
        np.testing.assert_allclose(R_ref @ m.velocity, obs.base_rotation @ c.velocity, atol=1e-12)
        np.testing.assert_allclose(m.force, c.force)
    np.testing.assert_allclose(R_ref @ moved.inertia @ R_ref.T, obs.base_rotation @ obs.inertia @ obs.base_rotation.T, atol=1e-12)
    assert not np.allclose(moved.contacts[0].position, obs.contacts[0].position)  # base axes did change
    same = with_base_rotation(obs, obs.base_rotation)
    np.testing.assert_allclose(same.contacts[1].rotation, obs.contacts[1].rotation, atol=1e-12)


def test_a_reference_captured_on_the_real_geometry_is_stored_in_the_moving_frame() -> None:
    obs, offset = _obs(), np.array([0.05, 0.0, 0.0])
    kin = {c.surface: (c.position.copy(), c.rotation.copy()) for c in obs.contacts}
    captured = BalanceReference(1.0, obs.com.copy(), obs.base_rotation, kin, ("LeftFoot", "RightFoot"))
    rel = relative_reference(captured, offset, obs.base_rotation)
    rel_obs = relative_observation(obs, offset, np.zeros(3))
    np.testing.assert_allclose(rel_obs.com - rel.com, 0.0, atol=1e-15)  # x^Δ = 0 at the capture
    for c in rel_obs.contacts:
        np.testing.assert_allclose(c.position - rel.kinematics[c.surface][0], 0.0, atol=1e-15)


def _write(tmp_path: Path, line: str) -> Path:
    text = HAND_ON_TABLE.read_text().replace("\nbalance: {state: Compliant}\n", f"\n{line}\n", 1)  # the shipped key, replaced
    assert line in text
    path = tmp_path / "hand_on_table.yaml"
    path.write_text(text)
    (tmp_path / "scenario.schema.json").write_text("{}")
    return path


def _line(path: Path, needle: str) -> int:
    return next(i for i, text in enumerate(path.read_text().splitlines(), 1) if text.startswith(needle))


def test_an_unknown_balance_state_is_a_load_time_error_at_its_line(tmp_path: Path) -> None:
    path = _write(tmp_path, "balance: {state: Compliantt}")
    with pytest.raises(UnknownNameError) as err:
        load_scenario(path)
    assert f"{path}:{_line(path, 'balance:')}" in str(err.value) and "Compliant" in str(err.value)


def test_a_balance_state_of_another_type_is_a_load_time_error_at_its_line(tmp_path: Path) -> None:
    path = _write(tmp_path, "balance: {state: Shift}")
    with pytest.raises(ConfigError) as err:
        load_scenario(path)
    assert f"{path}:{_line(path, 'balance:')}" in str(err.value) and "MetaTasks" in str(err.value)


def test_the_balance_key_is_set_and_disabled_from_the_command_line() -> None:
    key = load_scenario(HAND_ON_TABLE, ["balance.state=Compliant"]).config.balance
    assert key is not None and key.enabled and key.state == "Compliant"
    off = load_scenario(HAND_ON_TABLE, ["balance.state=Compliant", "balance.enabled=false"]).config.balance
    assert off is not None and off.enabled is False


def test_balanced_wrenches_meet_the_equilibrium_of_the_moving_reference() -> None:
    from fsm_balance.balance.component_reference import balanced_wrenches
    from fsm_balance.balance.wrench_feedforward import equilibrium_rhs
    from fsm_balance.mechanics import GRAVITY

    levers = np.array([[0.05, 0.1, -0.8], [0.05, -0.1, -0.8]])  # the CoM 5 cm ahead of the feet
    forces, moments = np.array([[0.0, 0.0, 300.0], [0.0, 0.0, 300.0]]), np.zeros((2, 3))  # balanced about the old CoM
    acc, m = np.array([0.1, 0.0, 0.0]), 61.0
    f, t = balanced_wrenches(levers, forces, moments, equilibrium_rhs(m, acc))
    np.testing.assert_allclose(f.sum(axis=0), m * (acc - GRAVITY), atol=1e-9)
    np.testing.assert_allclose(sum(np.cross(levers[i], f[i]) + t[i] for i in range(2)), 0.0, atol=1e-9)
    again = balanced_wrenches(levers, f, t, equilibrium_rhs(m, acc))  # already balanced: unchanged
    np.testing.assert_allclose(np.hstack(again), np.hstack((f, t)), atol=1e-9)


@pytest.mark.parametrize(("config", "overrides", "on"), [
    ("contact_sequence", [], True),  # the balance state runs inside a Parallel: found
    ("compliant_standing", [], True),
    ("compliant_standing", ["states.Balance.base=Stand"], False),  # HalfSitting alone: nothing derives from Compliant
    ("hand_on_table", ["states.Balance.base=Rigid"], False),  # a balance of its own
    ("hand_on_table", ["balance.enabled=false"], False),
])
def test_the_component_runs_when_the_fsm_uses_its_state(config: str, overrides: list[str], on: bool) -> None:
    from fsm_balance.control.controller import Controller

    ctl = Controller(load_scenario(ROOT / f"configs/{config}.yaml", overrides))
    assert (ctl.balance is not None) is on


def _standing(speed: float) -> BalanceObservation:
    """_obs() carrying its weight (2 x 300 N for 60 kg ~ 588.6 N), its CoM at ``speed`` [m/s]."""
    obs = _obs()
    return dataclasses.replace(obs, com_velocity=np.array([speed, 0.0, 0.0]))


def test_after_a_motion_one_relinearisation_is_due_once_the_robot_has_been_still_for_the_settle_time() -> None:
    from fsm_balance.balance.compliant_config import ReferenceConfig
    from fsm_balance.balance.component_relinearize import AfterMotion
    from fsm_balance.balance.rest import RestDetector

    dt = 0.005
    after = AfterMotion(RestDetector(ReferenceConfig(settle_time=0.1)))
    still, moving_robot = _standing(0.0), _standing(0.05)
    assert not any(after.due(still, dt, False) for _ in range(100))  # no motion yet: nothing due
    after.moved()
    assert not any(after.due(still, dt, True) for _ in range(100))  # the reference still moves
    assert not any(after.due(moving_robot, dt, False) for _ in range(100))  # the robot is not at rest
    ticks = [after.due(still, dt, False) for _ in range(40)]
    assert ticks.index(True) == 19 and sum(ticks) == 1  # 20 still ticks = 0.1 s, then once only
