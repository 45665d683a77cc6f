"""The compliant balance's log entries and panel elements (mc_rtc's ``addToLogger`` / ``addToGUI``).

Registered by the law's owner under itself as the source (removed at its teardown), again at
every capture (the state vector's size and the contact set change):

- log: ``balance/x``, ``balance/z``, ``balance/y`` (nx), ``balance/u`` (6 per contact) at
  :data:`VECTOR_RATE` (wide vectors, read for their trend), ``balance/switch_blend``; per contact
  ``balance/<s>/force``, ``moment``, ``force_ref``, ``moment_ref`` (world axes, on the robot) and
  ``contacts/<s>/reference/force``, ``moment`` (surface frame) and ``contacts/<s>/normal_force_error``
  (measured − reference f_z [N]);
  the values of the ticks the law commanded (NaN otherwise);
- GUI category ``("Compliant balance",)``: the status, Enabled, the Q scales, Recompute gain and
  each contact's reference-force arrow; ``("Compliant balance", "W <s>")``: the trade-off W.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

from fsm_balance.balance.compliant_law import BalanceCommand, CompliantLaw
from fsm_balance.balance.limits_telemetry import register_limits_telemetry
from fsm_balance.balance.observation import BalanceObservation
from fsm_balance.fsm.api import Ctl
from fsm_balance.telemetry import (
    ArrayInput,
    Arrow,
    Button,
    Checkbox,
    Label,
    NumberInput,
)

XYZ = ("x", "y", "z")
CATEGORY = ("Compliant balance",)
VECTOR_RATE = 5.0  # [Hz] the LQR vectors in the run log (the per-contact wrenches stay at the log's rate)


class LawOwner(Protocol):
    """What the telemetry needs of the law's owner (``CompliantBalance``)."""

    name: str
    law: CompliantLaw
    enabled: bool
    observation: BalanceObservation | None
    command: BalanceCommand | None

    def recompute(self, ctl: Ctl) -> float: ...


def status(owner: LawOwner) -> str:
    law = owner.law
    state = "running" if law.captured else "waiting for the robot to settle (reference capture)"
    g = law.gain
    gain = f"gain {g.ms:.1f} ms ({g.method}), {g.count} computed" if g is not None else "no gain yet"
    return f"**{owner.name}**: {state}  \n{gain}"


def register_telemetry(owner: LawOwner, ctl: Ctl) -> None:
    law = owner.law
    surfaces = law.reference.surfaces if law.reference is not None else ()

    def commanded(pick: Callable[[BalanceCommand], Any]) -> Callable[[], Any]:
        return lambda: pick(owner.command) if owner.command is not None else None

    def set_enabled(value: bool) -> None:
        owner.enabled = bool(value)

    def set_scale(block: str) -> Callable[[float], None]:
        def setter(value: float) -> None:
            law.Q_scale[block] = float(value)
        return setter

    elements: list[Any] = [
        Label("status", lambda: status(owner)),
        Checkbox("Enabled", lambda: owner.enabled, set_enabled, hint="off: the contact tasks hold zero acceleration"),
        *(NumberInput(f"Q scale {b}", lambda b=b: law.Q_scale[b], set_scale(b), min=1e-6, step=0.1,
                      hint="multiplies this block of Q; applied by Recompute gain") for b in ("com", "contact")),
        Button("Recompute gain", lambda: owner.recompute(ctl), hint="new LQR gain around the current state with these W and Q"),
    ]
    if law.feedback is not None:
        nx, nu = law.feedback.model.nx, 6 * len(surfaces)
        for key in ("x", "z", "y"):
            ctl.logger.add(owner, f"balance/{key}", commanded(lambda c, key=key: getattr(c.output, key)), size=nx, rate=VECTOR_RATE)
        ctl.logger.add(owner, "balance/u", commanded(lambda c: c.output.u), size=nu, rate=VECTOR_RATE)
        ctl.logger.add(owner, "balance/switch_blend", commanded(lambda c: c.blend))
        register_limits_telemetry(owner, ctl)
    for s in surfaces:
        _contact_entries(owner, ctl, s)
        elements.append(Arrow(f"reference force {s}", lambda s=s: ctl.real.frame_pose(s)[1].copy(),
                              lambda s=s: law.feedback.reference_wrenches()[s][0].copy() if law.feedback is not None else None))
        _w_inputs(owner, ctl, s)
    ctl.gui.add(owner, CATEGORY, *elements)


def _contact_entries(owner: LawOwner, ctl: Ctl, s: str) -> None:
    law = owner.law

    def measured(k: int) -> Callable[[], np.ndarray | None]:
        def get() -> np.ndarray | None:
            if owner.command is None or owner.observation is None:
                return None
            c = owner.observation.contact(s)
            return (c.force, c.moment)[k]
        return get

    def reference(k: int, surface_frame: bool = False) -> Callable[[], np.ndarray | None]:
        def get() -> np.ndarray | None:
            if owner.command is None or law.feedback is None:
                return None
            w = law.feedback.reference_wrenches()[s][k]
            return ctl.real.frame_pose(s)[0].T @ w if surface_frame else w
        return get

    def normal_error() -> float | None:
        ref = reference(0, surface_frame=True)()
        w = ctl.measured_wrench(s)
        return None if ref is None or w is None else float(w[0][2] - ref[2])

    for k, kind in enumerate(("force", "moment")):
        unit = "N" if kind == "force" else "N.m"
        ctl.logger.add(owner, f"balance/{s}/{kind}", measured(k), unit=unit, labels=XYZ)
        ctl.logger.add(owner, f"balance/{s}/{kind}_ref", reference(k), unit=unit, labels=XYZ)
        ctl.logger.add(owner, f"contacts/{s}/reference/{kind}", reference(k, surface_frame=True), unit=unit, labels=XYZ)
    ctl.logger.add(owner, f"contacts/{s}/normal_force_error", normal_error, unit="N")


def _w_inputs(owner: LawOwner, ctl: Ctl, s: str) -> None:
    law = owner.law

    def setter(k: int) -> Callable[[np.ndarray], None]:
        def set_w(value: np.ndarray) -> None:
            w = list(law.effective_w(s))
            w[k] = np.clip(np.asarray(value, float).reshape(3), 0.0, 0.99)
            law.W_override[s] = (w[0], w[1])
        return set_w

    ctl.gui.add(owner, (*CATEGORY, f"W {s}"),
                ArrayInput("W force", lambda: law.effective_w(s)[0], setter(0), min=(0.0,) * 3, max=(0.99,) * 3, step=0.01),
                ArrayInput("W moment", lambda: law.effective_w(s)[1], setter(1), min=(0.0,) * 3, max=(0.99,) * 3, step=0.01))
