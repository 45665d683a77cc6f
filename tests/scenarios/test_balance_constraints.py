"""CompliantBalance's optional predicted-wrench constraints (friction pyramid, CoP in the sole)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from fsm_balance.config.loader import load_scenario
from fsm_balance.errors import ConfigError
from fsm_balance.mechanics import wrench_cone

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / "configs/compliant_standing.yaml"
ON = ["states.Compliant.constraints.friction=0.3", "states.Compliant.constraints.cop=true", "perturbations=[]"]


def _balance(ctl: Any) -> Any:
    """The running CompliantBalance state, owner of its panel elements (None before it starts)."""
    return next((p.source for p in ctl.gui.elements() if type(p.source).__name__ == "BalanceComponent"), None)


def test_rows_predict_the_wrench_and_the_qp_respects_them() -> None:
    from fsm_balance.control.controller import Controller

    ctl = Controller(load_scenario(CONFIG, ON))
    while _balance(ctl) is None or not _balance(ctl).law.captured:
        ctl.tick()
    for _ in range(20):
        ctl.tick()
    limits = ctl.solver.constraints[0]
    G, h = limits.rows(ctl.robot)
    assert G.shape == (2 * 9, ctl.robot.nv)  # per foot: f_z floor + 4 pyramid + 4 CoP rows
    qdd = ctl.solver.last.qdd
    assert np.all(G @ qdd <= h + 1e-6)  # the solved q̈ satisfies them
    # independent prediction for one foot and a random q̈
    rng = np.random.default_rng(0)
    x = rng.normal(0.0, 1.0, ctl.robot.nv)
    bal, s = _balance(ctl), "LeftFoot"
    T = bal.config.constraints.horizon
    surfaces = bal.law.reference.surfaces
    c = bal.law.feedback.model.contacts[surfaces.index(s)]
    R = ctl.robot.frame_pose(s)[0]
    v, w = ctl.robot.frame_velocity(s)
    a = ctl.robot.frame_jacobian(s) @ x + ctl.robot.frame_jdot_v(s)
    f, t = ctl.measured_wrench(s)
    Rw = ctl.real.frame_pose(s)[0]
    f_pred = Rw @ f - c.Kfp @ (v * T + 0.5 * a[:3] * T * T) - c.Kfd @ a[:3] * T
    t_pred = Rw @ t - c.Ktp @ (w * T + 0.5 * a[3:] * T * T) - c.Ktd @ a[3:] * T
    wrench = np.concatenate([R.T @ f_pred, R.T @ t_pred])
    i = surfaces.index(s)
    rows = slice(9 * i, 9 * i + 9)
    lhs = G[rows] @ x - h[rows]
    Gw, hw = wrench_cone(friction=0.3, half_extents=ctl.module.surfaces[s].half_extents)
    now = Gw @ np.concatenate([f, t])
    np.testing.assert_allclose(lhs, Gw @ wrench - np.maximum(hw, now), atol=1e-8)


def test_constraints_need_the_native_backend() -> None:
    with pytest.raises(ConfigError, match="need solver.backend: native"):
        load_scenario(CONFIG, [*ON, "solver.backend=placo"])
