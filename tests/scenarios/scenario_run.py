"""Run a scenario headless and keep what the multi-contact tests check, tick by tick."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from fsm_balance.config.loader import load_scenario
from fsm_balance.control.loop import Ending, run_controller

ROOT = Path(__file__).resolve().parents[2]


@dataclass
class Run:
    """A finished run: the controller, its summary JSON and per-tick records."""

    ctl: Any
    summary: dict[str, Any]
    time: np.ndarray  # (n,) [s] after each tick
    com_error: np.ndarray  # (n,) [m] horizontal CoM error to ctl.com_reference (nan without one)
    contacts: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)  # surface -> stat -> (n,), nan when not in contact
    force_ref: dict[str, np.ndarray] = field(default_factory=dict)  # surface -> (n,) [N] balance reference normal force

    def events(self, kind: str) -> list[dict[str, Any]]:
        return [e for e in self.ctl.events if e["kind"] == kind]

    def window(self, t0: float, t1: float = float("inf")) -> np.ndarray:
        return (self.time >= t0) & (self.time < t1)


def running_state(ctl: Any, type_name: str) -> Any:
    """The running state of class ``type_name`` that registered panel elements (the balance
    states do), None if none runs."""
    return next((p.source for p in ctl.gui.elements() if type(p.source).__name__ == type_name), None)


def run(config: str | Path, duration: float, overrides: tuple[str, ...] = ()) -> Run:
    """Tick ``config`` for ``duration`` simulated seconds (or until a fall)."""
    from fsm_balance.control.controller import Controller

    ctl = Controller(load_scenario(Path(config), list(overrides)))
    times: list[float] = []
    com_err: list[float] = []
    rows: list[dict[str, Any]] = []

    def record(ctl: Controller) -> None:
        times.append(ctl.time)
        e = ctl.com_error
        com_err.append(float("nan") if e is None else float(e))
        row: dict[str, Any] = {s: {"normal_force": c.normal_force, "cop_margin": c.cop_margin, "friction_ratio": c.friction_ratio}
                               for s, c in ctl.contact_samples.items()}
        for entry in ctl.logger.entries():  # a state's reference wrench (surface frame): its normal force
            parts = entry.name.split("/")
            if len(parts) == 4 and parts[0] == "contacts" and parts[2:] == ["reference", "force"] and (f := entry.getter()) is not None:
                row["ref/" + parts[1]] = float(np.asarray(f)[2])
        rows.append(row)

    summary = run_controller(ctl, Ending(duration), record)
    surfaces = sorted({k for r in rows for k in r if not k.startswith("ref/")})
    contacts = {s: {stat: np.array([r[s][stat] if s in r else np.nan for r in rows])
                    for stat in ("normal_force", "cop_margin", "friction_ratio")} for s in surfaces}
    refs = sorted({k[4:] for r in rows for k in r if k.startswith("ref/")})
    force_ref = {s: np.array([r.get("ref/" + s, np.nan) for r in rows]) for s in refs}
    return Run(ctl, summary.to_json(), np.array(times), np.array(com_err), contacts, force_ref)
