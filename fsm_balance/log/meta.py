"""The run log's static parts: ``/meta/run`` (what was run), the viewer's default blueprint."""

from __future__ import annotations

import time as _time
from typing import TYPE_CHECKING, Any

import rerun.blueprint as rrb

from fsm_balance.log.entries import SIM_TIME
from fsm_balance.log.rates import Rates
from fsm_balance.log.reader import PACKED

if TYPE_CHECKING:
    from fsm_balance.control.controller import Controller

LAYOUT_VERSION = 3  # 1: every series at every tick on both timelines; 2: decimated (log.rate), scalars on sim_time only;
# 3: the full-rate series packed into /full_rate, one multi-line entity per entry


def metadata(ctl: Controller, rates: Rates) -> dict[str, Any]:
    """``/meta/run``: scenario, robot, control mode, backend, dt, joints, surfaces, contacts, metrics
    settings, the log's rates."""
    cfg = ctl.config
    return {
        "layout_version": LAYOUT_VERSION,
        "scenario": str(ctl.scenario.path),
        "overrides": list(ctl.scenario.overrides),
        "robot": ctl.module.name,
        "control_mode": ctl.control_mode,
        "backend": cfg.solver.backend,
        "dt": ctl.dt,
        "sim_timestep": cfg.simulation.timestep,
        "started": _time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "joints": list(ctl.real.joint_names),
        "surfaces": {name: {"body": s.body, "size": list(s.size), "half_extents": list(s.half_extents)}
                     for name, s in ctl.module.surfaces.items()},
        "contacts": [{"robot_surface": c.robot_surface, "env_surface": c.env_surface, "friction": c.friction}
                     for c in ctl.contacts.values()],
        "metrics": {"settle_time": ctl.metrics.settle_time, "min_normal_force": ctl.metrics.min_normal_force},
        "main_fsm": ctl.executor.name,
        "log": {"rate": rates.config.rate, "pose_rate": rates.config.pose_rate, "full_rate": list(rates.patterns)},
    }


def blueprint(ctl: Controller) -> rrb.Blueprint:
    """3D view and events on the left; on the right the series kept at every tick (the report's:
    CoM error, CoP, normal forces, pushes; one line each, named), the CoM and the QP's contact forces."""
    contacts = [c.robot_surface for c in ctl.contacts.values()]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial3DView(origin="/world", name="robot"),
                rrb.TextLogView(origin="/", contents=["+ /fsm/**", "+ /pushes", "+ /panel", "+ /messages"], name="events"),
                row_shares=[3, 1],
            ),
            rrb.Vertical(
                rrb.TimeSeriesView(origin=PACKED, name="every tick: the report's signals (SI units)"),
                rrb.TimeSeriesView(origin="/com", contents=["+ /com/measured", "+ /com/control", "+ /com/reference"], name="CoM [m]"),
                rrb.TimeSeriesView(origin="/contacts", contents=[f"+ /contacts/{s}/qp/force" for s in contacts], name="QP contact forces [N]"),
                row_shares=[2, 1, 1],
            ),
            column_shares=[2, 3],
        ),
        rrb.TimePanel(timeline=SIM_TIME),
    )
