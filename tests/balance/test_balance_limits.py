"""The compliant law's contact limits (eq. C.1–C.2 inside ``CompliantLaw``) on synthetic observations."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from test_compliant_law import DT, FEET, observe

from fsm_balance.balance import BalanceObservation, CompliantLaw, CompliantLawConfig, ContactObservation
from fsm_balance.balance.limits import LimitsConfig, surface_wrenches
from fsm_balance.config.loader import load_every_variant
from fsm_balance.errors import ConfigError, ModelError

HALF = {s: (0.126, 0.05) for s in FEET}  # [m] JVRC-1 sole half extents
LIMITS = LimitsConfig(friction=0.7, cop=True, min_force=10.0)
ROW_TOL = 1e-5  # [N or N m]: DAQP's primal tolerance on rows of order one


def captured(limits: LimitsConfig = LimitsConfig(), half_extents: dict | None = None) -> CompliantLaw:
    law = CompliantLaw(dataclasses.replace(CompliantLawConfig(), limits=limits), dt=DT,
                       half_extents=HALF if half_extents is None else half_extents)
    ref = observe()
    law.capture(ref, ref.surfaces)
    return law


def _pitch(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def tipping(law: CompliantLaw) -> BalanceObservation:
    """The left sole pitched 0.07 rad toe-down, turning on at 1 rad/s, its measured wrench the
    model's at that state (CoP near the toe)."""
    ref = observe()
    left = dataclasses.replace(ref.contact("LeftFoot"), rotation=_pitch(0.07), angular_velocity=np.array([0.0, 1.0, 0.0]))
    kin = dataclasses.replace(ref, contacts=(left, ref.contact("RightFoot")))
    x = law.feedback.x_delta(kin)
    forces, moments = law.feedback.model.wrenches(x)
    contacts = tuple(ContactObservation(c.surface, c.position, c.rotation, c.velocity, c.angular_velocity, forces[i], moments[i])
                     for i, c in enumerate(kin.contacts))
    return dataclasses.replace(kin, contacts=contacts)


def _worst_cop(predicted: np.ndarray) -> float:
    """Largest |CoP| beyond the rectangle over horizon points and contacts [m] (≤ 0: inside)."""
    fz = predicted[..., 2]
    cop_x, cop_y = -predicted[..., 4] / fz, predicted[..., 3] / fz
    return float(max((np.abs(cop_x) - 0.126).max(), (np.abs(cop_y) - 0.05).max()))


def test_limits_off_by_default_leave_the_law_unchanged() -> None:
    assert not CompliantLawConfig().limits.any
    law = captured()
    assert law.feedback.limits is None
    out = law.command(tipping(law)).output
    assert out.limits is None
    assert np.array_equal(out.u, -law.feedback.K @ out.y)  # u = −K_y y^Δ, bit for bit
    assert law.limit_stats.summary["ticks"] == 0


def test_a_cop_past_the_edge_is_projected_inside() -> None:
    plain, limited = captured(), captured(LIMITS)
    obs = tipping(limited)
    u_lqr = plain.command(obs).output.u
    x = limited.feedback.x_delta(obs)
    w = surface_wrenches(obs, ("LeftFoot", "RightFoot"))
    projection = limited.feedback.limits
    assert _worst_cop(projection.predict(x, u_lqr, w)) > 0.01  # the plain LQR rolls the sole past its toe
    out = limited.command(obs).output
    assert np.array_equal(out.limits.u_lqr, u_lqr)
    assert out.limits.command.status == "optimal" and out.limits.command.violation <= ROW_TOL
    predicted = projection.predict(x, out.u, w)
    assert _worst_cop(predicted) <= ROW_TOL / 10.0  # [m] inside (to the QP's tolerance over f_z ~ 300 N)
    assert predicted[..., 2].min() >= LIMITS.min_force - ROW_TOL
    assert limited.limit_stats.summary["optimal"] == 1


def test_at_the_reference_the_projection_is_inactive() -> None:
    law = captured(LIMITS)
    out = law.command(observe(0.1)).output
    assert out.limits.command.status == "inactive"
    assert np.array_equal(out.u, out.limits.u_lqr)


def test_the_margin_shrinks_the_rectangle_and_must_leave_one() -> None:
    assert LimitsConfig(cop=True, margin=0.02).contact((0.126, 0.05)).half_extents == pytest.approx((0.106, 0.03))
    with pytest.raises(ModelError, match="margin"):
        captured(LimitsConfig(cop=True, margin=0.05))
    with pytest.raises(ModelError, match="half extents"):
        captured(LimitsConfig(cop=True), half_extents={})


SCENARIO = """\
robot: jvrc1
contacts:
  - {robot_surface: LeftFoot, env_surface: floor}
  - {robot_surface: RightFoot, env_surface: floor}
states:
  Balance:
    base: CompliantBalance
    limits: LIMITS
init: Balance
"""


@pytest.mark.parametrize(("limits", "message"), [
    ("{friction: -0.7, cop: true}", "must be > 0"),
    ("{cop: true, min_force: -10.0}", "must be >= 0"),
    ("{cop: true, horizon: [0.02, -0.05]}", "must be > 0"),
    ("{cop: true, yaw: true}", "need friction and cop"),
    ("{cop: true, horizn: [0.05]}", "unknown key"),
])
def test_bad_limits_are_refused_at_load_with_their_line(tmp_path: Path, limits: str, message: str) -> None:
    path = tmp_path / "s.yaml"
    text = SCENARIO.replace("LIMITS", limits)
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_every_variant(path)
    assert message in str(info.value)
    assert info.value.mark.line == text.splitlines().index(f"    limits: {limits}") + 1
    assert f"s.yaml:{info.value.mark.line}" in str(info.value)
